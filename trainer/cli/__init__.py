"""Headless command line: ``python main.py SUBCOMMAND ...``.

Each subcommand lives in its own module in :mod:`trainer.cli` and exposes
``register(subparsers)`` (adds its parser and sets ``func``) — so adding a command
never edits this file. Errors of the project's own types become one clear line on
stderr and their exit code; bad flags exit 2 (argparse).
"""
from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import signal
import sys
import threading

from trainer.errors import ConfigError, TrainerError
from robot_models.errors import ModelError


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and exit 2, as argparse does, without the usage dump
        self.exit(2, f"{self.prog}: error: {message}\n(see '{self.prog} --help')\n")


def _version() -> str:
    """The installed distribution's version (pyproject.toml), else the package's."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tr400-trainer")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tr400", description=(
        "TR400 direct-training simulator (after F. Dessen, 1988). Without a subcommand the "
        "desktop application opens; with one the headless engine runs."))
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        mod.register(sub)
    return parser


#: The engine's parameter names (ConfigError.parameter) as the commands' flags.
FLAG_NAMES = {"mode": "--mode", "rate_hz": "--rate", "timing": "--timing", "velocity_scale": "--velocity-scale",
              "fault": "--fault", "time_factor": "--time-factor", "speed": "--speed", "servo": "--servo",
              "duration": "--duration", "set": "--set", "grid": "--grid", "range": "--range", "sample": "--sample",
              "jobs": "--jobs", "scheduler": "--scheduler", "params": "--params"}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that every ``finally`` runs (exit 143)."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _quiet_signals() -> None:
    """Ignore further SIGINT/SIGTERM while the process reports and exits: no second traceback."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            signal.signal(sig, signal.SIG_IGN)
        except ValueError:  # not the main thread
            pass


def main(argv=None) -> int:
    """Run one subcommand; its exit status (130 / 143 after SIGINT / SIGTERM, no traceback)."""
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:  # also while the parser imports the subcommands
        _quiet_signals()
        code = 143 if isinstance(exc, Terminated) else 130
        print(f"tr400: {'terminated' if code == 143 else 'interrupted'}", file=sys.stderr)
        return code
    finally:  # (a command that ignores further signals on its way out keeps them ignored)
        if old is not None and signal.getsignal(signal.SIGTERM) is _on_sigterm:
            signal.signal(signal.SIGTERM, old)


def _call(args) -> int:
    """Run the command with numerical warnings off: every input is checked for finite numbers and
    ranges, and a result that overflows is reported as such; numpy's RuntimeWarning lines on
    stderr (overflow in an IK step on an absurd pose) would only bury the one-line message."""
    import warnings

    import numpy as np

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return int(args.func(args) or 0)


def _main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        if getattr(args, "report", None) == "-":  # stdout holds the JSON report alone
            import contextlib

            from trainer.cli import _options

            _options.REPORT_STDOUT = sys.stdout
            try:
                with contextlib.redirect_stdout(sys.stderr):
                    return _call(args)
            finally:
                _options.REPORT_STDOUT = None
        return _call(args)
    except TrainerError as exc:
        text = exc.named(FLAG_NAMES) if isinstance(exc, ConfigError) else str(exc)
        print(f"tr400 {args.command}: {text}", file=sys.stderr)
        return exc.exit_code
    except ModelError as exc:
        print(f"tr400 {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        _quiet_signals()
        code = 143 if isinstance(exc, Terminated) else 130
        print(f"tr400 {args.command}: {'terminated' if code == 143 else 'interrupted'}", file=sys.stderr)
        return code
    except OSError as exc:
        print(f"tr400 {args.command}: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: say so in one line; TR400_DEBUG=1 shows the traceback
        if os.environ.get("TR400_DEBUG"):
            raise
        print(f"tr400 {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(please report it; TR400_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 1
