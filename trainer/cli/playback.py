"""``playback``: replay a recorded program — moved to a new frame, with a new tool — and measure it."""
from __future__ import annotations

import os

from trainer.cli._options import add_common, add_preset, check_args_outputs, config_from_args, print_run_tail, reporting
from trainer.cli.mcap_info import add_mcap, mcap_observers


#: samples a program needs to be played back: a start and an end (plan_playback resamples 2 or 3
#: samples for its cubic spline; two play as a straight move)
MIN_SAMPLES = 2


def register(sub) -> None:
    p = sub.add_parser("playback", help="play a recorded program back on the robot (Fig. 2.4) and measure it")
    p.add_argument("program", help="the program to play (*.motion.json)")
    p.add_argument("--frame", default=None, metavar="dx,dy,dz,rx,ry,rz",
                   help="refer the program to a new frame B: metres and degrees, rotations about base x, y, z")
    p.add_argument("--tool", default=None, metavar="FILE|dx,dy,dz",
                   help="new tool description F: a translation in m, 6 values as --frame, or a JSON file with a 4x4")
    # the names of trainer.playback.retime.SPEED_CAPS (not imported here: toppra is slow to import)
    p.add_argument("--timing", default=None, choices=["process", "recorded", "optimal", "scaled"],
                   help="process: the recorded speed where the gun sprays, time-optimal where it is off "
                        "(default for a program with a trigger); recorded: the recorded timing, slowed only "
                        "where a limit would break (default otherwise); time-optimal (toppra); or scaled "
                        "(recorded x --time-factor)")
    p.add_argument("--velocity-scale", type=float, default=1.0, help="joint velocity limits x K, K in (0, 1]")
    p.add_argument("--time-factor", type=float, default=1.0,
                   help="for --timing scaled: recorded times x this factor (2 = half speed)")
    add_preset(p)
    p.add_argument("--fault", action="append", default=[], metavar="KIND@T[:k=v,...]",
                   help="inject a fault (see 'record --help'); repeatable")
    p.add_argument("--out", default=None, metavar="FILE", help="write the executed program here")
    add_common(p)
    add_mcap(p)
    p.set_defaults(func=run)


def _tool(text):
    import json

    import numpy as np

    from trainer.errors import ConfigError
    from trainer.playback import tool_from_flag

    if os.path.isfile(text):
        try:
            with open(text, encoding="utf-8") as fh:
                obj = json.load(fh)
            H = np.asarray(obj["tool"] if isinstance(obj, dict) else obj, dtype=float)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ConfigError(f"--tool {text}: not a JSON 4x4 pose ({exc})") from None
        from trainer.playback.frames import check_pose

        return check_pose(H, f"--tool {text}")
    return tool_from_flag(text)


def run(args) -> int:
    tool_file = args.tool if args.tool is not None and os.path.isfile(args.tool) else None
    check_args_outputs(args, [("--out", args.out), ("--mcap", args.mcap)],
                       [("program", args.program), ("tool file", tool_file)])
    with reporting(args) as report:
        report["program"] = args.program
        return _run(args, report)


def _run(args, report: dict) -> int:
    from trainer.engine.faults import parse_fault
    from trainer.files.motion_file import load_operator_file, save_program
    from trainer.playback import frame_from_flag, plan_playback
    from trainer.playback.run import playback_run

    from trainer.errors import ConfigError, PlaybackError

    if args.time_factor != 1.0 and args.timing != "scaled":
        raise ConfigError(f"--time-factor {args.time_factor:g} only applies to --timing scaled "
                          f"(this run: --timing {args.timing})")
    cfg = config_from_args(args)
    faults = [parse_fault(f) for f in args.fault]
    B = frame_from_flag(args.frame) if args.frame is not None else None
    F = _tool(args.tool) if args.tool is not None else None
    program = load_operator_file(args.program, "program")  # a motion file or a CSV, told apart by content
    if len(program) < MIN_SAMPLES:
        raise PlaybackError(f"{args.program}: {len(program)} sample(s); playback needs at least {MIN_SAMPLES} "
                            "(a start and an end; two play as a straight move)")
    try:
        plan = plan_playback(program, frame=B, tool=F, timing=args.timing, velocity_scale=args.velocity_scale,
                             time_factor=args.time_factor, arm=cfg.arm, hydraulics=cfg.hydraulics)
    except Exception as exc:
        unreachable = getattr(exc, "samples", None)
        if unreachable is not None:
            report["unreachable_samples"] = [int(i) for i in unreachable]
        raise
    observers = mcap_observers(args, program_path=plan.desired_poses)
    res = playback_run(cfg, plan, faults=faults, observers=observers)
    report.update(res.report)
    from trainer.paint.report import paint_playback

    report.update(paint_playback(plan, program, res, cfg.paint))
    if args.mcap:
        report["mcap"] = args.mcap
    if args.out and res.program is not None:
        save_program(res.program, args.out)
        report["out"] = args.out
    _print(report)
    return 0 if report.get("stop_reason") is None else 4


def _print(r: dict) -> None:
    appr = r.get("approach_s") or 0.0
    print(f"played {r['recorded_duration_s']:.2f} s of program in {r['duration_s']:.2f} s ({r['timing']} timing; "
          f"retimed in {r['retime_wall_s'] * 1e3:.0f} ms), after a {appr:.2f} s move to the start; "
          f"simulated at {r['real_time_factor'] or 0:.1f}x real time")
    print(f"  tool path error: rms {r['tool_path_error_rms_m'] * 1e3:.3f} mm, max {r['tool_path_error_max_m'] * 1e3:.3f} mm "
          f"(geometric); max {r['tool_path_error_along_max_m'] * 1e3:.3f} mm at the same path parameter")
    print(f"  tool axis error: rms {r['tool_axis_error_rms_rad'] * 1e3:.2f} mrad, max {r['tool_axis_error_max_rad'] * 1e3:.2f} mrad; "
          f"arc length ratio {r['arc_length_ratio']:.4f}; smoothing deviation {r['smoothing_deviation_m'] * 1e3:.3f} mm")
    if r.get("holds"):
        held = r.get("hold_error_max_m")
        print(f"  {len(r['holds'])} hold(s) where the program stands still; tool off the stop point by at most "
              f"{held * 1e3:.3f} mm" if held is not None else f"  {len(r['holds'])} hold(s)")
    print(f"  limit ratios (dense check): velocity {r['max_joint_velocity_ratio']:.3f}, acceleration "
          f"{r['max_joint_acceleration_ratio']:.3f}")
    slowed = [x for x in r.get("slowed") or [] if x.get("why") == "limit"]
    if slowed and r.get("timing") != "optimal":
        lost = sum(x["lost_s"] for x in slowed)
        worst = min(slowed, key=lambda x: x["factor"])
        print(f"  slowed by a limit in {len(slowed)} stretch(es), {lost:.2f} s in all; slowest at "
              f"{worst['start_s']:.2f}-{worst['end_s']:.2f} s of the program, x{worst['factor']:.2f} of its speed")
        if r.get("timing") == "process":
            print(f"  (gun-on stretches: the film there is thicker by up to "
                  f"{max(x.get('film_gain', 0.0) for x in slowed) * 100:.0f} %)")
    elif r.get("timing") != "optimal":
        print("  no limit slowed the timing")
    if r.get("ok") is False:
        print("  NOT OK: " + "; ".join(r.get("not_ok", [])))
    elif r.get("ok"):
        print("  ok: within every tolerance")
    print_run_tail(r, "executed program")
