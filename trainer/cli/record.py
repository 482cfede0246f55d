"""``record``: the robot tracks a simulated operator's tool and records its motion."""
from __future__ import annotations

import os

from trainer.cli._options import add_common, add_preset, check_args_outputs, config_from_args, reporting


def register(sub) -> None:
    p = sub.add_parser("record", help="track a simulated operator's tool and record its motion (Fig. 2.3)")
    p.add_argument("--operator", default="zigzag",
                   help="zigzag, circle, figure8, line, step, hold, or a CSV/motion file (default zigzag)")
    p.add_argument("--speed", type=float, default=1.0, help="speed factor of the operator motion (default 1)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the whole motion)")
    add_preset(p)
    p.add_argument("--mode", default="hand-operated", choices=["hand-operated", "assisted"],
                   help="hand-operated tool (C = T·M·ᴹD) or assisted tool operation (C = T·E)")
    p.add_argument("--rate", type=float, default=None, help="recording rate in Hz (default 80)")
    p.add_argument("--fault", action="append", default=[], metavar="KIND@T[:k=v,...]",
                   help="inject a fault at T s: sensor-dropout, sensor-noise-burst, marker-jump, "
                        "valve-stuck (servo=N), pressure-sensor-bias (servo=N,bias=PA), supply-loss; repeatable")
    p.add_argument("--out", default=None, metavar="FILE", help="write the program here (*.motion.json)")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.files.journal import journal_path
    from trainer.files.outputs import Output

    operator_file = args.operator if os.path.exists(args.operator) else None
    journal = None if args.out is None else str(journal_path(args.out))
    check_args_outputs(args, [("--out", args.out), Output("--out's journal", journal, may_exist=True)],
                       [("operator file", operator_file)])
    with reporting(args) as report:
        return _run(args, report)


def _run(args, report: dict) -> int:
    from trainer.errors import ConfigError
    from trainer.engine.faults import parse_fault
    from trainer.record.operators import make_operator
    from trainer.record.run import record_run

    cfg = config_from_args(args)
    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration must be positive, got {args.duration}")
    faults = [parse_fault(f) for f in args.fault]
    operator = make_operator(args.operator, args.speed)
    journal = None
    if args.out:
        from trainer.files.journal import JournalWriter

        from robot_models.tr400 import sensor_mount

        rate = args.rate if args.rate is not None else cfg.sim.record_rate_hz
        journal = JournalWriter(args.out, header={
            "mode": args.mode, "sample_rate_hz": rate, "sensor_mount": sensor_mount(cfg.arm).tolist(),
            "operator": args.operator, "preset": cfg.control.preset})
    try:
        res = record_run(cfg, operator, duration=args.duration, mode=args.mode, rate_hz=args.rate, journal=journal,
                         faults=faults)
        report.update(res.report)
        if args.out:
            journal.commit(res.program)
            report["out"] = args.out
    except BaseException:
        if journal is not None:
            journal.close(final=False)  # keep the journal: `recover` rebuilds the program from it
            report["journal"] = str(journal.path) if hasattr(journal, "path") else args.out + ".journal"
        raise
    _print(report)
    return 0 if report.get("stop_reason") is None else 4


def _print(rep: dict) -> None:
    def mm(key):
        v = rep.get(key)
        return "-" if v is None else f"{v * 1e3:.3f} mm"

    print(f"recorded {rep.get('samples', 0)} samples over {rep['sim_time_s']:.2f} s simulated "
          f"({rep['real_time_factor'] or 0:.1f}x real time), preset {rep['preset']}, mode {rep.get('mode')}")
    print(f"  tracking: max radial deviation {mm('max_radial_deviation_m')}, rms {mm('rms_radial_deviation_m')}, "
          f"max axial {mm('max_axial_deviation_m')}")
    print(f"  recording error vs the true marker path: rms {mm('recording_position_error_rms_m')}, "
          f"max {mm('recording_position_error_max_m')}")
    if rep.get("max_pressure_pa") is not None:
        print(f"  pressures: {rep['min_pressure_pa'] / 1e5:.1f} .. {rep['max_pressure_pa'] / 1e5:.1f} bar")
    if rep.get("stop_reason"):
        print(f"  PROTECTIVE STOP at {rep['stop_time_s']:.3f} s: {rep['stop_reason']}")
    if rep.get("out"):
        print(f"  program written to {rep['out']}")
