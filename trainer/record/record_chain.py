"""The record-mode sensor chain, one call per control period and one per recorded sample.

The chain is the models' own functions, called in order (no equation, check or loop of its
own): FK ``tr400.pose_elements``, ᴹD ``tr400.relative_elements``, p ``sensor.kinematics.deviation_of``,
y ``sensor.measurement.measure_packed`` (range, Q(p), gains, noise), p̂
``sensor.inversion.invert_packed``, ᴹd ``sensor.kinematics.deviation_vector_of``, J⁻¹
``tr400.singular_terms`` and ``tr400.joint_correction``; per sample ᴹD
``sensor.kinematics.deviation_rows`` and the poses ``tr400.compose_elements``. Like them it is
decorated by :func:`robot_models._jit.jit`: compiled, or the same source run as Python
(``TR400_JIT=0``). :class:`trainer.record.tracking.SensorTracking` and
:class:`trainer.record.recorder.Recorder` call nothing else.

The per-period chain (:func:`tracking_chain` = :func:`measured` (:func:`measure_front`,
:func:`finite_y`) + :func:`tracking_back`)::

    FK (A1.2, A1.3, A1.8, A1.20) → ᴹD = (T·M)⁻¹·C (2.5), (2.11) → p (3.5)-(3.15)
    → range (4.3), (4.4) → y = Q(p) (9.26)/(9.28), (10.9), (9.32)-(9.37), (10.8) → gains → + noise
    → p̂ = Q⁻¹(y) (10.1)-(10.22) → plausibility → ᴹd (3.2) → e = J⁻¹·ᴹd (A1.24, A1.10, A1.5, A1.13)

and per recorded sample (:func:`recording_chain`, :func:`compose_sample`): the same up to y,
the recording inverse, ᴹD (3.15), then C = T·M·ᴹD (2.11) or C = T·E (4.1).

The functions never raise: they return a status (:mod:`robot_models.sensor.packed`; 0: all
good) and the caller raises the exception with its message. Parameters: the arm's
(:func:`arm_constants`), the sensor's measurement constants (``DeviationSensor.packed``) and
one inversion method's (``SensorInverse.method``).
"""
from __future__ import annotations

import math

import numpy as np

from robot_models import _jit, tr400
from robot_models._jit import jit
from robot_models.hydraulics import ELASTIC_SERVO, K_IKS, S_TAU
from robot_models.sensor.inversion import invert_packed
from robot_models.sensor.kinematics import deviation_of, deviation_rows, deviation_vector_of
from robot_models.sensor.measurement import measure_packed
from robot_models.sensor.packed import G_B, IMPLAUSIBLE, JOINT, NON_FINITE, OK, RAD_LIMIT2, ROLL, TILT

from trainer.engine.period import control_tail
from trainer.engine.telemetry import INDEX

#: the arm's constants (:func:`arm_constants`): m, (A1.3), (A1.20)
ARM_A2, ARM_A3, ARM_D, ARM_B = 0, 1, 2, 3

# the telemetry columns :func:`record_period` writes: p1…p6, d1…d6, the marker's and the tool's position
_PD, _MARKER, _TOOL = INDEX["p1"], INDEX["marker_x"], INDEX["tool_x"]
assert INDEX["d1"] == _PD + 6 and INDEX["tool_x"] == _MARKER + 3

#: rows of the work array W (:func:`work_array`) the chains fill: p, y, p̂, ᴹd, e, the sensor frame's rows
W_P, W_Y, W_PHAT, W_D, W_E, W_S = 0, 1, 2, 3, 4, 5


def arm_constants(arm: tr400.TR400Params):
    """a2, a3, D, B (m) of the arm, as :func:`robot_models._jit.vector`."""
    return _jit.vector([arm.a2, arm.a3, arm.D, arm.B])


def work_array():
    """The (6, 12) work array of the chains: rows W_P (p, 6), W_Y (y, 5 or 6; the y before it in
    columns 6–11, :func:`record_period`), W_PHAT (p̂, 6), W_D (ᴹd, 6), W_E (e, 5; the joint
    sensors' angles in columns 5–9, :func:`record_period`), W_S (sensor rows, 12); as
    :func:`robot_models._jit.block`."""
    return _jit.block(np.zeros((6, 12)))


@jit
def _into(r, out):
    for i in range(12):
        out[i] = r[i]


@jit
def sensor_frame(a, t1, t2, t3, t4, t5, out):
    """The sensor frame's rows [R | p] at θ (A1.20) into ``out[0:12]`` (:func:`tr400.pose_elements`)."""
    _into(tr400.pose_elements(t1, t2, t3, t4, t5, a[ARM_A2], a[ARM_A3], a[ARM_D], a[ARM_B]), out)


@jit
def internal_deviation(c, S, C, p):
    """p (6 values) into ``p`` of the marker pose C (4×4, base frame) in the sensor frame S (its
    rows, 12 floats): ᴹD (2.5) (:func:`tr400.relative_elements`), p (3.5)-(3.15)
    (:func:`deviation_of`). TILT where the marker axis does not point along +z of the sensor
    (``internal_deviation_rows`` raises there), else OK."""
    C0, C1, C2 = C[0], C[1], C[2]
    r = tr400.relative_elements(S[0], S[1], S[2], S[3], S[4], S[5], S[6], S[7], S[8], S[9], S[10], S[11],
                                C0[0], C0[1], C0[2], C0[3], C1[0], C1[1], C1[2], C1[3], C2[0], C2[1], C2[2], C2[3])
    if not r[10] > 1e-9:
        return TILT
    p[0], p[1], p[2], p[3], p[4], p[5] = deviation_of(r[0], r[2], r[4], r[6], r[8], r[10], r[3], r[7], r[11], c[G_B])
    return OK


@jit
def measure_front(a, c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W):
    """The front of both chains: the sensor frame at θ with θ4 − ``defl`` (link 3's deflection, as
    ``Session.true_sensor_rows``) into W[W_S] unless ``have_rows`` (the rows are there), p of the
    marker pose C into W[W_P], y = the measurement (:func:`measure_packed`, noise row ``k`` of
    ``nz``) into W[W_Y]. Returns OK, TILT, RANGE or NEED_NOISE."""
    S = W[W_S]
    if not have_rows:
        sensor_frame(a, t1, t2, t3, t4 + (-defl), t5, S)
    st = internal_deviation(c, S, C, W[W_P])
    if st != OK:
        return st
    return measure_packed(c, W[W_P], nz, k, W[W_Y])


@jit
def finite_y(c, y):
    """NON_FINITE unless every measurement is finite (a lost signal), else OK."""
    for i in range(6 if c[ROLL] != 0.0 else 5):
        if not math.isfinite(y[i]):
            return NON_FINITE
    return OK


@jit
def measured(a, c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W):
    """:func:`measure_front` then :func:`finite_y`: the measurements of both chains, or the first failure."""
    st = measure_front(a, c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W)
    return finite_y(c, W[W_Y]) if st == OK else st


@jit
def tracking_back(a, c, m, theta, W):
    """From the measurements W[W_Y]: p̂ by the tracking method ``m`` (:func:`invert_packed`) into
    W[W_PHAT]; IMPLAUSIBLE if p̂ lies outside the radial range (4.3) (squares, as
    ``range_status``); ᴹd (3.2) into W[W_D]; JOINT near a singularity (or ᴹd not finite), else
    e = J⁻¹·ᴹd at the measured angles θ (5) into W[W_E] and OK."""
    q = W[W_PHAT]
    invert_packed(c, m, W[W_Y], q)
    lim2 = c[RAD_LIMIT2]
    if not (q[0] * q[0] + q[1] * q[1] < lim2 and q[2] * q[2] + q[3] * q[3] < lim2):
        return IMPLAUSIBLE
    d = W[W_D]
    d[0], d[1], d[2], d[3], d[4], d[5] = deviation_vector_of(q[0], q[1], q[2], q[3], q[4], q[5], c[G_B])
    near, reach, c23, s23, c5 = tr400.singular_terms(theta[1], theta[2], theta[4], a[ARM_A2], a[ARM_A3])
    if near != 0 or not (math.isfinite(d[0]) and math.isfinite(d[1]) and math.isfinite(d[2])
                         and math.isfinite(d[3]) and math.isfinite(d[4]) and math.isfinite(d[5])):
        return JOINT          # tr400.joint_error_list raises there (a singularity, or ᴹd not finite)
    e = W[W_E]
    e[0], e[1], e[2], e[3], e[4] = tr400.joint_correction(theta[2], theta[3], theta[4], d[0], d[1], d[2], d[3],
                                                          d[4], d[5], a[ARM_A2], a[ARM_A3], a[ARM_D], a[ARM_B],
                                                          reach, c23, s23, c5)
    return OK


@jit
def tracking_chain(a, c, m, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, theta, W):
    """One control period, ``SensorTracking.error`` without fault hooks: :func:`measure_front`,
    :func:`finite_y`, :func:`tracking_back`. Returns OK or the first failing stage."""
    st = measured(a, c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W)
    return tracking_back(a, c, m, theta, W) if st == OK else st


@jit
def record_period(args, t, t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, S, K, SP, CS, PP, T, anti_windup, E, UFF, row,
                  step, NZ, noisy, IP, dt, g2, g3):
    """A record period in one call, as the session loop takes a sensing reference's period
    (``ReferenceSource.sensing_kernel``): :func:`tracking_chain` (``args`` = (a, c, m, C,
    have_rows, nz, k, W) as it takes them) at the rigid state θ = (t1…t5) rad with link 3's
    deflection δ = τ3/ks (7.29) from the bank's state and the joint sensors' angles θ with
    θ3 + δ (7.40); on OK e into ``E`` (5), the telemetry columns p, ᴹd (12), the marker's and
    the sensor frame's positions (3 + 3, m) into ``row``, then
    :func:`trainer.engine.period.control_tail` on e (the other arguments are control_tail's).
    Returns (the chain's status, control_tail's status, lowest and highest chamber pressure
    (Pa), the five URDF joint torques (N m), p1…p5 of the reading); a failed chain: nothing else
    has run; control_tail's status 1: e is in ``E``, the rest needs the loop's general path."""
    a, c, m, C, have_rows, nz, k, W = args
    defl = S[S_TAU + ELASTIC_SERVO] * K[ELASTIC_SERVO][K_IKS]
    y = W[W_Y]
    for j in range(6):  # the last y, should this one not be finite (SensorTracking._settle)
        y[6 + j] = y[j]
    th = W[W_E][5:10]  # the joint sensors' angles (as an array: the general path's tracking_chain)
    th[0], th[1], th[2], th[3], th[4] = t1, t2, t3 + defl, t4, t5
    st = tracking_chain(a, c, m, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, th, W)
    if st != OK:
        return st, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    e, p, d, R = W[W_E], W[W_P], W[W_D], W[W_S]
    for j in range(5):
        E[j] = e[j]
    for j in range(6):
        row[_PD + j] = p[j]
        row[_PD + 6 + j] = d[j]
    for j in range(3):
        row[_MARKER + j] = C[j][3]
        row[_TOOL + j] = R[4 * j + 3]
    status, lo, hi, f1, f2, f3, f4, f5 = control_tail(t, t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, E[0], E[1], E[2],
                                                      E[3], E[4], S, K, SP, CS, PP, T, anti_windup, E, UFF, row,
                                                      step, NZ, noisy, IP, dt, g2, g3)
    return OK, status, lo, hi, f1, f2, f3, f4, f5, p[0], p[1], p[2], p[3], p[4]


@jit
def deviation_into(c, m, y, phat, D):
    """p̂ from y by the method ``m`` into ``phat``, then ᴹD (3.15) (4×4) into ``D``."""
    invert_packed(c, m, y, phat)
    r = deviation_rows(phat[0], phat[1], phat[2], phat[3], phat[4], phat[5], c[G_B])
    for i in range(3):
        row = D[i]
        row[0], row[1], row[2], row[3] = r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]
    row = D[3]
    row[0], row[1], row[2], row[3] = 0.0, 0.0, 0.0, 1.0


@jit
def recording_chain(a, c, m, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, D, W):
    """One recorded sample's ᴹD, ``SensorTracking.measured_deviation`` without fault hooks: y as
    in :func:`tracking_chain`, p̂ by the recording method ``m`` (W[W_PHAT]), ᴹD (3.15) into ``D``.
    Returns OK, TILT, RANGE, NEED_NOISE or NON_FINITE."""
    st = measured(a, c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W)
    if st == OK:
        deviation_into(c, m, W[W_Y], W[W_PHAT], D)
    return st


@jit
def compose_sample(a, t, theta, hand, D, M, E, has_true, C_true, joints, out, C4):
    """One recorded sample (``Recorder.add``): T = frame 5 at θ (A1.2), (A1.3), (A1.8)
    (:func:`tr400.pose_elements`), then C = (T·M)·ᴹD (2.11) if ``hand`` else C = T·E (4.1)
    (:func:`tr400.compose_elements`); the stored row [t, p (3), R (9, row-major), joints (5)] and,
    if ``has_true``, the recording error against C_true: |C − C_true|² and the axis angle
    acos(z_C·z_true) (clamped to [−1, 1]). ``out``: (3, 18) — C's rows in ``out[0][:12]``, the two
    errors in ``out[0][12:14]``, scratch in ``out[1]``, the stored row in ``out[2]``; ``C4``: C as
    4×4. Poses are 4×4 (rows indexable)."""
    T = out[1]
    _into(tr400.pose_elements(theta[0], theta[1], theta[2], theta[3], theta[4], a[ARM_A2], a[ARM_A3], a[ARM_D],
                              0.0), T)
    for step in range(2 if hand else 1):
        B = (M if hand else E) if step == 0 else D
        B0, B1, B2 = B[0], B[1], B[2]
        _into(tr400.compose_elements(T[0], T[1], T[2], T[3], T[4], T[5], T[6], T[7], T[8], T[9], T[10], T[11],
                                     B0[0], B0[1], B0[2], B0[3], B1[0], B1[1], B1[2], B1[3],
                                     B2[0], B2[1], B2[2], B2[3]), T)
    R = out[2]
    R[0] = t
    R[1], R[2], R[3] = T[3], T[7], T[11]
    R[4], R[5], R[6] = T[0], T[1], T[2]
    R[7], R[8], R[9] = T[4], T[5], T[6]
    R[10], R[11], R[12] = T[8], T[9], T[10]
    for i in range(5):
        R[13 + i] = joints[i]
    head = out[0]
    for i in range(12):
        head[i] = T[i]
    for i in range(3):
        row = C4[i]
        row[0], row[1], row[2], row[3] = T[4 * i], T[4 * i + 1], T[4 * i + 2], T[4 * i + 3]
    row = C4[3]
    row[0], row[1], row[2], row[3] = 0.0, 0.0, 0.0, 1.0
    if has_true:
        X0, X1, X2 = C_true[0], C_true[1], C_true[2]
        dx, dy, dz = T[3] - X0[3], T[7] - X1[3], T[11] - X2[3]
        head[12] = dx * dx + dy * dy + dz * dz
        cz = T[2] * X0[2] + T[6] * X1[2] + T[10] * X2[2]
        cz = cz if cz < 1.0 else 1.0        # min(1.0, cz)
        cz = cz if cz > -1.0 else -1.0      # max(-1.0, ·)
        head[13] = math.acos(cz)
