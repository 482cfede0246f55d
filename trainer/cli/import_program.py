"""``import``: a program from a ROS 2 bag topic (``PoseStamped`` or ``JointTrajectory``).

The module is not called ``import.py`` (a keyword); it registers the command ``import``.
"""
from __future__ import annotations

from trainer.cli._options import add_force, check_args_outputs


def register(sub) -> None:
    p = sub.add_parser("import", help="read a program from a ROS 2 bag (PoseStamped or JointTrajectory topic)")
    p.add_argument("bag", help="a ROS 2 bag folder (e.g. written by 'export --format ros2-bag')")
    p.add_argument("--topic", default=None,
                   help="the topic to read (default /tr400/tool_poses if present, else /tr400/joint_trajectory)")
    p.add_argument("--out", required=True, metavar="FILE", help="write the program here (*.motion.json)")
    add_force(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import os

    from trainer.files.motion_file import save_program
    from trainer.exchange.ros2 import read_program

    check_args_outputs(args, [("--out", args.out)], [("bag", args.bag)])
    if os.path.abspath(args.out).startswith(os.path.abspath(args.bag) + os.sep):
        from trainer.errors import ConfigError

        raise ConfigError(f"--out {args.out}: inside the input bag {args.bag}; not written there")
    program = read_program(args.bag, args.topic)
    save_program(program, args.out)
    print(f"imported {len(program)} samples over {program.duration:.3f} s from {args.bag} "
          f"({program.meta.get('topic')}) -> {args.out}")
    return 0
