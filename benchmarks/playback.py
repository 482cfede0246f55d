"""Benchmark of playback planning: IK, path preparation, toppra retiming, raw toppra.

``python -m benchmarks.playback [--json FILE] [--repeat N]``: a 60 s zigzag program (0.3 m/s)
at 80 Hz and at 100 Hz. For each: wall time of the IK (joint_path), path preparation,
retiming (retime.retime, all of it), and the raw toppra call alone on the same prepared path
(TOPPRA construction + compute_parameterization, on the grid the retiming ended with); the
ratio retime / raw. Best of ``--repeat`` runs (the machine is shared). ``--json`` writes the
80 Hz figures: ik_s, prepare_s, retime_s, raw_toppra_s, total_s, ratio.
Targets: IK + preparation + retiming ≤ 0.5 s; retiming ≤ 1.5 × raw toppra.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from robot_models import tr400
from trainer.files.atomic import write_json
from trainer.playback import retime as rt
from trainer.playback.frames import ProgramFrames
from trainer.playback.joint_path import solve_joint_path
from trainer.playback.limits import LimitModel
from trainer.playback.prepare import prepare_path
from trainer.playback.synthetic import zigzag_program


def measure(rate_hz: float, repeat: int) -> dict:
    arm = tr400.TR400Params()
    prog = zigzag_program(60.0, rate_hz, speed=0.3)
    limits = LimitModel(None, arm)
    fr = ProgramFrames.for_program(prog, arm=arm)
    P = fr.desired_tool_poses(prog.poses())
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        jp = solve_joint_path(P, fr.wrist_to_tool, arm)
        t1 = time.perf_counter()
        pp = prepare_path(prog.t, jp.theta, fr.wrist_to_tool, arm)
        t2 = time.perf_counter()
        traj = rt.retime(pp, limits, "optimal")
        t3 = time.perf_counter()
        _, _, raw = rt.run_toppra(pp, limits, np.asarray(traj.s_grid), rt.SD_CAP, 1e-2)
        row = {"ik_s": t1 - t0, "prepare_s": t2 - t1, "retime_s": t3 - t2, "raw_toppra_s": raw,
               "total_s": t3 - t0, "samples": len(prog), "gridpoints": int(len(traj.s_grid)),
               "waypoints": int(len(pp.knots)), "duration_s": traj.duration,
               "attempts": traj.timings["attempts"]}
        row["ratio"] = row["retime_s"] / row["raw_toppra_s"]
        if best is None or row["total_s"] < best["total_s"]:
            best = row
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.playback", description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="write the 80 Hz figures as JSON")
    ap.add_argument("--repeat", type=int, default=3, help="runs per rate, best kept (default 3)")
    args = ap.parse_args(argv)
    results = {}
    for rate in (80.0, 100.0):
        r = measure(rate, max(1, args.repeat))
        results[rate] = r
        print(f"{rate:.0f} Hz, {r['samples']} samples, 60 s program -> {r['duration_s']:.2f} s optimal "
              f"({r['waypoints']} waypoints, {r['gridpoints']} gridpoints, {r['attempts']} toppra attempt(s))")
        print(f"  IK {r['ik_s']:.3f} s  preparation {r['prepare_s']:.3f} s  retiming {r['retime_s']:.3f} s  "
              f"raw toppra {r['raw_toppra_s']:.3f} s  total {r['total_s']:.3f} s  "
              f"retime/raw {r['ratio']:.2f}")
    if args.json:
        r = results[80.0]
        write_json(args.json, {k: r[k] for k in ("ik_s", "prepare_s", "retime_s", "raw_toppra_s", "total_s", "ratio")})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
