"""The record chain (trainer/record/record_chain.py and the sensor functions it calls) gives the
same results compiled and interpreted, bit for bit.

The probe at the end of this file, run in two processes, one compiled and one with
``TR400_JIT=0`` (the switch is made once per process, in robot_models/_jit.py), prints a digest
of everything it saw: (a) the sensor's public calls (measure, model, every inverse; range
errors and their messages) and (b) per call of SensorTracking.error / measured_deviation over
random poses, near the range limits and past them (same exception, same message, same state),
the recorder's pose arithmetic, and whole record runs (same telemetry, program and report).
The two digests are equal (numba without fastmath does the same IEEE arithmetic as CPython).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os

import numpy as np
import pytest

from robot_models import _jit, tr400
from robot_models.errors import SensorRangeError
from robot_models.sensor import DeviationSensor, SensorParams, deviation_transform

import numba  # noqa: F401,E402  (declared dependency: a broken install fails, it does not skip)

from trainer.config import make_config  # noqa: E402
from trainer.record.operators import make_operator  # noqa: E402
from trainer.record.recorder import Recorder  # noqa: E402
from trainer.record.run import build_record_session  # noqa: E402
from trainer.record.tracking import SensorTracking  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

ARM = tr400.TR400Params()
METHODS = ("poly0", "poly2", "poly4", "newton", "newton3", "sequential", "iterative")
#: sensor variants: the default, the plain reduction (9.25) with roll and gain errors, no coupling
VARIANTS = {
    "default": {},
    "9.25-roll-gains": dict(reduction="9.25", roll=True, gain_error=(0.01, -0.02, 0.005, 0.0, 0.03, 0.01)),
    "uncoupled": dict(rotational_coupling=0.0, misalignment=0.0, axial_order=8),
}
LIM = 0.012   # a1 − a2 (m)


def _sensor(variant: str, seed: int = 7, **changes) -> DeviationSensor:
    p = dataclasses.replace(SensorParams(), **{**VARIANTS[variant], **changes})
    return DeviationSensor.from_params(p, np.random.default_rng(seed))


def _p(r1, a1, r2, a2, p5, p6):
    """p from polar radial deviations in the two planes (m, rad)."""
    return [r1 * math.cos(a1), r1 * math.sin(a1), r2 * math.cos(a2), r2 * math.sin(a2), p5, p6]


# ---------------------------------------------------------------------------
# (a) the sensor's public calls, every method, in and out of range
# ---------------------------------------------------------------------------
def _sensor_calls(out: dict) -> None:
    """measure_list (range errors and their messages, noise), model_list and invert_list over the
    variants and every method, on random and edge inputs (NaN, beyond contact, saturation)."""
    for variant in VARIANTS:
        s, dig, raised = _sensor(variant), _Digest(), 0
        rng = np.random.default_rng(1)
        for _ in range(300):
            r1, r2 = rng.uniform(0, 1.05 * LIM, 2)
            p = _p(r1, rng.uniform(0, 7), r2, rng.uniform(0, 7), rng.uniform(-0.035, 0.035), rng.uniform(-1, 1))
            kind, y = _outcome(lambda: s.measure_list(p))
            dig.add(kind, y, s.model_list(p))
            if kind != "ok":
                raised += 1
                y = list(rng.uniform(-1.2, 1.2, 6))[:s.n_outputs]
            for method in METHODS:
                dig.add(s.invert_list(y, method, 3 if method == "newton" else 5))
        for y in ([0.0] * 6, [math.nan] * 6, [1.5, 0.2, -0.3, 0.99, 2.0, 0.0], [0.999, 0.0, 0.0, -0.999, -0.95, 0.0]):
            for method in METHODS:
                dig.add(s.invert_list(y[:s.n_outputs], method))
        for e in (LIM, np.nextafter(LIM, 0), np.nextafter(LIM, 1), LIM * (1 - 1e-15)):   # the edge of (4.3)
            for p in (_p(e, 0.3, 0.0, 0.0, 0.0, 0.0), _p(0.001, 0.3, e, 2.0, 0.0, 0.0)):
                dig.add(*_outcome(lambda: s.measure_list(p)))
        out[f"sensor-{variant}"] = (dig.hex(), raised)


def test_the_sensor_range_check_names_the_plane_and_draws_no_noise_when_it_fails():
    s = _sensor("default")
    s.measure_list([0.0] * 6)
    state, k = s.rng.bit_generator.state, s._noise_k
    with pytest.raises(SensorRangeError, match="plane 2") as ei:
        s.measure_list(_p(0.001, 0.3, LIM, 2.0, 0.0, 0.0))
    assert ei.value.plane == 2 and ei.value.excess_m >= 0.0
    assert (s.rng.bit_generator.state, s._noise_k) == (state, k)     # nothing drawn, no row used
    for _ in range(s.NOISE_BLOCK - 1):
        s.measure_list([0.0] * 6)
    with pytest.raises(SensorRangeError, match="axial"):
        s.measure_list([0.0, 0.0, 0.0, 0.0, 0.04, 0.0])
    assert s.rng.bit_generator.state == state                          # the next block is drawn only when used
    s.measure_list([0.0] * 6)
    assert s.rng.bit_generator.state != state and s._noise_k == 1


# ---------------------------------------------------------------------------
# (b) per call and whole runs: the probe, compiled against TR400_JIT=0
# ---------------------------------------------------------------------------
class _FixedPose:
    """An operator that holds the marker where the probe puts it."""

    duration = 1.0

    def __init__(self, C):
        self.C = C

    def pose(self, t):
        return self.C.copy()


class _Digest:
    """sha256 over everything fed to it (floats as their IEEE bytes, the rest as text)."""

    def __init__(self):
        self.h = hashlib.sha256()

    def add(self, *values):
        for v in values:
            if isinstance(v, (np.ndarray, list, tuple)) and not any(isinstance(x, str) for x in np.ravel(v)):
                self.h.update(np.ascontiguousarray(v, dtype=float).tobytes())
            else:
                self.h.update(repr(v).encode())

    def hex(self):
        return self.h.hexdigest()[:16]


def _outcome(fn):
    try:
        return "ok", fn()
    except Exception as exc:  # noqa: BLE001 - the type and message are what is compared
        return type(exc).__name__, str(exc)


def _call(session, ref, C, th, cached: bool, what: str, dig: _Digest) -> str:
    """One call of ``ref`` at the given state; its result (or exception) and state into ``dig``."""
    ref.operator.C = C
    session._th = list(th)
    session._sensor_rows = session._rows_in = None  # a new state: no sensor frame known for it
    if cached:            # the session has the sensor frame of this state already
        session.true_sensor_rows()
    theta = session.measured_theta()
    if what == "error":
        kind, value = _outcome(lambda: ref.error(session.context, 0.5, theta))
        if kind == "ok":
            assert value[1] is None
            value = value[0]
    else:
        kind, value = _outcome(lambda: ref.measured_deviation(session.context, 0.5))
    dig.add(kind, value, session.true_sensor_rows(), ref.last_p, ref.last_d, ref.last_y, ref.sensor._noise_k,
            ref.sensor.rng.bit_generator.state["state"])
    return kind


def _marker(session, th, p, tilt_over=False):
    rows = tr400.pose_rows([th[0], th[1], th[2], th[3] - session.bank.link3_deflection(), th[4]], ARM, sensor=True)
    S = np.array([*rows, [0.0, 0.0, 0.0, 1.0]])
    D = deviation_transform(p)
    if tilt_over:      # marker axis turned past 90°: no crossing of the measurement planes
        D = D @ np.array([[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, -1.0, 0], [0, 0, 0, 1.0]])
    return S @ D


def _ref(session, variant, tracking, recording, S=None, **changes):
    op = _FixedPose(session.reference.marker_pose(0.0))
    return SensorTracking(op, _sensor(variant, **changes), tracking, recording, S=S, tracking_iterations=2,
                          recording_iterations=4)


def _per_call(session, out: dict) -> None:
    th0 = list(session._th)
    for variant, tracking, recording in (("default", "poly2", "iterative"), ("9.25-roll-gains", "newton", "sequential"),
                                         ("uncoupled", "poly4", "newton3")):
        ref, dig, kinds = _ref(session, variant, tracking, recording), _Digest(), {}
        rng = np.random.default_rng(4)
        for i in range(400):
            th = [v + dv for v, dv in zip(th0, rng.normal(0, 0.05, 5))]
            r1, r2 = rng.uniform(0, 1.05 * LIM, 2)
            p = _p(r1, rng.uniform(0, 7), r2, rng.uniform(0, 7), rng.uniform(-0.034, 0.034), rng.normal(0, 0.3))
            if i % 50 == 7:
                th[4] = math.pi / 2 - 0.01        # wrist singularity (A1.13)
            if i % 50 == 11:
                p[0] = LIM * (1 - 1e-16)          # at the edge of (4.3)
            C = _marker(session, th, p, tilt_over=(i % 50 == 13))
            if i % 50 == 17:
                C = C * math.nan
            k = _call(session, ref, C, th, bool(i % 3), "error" if i % 4 else "measured", dig)
            kinds[k] = kinds.get(k, 0) + 1
        out[f"calls-{variant}"] = (dig.hex(), kinds)
    # (10.19) on the plain reduction (9.25) with much noise near the housing: p̂ outside at times;
    # a coordination matrix S (6.17)
    ref = _ref(session, "default", "iterative", "iterative", S=np.diag([1.0, 0.9, 0.8, 1.1, 1.0]), noise_std=0.05,
               reduction="9.25")
    dig, kinds, rng = _Digest(), {}, np.random.default_rng(5)
    for _ in range(200):
        p = _p(rng.uniform(0.009, 0.0119), 1.0, rng.uniform(0, 0.0119), 2.0, 0.0, 0.0)
        k = _call(session, ref, _marker(session, th0, p), th0, False, "error", dig)
        kinds[k] = kinds.get(k, 0) + 1
    out["calls-implausible"] = (dig.hex(), kinds)


def _recorder(out: dict) -> None:
    M = tr400.sensor_mount(ARM)
    for mode in ("hand-operated", "assisted"):
        E = M @ tr400.homogeneous(tr400.rot_x(0.1), [0.0, 0.01, 0.2]) if mode == "assisted" else None
        rec, dig = Recorder(mode, 80.0, ARM, M, E=E), _Digest()
        rng = np.random.default_rng(6)
        for i in range(300):
            theta = rng.uniform(ARM.theta_min, ARM.theta_max)
            D = deviation_transform(list(rng.normal(0, 0.005, 6)))
            C_true = tr400.sensor_pose(theta, ARM) @ deviation_transform(list(rng.normal(0, 0.005, 6)))
            joints = theta + rng.normal(0, 1e-3, 5)
            C = rec.add(i / 80.0, theta, D if mode == "hand-operated" else None, C_true if i % 5 else None,
                        joints=joints)
            dig.add(C, rec.next_t)
        prog = rec.program()
        dig.add(prog.t, prog.position, prog.quaternion, prog.joints, sorted(rec.error_figures().items()))
        out[f"recorder-{mode}"] = dig.hex()


def _runs(out: dict) -> None:
    from trainer.config import make_config

    from trainer.engine.faults import parse_fault

    cases = {"default": ((), None, "hand-operated", 2.5, 1.0),
             "9.25-roll-newton3-sequential-noise-S": (
                 ("sensor.reduction=9.25", "sensor.roll=true", "sensor.tracking_inverse=newton3",
                  "sensor.recording_inverse=sequential", "sensor.noise_std=1e-3"), np.diag([1.0, 0.9, 0.9, 1.0, 1.0]),
                 "hand-operated", 2.5, 1.0),
             "assisted-poly4": (("sensor.tracking_inverse=poly4",), None, "assisted", 2.5, 1.0),
             # an operator too fast to follow: the stop (its reason, its time) as well
             "lost": ((), None, "hand-operated", 2.0, 8.0),
             # faults: the chain in pieces, the hooks on the marker and on y in between
             "faults": ((), None, "hand-operated", 2.0, 1.0)}
    for name, (sets, S, mode, duration, speed) in cases.items():
        faults = [parse_fault("sensor-noise-burst@0.5"), parse_fault("marker-jump@1.5")] if name == "faults" else ()
        s = build_record_session(make_config(list(sets)), make_operator("zigzag", speed), mode=mode, S=S,
                                 faults=faults)
        try:
            r = s.run(duration)
        finally:
            s.close()
        dig = _Digest()
        dig.add(r.telemetry.snapshot().data, r.program.t, r.program.position, r.program.quaternion, r.program.joints,
                sorted((k, v) for k, v in r.report.items() if k not in ("wall_time_s", "real_time_factor")))
        out[f"run-{name}"] = (dig.hex(), len(r.program), None if r.stop is None else r.stop.kind)


def probe() -> dict:
    """Everything the per-call sweeps, the recorder and the runs gave, as digests and counts."""
    from trainer.config import make_config

    out = {"compiled": _jit.enabled()}
    _sensor_calls(out)
    session = build_record_session(make_config(), make_operator("zigzag"))
    try:
        session.run(0.2)          # link 3 bent, the noise block drawn
        out["chain-compiled"] = _ref(session, "default", "poly2", "iterative").compiled
        _per_call(session, out)
    finally:
        session.close()
    _recorder(out)
    _runs(out)
    return out


def _probe(env_jit: str | None) -> dict:
    res = _jit.run_child([os.path.abspath(__file__)], jit=env_jit, cwd=ROOT, timeout=600)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.splitlines()[-1])


def test_compiled_chain_recorder_and_record_runs_equal_the_interpreted_ones():
    compiled, interpreted = _probe(None), _probe("0")
    assert compiled.pop("compiled") and compiled.pop("chain-compiled")
    assert not interpreted.pop("compiled") and not interpreted.pop("chain-compiled")
    assert compiled == interpreted
    kinds = compiled["calls-default"][1]
    assert kinds["ok"] > 250 and kinds["SensorRangeError"] > 20 and kinds["SingularityError"] >= 4
    kinds = compiled["calls-implausible"][1]
    assert kinds.get("InvalidMeasurement", 0) > 10 and kinds.get("ok", 0) > 10
    assert [compiled[f"run-{n}"][1:] for n in ("default", "assisted-poly4")] == [[200, None]] * 2
    assert compiled["run-lost"][2] == "sensor-range" and compiled["run-faults"][1:] == [120, "sensor-range"]


if __name__ == "__main__":
    print(json.dumps(probe()))
