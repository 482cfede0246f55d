"""``sweep``: one run per point of a parameter grid or random sample; one table, one plot."""
from __future__ import annotations

from trainer.cli._options import add_force, check_args_outputs, check_duration
from trainer.cli._progress import add_quiet, bar


def register(sub) -> None:
    p = sub.add_parser("sweep", help="run a parameter grid or random sample (--grid/--range) and tabulate the results")
    p.add_argument("--grid", action="append", default=[], metavar="PATH=V1,V2,...",
                   help="a grid axis: a --set path or operator.speed, operator.name, duration, record.rate_hz, "
                        "step.servo, step.size_mm (repeatable; Cartesian product)")
    p.add_argument("--range", action="append", default=[], metavar="PATH=LO:HI[:log]",
                   help="a random axis for --sample: uniform (or log-uniform) in [LO, HI] (repeatable)")
    p.add_argument("--sample", type=int, default=None, metavar="N", help="N random points instead of the grid")
    p.add_argument("--seed", type=int, default=0, help="seed of the random sample (default 0); the runs' own "
                                                        "seed is sim.seed (--set sim.seed=K)")
    p.add_argument("--scenario", metavar="FILE", help="base run: a scenario file (its expectations are ignored)")
    p.add_argument("--mode", choices=["record", "step"], default="record", help="base run without --scenario")
    p.add_argument("--operator", default="line", help="record: the operator motion (default line)")
    p.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run (default 2)")
    p.add_argument("--preset", default=None, help="controller preset of the base run (default fb-pi)")
    p.add_argument("--fault", action="append", default=[], metavar="KIND@T[:k=v,...]", help="record: inject a fault")
    p.add_argument("--servo", type=int, default=3, help="step: the servo (default 3)")
    p.add_argument("--size-mm", type=float, default=10.0, help="step: the step in mm (default 10)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="override a model parameter in every run (repeatable)")
    p.add_argument("--metric", action="append", default=[], help="table column (repeatable; default: the mode's)")
    p.add_argument("--jobs", "-j", type=int, default=None, help="parallel runs (default: cores, at most 4)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT|local",
                   help="run on a Dask scheduler, or 'local' for a LocalCluster of --jobs workers")
    p.add_argument("--out", metavar="PREFIX", help="write PREFIX.csv and PREFIX.json")
    p.add_argument("--plot", metavar="PNG", help="summary plot (default: max radial deviation over speed per preset)")
    p.add_argument("--plot-x", default=None, help="x of the plot (an axis or a metric)")
    p.add_argument("--plot-y", default=None, help="y of the plot (a metric)")
    add_force(p)
    add_quiet(p)
    p.set_defaults(func=run)


def base_spec(args) -> dict:
    from trainer.studies.regress.scenario import load_scenario, validate_scenario

    if args.scenario:
        return load_scenario(args.scenario).spec
    check_duration(args.duration)
    obj = {"name": "sweep", "mode": args.mode, "duration": args.duration}
    if args.preset is not None:
        obj["preset"] = args.preset
    if args.mode == "record":
        obj["record"] = {"operator": args.operator}
        obj["faults"] = list(args.fault)
    else:
        obj["step"] = {"servo": args.servo, "size_mm": args.size_mm}
    return validate_scenario(obj, "sweep", "sweep").spec


def run(args) -> int:
    from trainer.files.atomic import atomic_write_text, write_json
    from trainer.studies.regress.backends import default_jobs, make_backend
    from trainer.studies.regress.sweep import parse_grid, parse_range, plot_sweep, points, run_sweep

    from trainer.files.outputs import Output

    prefix = _prefix(args.out)
    csv, js = (args.out, None) if not prefix else (prefix + ".csv", prefix + ".json")
    check_args_outputs(args, [("--out", csv), ("--out", js), Output("--plot", args.plot, image=True)],
                       [("scenario", args.scenario)])
    if args.seed < 0:
        from trainer.errors import ConfigError

        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    base = base_spec(args)
    axes = [parse_grid(g) for g in args.grid] + [parse_range(r) for r in args.range]
    n = len(points(axes, args.sample, args.seed))
    jobs = args.jobs if args.jobs is not None else default_jobs()
    print(f"sweep: {n} run{'s' if n != 1 else ''} of {base['mode']}", flush=True)
    done = [0]
    pbar = bar(n, "sweep", args)

    def progress(i, ans):
        done[0] += 1
        pbar.update(1)
        if ans.get("status") != "ok":
            line = f"  [{done[0]}/{n}] point {i}: FAILED: {(ans.get('error') or '').strip().splitlines()[0]}"
            pbar.write(line) if not pbar.disable else print(line, flush=True)

    try:
        with make_backend(jobs, args.scheduler) as backend:
            res = run_sweep(base, axes, backend, sample=args.sample, seed=args.seed, overrides=args.overrides,
                            metrics=args.metric or None, on_done=progress)
    finally:
        pbar.close()
    print(format_rows(res))
    print(f"{len(res.points)} runs ({res.failed} failed) in {res.wall_s:.1f} s on {res.backend.get('name')}: "
          f"{len(res.points) / res.wall_s:.2f} runs/s")
    if args.out:
        atomic_write_text(prefix + ".csv", res.to_csv())
        write_json(prefix + ".json", res.to_json())
        print(f"table written to {prefix}.csv and {prefix}.json")
    if args.plot:
        x, y = plot_sweep(res, args.plot, x=args.plot_x, y=args.plot_y)
        print(f"plot of {y} over {x} written to {args.plot}")
    return 0 if res.failed == 0 else 1


def _prefix(out):
    """PREFIX of ``--out PREFIX`` (a trailing .csv/.json or dot dropped), or None."""
    if out is None:
        return None
    if out.strip() == "":
        return ""
    prefix = out[:-4] if out.endswith(".csv") else out[:-5] if out.endswith(".json") else out
    return prefix[:-1] if prefix.endswith(".") else prefix


def format_rows(res, width: int = 6) -> str:
    from trainer.studies.regress.scenario import _fmt

    cols = ["point", *res.axes, "status", *res.metrics[:width]]
    rows = [[_fmt(r.get(c)) if not isinstance(r.get(c), str) else r.get(c)[:40] for c in cols] for r in res.rows()]
    w = [max(len(c), *(len(r[i]) for r in rows)) if rows else len(c) for i, c in enumerate(cols)]
    out = ["  ".join(c.ljust(w[i]) for i, c in enumerate(cols))]
    out += ["  ".join(v.ljust(w[i]) for i, v in enumerate(r)) for r in rows]
    return "\n".join(out)
