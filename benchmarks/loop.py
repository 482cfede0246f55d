"""Engine loop speed against the physics floor (issue 8).

(a) floor: a bare PyBullet loop on the same URDF and time step — read the joint states, write
    torques, step; (b) the full record loop on the zigzag (physics, hydraulics, sensor, control,
    recording, supervision, telemetry); (c) the same with telemetry subscribers attached (what
    the GUI does) but no pacing. Prints µs per simulated ms, the real-time factor and full/floor.

    python -m benchmarks.loop [--seconds 5] [--repeat 3] [--json FILE]

Medians of ``--repeat`` runs, all measured in this one process, so the ratio is fair on a
shared, noisy machine. Each figure is measured twice: wall-clock time (``perf_counter``) and
this process's CPU time (``process_time``); on a machine shared with other jobs the CPU-time
ratio is the steadier one (time spent descheduled is not counted), so both are printed.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np


def floor_us_per_ms(sim_seconds: float) -> float:
    import pybullet as pb

    from robot_models.urdf import robot_urdf
    from trainer.sim import BASE_TO_WORLD, JOINT_INDICES
    from robot_models import tr400

    c = pb.connect(pb.DIRECT)
    pb.setTimeStep(1e-3, physicsClientId=c)
    pb.setGravity(0, 0, -9.81, physicsClientId=c)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "tr400.urdf")
        with open(path, "w") as fh:
            fh.write(robot_urdf())
        quat = tr400.quat_from_matrix(BASE_TO_WORLD)
        robot = pb.loadURDF(path, [0, 0, 0], quat, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                            physicsClientId=c)
    pb.setJointMotorControlArray(robot, JOINT_INDICES, pb.VELOCITY_CONTROL, forces=[0.0] * 5, physicsClientId=c)
    n = int(sim_seconds * 1000)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        states = pb.getJointStates(robot, JOINT_INDICES, physicsClientId=c)
        tau = [-10.0 * s[0] - 1.0 * s[1] for s in states]
        pb.setJointMotorControlArray(robot, JOINT_INDICES, pb.TORQUE_CONTROL, forces=tau, physicsClientId=c)
        pb.stepSimulation(physicsClientId=c)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    pb.disconnect(c)
    return wall / n * 1e6, cpu / n * 1e6


def full_us_per_ms(sim_seconds: float, subscribers: int = 0) -> tuple[float, float]:
    from trainer.config import make_config
    from trainer.operator import make_operator
    from trainer.recording_run import build_record_session

    s = build_record_session(make_config(), make_operator("zigzag"))
    seen = []
    for _ in range(subscribers):
        s.telemetry.subscribers.append(lambda row: seen.append(row[0]))
    s.run(0.1)  # warm-up (fits, caches)
    t0, c0 = time.perf_counter(), time.process_time()
    steps0 = s.steps
    s.run(0.1 + sim_seconds)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = s.steps - steps0
    if s.stop is not None:
        raise RuntimeError(f"the benchmark run stopped: {s.stop.reason}")
    s.close()
    return wall / n * 1e6, cpu / n * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.loop", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per measurement")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    floors, fulls, subs = [], [], []
    for _ in range(args.repeat):
        floors.append(floor_us_per_ms(args.seconds))
        fulls.append(full_us_per_ms(args.seconds))
        subs.append(full_us_per_ms(args.seconds, subscribers=3))
    med = {}
    for name, runs in (("floor", floors), ("full", fulls), ("subs", subs)):
        med[name] = (statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs))
    fl, fu, su = med["floor"][0], med["full"][0], med["subs"][0]
    flc, fuc, suc = med["floor"][1], med["full"][1], med["subs"][1]
    print("                                      wall clock                       | CPU time")
    print(f"(a) floor, bare PyBullet loop      : {fl:8.1f} us per simulated ms ({1000 / fl:6.1f}x real time) | {flc:7.1f} us")
    print(f"(b) full record loop (zigzag)      : {fu:8.1f} us per simulated ms ({1000 / fu:6.1f}x real time) | {fuc:7.1f} us")
    print(f"(c) full loop + 3 telemetry subscr.: {su:8.1f} us per simulated ms ({1000 / su:6.1f}x real time) | {suc:7.1f} us")
    print(f"ratio full/floor: {fu / fl:.2f} wall, {fuc / flc:.2f} CPU (target <= 2.5); "
          f"with subscribers {su / fl:.2f} wall, {suc / flc:.2f} CPU; medians of {args.repeat} runs of {args.seconds:g} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"floor_us_per_ms": fl, "full_us_per_ms": fu, "full_with_subscribers_us_per_ms": su,
                       "ratio": fu / fl, "real_time_factor": 1000 / fu,
                       "cpu": {"floor_us_per_ms": flc, "full_us_per_ms": fuc, "full_with_subscribers_us_per_ms": suc,
                               "ratio": fuc / flc},
                       "runs": {"floor": floors, "full": fulls, "subscribers": subs}}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
