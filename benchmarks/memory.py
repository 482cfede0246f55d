"""Memory growth of record mode over a long run (issue 8): target ≤ 50 MB per simulated hour.

Records a looping operator motion (the circle, restarted at its end: rest to rest, so the
loop is smooth) through the full engine — physics, hydraulics, sensor, control, supervision,
telemetry ring buffer, the recorder — with the recording streamed to a journal, as
``python main.py record --out FILE`` does. Resident set size (``/proc/self/status`` VmRSS) is
sampled every ``--every`` simulated seconds; the growth is measured from the end of a warm-up
(the telemetry ring buffer filled once, caches and fits made) to the end, and extrapolated
linearly to one hour if the run is shorter.

    python -m benchmarks.memory [--seconds 3600] [--every 60] [--no-journal] [--json FILE]

Prints the RSS curve, the growth, MB per simulated hour, the recorder's own storage, and the RSS
after the final program is built (one more copy of the samples, needed once at the end).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time


def rss_mb() -> float:
    """Resident set size of this process, MB (Linux /proc)."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


class Looped:
    """An operator motion played over and over (``pose(t)`` of the base motion at t mod its duration)."""

    def __init__(self, base):
        self.base = base
        self.name = f"{base.name} (looped)"
        self.duration = math.inf
        self._T = float(base.duration)

    def pose(self, t: float):
        return self.base.pose(t % self._T)


def run(seconds: float, every: float, journal: bool, warmup: float) -> dict:
    import numpy as np  # noqa: F401  (imported before the first RSS sample)

    from robot_models.tr400 import sensor_mount
    from trainer.config import make_config
    from trainer.files.journal import JournalWriter
    from trainer.record.operators import make_operator
    from trainer.record.run import build_record_session

    cfg = make_config()
    with tempfile.TemporaryDirectory() as tmp:
        jw = None
        if journal:
            jw = JournalWriter(os.path.join(tmp, "long.motion.json"), header={
                "mode": "hand-operated", "sample_rate_hz": cfg.sim.record_rate_hz,
                "sensor_mount": sensor_mount(cfg.arm).tolist(), "operator": "circle (looped)"})
        s = build_record_session(cfg, Looped(make_operator("circle")), journal=jw)
        cap_s = s.telemetry.capacity * cfg.sim.control_period
        warmup = max(warmup, cap_s + 1.0)  # the ring buffer's pages are touched once during its first fill
        curve = []
        w0 = time.perf_counter()
        t = 0.0
        base = None
        from trainer.cli._progress import bar

        progress = bar(round(seconds), "simulated", unit="s")  # on a terminal only (stderr)
        say = (lambda line: print(line, flush=True)) if progress.disable else progress.write
        while t < seconds - 1e-9:
            t = min(seconds, t + every)
            # control_step directly: Session.run() ends with result(), which builds the whole
            # program — a temporary copy per slice that would inflate the heap's high-water mark
            end = int(round(t / s.dt))
            while s.steps < end and s.control_step():
                pass
            if s.stop is not None:
                raise RuntimeError(f"the run stopped at {s.stop.time_s:.2f} s: {s.stop.reason}")
            m = rss_mb()
            curve.append((round(s.t, 3), round(m, 2), round(time.perf_counter() - w0, 1)))
            if base is None and s.t >= warmup - 1e-9:
                base = (s.t, m)
            say(f"  t = {s.t:8.1f} s simulated   RSS {m:8.1f} MB   wall {time.perf_counter() - w0:7.1f} s")
            progress.update(round(s.t) - progress.n)
        progress.close()
        end_t, end_m = s.t, curve[-1][1]
        samples = len(s.recorder)
        store_mb = sum(b.nbytes for b in s.recorder._store._done) / 2**20 + s.recorder._store._raw.nbytes / 2**20
        prog = s.recorder.program()
        after_program = rss_mb()  # the final program is one more copy of the samples
        s.close()
        if jw is not None:
            jw.close(final=False)
    if base is None or end_t <= base[0]:
        raise RuntimeError(f"run longer than the warm-up ({warmup:.0f} s) to measure growth")
    growth = end_m - base[1]
    per_hour = growth / (end_t - base[0]) * 3600.0
    return {"simulated_s": end_t, "warmup_s": base[0], "rss_start_mb": base[1], "rss_end_mb": end_m,
            "growth_mb": growth, "growth_mb_per_hour": per_hour, "samples": samples,
            "recorder_store_mb": store_mb, "program_samples": len(prog), "journal": journal,
            "rss_after_final_program_mb": after_program,
            "extrapolated": end_t < 3600.0 - 1e-6, "curve": curve}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.memory", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=3600.0, help="simulated seconds (default one hour)")
    ap.add_argument("--every", type=float, default=60.0, help="RSS sample interval, simulated s")
    ap.add_argument("--warmup", type=float, default=0.0, help="simulated s before the growth is measured "
                                                               "(at least the telemetry buffer's span + 1 s)")
    ap.add_argument("--no-journal", action="store_true", help="keep the recording in memory only")
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    r = run(args.seconds, args.every, not args.no_journal, args.warmup)
    print(f"RSS {r['rss_start_mb']:.1f} MB at {r['warmup_s']:.0f} s -> {r['rss_end_mb']:.1f} MB at "
          f"{r['simulated_s']:.0f} s: growth {r['growth_mb']:.1f} MB = {r['growth_mb_per_hour']:.1f} MB per simulated "
          f"hour{' (extrapolated linearly)' if r['extrapolated'] else ''} (target <= 50)")
    print(f"recorder: {r['samples']} samples in {r['recorder_store_mb']:.1f} MB; journal: {'on' if r['journal'] else 'off'}; "
          f"RSS after building the final program {r['rss_after_final_program_mb']:.1f} MB")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
