"""One module per headless subcommand; each defines ``register(subparsers)``.

Shared flags (``--set``, ``--report``, ``--seed``) come from :func:`add_common`.
"""
from __future__ import annotations

import argparse

from ..atomic import write_json
from ..config import make_config


def add_common(parser: argparse.ArgumentParser, report: bool = True) -> None:
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                        help="override a model parameter, e.g. --set hydraulics.beta=5e8 (repeatable)")
    parser.add_argument("--seed", type=int, default=None, help="seed of every random source (default: sim.seed)")
    if report:
        parser.add_argument("--report", metavar="FILE", help="write the run's figures as JSON (SI units)")


def config_from_args(args):
    """The run's :class:`trainer.config.Config` from ``--set`` and ``--seed``."""
    cfg = make_config(args.overrides)
    if getattr(args, "seed", None) is not None:
        cfg.sim.seed = int(args.seed)
    return cfg


def maybe_report(args, report: dict) -> None:
    if getattr(args, "report", None):
        write_json(args.report, report)
