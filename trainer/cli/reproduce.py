"""``reproduce``: the dissertation's printed figures beside this project's models; its figures as
PNG (``--figures DIR``) and the fidelity page (``--fidelity FILE``, docs/fidelity.md)."""
from __future__ import annotations

import sys

from trainer.cli._options import add_common, check_args_outputs, config_from_args, maybe_report
from trainer.cli._progress import add_quiet


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="table of the dissertation's figures vs this project's models (SI)")
    p.add_argument("--figures", metavar="DIR", help="draw the seed's figures from the models as PNG into DIR")
    p.add_argument("--fidelity", metavar="MD", help="write the fidelity page (Markdown), e.g. docs/fidelity.md")
    add_common(p)
    add_quiet(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import os

    from trainer.files.outputs import check_out_dir
    from trainer.studies.fidelity import all_rows
    from trainer.studies.seed_figures import FIGURE_FILES

    outputs = [("--fidelity", args.fidelity)]
    if args.figures is not None:
        check_out_dir("--figures", args.figures)  # a folder (write_all makes a new one)
        if os.path.isdir(args.figures):
            outputs += [("--figures", os.path.join(args.figures, f)) for f in FIGURE_FILES]
    check_args_outputs(args, outputs)
    cfg = config_from_args(args)
    rows = all_rows(cfg)
    print(f"{'name':<18} {'equation':<26} {'seed':>11} {'model':>11} {'diff':>8}  within  source")
    for r in rows:
        d = "" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+.1f} %"
        print(f"{r['name']:<18} {r['equation']:<26} {r['seed']:>11.4g} {r['model']:>11.4g} {d:>8}  "
              f"{'yes' if r['within'] else 'NO ':<6}  {r['source']}")
    n_in = sum(r["within"] for r in rows)
    print(f"{len(rows)} rows, {n_in} within tolerance ({100 * n_in / len(rows):.0f} %)"
          " (rows marked 'experiment' come from Table A4.1's experimental gains)")
    log = lambda s: print(s, file=sys.stderr)  # noqa: E731
    if args.figures:
        from trainer.studies.seed_figures import write_all

        from trainer.cli._progress import bar

        progress = bar(len(FIGURE_FILES), "figures", args, unit="figure")
        try:
            paths = write_all(cfg, args.figures, log if progress.disable else progress.write, done=progress.update)
        finally:
            progress.close()
        print(f"{len(paths)} figures written to {args.figures}")
    if args.fidelity:
        from trainer.files.atomic import atomic_write_text
        from trainer.studies.fidelity import page

        atomic_write_text(args.fidelity, page(cfg, log))
        print(f"fidelity page written to {args.fidelity}")
    maybe_report(args, {"rows": rows, "n_rows": len(rows), "n_within": n_in})
    return 0
