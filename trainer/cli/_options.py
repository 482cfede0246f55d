"""One module per headless subcommand; each defines ``register(subparsers)``.

Shared flags (``--set``, ``--report``, ``--seed``, ``--force``) come from :func:`add_common`.
Every command calls :func:`check_args_outputs` with its outputs and inputs before any work
starts (the output policy of :mod:`trainer.files.outputs`).
"""
from __future__ import annotations

import argparse

from trainer.files.atomic import write_json
from trainer.config import make_config


def add_common(parser: argparse.ArgumentParser, report: bool = True) -> None:
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                        help="override a model parameter, e.g. --set hydraulics.beta=5e8 (repeatable)")
    parser.add_argument("--seed", type=int, default=None, help="seed of every random source (default: sim.seed)")
    parser.add_argument("--params", default="printed", choices=("printed", "identified"),
                        help="parameter set: printed (the dissertation's constants, default) or identified "
                             "(fitted to Appendix A4's experiments; see docs/fidelity.md); --set applies on top")
    if report:
        parser.add_argument("--report", metavar="FILE", help="write the run's figures as JSON (SI units)")
    add_force(parser)


def add_force(parser: argparse.ArgumentParser) -> None:
    """``--force``: outputs may replace existing files (never an input, never another output)."""
    parser.add_argument("--force", action="store_true",
                        help="replace existing output files (an input or another output is never replaced)")


def check_args_outputs(args, outputs=(), inputs=()) -> None:
    """The output policy (:func:`trainer.files.outputs.check_outputs`) for this command's
    ``--report`` (if it has one) and ``outputs``, against ``inputs``; ``--force`` from ``args``.
    Call it before any work starts."""
    from trainer.files.outputs import check_outputs

    report = getattr(args, "report", None)
    check_outputs([*outputs, ("--report", report)], inputs, force=bool(getattr(args, "force", False)))


from trainer.config import MAX_DURATION_S  # noqa: E402  (the one limit, shared with playback plans)


def check_duration(value, flag: str = "--duration", cfg=None) -> None:
    """``--duration``: None (the default) or a positive number of simulated seconds up to a week
    — and, given the run's ``cfg``, at least one control period (a shorter run computes nothing)."""
    from trainer.errors import ConfigError

    if value is None:
        return
    if not 0 < value <= MAX_DURATION_S:
        raise ConfigError(f"{flag} must be in (0, {MAX_DURATION_S:.0f}] s (a week), got {value:g}")
    if cfg is not None and value < cfg.sim.control_period:
        raise ConfigError(f"{flag} {value:g} s is shorter than one control period (sim.control_period = "
                          f"{cfg.sim.control_period:g} s)")


PRESET_HELP = "servo controller preset: 1..6 (Table A4.1), zn-p, zn-pi, fb-p, fb-pi (default fb-pi)"


def add_preset(parser: argparse.ArgumentParser) -> None:
    """``--preset NAME``: shorthand for ``--set control.preset=NAME`` (applied by :func:`config_from_args`)."""
    parser.add_argument("--preset", default=None, help=PRESET_HELP)


def config_from_args(args):
    """The run's :class:`trainer.config.Config` from ``--set``, ``--preset`` and ``--seed``."""
    from trainer.config import apply_override
    from trainer.errors import ConfigError

    from trainer.parameter_sets import overrides as set_overrides

    cfg = make_config(set_overrides(getattr(args, "params", None)) + list(args.overrides))
    preset = getattr(args, "preset", None)
    if preset is not None:
        try:
            apply_override(cfg, f"control.preset={preset}")
        except ConfigError as exc:
            raise ConfigError(str(exc).replace(f"set control.preset={preset}", f"--preset {preset}", 1)) from None
    if getattr(args, "seed", None) is not None:  # validated as sim.seed is, the message naming the flag
        try:
            apply_override(cfg, f"sim.seed={int(args.seed)}")
        except ConfigError as exc:
            raise ConfigError(str(exc).replace(f"set sim.seed={int(args.seed)}", f"--seed {args.seed}", 1)) from None
    return cfg


#: where ``--report -`` writes its JSON (set by the CLI entry, which sends the command's own
#: lines to stderr meanwhile, so that stdout holds the JSON alone)
REPORT_STDOUT = None


def maybe_report(args, report: dict) -> None:
    if getattr(args, "report", None) == "-":
        import json
        import sys

        from trainer.files.atomic import json_default

        out = REPORT_STDOUT or sys.stdout
        out.write(json.dumps(report, indent=2, allow_nan=False, default=json_default) + "\n")
        out.flush()
    elif getattr(args, "report", None):
        write_json(args.report, report)


class reporting:
    """``with reporting(args) as report:`` — the ``--report`` file is written however the block ends.

    The block fills the dict; on an exception the report also gets ``"error"`` (the message)
    and ``"ok": false``, and the exception goes on to the CLI edge, which prints it.
    """

    def __init__(self, args):
        self.args = args
        self.report: dict = {}

    def __enter__(self) -> dict:
        return self.report

    def __exit__(self, exc_type, exc, tb):
        if exc is not None:
            self.report["ok"] = False
            self.report["error"] = str(exc) or exc_type.__name__
        else:
            self.report.setdefault("ok", self.report.get("stop_reason") is None)
        try:
            maybe_report(self.args, self.report)
        except OSError as werr:
            if exc is None:
                raise
            import sys

            print(f"tr400: could not write --report {self.args.report}: {werr}", file=sys.stderr)
        return False


def print_run_tail(rep: dict, written: str) -> None:
    """The last lines of a record or playback summary: the coat, a protective stop, where the
    program (``written`` names it) and the MCAP log went."""
    if rep.get("film_mean_m") is not None:
        from trainer.paint.report import film_line

        print(film_line(rep))
    if rep.get("stop_reason"):
        print(f"  PROTECTIVE STOP at {rep['stop_time_s']:.3f} s: {rep['stop_reason']}")
    if rep.get("out"):
        print(f"  {written} written to {rep['out']}")
    if rep.get("mcap"):
        print(f"  MCAP log written to {rep['mcap']}")
