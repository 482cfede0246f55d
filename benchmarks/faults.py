"""The fault table of issue 9: each injected fault, the time to detection, what the robot did, the samples kept.

    python -m benchmarks.faults [--at 1.0] [--duration 2.5] [--json FILE]

Each fault is injected at ``--at`` s into a zigzag recording (hand-operated, default preset).
"""
from __future__ import annotations

import argparse
import json

FAULTS = (
    "sensor-dropout@{t}",
    "sensor-noise-burst@{t}",
    "sensor-noise-burst@{t}:std=0.02",
    "marker-jump@{t}",
    "valve-stuck@{t}:servo=3",
    "pressure-sensor-bias@{t}:servo=3,bias=5e6",
    "pressure-sensor-bias@{t}:servo=3,bias=3e5",
    "supply-loss@{t}",
)


def run_fault(spec: str, duration: float):
    from trainer.config import make_config
    from trainer.engine.faults import parse_fault
    from trainer.record.operators import make_operator
    from trainer.record.run import record_run

    fault = parse_fault(spec)
    res = record_run(make_config(), make_operator("zigzag"), duration=duration, faults=[fault])
    r = res.report
    return {
        "fault": spec,
        "stopped": r["stop_reason"] is not None,
        "detected_after_s": None if r["stop_time_s"] is None else r["stop_time_s"] - fault.t,
        "stop_kind": r["stop_kind"],
        "stop_reason": r["stop_reason"],
        "samples_kept": r["samples"],
        "last_sample_s": float(res.program.t[-1]) if len(res.program) else None,
        "max_radial_deviation_m": r["max_radial_deviation_m"],
        "recording_position_error_max_m": r["recording_position_error_max_m"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.faults")
    ap.add_argument("--at", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=2.5)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    rows = [run_fault(f.format(t=a.at), a.duration) for f in FAULTS]
    print(f"{'fault':44s} {'detected after':>14s}  {'samples':>7s}  what the robot did")
    for r in rows:
        det = "-" if r["detected_after_s"] is None else f"{r['detected_after_s'] * 1e3:8.1f} ms"
        did = f"protective stop ({r['stop_kind']}): {r['stop_reason']}" if r["stopped"] else \
            f"kept tracking (max radial {r['max_radial_deviation_m'] * 1e3:.2f} mm)"
        print(f"{r['fault']:44s} {det:>14s}  {r['samples_kept']:7d}  {did}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
