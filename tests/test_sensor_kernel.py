"""The compiled sensor chain (trainer/sensor_kernel.py) equals the Python models, bit for bit.

(a) piece by piece and per call of SensorTracking.error / measured_deviation over random and
hypothesis poses, near the range limits and past them (same exception, same message);
(b) whole record runs with the compiled chain on and off give the same telemetry, program
and report (exactly: numba without fastmath does the same IEEE arithmetic as CPython).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from robot_models import tr400
from robot_models.errors import SensorRangeError
from robot_models.sensor import DeviationSensor, SensorParams, deviation_transform

import numba  # noqa: F401,E402  (declared dependency: a broken install fails, it does not skip)

from trainer.record import sensor_kernel as sk  # noqa: E402
from trainer.config import make_config  # noqa: E402
from trainer.record.operators import make_operator  # noqa: E402
from trainer.record.recorder import Recorder  # noqa: E402
from trainer.record.run import build_record_session  # noqa: E402
from trainer.record.tracking import SensorTracking  # noqa: E402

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
# (a) the pieces
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("variant", list(VARIANTS))
def test_inverse_twins_equal_the_python_inverses(variant):
    s = _sensor(variant, noise_std=0.0)
    c = sk.sensor_constants(s, ARM)
    rng = np.random.default_rng(1)
    ys = []
    for _ in range(150):
        r1, r2 = rng.uniform(0, 1.05 * LIM, 2)
        p = _p(r1, rng.uniform(0, 2 * np.pi), r2, rng.uniform(0, 2 * np.pi), rng.uniform(-0.035, 0.035),
               rng.uniform(-1, 1))
        ys.append(s.model_list(p) if r1 < LIM and r2 < LIM else list(rng.uniform(-1.2, 1.2, 6)))
    ys += [[0.0] * 6, [math.nan] * 6, [1.5, 0.2, -0.3, 0.99, 2.0, 0.0], [0.999, 0.0, 0.0, -0.999, -0.95, 0.0]]
    out = np.zeros(6)
    for method in METHODS:
        m = sk.method_constants(s, method, 3 if method == "newton" else 5)
        for y in ys:
            y = y[:s.n_outputs]
            sk.invert(c, m, np.array(y + [0.0] * (6 - len(y))), out)
            want = s.invert_list(y, method, 3 if method == "newton" else 5)
            np.testing.assert_array_equal(out, want, err_msg=f"{method} at y = {y}")


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_measure_twin_equals_measure_list_with_its_noise_and_range_errors(variant):
    s_py, s_jit = _sensor(variant), _sensor(variant)
    c = sk.sensor_constants(s_jit, ARM)
    rng = np.random.default_rng(2)
    y = np.zeros(6)
    cases = []
    for _ in range(300):
        r1, r2 = rng.uniform(0, 1.1 * LIM, 2)
        cases.append(_p(r1, rng.uniform(0, 7), r2, rng.uniform(0, 7), rng.uniform(-0.036, 0.036), rng.normal()))
    for e in (LIM, np.nextafter(LIM, 0), np.nextafter(LIM, 1), LIM * (1 - 1e-15)):   # the edge of (4.3)
        cases.append(_p(e, 0.3, 0.0, 0.0, 0.0, 0.0))
        cases.append(_p(0.001, 0.3, e, 2.0, 0.0, 0.0))
    cases += [[0.0, 0.0, 0.0, 0.0, 0.033, 0.0], [0.0, 0.0, 0.0, 0.0, np.nextafter(0.033, 1), 0.0],
              [math.nan] * 6]
    s_py.measure_list([0.0] * 6)
    s_jit.measure_list([0.0] * 6)     # both draw their first noise block
    raised = 0
    for p in cases:
        try:
            want = s_py.measure_list(p)
        except SensorRangeError:
            want = None
            raised += 1
        st_ = sk.measure(c, np.array(p), np.array(s_jit._noise), s_jit._noise_k, y)
        if want is None:
            assert st_ == sk.RANGE
            continue
        if st_ != sk.OK:   # only within 1e-15 of the limit may the kernel hand over to Python
            assert max(math.hypot(p[0], p[1]), math.hypot(p[2], p[3])) >= LIM * (1 - 2e-15)
            s_jit.measure_list(p)
            continue
        s_jit._noise_k += 1
        np.testing.assert_array_equal(y[:s_py.n_outputs], want, err_msg=f"p = {p}")
        if s_jit._noise_k == s_jit.NOISE_BLOCK:
            s_jit._noise_k = 0
            s_jit._noise = s_jit.rng.normal(0.0, s_jit.noise_std, (s_jit.NOISE_BLOCK, s_jit.n_outputs)).tolist()
    assert raised > 50


def test_kinematics_twins_equal_the_python_kinematics():
    rng = np.random.default_rng(3)
    c = sk.sensor_constants(_sensor("default"), ARM)
    out = np.zeros(12)
    D = np.empty((4, 4))
    e = np.zeros(5)
    for _ in range(300):
        th = [float(v) for v in rng.uniform(ARM.theta_min, ARM.theta_max)]
        sk.sensor_rows(c, *th, out)
        rows = tr400.pose_rows(th, ARM, sensor=True)
        np.testing.assert_array_equal(out, [*rows[0], *rows[1], *rows[2]])
        p = list(rng.normal(0, 0.01, 6))
        sk.deviation_transform(c, np.array(p), D)
        np.testing.assert_array_equal(D, deviation_transform(p))
        C = tr400.sensor_pose(th, ARM) @ deviation_transform(p)
        status, *pk = sk.internal_deviation(c, out, C)
        from robot_models.sensor import internal_deviation_rows
        assert status == sk.OK
        assert pk == internal_deviation_rows(tr400.relative_pose_rows(rows, C.tolist()))
        d = list(rng.normal(0, 0.01, 6))
        assert sk.joint_error(c, np.array(th), np.array(d), e) == sk.OK
        assert e.tolist() == tr400.joint_error_list(th, d, ARM)


# ---------------------------------------------------------------------------
# (a) per call, through SensorTracking on a real session
# ---------------------------------------------------------------------------
class _FixedPose:
    """An operator that holds the marker where the test puts it."""

    duration = 1.0

    def __init__(self, C):
        self.C = C

    def pose(self, t):
        return self.C.copy()


@pytest.fixture(scope="module")
def session():
    s = build_record_session(make_config(), make_operator("zigzag"))
    s.run(0.2)          # link 3 bent, the noise block drawn
    yield s
    s.close()


def _pair(session, variant="default", tracking="poly2", recording="iterative", S=None, **changes):
    """Two SensorTracking references, Python and compiled, on identically seeded sensors."""
    op = _FixedPose(session.reference.marker_pose(0.0))
    refs = [SensorTracking(op, _sensor(variant, **changes), tracking, recording, S=S, tracking_iterations=2,
                           recording_iterations=4, jit=j) for j in (False, True)]
    assert not refs[0].compiled and refs[1].compiled
    return op, refs


def _outcome(fn):
    try:
        return "ok", fn()
    except Exception as exc:  # noqa: BLE001 - the type and message are what is compared
        return type(exc).__name__, str(exc)


def _same_call(session, op, refs, C, th, cached: bool, what: str = "error"):
    """Call both references at the same state; assert the same result (or exception) and state."""
    op.C = C
    session._th = list(th)
    theta = session.measured_theta()
    results, rows = [], []
    for ref in refs:
        session._sensor_rows = None
        if cached:            # the session has the sensor frame of this state already
            session.true_sensor_rows()
        if what == "error":
            res = _outcome(lambda: ref.error(session.context, 0.5, theta))
        else:
            res = _outcome(lambda: ref.measured_deviation(session.context, 0.5))
        results.append(res)
        rows.append(session.true_sensor_rows())
    (ka, va), (kb, vb) = results
    assert ka == kb, (va, vb)
    if ka == "ok":
        if what == "error":
            assert list(va[0]) == list(vb[0]) and va[1] is vb[1] is None
        else:
            np.testing.assert_array_equal(va, vb)
    else:
        assert va == vb
    assert rows[0] == rows[1]
    a, b = refs
    assert list(a.last_p) == list(b.last_p)
    assert list(a.last_d) == list(b.last_d)
    assert (a.last_y is None and b.last_y is None) or list(a.last_y) == list(b.last_y)
    assert a.sensor._noise_k == b.sensor._noise_k
    assert a.sensor.rng.bit_generator.state == b.sensor.rng.bit_generator.state
    return ka


def _marker(session, th, p, tilt_over=False):
    rows = tr400.pose_rows([th[0], th[1], th[2], th[3] - session.bank.link3_deflection(), th[4]], ARM, sensor=True)
    S = np.array([*rows, [0.0, 0.0, 0.0, 1.0]])
    D = deviation_transform(p)
    if tilt_over:      # marker axis turned past 90°: no crossing of the measurement planes
        D = D @ np.array([[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, -1.0, 0], [0, 0, 0, 1.0]])
    return S @ D


@pytest.mark.parametrize("variant,tracking,recording", [
    ("default", "poly2", "iterative"),
    ("9.25-roll-gains", "newton", "sequential"),
    ("uncoupled", "poly4", "newton3"),
])
def test_error_and_measured_deviation_per_call_equal_the_python_chain(session, variant, tracking, recording):
    op, refs = _pair(session, variant, tracking, recording)
    th0 = list(session._th)
    rng = np.random.default_rng(4)
    kinds = {}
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
        k = _same_call(session, op, refs, C, th, cached=bool(i % 3), what="error" if i % 4 else "measured")
        kinds[k] = kinds.get(k, 0) + 1
    assert kinds["ok"] > 250 and kinds["SensorRangeError"] > 20 and kinds["SingularityError"] >= 4


def test_implausible_measurement_and_coordination_matrix_per_call(session):
    S = np.diag([1.0, 0.9, 0.8, 1.1, 1.0])
    # (10.19) on the plain reduction (9.25) with much noise near the housing: p̂ outside at times
    op, refs = _pair(session, "default", "iterative", S=S, noise_std=0.05, reduction="9.25")
    th0 = list(session._th)
    rng = np.random.default_rng(5)
    kinds = {}
    for _ in range(200):
        p = _p(rng.uniform(0.009, 0.0119), 1.0, rng.uniform(0, 0.0119), 2.0, 0.0, 0.0)
        k = _same_call(session, op, refs, _marker(session, th0, p), th0, cached=False)
        kinds[k] = kinds.get(k, 0) + 1
    assert kinds.get("InvalidMeasurement", 0) > 10 and kinds.get("ok", 0) > 10


@settings(max_examples=150, deadline=None)
@given(st.floats(0.0, 0.0125), st.floats(0.0, 6.3), st.floats(0.0, 0.0125), st.floats(0.0, 6.3),
       st.floats(-0.034, 0.034), st.floats(-0.5, 0.5), st.booleans())
def test_error_per_call_hypothesis(session, r1, a1, r2, a2, p5, p6, cached):
    op, refs = _HYP_REFS.get(id(session)) or _HYP_REFS.setdefault(id(session), _pair(session))
    th = list(session._th)
    _same_call(session, op, refs, _marker(session, th, _p(r1, a1, r2, a2, p5, p6)), th, cached)


_HYP_REFS: dict = {}


# ---------------------------------------------------------------------------
# (a') the recorder's pose arithmetic
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["hand-operated", "assisted"])
def test_recorder_twin_equals_python_recorder(mode):
    M = tr400.sensor_mount(ARM)
    E = M @ tr400.homogeneous(tr400.rot_x(0.1), [0.0, 0.01, 0.2]) if mode == "assisted" else None
    recs = [Recorder(mode, 80.0, ARM, M, E=E, jit=j) for j in (False, True)]
    assert not recs[0].compiled and recs[1].compiled
    rng = np.random.default_rng(6)
    for i in range(300):
        theta = rng.uniform(ARM.theta_min, ARM.theta_max)
        D = deviation_transform(list(rng.normal(0, 0.005, 6)))
        C_true = tr400.sensor_pose(theta, ARM) @ deviation_transform(list(rng.normal(0, 0.005, 6)))
        joints = theta + rng.normal(0, 1e-3, 5)
        t = i / 80.0
        outs = [r.add(t, theta, D if mode == "hand-operated" else None, C_true if i % 5 else None, joints=joints)
                for r in recs]
        np.testing.assert_array_equal(outs[0], outs[1])
        assert recs[0].next_t == recs[1].next_t
    a, b = (r.program() for r in recs)
    for f in ("t", "position", "quaternion", "joints"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert recs[0].error_figures() == recs[1].error_figures()


# ---------------------------------------------------------------------------
# (b) whole record runs
# ---------------------------------------------------------------------------
def _run(sets, jit, duration, S=None, mode="hand-operated", speed=1.0):
    cfg = make_config(list(sets))
    op = make_operator("zigzag", speed)
    s = build_record_session(cfg, op, mode=mode, S=S)
    r = s.reference
    s.reference = SensorTracking(op, r.sensor, r.tracking_method, r.recording_method, S=S,
                                 tracking_iterations=r.tracking_iterations,
                                 recording_iterations=r.recording_iterations, jit=jit)
    s.recorder = Recorder(mode, s.recorder.rate_hz, cfg.arm, s.recorder.M, jit=jit)
    assert s.reference.compiled == jit and s.recorder.compiled == jit
    try:
        return s.run(duration)
    finally:
        s.close()


@pytest.mark.parametrize("sets,S,mode", [
    ((), None, "hand-operated"),
    (("sensor.reduction=9.25", "sensor.roll=true", "sensor.tracking_inverse=newton3",
      "sensor.recording_inverse=sequential", "sensor.noise_std=1e-3"), np.diag([1.0, 0.9, 0.9, 1.0, 1.0]),
     "hand-operated"),
    (("sensor.tracking_inverse=poly4",), None, "assisted"),
])
def test_record_run_compiled_equals_python(sets, S, mode):
    a, b = (_run(sets, jit, 2.5, S, mode) for jit in (False, True))
    assert a.stop is None and b.stop is None
    np.testing.assert_array_equal(a.telemetry.snapshot().data, b.telemetry.snapshot().data)
    for f in ("t", "position", "quaternion", "joints"):
        np.testing.assert_array_equal(getattr(a.program, f), getattr(b.program, f))
    assert len(a.program) == 200
    strip = ("wall_time_s", "real_time_factor")
    assert {k: v for k, v in a.report.items() if k not in strip} == {k: v for k, v in b.report.items()
                                                                     if k not in strip}


def test_record_run_that_loses_the_marker_stops_the_same_way():
    # an operator too fast to follow: the stop comes from the compiled chain's status, the
    # message from the Python models
    a, b = (_run((), jit, 2.0, speed=8.0) for jit in (False, True))
    assert a.stop is not None and a.stop.kind == "sensor-range"
    assert (a.stop.reason, a.stop.time_s) == (b.stop.reason, b.stop.time_s)
    np.testing.assert_array_equal(a.telemetry.snapshot().data, b.telemetry.snapshot().data)
    np.testing.assert_array_equal(a.program.position, b.program.position)
