"""``reproduce``: the dissertation's model-derived figures beside this project's models."""
from __future__ import annotations

from trainer.cli._options import add_common, check_args_outputs, config_from_args, maybe_report


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="table of the dissertation's figures vs this project's models (SI)")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.studies.analysis import reproduce_rows  # noqa: F401  (registers the Section 6.3 rows)
    from trainer.studies.reproduce import reproduce

    check_args_outputs(args, [])
    cfg = config_from_args(args)
    rows = reproduce(cfg)
    print(f"{'name':<16} {'equation':<24} {'seed':>11} {'model':>11} {'diff':>8}  source")
    for r in rows:
        d = "" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+.1f} %"
        print(f"{r['name']:<16} {r['equation']:<24} {r['seed']:>11.4g} {r['model']:>11.4g} {d:>8}  {r['source']}")
    worst = max((abs(r["rel_diff"]) for r in rows if r["source"] == "model" and r["rel_diff"] is not None),
                default=0.0)
    print(f"largest difference on rows the dissertation computes from its model: {100 * worst:.1f} %"
          " (rows marked 'experiment' come from Table A4.1's experimental gains)")
    maybe_report(args, {"rows": rows})
    return 0
