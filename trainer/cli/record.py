"""``record``: the robot tracks a simulated operator's tool and records its motion."""
from __future__ import annotations

import os
import signal
import sys

from trainer.cli._options import add_common, add_preset, check_args_outputs, check_duration, config_from_args, print_run_tail, reporting
from trainer.cli._progress import RunProgress, add_quiet
from trainer.cli.mcap_info import add_mcap, mcap_observers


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
    add_mcap(p)
    add_quiet(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.files.journal import journal_path
    from trainer.files.outputs import Output

    operator_file = args.operator if os.path.exists(args.operator) else None
    journal = None if args.out is None else str(journal_path(args.out))
    check_args_outputs(args, [("--out", args.out), Output("--out's journal", journal, may_exist=True),
                              ("--mcap", args.mcap)], [("operator file", operator_file)])
    with _StopOnSignal() as stop, reporting(args) as report:  # SIGINT/SIGTERM end the run and save it
        return _run(args, report, stop)


def _run(args, report: dict, stop) -> int:
    from trainer.engine.faults import parse_fault
    from trainer.record.operators import make_operator
    from trainer.record.run import record_run

    cfg = config_from_args(args)
    check_duration(args.duration, cfg=cfg)
    faults = [parse_fault(f) for f in args.fault]
    operator = make_operator(args.operator, args.speed)
    rate = args.rate if args.rate is not None else cfg.sim.record_rate_hz
    _check_size(rate, args.duration if args.duration is not None else operator.duration)
    observers = mcap_observers(args) + [RunProgress(args.duration or operator.duration, args)]
    journal = None
    if args.out:
        from trainer.files.journal import JournalWriter
        from trainer.record.run import journal_header

        journal = JournalWriter(args.out, header=journal_header(cfg, operator, args.mode, rate, args.operator))
    try:
        res = record_run(cfg, operator, duration=args.duration, mode=args.mode, rate_hz=args.rate,
                         journal=journal, faults=faults, stop=stop, observers=observers)
        report.update(res.report)
        if args.mcap:
            report["mcap"] = args.mcap
        if stop.signal:
            report["interrupted"] = stop.name
            res.program.meta["interrupted"] = {"signal": stop.name, "sim_time_s": res.report["sim_time_s"]}
        if args.out and len(res.program):
            journal.commit(res.program)  # saved (verified) before the journal goes
            report["out"] = args.out
        elif journal is not None:
            journal.close(final=False)  # nothing was recorded: the empty journal is removed
    except BaseException:
        if journal is not None:
            journal.close(final=False)  # keep the journal: `recover` rebuilds the program from it
            if journal.path.exists():
                report["journal"] = str(journal.path)
                print(f"tr400 record: what was recorded is kept in {journal.path}; save it with "
                      f"'python main.py recover {journal.path}'", file=sys.stderr)
        raise
    _print(report)
    if stop.signal:
        saved = f"{report.get('samples', 0)} samples saved to {args.out}" if report.get("out") else \
            ("nothing was recorded" if not report.get("samples") else "not saved (no --out)")
        print(f"interrupted by {stop.name} at t = {report.get('sim_time_s', 0):.3f} s simulated: {saved}")
        return 128 + stop.signal
    return 0 if report.get("stop_reason") is None else 4


def _check_size(rate_hz: float, duration_s: float) -> None:
    """Refuse, before it starts, a recording whose file could pass what the loader reads."""
    import math

    from trainer.errors import ConfigError
    from trainer.files.motion_file import MAX_SAMPLE_BYTES, max_recording_samples

    n = max_recording_samples()
    if math.isfinite(duration_s) and rate_hz * duration_s > n:
        raise ConfigError(f"a recording of {duration_s:g} s at {rate_hz:g} Hz would hold {rate_hz * duration_s:.0f} "
                          f"samples; at most {n} are recorded (a file of {n * MAX_SAMPLE_BYTES / 2 ** 30:.0f} GiB at "
                          f"most, half the loader's limit): record less, or at a lower --rate")


class _StopOnSignal:
    """While active, SIGINT and SIGTERM set this flag (``is_set()``) instead of raising: the run
    ends after its control step and what was recorded is saved. Further signals only set it
    again, so a second Ctrl-C during the save cannot tear it."""

    def __init__(self):
        self.signal = 0
        self._old = {}

    @property
    def name(self) -> str:
        return signal.Signals(self.signal).name if self.signal else ""

    def is_set(self) -> bool:
        return bool(self.signal)

    def _handle(self, signum, frame):
        if not self.signal:
            self.signal = signum

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: signals stay as they were
                pass
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            # after a signal the process is on its way out: more of them must not interrupt that
            signal.signal(sig, signal.SIG_IGN if self.signal else old)
        return False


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
    print_run_tail(rep, "program")
