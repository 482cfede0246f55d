"""``demo``: run the headless engine on a built-in example and say what it did."""
from __future__ import annotations

import time

import numpy as np

from . import add_common, config_from_args, maybe_report


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the headless engine on a built-in example and print what it did")
    p.add_argument("--duration", type=float, default=3.0, help="simulated seconds (default 3)")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from robot_models import tr400
    from ..errors import ConfigError
    from ..sim import ArmSim

    if not args.duration > 0:
        raise ConfigError(f"--duration must be positive, got {args.duration}")
    cfg = config_from_args(args)
    home = tr400.home_theta(cfg.arm)
    S = tr400.sensor_pose(home, cfg.arm)
    print("TR400 home pose (base frame: y up, z reach, x lateral)")
    print("  theta [deg]      :", " ".join(f"{np.degrees(t):7.2f}" for t in home))
    print("  sensor origin [m]:", " ".join(f"{v:7.3f}" for v in S[:3, 3]))
    print("  sensor axis      :", " ".join(f"{v:7.3f}" for v in S[:3, 2]))
    # A few seconds of motion: a smooth torque pulse on joints 1 and 3 under spring balancing.
    sim = ArmSim(cfg.arm, dt=cfg.sim.dt, gravity=cfg.sim.gravity, spring_balance=cfg.sim.spring_balance)
    steps = int(round(args.duration / cfg.sim.dt))
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * cfg.sim.dt
        pulse = np.sin(np.pi * t / args.duration) if t < args.duration else 0.0
        sim.apply_torques(np.array([3.0, 0.0, -4.0, 0.0, 0.0]) * pulse)
        sim.step()
    wall = time.perf_counter() - t0
    theta, dtheta = sim.read_state()
    S1 = sim.sensor_pose()
    sim.close()
    print(f"simulated {args.duration:.2f} s of motion in {wall:.2f} s ({args.duration / wall:.0f}x real time)")
    print("  theta [deg]      :", " ".join(f"{np.degrees(t):7.2f}" for t in theta))
    print("  sensor origin [m]:", " ".join(f"{v:7.3f}" for v in S1[:3, 3]))
    maybe_report(args, {"sim_time_s": args.duration, "wall_time_s": wall,
                        "theta_rad": theta, "sensor_position_m": S1[:3, 3]})
    return 0
