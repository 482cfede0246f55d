"""``export``: a program's played-back joint trajectory for ROS 2 and real controllers.

Formats: ``ros2-bag`` (a ROS 2 bag folder via rosbags: JointTrajectory + PoseStamped tool poses),
``joint-trajectory-yaml`` (the JointTrajectory as ``ros2 topic echo`` prints it), ``csv-joints``
(t, joint angles, rates, accelerations). See :mod:`trainer.exchange.ros2` for joints and topics.
"""
from __future__ import annotations

from trainer.cli._options import add_common, check_args_outputs, config_from_args

FORMATS = ("ros2-bag", "joint-trajectory-yaml", "csv-joints")


def register(sub) -> None:
    p = sub.add_parser("export", help="export a program's retimed joint trajectory (ROS 2 bag, YAML, CSV)")
    p.add_argument("program", help="the program (*.motion.json)")
    p.add_argument("--format", required=True, choices=FORMATS)
    p.add_argument("--out", required=True, metavar="PATH", help="output file (a folder for ros2-bag)")
    p.add_argument("--timing", default=None, choices=["process", "recorded", "optimal", "scaled"],
                   help="as for playback (default as playback's: process for a program with a trigger, "
                        "else recorded)")
    p.add_argument("--velocity-scale", type=float, default=1.0, help="joint velocity limits x K, K in (0, 1]")
    p.add_argument("--time-factor", type=float, default=1.0,
                   help="for --timing scaled: recorded times x this factor (2 = half speed)")
    p.add_argument("--rate", type=float, default=None, help="trajectory points per second (default: the program's rate)")
    add_common(p, report=False)
    p.set_defaults(func=run)


def run(args) -> int:
    import os

    from trainer.errors import ConfigError
    from trainer.exchange import ros2
    from trainer.files.atomic import atomic_write_bytes
    from trainer.files.motion_file import load_operator_file
    from trainer.playback import plan_playback

    if args.format == "ros2-bag":  # a folder: the policy's file checks do not apply
        from trainer.files.outputs import check_out_dir

        check_out_dir("--out", args.out, [("program", args.program)])
        if os.path.isdir(args.out) and not args.force:
            raise ConfigError(f"--out {args.out}: exists; not overwritten (use --force, or name another folder)")
        if os.path.isdir(args.out) and not os.path.exists(os.path.join(args.out, "metadata.yaml")):
            raise ConfigError(f"--out {args.out}: a folder that is not a ROS 2 bag; not replaced")
        if os.path.abspath(args.program).startswith(os.path.abspath(args.out) + os.sep):
            raise ConfigError(f"--out {args.out}: holds the input program; not replaced")
    else:
        check_args_outputs(args, [("--out", args.out)], [("program", args.program)])
    if args.rate is not None and not args.rate > 0:
        raise ConfigError(f"--rate must be positive, got {args.rate}")
    cfg = config_from_args(args)
    program = load_operator_file(args.program, "program")  # a motion file or a CSV
    plan = plan_playback(program, timing=args.timing, velocity_scale=args.velocity_scale,
                         time_factor=args.time_factor, arm=cfg.arm,
                         hydraulics=cfg.hydraulics)  # timing None: the one playback would take
    timing = plan.figures["timing"]
    traj = ros2.sample_plan(plan, args.rate or program.sample_rate_hz)
    if args.format == "ros2-bag":
        ros2.write_bag(args.out, program, traj)
    elif args.format == "joint-trajectory-yaml":
        atomic_write_bytes(args.out, ros2.trajectory_yaml(traj).encode())
    else:
        atomic_write_bytes(args.out, ros2.joints_csv(traj).encode())
    print(f"{args.format}: {len(traj['t'])} trajectory points over {plan.duration:.3f} s "
          f"({timing} timing), {len(program)} tool poses -> {args.out}")
    return 0
