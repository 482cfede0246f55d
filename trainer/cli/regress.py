"""``regress``: run scenario suites, judge them against their expectations and the baseline."""
from __future__ import annotations

import os
from pathlib import Path

from trainer.cli._options import add_common, check_args_outputs

#: The shipped suite (the project's own regression baseline).
DEFAULT_SUITE = Path(__file__).resolve().parents[2] / "scenarios"


def register(sub) -> None:
    p = sub.add_parser("regress", help="run scenario suites (scenarios/*.json) and judge them; exit 1 on a failure")
    p.add_argument("suites", nargs="*", metavar="SUITE",
                   help="scenario files or folders (default: the shipped scenarios/ folder)")
    p.add_argument("--tag", action="append", default=[], help="only scenarios with this tag (repeatable), e.g. fast")
    p.add_argument("--only", action="append", default=[], metavar="NAME", help="only this scenario (repeatable)")
    p.add_argument("--jobs", "-j", type=int, default=None, help="parallel runs of the local process pool "
                                                                "(default: the number of cores, at most 4)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT|local",
                   help="run on a Dask distributed scheduler, or 'local' to start a LocalCluster of --jobs workers")
    p.add_argument("--junit", metavar="FILE", help="write JUnit XML (one testcase per scenario)")
    p.add_argument("--json", metavar="FILE", help="write a JSON summary with every check and report")
    p.add_argument("--baseline", metavar="FILE", help="baseline file (default: baseline.json in the first suite's folder)")
    p.add_argument("--update-baseline", action="store_true",
                   help="store this run's values as the new baseline (deliberately)")
    p.add_argument("--out-dir", metavar="DIR", help="save each scenario's report (and recorded program) here")
    p.add_argument("--gui-offscreen", action="store_true",
                   help="also run each scenario through the application's window (QT_QPA_PLATFORM=offscreen) "
                        "and save its plots as PNG in --out-dir (needs the desktop application: run via main.py)")
    add_common(p, report=False)
    from trainer.cli._progress import add_quiet

    add_quiet(p)
    p.set_defaults(func=run)


def default_baseline(suites: list[str]) -> str:
    first = suites[0]
    folder = first if os.path.isdir(first) else os.path.dirname(first) or "."
    return os.path.join(folder, "baseline.json")


def _check_outputs(args, scenarios, base_path) -> None:
    """The output policy: --junit, --json and the files --out-dir will hold, against every
    scenario file, the files scenarios read, and the baseline (written only by --update-baseline)."""
    from trainer.files.outputs import Output, check_out_dir

    inputs = [("scenario file", sc.source) for sc in scenarios if sc.source and os.path.isfile(sc.source)]
    for sc in scenarios:
        for key in (("record", "operator"), ("playback", "program")):
            v = (sc.spec.get(key[0]) or {}).get(key[1])
            if isinstance(v, str) and os.path.isfile(v):
                inputs.append((f"{'.'.join(key)} of scenario {sc.name}", v))
    outputs = [("--junit", args.junit), ("--json", args.json)]
    if args.update_baseline:
        outputs.append(Output("--update-baseline", base_path, may_exist=True))
    else:
        inputs.append(("baseline", base_path))
    if args.out_dir is not None:
        check_out_dir("--out-dir", args.out_dir, inputs)
        kinds = [".report.json", ".motion.json"] + ([".window.png", ".plots.png"] if args.gui_offscreen else [])
        if os.path.isdir(args.out_dir):  # (a folder still to be made holds nothing to protect)
            outputs += [("--out-dir", os.path.join(args.out_dir, sc.name + k)) for sc in scenarios for k in kinds]
    check_args_outputs(args, outputs, inputs)


def run(args) -> int:
    from trainer.studies.regress.suite import format_table, load_baseline, summary, update_baseline, write_junit
    from trainer.files.atomic import write_json
    from trainer.parameter_sets import overrides as set_overrides

    # --params: the set's overrides on every scenario (after the scenario's own "params"/"set")
    args.overrides = set_overrides(args.params) + list(args.overrides)
    suites = args.suites or [str(DEFAULT_SUITE)]
    scenarios = _select(args, suites)
    base_path = args.baseline or default_baseline(suites)
    _check_outputs(args, scenarios, base_path)
    if args.out_dir:
        os.makedirs(args.out_dir, exist_ok=True)
    baseline = load_baseline(base_path)
    n = len(scenarios)
    print(f"regress: {n} scenario{'s' if n != 1 else ''} from {', '.join(suites)}", flush=True)
    result = _run_with_progress(args, scenarios, baseline)
    print()
    print(format_table(result))
    if args.out_dir:
        _save_reports(args.out_dir, result)
    if args.gui_offscreen:
        from trainer.studies.regress import hooks

        pngs = hooks.gui_runner()(scenarios, args.out_dir, overrides=args.overrides, seed=args.seed,
                                  reports={o.scenario.name: o.answer.get("report", {}) for o in result.outcomes})
        print(f"gui-offscreen: {len(pngs)} PNG file(s) in {args.out_dir}")
    if args.junit:
        write_junit(args.junit, result)
        print(f"JUnit XML written to {args.junit}")
    if args.json:
        write_json(args.json, summary(result))
        print(f"JSON summary written to {args.json}")
    if args.update_baseline:
        names = update_baseline(base_path, result)
        print(f"baseline {base_path} updated for {len(names)} scenario(s)")
    return 0 if result.passed else 1


def _select(args, suites: list[str]) -> list:
    """The scenarios of ``suites`` that --tag/--only select; ConfigError for a --only naming none,
    an empty selection, a bad --set (once, not in every run) or a --gui-offscreen that cannot run."""
    from trainer.errors import ConfigError
    from trainer.studies.regress import hooks
    from trainer.studies.regress.runner import build_config
    from trainer.studies.regress.scenario import discover, select

    scenarios = select(discover(suites), tags=args.tag, names=args.only)
    unknown = set(args.only) - {s.name for s in scenarios}
    if unknown:
        raise ConfigError(f"--only: no scenario named {', '.join(sorted(unknown))}")
    if not scenarios:
        raise ConfigError("no scenario matches --tag/--only")
    for sc in scenarios:  # a bad --set fails here, once, not in every run
        try:
            build_config(sc.spec, args.overrides, args.seed)
        except ConfigError as exc:
            raise ConfigError(f"{exc} (in scenario {sc.name})") from None
    if args.gui_offscreen and not args.out_dir:
        raise ConfigError("--gui-offscreen needs --out-dir DIR for the PNG files")
    if args.gui_offscreen and hooks.gui_runner() is None:
        raise ConfigError("--gui-offscreen needs the desktop application (ui/); run it as 'python main.py regress'")
    return scenarios


def _run_with_progress(args, scenarios: list, baseline):
    """The suite run on --jobs/--scheduler, a line (or a progress bar's step) per finished scenario."""
    from trainer.cli._progress import bar
    from trainer.studies.regress.backends import default_jobs, make_backend
    from trainer.studies.regress.suite import run_suite

    jobs = args.jobs if args.jobs is not None else default_jobs()
    n = len(scenarios)
    done = [0]
    pbar = bar(n, "regress", args, unit="scenario")

    def progress(o):
        done[0] += 1
        pbar.update(1)
        wall = o.answer.get("wall_s")
        line = (f"  [{done[0]}/{n}] {o.scenario.name}: {o.status}"
                + (f" ({wall:.1f} s)" if isinstance(wall, float) else ""))
        pbar.write(line) if not pbar.disable else print(line, flush=True)

    try:
        with make_backend(jobs, args.scheduler) as backend:
            return run_suite(scenarios, backend, overrides=args.overrides, seed=args.seed, baseline=baseline,
                             on_done=progress, keep_programs=bool(args.out_dir))
    finally:
        pbar.close()


def _save_reports(out_dir: str, result) -> None:
    """Each scenario's report (and recorded program, if it kept one) into ``out_dir``."""
    from trainer.files.atomic import write_json
    from trainer.files.motion_file import parse_program_bytes, save_program

    for o in result.outcomes:
        write_json(os.path.join(out_dir, f"{o.scenario.name}.report.json"), o.answer.get("report", {}))
        text = o.answer.get("program_text")
        if text:
            save_program(parse_program_bytes(text.encode("utf-8"), o.scenario.name),
                         os.path.join(out_dir, f"{o.scenario.name}.motion.json"))
