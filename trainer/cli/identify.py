"""``identify``: fit the ``identified`` parameter set to Appendix A4's experiments (trainer.studies.identify)."""
from __future__ import annotations

import json
import sys

from trainer.cli._options import maybe_report


def register(sub) -> None:
    p = sub.add_parser("identify", help="fit the identified parameter set to the A4.2 experiments (scipy.optimize)")
    p.add_argument("--out", metavar="JSON", help="write the parameter set here (default: print it)")
    p.add_argument("--force", action="store_true", help="replace an existing --out/--report file")
    p.add_argument("--maxfev", type=int, default=40, help="largest number of model evaluations of the fit (default 40)")
    p.add_argument("--report", metavar="FILE", help="write the fit's figures as JSON (SI units)")
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.errors import ConfigError
    from trainer.files.atomic import write_json
    from trainer.files.outputs import check_outputs
    from trainer.studies import identify

    if args.maxfev < 1:
        raise ConfigError(f"--maxfev must be at least 1, got {args.maxfev}")
    check_outputs([("--out", args.out), ("--report", args.report)], force=args.force)
    log = lambda s: print(s, file=sys.stderr)  # noqa: E731
    log("ct in the printed units (ct_scale = 1), β swept:")
    infeasible = identify.printed_units_infeasible()
    for row in infeasible:
        log(f"  beta {row['beta_pa']:.0e} Pa: unstable presets {','.join(row['unstable_presets']) or 'none'}; "
            f"met: {', '.join(k for k, v in row['constraints'].items() if v) or 'none'}")
    log("fit of " + ", ".join(f[0] for f in identify.FREE) + ":")
    res = identify.fit(maxfev=args.maxfev, log=log)
    pset = identify.parameter_set(res, infeasible)
    for k, v in pset["fit"]["constraints"].items():
        log(f"  {k:<12} {'met' if v else 'NOT met'}")
    if args.out:
        write_json(args.out, pset)
        log(f"parameter set written to {args.out}")
    else:
        print(json.dumps(pset, indent=2))
    maybe_report(args, pset)
    return 0
