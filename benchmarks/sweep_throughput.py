"""Throughput of the sweep backends on one sweep: process pool with 1 and 2 jobs, Dask LocalCluster.

    python -m benchmarks.sweep_throughput [--duration 1.0]

The sweep: presets zn-pi, fb-p, fb-pi x operator speed 0.5, 1, 1.5, 2 (12 record runs of the
line stroke, ``--duration`` simulated seconds each). Prints, per backend, the start-up time
(pool or cluster), the time of the runs, runs/s and s/run, and whether the result tables
are identical (they must be: same seeds).
"""
from __future__ import annotations

import argparse
import os
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    args = ap.parse_args(argv)
    from trainer.regress.backends import DaskBackend, ProcessBackend
    from trainer.regress.scenario import validate_scenario
    from trainer.regress.sweep import parse_grid, run_sweep

    base = validate_scenario({"name": "bench", "mode": "record", "duration": args.duration,
                              "record": {"operator": "line"}}, "bench").spec
    axes = [parse_grid("control.preset=zn-pi,fb-p,fb-pi"), parse_grid("operator.speed=0.5,1,1.5,2")]
    tables = {}
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start")
    print(f"{'backend':34s} {'start s':>8s} {'runs s':>8s} {'runs/s':>8s} {'s/run':>7s}")
    for label, make in [("process pool, 1 job", lambda: ProcessBackend(1)),
                        ("process pool, 2 jobs", lambda: ProcessBackend(2)),
                        ("dask LocalCluster, 2 workers", lambda: DaskBackend("local", 2))]:
        t0 = time.perf_counter()
        with make() as backend:
            t1 = time.perf_counter()
            res = run_sweep(base, axes, backend)
        n = len(res.points)
        tables[label] = res.to_csv()
        print(f"{label:34s} {t1 - t0:8.1f} {res.wall_s:8.1f} {n / res.wall_s:8.2f} {res.wall_s / n:7.2f}"
              + ("" if res.failed == 0 else f"  ({res.failed} failed)"), flush=True)
    same = len(set(tables.values())) == 1
    print(f"result tables identical across backends: {same}")
    if not same:  # show the rows that differ (first backend vs each other)
        ref_label, ref = next(iter(tables.items()))
        for label, tab in tables.items():
            for a, b in zip(ref.splitlines(), tab.splitlines()):
                if a != b:
                    print(f"  {ref_label}: {a}\n  {label}: {b}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
