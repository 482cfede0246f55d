"""Throughput of the sweep backends on one sweep: process pool with 1 and 2 jobs, Dask LocalCluster.

    python -m benchmarks.sweep_throughput [--duration 1.0] [--repeat 3] [--ceiling 3]

The sweep: presets zn-pi, fb-p, fb-pi x operator speed 0.5, 1, 1.5, 2 (12 record runs of the
line stroke, ``--duration`` simulated seconds each). Prints, per backend, the start-up time
(pool or cluster), the time of the runs, runs/s and s/run, and whether the result tables
are identical (they must be: same seeds).

Then the machine's own ceiling, measured in the same run: the bare PyBullet loop of
``benchmarks.loop`` (no project code) for ``--ceiling`` s in one process, then in two at once;
the throughput ratio of the two is what two jobs *can* give here (on this shared 2-vCPU machine
two busy processes slow each other by 0-40 %, depending on the neighbours). The sweep's
2-job gain is printed against it.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=3, help="alternating 1-job / 2-job sweeps (median of the pairs)")
    ap.add_argument("--ceiling", type=float, default=3.0, help="simulated s of the bare loop per process")
    args = ap.parse_args(argv)
    from trainer.studies.regress.backends import DaskBackend, ProcessBackend
    from trainer.studies.regress.scenario import validate_scenario
    from trainer.studies.regress.sweep import parse_grid, run_sweep

    base = validate_scenario({"name": "bench", "mode": "record", "duration": args.duration,
                              "record": {"operator": "line"}}, "bench").spec
    axes = [parse_grid("control.preset=zn-pi,fb-p,fb-pi"), parse_grid("operator.speed=0.5,1,1.5,2")]
    tables, rates = {}, {}
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start")
    print(f"{'backend':34s} {'start s':>8s} {'runs s':>8s} {'runs/s':>8s} {'s/run':>7s}")
    # the two process pools alternate --repeat times (the machine's speed drifts), then Dask once
    order = [("process pool, 1 job", lambda: ProcessBackend(1)), ("process pool, 2 jobs", lambda: ProcessBackend(2))]
    order = order * args.repeat + [("dask LocalCluster, 2 workers", lambda: DaskBackend("local", 2))]
    for label, make in order:
        t0 = time.perf_counter()
        with make() as backend:
            t1 = time.perf_counter()
            res = run_sweep(base, axes, backend)
        n = len(res.points)
        tables[label] = res.to_csv()
        rates.setdefault(label, []).append(n / res.wall_s)
        print(f"{label:34s} {t1 - t0:8.1f} {res.wall_s:8.1f} {n / res.wall_s:8.2f} {res.wall_s / n:7.2f}"
              + ("" if res.failed == 0 else f"  ({res.failed} failed)"), flush=True)
    same = len(set(tables.values())) == 1
    print(f"result tables identical across backends: {same}")
    pairs = [b / a for a, b in zip(rates["process pool, 1 job"], rates["process pool, 2 jobs"])]
    gain = statistics.median(pairs)
    c1, c2 = machine_ceiling(args.ceiling)
    print(f"2 jobs / 1 job: {gain:.2f}x (median of {len(pairs)} alternating pairs: "
          f"{', '.join(f'{p:.2f}' for p in pairs)}); the machine's ceiling now (bare PyBullet loop, 2 processes "
          f"vs 1): {c2 / c1:.2f}x; the sweep gets {gain / (c2 / c1):.0%} of it")
    if not same:  # show the rows that differ (first backend vs each other)
        ref_label, ref = next(iter(tables.items()))
        for label, tab in tables.items():
            for a, b in zip(ref.splitlines(), tab.splitlines()):
                if a != b:
                    print(f"  {ref_label}: {a}\n  {label}: {b}")
    return 0 if same else 1


def _floor_steps_per_s(seconds: float) -> float:
    from benchmarks.loop import FloorLoop

    fl = FloorLoop()
    try:
        us = fl.run(seconds)[0]
    finally:
        fl.close()
    return 1e6 / us


def machine_ceiling(seconds: float) -> tuple[float, float]:
    """(simulated ms per s of wall time) of the bare PyBullet loop in 1 process and in 2 at once."""
    import concurrent.futures as cf
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    with cf.ProcessPoolExecutor(1, mp_context=ctx) as ex:
        one = ex.submit(_floor_steps_per_s, seconds).result()
    with cf.ProcessPoolExecutor(2, mp_context=ctx) as ex:
        two = sum(f.result() for f in [ex.submit(_floor_steps_per_s, seconds) for _ in range(2)])
    return one, two


if __name__ == "__main__":
    raise SystemExit(main())
