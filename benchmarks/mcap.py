"""Cost of writing a record run as MCAP (``record --mcap``) against the same loop without it.

    python -m benchmarks.mcap [--seconds 4] [--chunk 0.25] [--repeat 2]

Two record sessions on the zigzag run in this one process, interleaved ``--chunk`` simulated
seconds at a time: one plain, one with :class:`trainer.exchange.mcap_log.McapRunLog` subscribed to
its telemetry (interleaved so that the shared machine's changing speed falls on both alike).
The in-loop cost is the ratio of the summed chunk times (a chunk may or may not hold one of the
writer's batches, so a median of chunks would miss them); the end-of-run cost (the last rows,
the poses, paths, the atomic save) is timed once per repeat, as a fraction of the plain loop's
time for the same simulated seconds. The writer also times itself (``write_wall_s``: the loop
process's time spent on the MCAP), a figure that the machine's noise touches less.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

from benchmarks.loop import FullLoop


def measure(seconds: float, chunk: float, repeat: int, compression: str = "lz4") -> dict:
    ratios, finish_frac, walls = [], [], {"plain": [], "mcap": []}
    sums = {"plain": 0.0, "mcap": 0.0}
    self_timed = []
    from trainer.exchange.mcap_log import McapRunLog

    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeat):
            log = McapRunLog(os.path.join(tmp, f"run{r}.mcap"), compression=compression)
            plain, logged = FullLoop(), FullLoop()
            log.attach(logged.s)
            plain_total = 0.0
            try:
                for _ in range(max(1, int(round(seconds / chunk)))):
                    a, b = plain.run(chunk), logged.run(chunk)
                    walls["plain"].append(a[0])
                    walls["mcap"].append(b[0])
                    ratios.append(b[0] / a[0])
                    plain_total += a[0] * chunk * 1e3 * 1e-6  # µs per simulated ms × ms → s
                    sums["plain"] += a[0]
                    sums["mcap"] += b[0]
                t0 = time.perf_counter()
                log.finish(logged.s.result())
                finish_frac.append((time.perf_counter() - t0) / plain_total)
                self_timed.append(log.write_wall_s / plain_total)
            finally:
                plain.close()
                logged.close()
    return {"self_timed": statistics.median(self_timed), "ratio": sums["mcap"] / sums["plain"], "median_chunk_ratio": statistics.median(ratios), "finish_fraction": statistics.median(finish_frac),
            "plain_us_per_ms": statistics.median(walls["plain"]), "mcap_us_per_ms": statistics.median(walls["mcap"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.mcap", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=12.0)
    ap.add_argument("--chunk", type=float, default=0.25)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--compression", default="lz4", choices=["lz4", "zstd", "none"])
    args = ap.parse_args(argv)
    if not (0 < args.chunk <= args.seconds <= 20) or args.repeat < 1:
        ap.error("need 0 < --chunk <= --seconds <= 20 and --repeat >= 1")
    m = measure(args.seconds, args.chunk, args.repeat, args.compression)
    print(f"MCAP chunk compression: {args.compression}")
    total = m["ratio"] - 1 + m["finish_fraction"]
    print(f"record loop, plain      : {m['plain_us_per_ms']:7.1f} us per simulated ms (median chunk)")
    print(f"record loop, with MCAP  : {m['mcap_us_per_ms']:7.1f} us per simulated ms (median chunk)")
    print(f"in-loop cost            : {100 * (m['ratio'] - 1):+6.2f} % (summed chunks; median chunk ratio {m['median_chunk_ratio']:.4f})")
    print(f"end-of-run cost         : {100 * m['finish_fraction']:6.2f} % of the plain loop's time")
    print(f"MCAP cost, total        : {100 * total:+6.2f} % of the loop (target <= 5 %)")
    print(f"MCAP writer, self-timed : {100 * m['self_timed']:6.2f} % of the plain loop's time "
          "(timed inside the writer: its batches and finish)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
