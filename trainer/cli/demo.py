"""``demo``: record the zigzag with the headless engine, save it, play it back in a new frame."""
from __future__ import annotations

import os

import numpy as np

from trainer.cli._options import add_common, check_args_outputs, check_duration, config_from_args, maybe_report

NAME = "demo.motion.json"


def register(sub) -> None:
    p = sub.add_parser("demo", help="record the zigzag headless, save it, play it back moved; print what it did")
    p.add_argument("--duration", type=float, default=8.0, help="simulated seconds of recording (default 8)")
    p.add_argument("--out-dir", default=None, metavar="DIR",
                   help="folder for the recording (DIR/demo.motion.json); default: a new folder demo-N here")
    p.add_argument("--out", default=None, metavar="FILE", help="save the recording to FILE instead")
    p.add_argument("--no-playback", action="store_true", help="only record")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from robot_models import tr400

    from trainer.errors import ConfigError
    from trainer.files.motion_file import save_program
    from trainer.record.operators import make_operator
    from trainer.playback import frame_from_flag, plan_playback
    from trainer.playback.run import playback_run
    from trainer.record.run import record_run

    from trainer.files.outputs import check_out_dir

    check_duration(args.duration)
    if args.out is not None and args.out_dir is not None:
        raise ConfigError("--out and --out-dir: give one of them")
    if args.out is not None:
        out = args.out
        check_args_outputs(args, [("--out", out)])
    else:
        folder = args.out_dir if args.out_dir is not None else _free_folder_name()
        check_out_dir("--out-dir", folder)
        out = os.path.join(folder, NAME)
        check_args_outputs(args, [("--out-dir", out)] if os.path.isdir(folder) else [])
    cfg = config_from_args(args)
    check_duration(args.duration, cfg=cfg)
    if args.out is None:
        os.makedirs(folder, exist_ok=args.out_dir is not None)  # a fresh folder is never one that exists
    args.out = out
    home = tr400.home_theta(cfg.arm)
    S = tr400.sensor_pose(home, cfg.arm)
    print("TR400 home pose (base frame: y up, z reach, x lateral)")
    print("  theta [deg]      :", " ".join(f"{np.degrees(t):7.2f}" for t in home))
    print("  sensor origin [m]:", " ".join(f"{v:7.3f}" for v in S[:3, 3]))
    print(f"1. record: an operator paints the zigzag at 0.3 m/s; the robot tracks the tool "
          f"(preset {cfg.control.preset}), {args.duration:g} s")
    rec = record_run(cfg, make_operator("zigzag"), duration=args.duration)
    r = rec.report
    save_program(rec.program, args.out)
    print(f"   {r['samples']} samples at 80 Hz saved to {args.out}; simulated at {r['real_time_factor']:.1f}x real time")
    print(f"   tracking deviation max {r['max_radial_deviation_m'] * 1e3:.2f} mm (range 12 mm); recording error "
          f"max {r['recording_position_error_max_m'] * 1e3:.3f} mm — C = T·M·ᴹD is exact while tracking lags")
    report = {"record": r}
    if not args.no_playback and r["stop_reason"] is None:
        frame = "0.1,0.05,-0.1,0,10,0"
        print(f"2. playback: the program moved to a new frame ({frame}: m, deg), at the recorded timing "
              f"(as the Trallfa systems played back, Section 1.3; slowed only where a limit would break)")
        plan = plan_playback(rec.program, frame=frame_from_flag(frame), timing="recorded", arm=cfg.arm,
                             hydraulics=cfg.hydraulics)
        pb = playback_run(cfg, plan).report
        print(f"   {pb['recorded_duration_s']:.2f} s of program played in {pb['duration_s']:.2f} s at recorded "
              f"timing, after a {pb['approach_s']:.2f} s move to the start (velocity limit ratio "
              f"{pb['max_joint_velocity_ratio']:.2f}); tool path error rms {pb['tool_path_error_rms_m'] * 1e3:.2f} mm, "
              f"max {pb['tool_path_error_max_m'] * 1e3:.2f} mm; axis max {pb['tool_axis_error_max_rad'] * 1e3:.2f} mrad; "
              f"arc length ratio {pb['arc_length_ratio']:.4f}; {'ok' if pb['ok'] else 'NOT OK: ' + '; '.join(pb['not_ok'])}")
        report["playback"] = pb
    maybe_report(args, report)
    return 0 if r["stop_reason"] is None else 4


def _free_folder_name(base: str = ".") -> str:
    """A folder name ``demo-N`` in ``base`` that is not taken (the lowest N)."""
    n = 1
    while os.path.lexists(os.path.join(base, f"demo-{n}")):
        n += 1
    return os.path.join(base, f"demo-{n}")
