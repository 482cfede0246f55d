"""Playback loop speed against the physics floor (issue 18): the shared session loop in playback.

(a) floor: the bare PyBullet loop of :mod:`benchmarks.loop`; (b) a playback session of a 6 s
recorded zigzag in a new frame (trajectory reference at the playback control period, servos,
PyBullet, recording of the executed program, telemetry). Interleaved in ``--chunk`` simulated
seconds; the median of the per-chunk ratios is reported (the machine's speed moves; the ratio
taken chunk by chunk does not). Wall-clock time and this process's CPU time are both
measured; on a shared machine the CPU-time ratio is the steadier one.

    python -m benchmarks.playback_loop [--seconds 4] [--chunk 0.25] [--repeat 2]

``TR400_JIT=0`` runs it without compiled code, for comparison.
"""
from __future__ import annotations

import argparse
import statistics

from benchmarks.loop import FloorLoop, timed_run


#: simulated seconds of warm-up: past the approach, so that the path points are measured once
WARM_UP_S = 0.9


class PlaybackLoop:
    def __init__(self):
        from trainer.config import make_config
        from trainer.playback import frame_from_flag, plan_playback
        from trainer.playback.run import build_playback_session
        from trainer.record.operators import make_operator
        from trainer.record.run import record_run

        cfg = make_config()
        rec = record_run(cfg, make_operator("zigzag"), duration=6.0)
        plan = plan_playback(rec.program, frame=frame_from_flag("0.1,0.05,-0.1,0,10,0"), arm=cfg.arm,
                             hydraulics=cfg.hydraulics)
        self.s = build_playback_session(cfg, plan)
        # warm-up (caches, compiled code): past the approach, the pending path points measured
        self.s.run(WARM_UP_S)
        self.s.reference.figures()

    def run(self, sim_seconds: float) -> tuple[float, float]:
        """(wall, CPU) µs per simulated ms over ``sim_seconds``."""
        return timed_run(self.s, sim_seconds)

    def close(self) -> None:
        self.s.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.playback_loop", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--chunk", type=float, default=0.25)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    if not (0 < args.chunk <= args.seconds <= 4.8) or args.repeat < 1:
        ap.error("need 0 < --chunk <= --seconds <= 4.8 (the playback lasts about 6 s, 0.9 s of it warm-up) "
                 "and --repeat >= 1")
    floors, fulls, ratios, cpu_ratios = [], [], [], []
    for _ in range(args.repeat):
        floor, pb = FloorLoop(), PlaybackLoop()
        try:
            for _ in range(max(1, int(round(args.seconds / args.chunk)))):
                f, b = floor.run(args.chunk), pb.run(args.chunk)
                floors.append(f)
                fulls.append(b)
                ratios.append(b[0] / f[0])
                cpu_ratios.append(b[1] / f[1])
        finally:
            floor.close()
            pb.close()
    from robot_models import _jit

    def med(runs, i):
        return statistics.median(r[i] for r in runs)

    def spread(r):
        q = statistics.quantiles(r, n=4) if len(r) > 1 else None
        return f" (quartiles {q[0]:.2f}-{q[2]:.2f})" if q else ""

    print(f"compiled code: {'on' if _jit.enabled() else 'off (TR400_JIT=0 or no Numba)'}")
    print("                                wall clock                | CPU time")
    print(f"(a) floor, bare PyBullet loop : {med(floors, 0):8.1f} us per simulated ms | {med(floors, 1):7.1f} us")
    print(f"(b) playback loop             : {med(fulls, 0):8.1f} us per simulated ms | {med(fulls, 1):7.1f} us")
    print(f"ratio playback/floor: {statistics.median(ratios):.2f}{spread(ratios)} wall, "
          f"{statistics.median(cpu_ratios):.2f}{spread(cpu_ratios)} CPU (target <= 2.5); "
          f"median of {len(ratios)} interleaved {args.chunk:g} s chunks")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
