"""Cost of writing a record run as MCAP (``record --mcap``) against the same loop without it.

    python -m benchmarks.mcap [--seconds 16] [--chunk 0.25] [--repeat 2] [--compression none] [--batch-rows 1024]

Two record sessions on the zigzag run in this one process, interleaved ``--chunk`` simulated
seconds at a time: one plain, one with :class:`trainer.exchange.mcap_log.McapRunLog` subscribed to
its telemetry (interleaved, and each pair of chunks run in alternating order, so that the
shared machine's changing speed falls on both alike). The in-loop cost is the ratio of the summed
chunk times (a chunk may or may not hold one of the writer's batches, so a median of chunks
would miss them); the end-of-run cost (the last rows, the poses, paths, the atomic save with its
fsyncs) is timed once per repeat, as a fraction of the plain loop's time for the same simulated
seconds. Both are measured in wall-clock time and in this process's CPU time: on a loaded
machine the CPU time is the steadier figure (it leaves out the time the process waited for a
core, but also the fsyncs' wait for the disk). The writer also times itself (``write_wall_s``:
the loop process's wall time spent on the MCAP, its batches and its finish), which the loop's
noise does not touch.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

from benchmarks.loop import FullLoop


def measure(seconds: float, chunk: float, repeat: int, compression: str = "none", batch_rows: int | None = None) -> dict:
    from trainer.exchange.mcap_log import BATCH_ROWS, McapRunLog

    out = {k: [] for k in ("ratio", "ratio_cpu", "finish", "finish_cpu", "self_timed", "plain_us", "mcap_us")}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeat):
            log = McapRunLog(os.path.join(tmp, f"run{r}.mcap"), compression=compression,
                             batch_rows=batch_rows or BATCH_ROWS)
            plain, logged = FullLoop(), FullLoop()
            log.attach(logged.s)
            sums = {"plain": [0.0, 0.0], "mcap": [0.0, 0.0]}  # wall, CPU: µs per simulated ms, summed
            try:
                for i in range(max(1, int(round(seconds / chunk)))):
                    if i % 2:
                        b, a = logged.run(chunk), plain.run(chunk)
                    else:
                        a, b = plain.run(chunk), logged.run(chunk)
                    for key, (wall, cpu) in (("plain", a), ("mcap", b)):
                        sums[key][0] += wall
                        sums[key][1] += cpu
                    out["plain_us"].append(a[0])
                    out["mcap_us"].append(b[0])
                to_s = chunk * 1e3 * 1e-6  # µs per simulated ms, summed over chunks → s
                plain_wall, plain_cpu = sums["plain"][0] * to_s, sums["plain"][1] * to_s
                res = logged.s.result()  # the run's result, which the run makes with or without the MCAP
                t0, c0 = time.perf_counter(), time.process_time()
                log.finish(res)
                out["finish"].append((time.perf_counter() - t0) / plain_wall)
                out["finish_cpu"].append((time.process_time() - c0) / plain_cpu)
                out["ratio"].append(sums["mcap"][0] / sums["plain"][0])
                out["ratio_cpu"].append(sums["mcap"][1] / sums["plain"][1])
                out["self_timed"].append(log.write_wall_s / plain_wall)
            finally:
                plain.close()
                logged.close()
    med = {k: statistics.median(v) for k, v in out.items()}
    med["spread"] = {k: (min(v), max(v)) for k, v in out.items() if k not in ("plain_us", "mcap_us")}
    return med


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.mcap", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=16.0)
    ap.add_argument("--chunk", type=float, default=0.25)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--compression", default="none", choices=["none", "lz4", "zstd"])
    ap.add_argument("--batch-rows", type=int, default=None, help="telemetry rows per batch (default: the writer's)")
    args = ap.parse_args(argv)
    if not (0 < args.chunk <= args.seconds <= 20) or args.repeat < 1:
        ap.error("need 0 < --chunk <= --seconds <= 20 and --repeat >= 1")
    if args.batch_rows is not None and args.batch_rows < 1:
        ap.error("--batch-rows must be at least 1")
    from trainer.exchange.mcap_log import BATCH_ROWS

    batch_rows = args.batch_rows or BATCH_ROWS
    m = measure(args.seconds, args.chunk, args.repeat, args.compression, batch_rows)
    sp = m["spread"]

    def pct(key, offset=0.0):
        lo, hi = sp[key]
        return f"{100 * (m[key] - offset):+6.2f} % (runs {100 * (lo - offset):+.2f} … {100 * (hi - offset):+.2f})"

    print(f"MCAP chunk compression: {args.compression}, batches of {batch_rows} rows; "
          f"{args.seconds:g} s simulated, {args.repeat} repeat(s), "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"record loop, plain      : {m['plain_us']:7.1f} us per simulated ms (median chunk)")
    print(f"record loop, with MCAP  : {m['mcap_us']:7.1f} us per simulated ms (median chunk)")
    print(f"in-loop cost, wall      : {pct('ratio', 1.0)}  (summed chunks)")
    print(f"in-loop cost, CPU       : {pct('ratio_cpu', 1.0)}")
    print(f"end-of-run cost, wall   : {pct('finish')} of the plain loop's time")
    print(f"end-of-run cost, CPU    : {pct('finish_cpu')}")
    total = m["ratio"] - 1 + m["finish"]
    total_cpu = m["ratio_cpu"] - 1 + m["finish_cpu"]
    print(f"MCAP cost, total        : {100 * total:+6.2f} % wall, {100 * total_cpu:+6.2f} % CPU of the loop (target <= 5 %)")
    print(f"MCAP writer, self-timed : {pct('self_timed')} of the plain loop's time "
          "(timed inside the writer: its batches and finish)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
