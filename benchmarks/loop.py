"""Engine loop speed against the physics floor (issue 8).

(a) floor: a bare PyBullet loop on the same URDF and time step — read the joint states, write
    torques, step; (b) the full record loop on the zigzag (physics, hydraulics, sensor, control,
    recording, supervision, telemetry); (c) the same with telemetry subscribers attached (what
    the GUI does) but no pacing; (d) the full loop writing its crash journal, as ``record --out``
    does (a write to the OS every 0.25 s of recorded time, an fsync every 0.375 s of wall time).
    Prints µs per simulated ms, the real-time factor, full/floor and journal/full. Then (e), on
    its own (:func:`film_cost`): the film reports of a sprayed zigzag against its record loop.

    python -m benchmarks.loop [--seconds 4] [--chunk 0.25] [--repeat 3] [--json FILE]

All three run in this one process, *interleaved*: ``--chunk`` simulated seconds of (a), then of
(b), then of (c), again and again until each has run ``--seconds``; ``--repeat`` times over, on
fresh worlds. The ratio is taken per chunk triple and the median of those ratios is reported,
so that a change in the machine's speed (this 2-core machine is shared; its speed moves by
±30 % within seconds) falls on floor and full alike. Wall-clock time (``perf_counter``) and this
process's CPU time (``process_time``) are both measured; the wall-clock figures are the ones
quoted.

``TR400_JIT=0`` runs the engine without its compiled code (``robot_models/_jit.py``), for comparison
(target: within 4× of the floor).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time


class FloorLoop:
    """A bare PyBullet world with the TR400 URDF at 1 ms: read states, write torques, step."""

    def __init__(self):
        import pybullet as pb

        from robot_models import tr400
        from robot_models.urdf import robot_urdf
        from trainer.engine.sim import BASE_TO_WORLD, JOINT_INDICES

        self.pb, self.ji = pb, JOINT_INDICES
        self.c = c = pb.connect(pb.DIRECT)
        pb.setTimeStep(1e-3, physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "tr400.urdf")
            with open(path, "w") as fh:
                fh.write(robot_urdf())
            quat = tr400.quat_from_matrix(BASE_TO_WORLD)
            self.robot = pb.loadURDF(path, [0, 0, 0], quat, useFixedBase=True,
                                     flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        pb.setJointMotorControlArray(self.robot, JOINT_INDICES, pb.VELOCITY_CONTROL, forces=[0.0] * 5,
                                     physicsClientId=c)

    def run(self, sim_seconds: float) -> tuple[float, float]:
        """(wall, CPU) µs per simulated ms over ``sim_seconds``."""
        pb, robot, ji, c = self.pb, self.robot, self.ji, self.c
        n = int(round(sim_seconds * 1000))
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(n):
            states = pb.getJointStates(robot, ji, physicsClientId=c)
            tau = [-10.0 * s[0] - 1.0 * s[1] for s in states]
            pb.setJointMotorControlArray(robot, ji, pb.TORQUE_CONTROL, forces=tau, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return wall / n * 1e6, cpu / n * 1e6

    def close(self) -> None:
        self.pb.disconnect(self.c)


def timed_run(s, sim_seconds: float) -> tuple[float, float]:
    """Run session ``s`` ``sim_seconds`` further: (wall, CPU) µs per simulated ms (physics step)."""
    t0, c0, n0 = time.perf_counter(), time.process_time(), s.steps
    s.run(s.t + sim_seconds)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if s.stop is not None:
        raise RuntimeError(f"the benchmark run stopped: {s.stop.reason}")
    n = s.steps - n0
    return wall / n * 1e6, cpu / n * 1e6


class FullLoop:
    """The record session on the zigzag, run in chunks (``subscribers``: telemetry callbacks)."""

    def __init__(self, subscribers: int = 0, journal: bool = False):
        from trainer.config import make_config
        from trainer.record.operators import make_operator
        from trainer.record.run import build_record_session

        self.journal = self.tmp = None
        if journal:
            from trainer.files.journal import JournalWriter

            self.tmp = tempfile.TemporaryDirectory()
            self.journal = JournalWriter(os.path.join(self.tmp.name, "bench.motion.json"),
                                         {"mode": "hand-operated", "sample_rate_hz": 80.0})
        self.s = s = build_record_session(make_config(), make_operator("zigzag"), journal=self.journal)
        self.seen = []
        for _ in range(subscribers):
            s.telemetry.subscribers.append(lambda row: self.seen.append(row[0]))
        s.run(0.1)  # warm-up (fits, caches, compiled kernels)

    def run(self, sim_seconds: float) -> tuple[float, float]:
        return timed_run(self.s, sim_seconds)

    def close(self) -> None:
        self.s.close()
        if self.journal is not None:
            self.journal.close(final=False)
            self.tmp.cleanup()


def measure(seconds: float, chunk: float, repeat: int) -> dict:
    """Interleaved chunks of floor / full / full+subscribers; per-chunk figures and ratios."""
    runs = {"floor": [], "full": [], "subs": [], "journal": []}
    ratios, ratios_subs, ratios_journal = [], [], []
    for _ in range(repeat):
        floor, full, subs, jour = FloorLoop(), FullLoop(), FullLoop(subscribers=3), FullLoop(journal=True)
        try:
            for _ in range(max(1, int(round(seconds / chunk)))):
                f, b, c, d = floor.run(chunk), full.run(chunk), subs.run(chunk), jour.run(chunk)
                runs["floor"].append(f)
                runs["full"].append(b)
                runs["subs"].append(c)
                runs["journal"].append(d)
                ratios.append(b[0] / f[0])
                ratios_subs.append(c[0] / f[0])
                ratios_journal.append(d[0] / b[0])
        finally:
            floor.close()
            full.close()
            subs.close()
            jour.close()
    med = {k: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v)) for k, v in runs.items()}
    cpu_ratios = [b[1] / f[1] for b, f in zip(runs["full"], runs["floor"])]
    cpu_ratio = statistics.median(cpu_ratios)
    return {"median": med, "ratio": statistics.median(ratios), "ratio_subs": statistics.median(ratios_subs),
            "ratio_journal": statistics.median(ratios_journal),
            "ratio_cpu": cpu_ratio, "ratio_quartiles": statistics.quantiles(ratios, n=4) if len(ratios) > 1 else None,
            "ratio_cpu_quartiles": statistics.quantiles(cpu_ratios, n=4) if len(cpu_ratios) > 1 else None,
            "runs": runs}


def film_cost(repeat: int) -> dict:
    """(e) The cost of the film reports (issue 19: ≤ 10 % of the record loop): the record loop of
    the whole zigzag (it sprays across the panel) against the film reports on what it recorded
    (``trainer.paint.report.paint_record``: the painter's coat and the program's), timed one
    after the other on each of ``repeat`` runs; the median of the per-run ratios film/loop."""
    from trainer.config import make_config
    from trainer.paint.report import paint_record
    from trainer.record.operators import make_operator
    from trainer.record.run import build_record_session

    cfg = make_config()
    rows = []
    for k in range(repeat + 1):  # the first run warms up (fits, caches, compiled functions) and is not counted
        op = make_operator("zigzag")
        s = build_record_session(cfg, op)
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            res = s.run(op.duration if k else 1.0)
            loop, loop_cpu = time.perf_counter() - t0, time.process_time() - c0
        finally:
            s.close()
        if res.stop is not None:
            raise RuntimeError(f"the benchmark run stopped: {res.stop.reason}")
        t0, c0 = time.perf_counter(), time.process_time()
        paint_record(res, op, cfg.paint)
        film, film_cpu = time.perf_counter() - t0, time.process_time() - c0
        if k:
            rows.append({"loop_s": loop, "film_s": film, "ratio": film / loop, "ratio_cpu": film_cpu / loop_cpu,
                         "samples": len(res.program)})
    return {"ratio": statistics.median(r["ratio"] for r in rows),
            "ratio_cpu": statistics.median(r["ratio_cpu"] for r in rows), "runs": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.loop", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="simulated seconds of each loop per repeat")
    ap.add_argument("--chunk", type=float, default=0.25, help="simulated seconds per interleaved chunk")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    if not (0 < args.chunk <= args.seconds <= 20) or args.repeat < 1:
        ap.error("need 0 < --chunk <= --seconds <= 20 (the zigzag lasts 24.5 s) and --repeat >= 1")
    m = measure(args.seconds, args.chunk, args.repeat)
    (fl, flc), (fu, fuc), (su, suc) = m["median"]["floor"], m["median"]["full"], m["median"]["subs"]
    ju, juc = m["median"]["journal"]
    from trainer.engine import jit

    print(f"compiled kernels: {'on' if jit.enabled() else 'off (TR400_JIT=0 or no Numba)'}")
    print("                                      wall clock                       | CPU time")
    print(f"(a) floor, bare PyBullet loop      : {fl:8.1f} us per simulated ms ({1000 / fl:6.1f}x real time) | {flc:7.1f} us")
    print(f"(b) full record loop (zigzag)      : {fu:8.1f} us per simulated ms ({1000 / fu:6.1f}x real time) | {fuc:7.1f} us")
    print(f"(c) full loop + 3 telemetry subscr.: {su:8.1f} us per simulated ms ({1000 / su:6.1f}x real time) | {suc:7.1f} us")
    print(f"(d) full loop + crash journal      : {ju:8.1f} us per simulated ms ({1000 / ju:6.1f}x real time) | {juc:7.1f} us")
    q, qc = m["ratio_quartiles"], m["ratio_cpu_quartiles"]
    spread = f" (quartiles {q[0]:.2f}-{q[2]:.2f})" if q else ""
    spread_cpu = f" (quartiles {qc[0]:.2f}-{qc[2]:.2f})" if qc else ""
    print(f"ratio full/floor: {m['ratio']:.2f}{spread} wall, {m['ratio_cpu']:.2f}{spread_cpu} CPU "
          f"(target <= 2.0, issue 18; interpreted <= 4); "
          f"with subscribers {m['ratio_subs']:.2f}; median of {len(m['runs']['floor'])} interleaved "
          f"{args.chunk:g} s chunks")
    print(f"cost of the crash journal: journal/full {m['ratio_journal']:.3f} wall (median of the chunk ratios)")
    film = film_cost(args.repeat)
    r0 = film["runs"][0]
    print(f"(e) film reports of the sprayed zigzag ({r0['samples']} samples): film/loop {film['ratio']:.3f} wall "
          f"(loop {statistics.median(r['loop_s'] for r in film['runs']):.2f} s, film "
          f"{statistics.median(r['film_s'] for r in film['runs']):.3f} s), {film['ratio_cpu']:.3f} CPU; median of "
          f"{len(film['runs'])} runs; target <= 0.10")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"floor_us_per_ms": fl, "full_us_per_ms": fu, "full_with_subscribers_us_per_ms": su,
                       "ratio": m["ratio"], "ratio_with_subscribers": m["ratio_subs"],
                       "full_with_journal_us_per_ms": ju, "ratio_journal_to_full": m["ratio_journal"],
                       "real_time_factor": 1000 / fu, "compiled_kernels": jit.enabled(),
                       "cpu": {"floor_us_per_ms": flc, "full_us_per_ms": fuc, "full_with_subscribers_us_per_ms": suc,
                               "ratio": m["ratio_cpu"]},
                       "runs": m["runs"], "film_to_loop": film["ratio"], "film_to_loop_cpu": film["ratio_cpu"], "film_runs": film["runs"]}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
