"""The record-mode sensor chain as one compiled call per control period and one per sample.

The equations are the models' own functions in ``robot_models/`` (FK ``tr400.pose_elements``,
pose composition ``tr400.compose_elements``, J⁻¹ ``tr400.joint_correction``, p from ᴹD
``sensor.kinematics.deviation_of`` and back ``deviation_rows``, Q ``sensor.measurement.radial_measurement``
and ``sensor.axial.axial_y_dy``, the inverses ``sensor.inversion.plane_inverse`` and
``axial_inverse``), jit-decorated where they are written (:mod:`robot_models._jit`). This module
composes them over the model objects' parameters packed into two float64 arrays, so that the
engine pays one call per control period; what it adds is the orchestration (range checks,
gain errors and noise, the sequential and iterative inversion loops, the plausibility check,
the recorded row), held equal to the Python models — bit for bit — by
``tests/test_sensor_kernel.py``.

The per-period chain (:func:`tracking_chain`)::

    FK (A1.2, A1.3, A1.8, A1.20) → ᴹD = (T·M)⁻¹·C (2.5), (2.11) → p (3.5)-(3.15)
    → range (4.3), (4.4) → y = Q(p) (9.26)/(9.28), (10.9), (9.32)-(9.37), (10.8) → gains → + noise
    → p̂ = Q⁻¹(y) (10.1)-(10.22) → plausibility → ᴹd (3.2) → e = J⁻¹·ᴹd (A1.24, A1.10, A1.5, A1.13)

and per recorded sample (:func:`recording_chain`, :func:`compose_sample`): the same up to y,
the recording inverse, ᴹD (3.15), then C = T·M·ᴹD (2.11) or C = T·E (4.1).

The kernels never raise: they return a status (0: all good). On any other status the caller
runs the Python models, which raise the exception with its message (or, when a compiled
decision sat within a few ulps of a limit, simply give the result). ``math.hypot`` is the one
function whose compiled version differs from CPython's in the last bit, so the decisions that
use it ((4.3) and the plausibility check) hand anything within 10⁻¹⁵ of the limit to Python.

Parameters go in as two float64 arrays built once: :func:`sensor_constants` (arm, geometry,
measurement model, inverse fits) and :func:`method_constants` (one inversion method).
"""
from __future__ import annotations

import math

import numpy as np

from robot_models import tr400
from robot_models.sensor.axial import axial_y_dy as _axial_y_dy
from robot_models.sensor.inversion import axial_inverse, plane_inverse
from robot_models.sensor.kinematics import deviation_of, deviation_rows
from robot_models.sensor.measurement import radial_measurement

from trainer.engine.jit import njit

# ---------------------------------------------------------------------------
# layout of the constants array (sensor_constants)
# ---------------------------------------------------------------------------
ARM_A2, ARM_A3, ARM_D, ARM_B = 0, 1, 2, 3            # m, (A1.3), (A1.20)
G_A1, G_A2, G_B = 4, 5, 6                            # m, (A5.1)
MIS_C, MIS_S = 7, 8                                  # cos α, sin α of the misalignment (A5.3)
REDUCTION = 9                                        # 0: (9.29), 1: (9.25)
LEAKAGE = 10                                         # λ = a1/h0 (9.28)
ROT_K = 11                                           # rad⁻², k of (10.9)
AX_KAPPA = 12                                        # m⁻², κ of (10.8)
AX_ZC, AX_S, AX_HW, AX_W, AX_R, AX_E0 = 13, 14, 15, 16, 17, 18   # axial model (9.32)-(9.37)
AX_LIMIT = 19                                        # m, |p5| limit (4.4)
RAD_LIMIT = 20                                       # m, a1 − a2 (4.3)
ROLL = 21                                            # 1: y6 = p6 measured (Section 3.1)
GAINS_ON = 22                                        # 1: gain errors applied
GAIN0 = 23                                           # 6 relative gain errors
NOISE_ON = 29                                        # 1: additive noise (drawn in Python)
INV_K = 30                                           # m², K = a1² − a2² (10.1)
P5_PEAK = 31                                         # m, the axial model's maximum (Newton kept inside)
CA_N = 32                                            # number of c_a coefficients (10.7)
CA0 = 33                                             # c_a coefficients, up to 8
SQRT_PI = 41
N_CONST = 42

# layout of a method array (method_constants)
M_CODE, M_N, M_NN, M_C0, M_NPOLY, M_POLY0 = 0, 1, 2, 3, 4, 5
POLY, NEWTON, SEQUENTIAL, ITERATIVE = 0, 1, 2, 3
_CODES = {"poly0": POLY, "poly2": POLY, "poly4": POLY, "newton": NEWTON, "sequential": SEQUENTIAL,
          "iterative": ITERATIVE}

# statuses
OK, TILT, RANGE, NON_FINITE, IMPLAUSIBLE, JOINT = 0, 1, 2, 3, 4, 5

#: relative band around a limit tested with math.hypot inside which Python decides
_EDGE = 1e-15

# rows of the work array W (work_array) the chains fill: p, y, p̂, ᴹd, e, the sensor frame's rows
W_P, W_Y, W_PHAT, W_D, W_E, W_S = 0, 1, 2, 3, 4, 5


def work_array() -> np.ndarray:
    """The (6, 12) float64 work array of :func:`tracking_chain` / :func:`recording_chain`: rows
    W_P (p, 6), W_Y (y, 5 or 6), W_PHAT (p̂, 6), W_D (ᴹd, 6), W_E (e, 5), W_S (sensor rows, 12)."""
    return np.zeros((6, 12))


# ---------------------------------------------------------------------------
# constants, built once in Python from the model objects
# ---------------------------------------------------------------------------
def supported(sensor) -> bool:
    """Whether the compiled chain can stand in for ``sensor`` (a plain :class:`DeviationSensor`)."""
    from robot_models.sensor import DeviationSensor
    from robot_models.sensor.axial import AxialModel

    return (type(sensor) is DeviationSensor and type(sensor.axial) is AxialModel
            and sensor.reduction in ("9.29", "9.25"))


def arm_constants(arm: tr400.TR400Params) -> np.ndarray:
    """The constants array with the arm's part only (what :func:`compose_sample` reads)."""
    c = np.zeros(N_CONST)
    c[ARM_A2], c[ARM_A3], c[ARM_D], c[ARM_B] = arm.a2, arm.a3, arm.D, arm.B
    return c


def sensor_constants(sensor, arm: tr400.TR400Params) -> np.ndarray:
    """The constants array of the kernels, from the sensor and arm models (fits done once)."""
    from robot_models.sensor.inversion import SensorInverse

    if sensor._inverse is None:
        sensor._inverse = SensorInverse(sensor)
    inv = sensor._inverse
    g, ax = sensor.geometry, sensor.axial
    c = np.zeros(N_CONST)
    c[ARM_A2], c[ARM_A3], c[ARM_D], c[ARM_B] = arm.a2, arm.a3, arm.D, arm.B
    c[G_A1], c[G_A2], c[G_B] = g.a1, g.a2, g.b
    c[MIS_C], c[MIS_S] = sensor._ca, sensor._sa
    c[REDUCTION] = 1.0 if sensor.reduction == "9.25" else 0.0
    c[LEAKAGE] = sensor.leakage
    c[ROT_K] = sensor.rotational_coupling
    c[AX_KAPPA] = sensor.axial_coupling
    c[AX_ZC], c[AX_S], c[AX_HW], c[AX_W], c[AX_R], c[AX_E0] = ax.zc, ax.S, ax.B, ax.w, ax.r, ax._e0
    c[AX_LIMIT] = sensor.axial_limit
    c[RAD_LIMIT] = g.radial_limit
    c[ROLL] = 1.0 if sensor.roll else 0.0
    c[GAINS_ON] = 1.0 if sensor._gains else 0.0
    for i, v in enumerate(sensor.gain_error):
        c[GAIN0 + i] = v
    c[NOISE_ON] = 1.0 if sensor.noise_std > 0.0 else 0.0
    c[INV_K] = inv.K
    c[P5_PEAK] = inv._p5_peak
    if len(inv._ca_poly) > 8:
        raise ValueError("the compiled chain takes c_a polynomials of up to 8 coefficients")
    c[CA_N] = len(inv._ca_poly)
    for i, v in enumerate(inv._ca_poly):
        c[CA0 + i] = v
    c[SQRT_PI] = math.sqrt(math.pi)
    return c


def method_constants(sensor, method: str, iterations: int | None = None) -> np.ndarray:
    """The method array of one inversion method (as ``sensor.invert_list(y, method, iterations)``)."""
    from robot_models.sensor.inversion import newton_start
    from robot_models.sensor.params import parse_method

    name, n = parse_method(method, iterations)
    g = sensor.geometry
    code = _CODES[name]
    poly = ()
    if code == POLY:
        sensor.invert_list([0.0] * 5, method, iterations)   # builds the fits
        poly = sensor._inverse._poly[name]
        n_used, nn = 0, 0
    elif code == NEWTON:
        n_used = nn = n or 2
    elif code == SEQUENTIAL:
        n_used, nn = 0, 3
    else:
        n_used, nn = n or 4, 2
    c0 = newton_start(g.a1, g.a2, nn) if nn else 0.0
    m = np.zeros(M_POLY0 + max(len(poly), 1))
    m[M_CODE], m[M_N], m[M_NN], m[M_C0], m[M_NPOLY] = code, n_used, nn, c0, len(poly)
    for i, v in enumerate(poly):
        m[M_POLY0 + i] = v
    return m


# ---------------------------------------------------------------------------
# kinematics
# ---------------------------------------------------------------------------
@njit
def _pose_into(r, out):
    for i in range(12):
        out[i] = r[i]


@njit
def wrist_rows(c, t1, t2, t3, t4, t5, out):
    """``tr400.pose_rows(θ, arm)`` (A1.2), (A1.3), (A1.8) on the constants array: frame 5's rows
    [R | p] into ``out[0:12]`` (:func:`robot_models.tr400.pose_elements`)."""
    _pose_into(tr400.pose_elements(t1, t2, t3, t4, t5, c[ARM_A2], c[ARM_A3], c[ARM_D], 0.0), out)


@njit
def sensor_rows(c, t1, t2, t3, t4, t5, out):
    """``tr400.pose_rows(θ, arm, sensor=True)`` (A1.20) on the constants array: the sensor frame's
    rows [R | p] into ``out[0:12]`` (:func:`robot_models.tr400.pose_elements`)."""
    _pose_into(tr400.pose_elements(t1, t2, t3, t4, t5, c[ARM_A2], c[ARM_A3], c[ARM_D], c[ARM_B]), out)


@njit
def internal_deviation(c, S, C):
    """``internal_deviation_rows(relative_pose_rows(S, C))`` (2.5), (3.5)-(3.15) on the sensor rows:
    p of the marker pose C (4×4, base frame) in the sensor frame S (its rows, 12 floats).
    Returns (status, p1…p6); status TILT where the model raises (marker axis not along +z)."""
    a00, a01, a02, ax = S[0], S[1], S[2], S[3]
    a10, a11, a12, ay = S[4], S[5], S[6], S[7]
    a20, a21, a22, az = S[8], S[9], S[10], S[11]
    b00, b02, bx = C[0, 0], C[0, 2], C[0, 3]
    b10, b12, by = C[1, 0], C[1, 2], C[1, 3]
    b20, b22, bz = C[2, 0], C[2, 2], C[2, 3]
    dx, dy, dz = bx - ax, by - ay, bz - az
    # relative_pose_rows (2.5): the elements internal_deviation_rows reads
    m00 = a00 * b00 + a10 * b10 + a20 * b20
    m02 = a00 * b02 + a10 * b12 + a20 * b22
    tx = a00 * dx + a10 * dy + a20 * dz
    m10 = a01 * b00 + a11 * b10 + a21 * b20
    m12 = a01 * b02 + a11 * b12 + a21 * b22
    ty = a01 * dx + a11 * dy + a21 * dz
    m20 = a02 * b00 + a12 * b10 + a22 * b20
    m22 = a02 * b02 + a12 * b12 + a22 * b22
    tz = a02 * dx + a12 * dy + a22 * dz
    if not m22 > 1e-9:
        return TILT, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # internal_deviation_rows (3.5)-(3.15)
    p1, p2, p3, p4, p5, p6 = deviation_of(m00, m02, m10, m12, m20, m22, tx, ty, tz, c[G_B])
    return OK, p1, p2, p3, p4, p5, p6


@njit
def deviation_transform(c, p, D):
    """``robot_models.sensor.deviation_transform`` (3.5)-(3.15) on the constants array: ᴹD (4×4)
    from p (6 values) into ``D`` (:func:`robot_models.sensor.kinematics.deviation_rows`)."""
    r = deviation_rows(p[0], p[1], p[2], p[3], p[4], p[5], c[G_B])
    D[0, 0], D[0, 1], D[0, 2], D[0, 3] = r[0], r[1], r[2], r[3]
    D[1, 0], D[1, 1], D[1, 2], D[1, 3] = r[4], r[5], r[6], r[7]
    D[2, 0], D[2, 1], D[2, 2], D[2, 3] = r[8], r[9], r[10], r[11]
    D[3, 0], D[3, 1], D[3, 2], D[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit
def joint_error(c, theta, d, e):
    """``tr400.joint_error_list`` on the constants array: e (5 rad) into ``e`` from ᴹd (6 values) at
    θ (5 rad) (:func:`robot_models.tr400.joint_correction`). Returns JOINT where the model raises
    (near a singularity, or ᴹd not finite), else OK."""
    t2, t3 = theta[1], theta[2]
    reach = c[ARM_A2] * math.sin(t2) + c[ARM_A3] * math.cos(t3)
    c23 = math.cos(t2 - t3)
    c5 = math.cos(theta[4])
    if abs(reach) < 0.02 or abs(c23) < 0.02 or abs(c5) < 0.02:   # tr400.SINGULAR_* (A1.5), (A1.13)
        return JOINT
    s23 = math.sin(t2 - t3)
    m1, m2, m3, w1, w2, w3 = d[0], d[1], d[2], d[3], d[4], d[5]
    if not (math.isfinite(m1) and math.isfinite(m2) and math.isfinite(m3) and math.isfinite(w1)
            and math.isfinite(w2) and math.isfinite(w3)):
        return JOINT
    e[0], e[1], e[2], e[3], e[4] = tr400.joint_correction(t3, theta[3], theta[4], m1, m2, m3, w1, w2, w3, c[ARM_A2],
                                                          c[ARM_A3], c[ARM_D], c[ARM_B], reach, c23, s23, c5)
    return OK


# ---------------------------------------------------------------------------
# the measurement model Q(p)
# ---------------------------------------------------------------------------

@njit
def radial(c, p1, p2, p3, p4):
    """``DeviationSensor.radial_list`` on the constants array
    (:func:`robot_models.sensor.measurement.radial_measurement`): (y1, y2, y3, y4)."""
    return radial_measurement(p1, p2, p3, p4, c[MIS_C], c[MIS_S], c[G_A1], c[G_A2], c[REDUCTION] != 0.0,
                              c[LEAKAGE], c[ROT_K], c[G_B])


@njit
def axial_y_dy(c, p5):
    """:func:`robot_models.sensor.axial.axial_y_dy` on the constants array: (y5, dy5/dp5) at p5 (m)."""
    return _axial_y_dy(p5, c[AX_ZC], c[AX_S], c[AX_W], c[AX_HW], c[AX_R], c[AX_E0])


@njit
def measure(c, p, nz, k, y):
    """Compiled twin of ``DeviationSensor.measure_list``: range (4.3), (4.4), Q(p) (10.10) —
    radial (9.26)/(9.28), (10.9), axial (9.32)-(9.37) × (1 + κ·d²) (10.8), roll y6 = p6 —, gain
    errors, noise: y (5 or 6 values) into ``y`` from p (6 values); the noise is row ``k`` of
    ``nz`` (the block the sensor drew from its rng). Returns RANGE where the model raises (or
    sits within 10⁻¹⁵ of the radial limit, where Python decides), else OK; held equal by
    tests/test_sensor_kernel.py."""
    p1, p2, p3, p4, p5, p6 = p[0], p[1], p[2], p[3], p[4], p[5]
    lim = c[RAD_LIMIT]
    edge = lim - _EDGE * lim
    if not math.hypot(p1, p2) < edge or not math.hypot(p3, p4) < edge or not abs(p5) <= c[AX_LIMIT]:
        return RANGE
    y[0], y[1], y[2], y[3] = radial(c, p1, p2, p3, p4)
    d1, d2 = 0.5 * (p1 + p3), 0.5 * (p2 + p4)
    y[4] = axial_y_dy(c, p5)[0] * (1.0 + c[AX_KAPPA] * (d1 * d1 + d2 * d2))
    n = 5
    if c[ROLL] != 0.0:
        y[5] = p6
        n = 6
    if c[GAINS_ON] != 0.0:
        for i in range(n):
            y[i] = y[i] * (1.0 + c[GAIN0 + i])
    if c[NOISE_ON] != 0.0:
        for i in range(n):
            y[i] = y[i] + nz[k, i]
    return OK


# ---------------------------------------------------------------------------
# the inverse Q⁻¹(y) (robot_models/sensor/inversion.py)
# ---------------------------------------------------------------------------
@njit
def _plane(c, m, u, v, nn, c0):
    """``SensorInverse._plane`` on the constants arrays: :func:`robot_models.sensor.inversion.plane_inverse`."""
    return plane_inverse(u, v, c[REDUCTION] != 0.0, c[LEAKAGE], nn, c0, c[G_A1], c[INV_K], m[M_POLY0:],
                         int(m[M_NPOLY]), c[MIS_C], c[MIS_S])


@njit
def _planes(c, m, y1, y2, y3, y4, lo, hi, nn, c0):
    """Both planes from (y1/lo, y2/hi, y3/lo, y4/hi): ``_decoupled``'s and ``_radial``'s radial
    part, the rotational coupling 1 ∓ γ divided out (10.16), (10.22) (lo = hi = 1 divides exactly)."""
    p1, p2 = _plane(c, m, y1 / lo, y2 / hi, nn, c0)
    p3, p4 = _plane(c, m, y3 / lo, y4 / hi, nn, c0)
    return p1, p2, p3, p4


@njit
def _axial_inv(c, y5, p1, p2, p3, p4, steps):
    """``SensorInverse._axial``: p5 by (10.7) with the coupling (10.14), then Newton steps
    (Python's min/max, NaN included)."""
    return axial_inverse(y5, p1, p2, p3, p4, c[AX_KAPPA], c[CA0:], int(c[CA_N]), c[P5_PEAK], steps, c[AX_ZC],
                         c[AX_S], c[AX_W], c[AX_HW], c[AX_R], c[AX_E0])


@njit
def _res4(q1, q2, q3, q4, y):
    """max(|q_i − y_i|, i = 1…4) with Python's max semantics (NaN included)."""
    r = abs(q1 - y[0])
    for v in (abs(q2 - y[1]), abs(q3 - y[2]), abs(q4 - y[3])):
        if v > r:
            r = v
    return r


@njit
def invert(c, m, y, out):
    """Compiled twin of ``DeviationSensor.invert_list`` (``SensorInverse.invert_list``): p̂ (6)
    into ``out`` from y (5 or 6 values) by the method of ``m`` — poly (10.6), (10.7); newton
    (10.5); sequential (10.13), (10.22); iterative (10.19), (10.20); reductions (9.29) and
    (9.25); held equal by tests/test_sensor_kernel.py."""
    code = int(m[M_CODE])
    n = int(m[M_N])
    nn = int(m[M_NN])         # Newton iterations per plane (10.5); 0: the c_r polynomial (10.6)
    c0 = m[M_C0]
    y1, y2, y3, y4 = y[0], y[1], y[2], y[3]
    k = c[ROT_K]
    b = c[G_B]
    lo, hi = 1.0, 1.0
    p1, p2, p3, p4 = _planes(c, m, y1, y2, y3, y4, lo, hi, nn, c0)
    if code == POLY:
        steps = 0
    elif code == NEWTON:
        steps = 1
    elif code == SEQUENTIAL:   # (10.22): γ from the estimate, divided out, twice
        for _ in range(2 if k != 0.0 else 0):
            de1, de2 = (p4 - p2) / b, (p1 - p3) / b
            gam = k * (de1 * de1 - de2 * de2)
            lo, hi = 1.0 - gam, 1.0 + gam
            p1, p2, p3, p4 = _planes(c, m, y1, y2, y3, y4, lo, hi, nn, c0)
        steps = 2
    else:  # ITERATIVE (10.19) on the radial partition, steps through the coupled Newton inverse
        q1, q2, q3, q4 = radial(c, p1, p2, p3, p4)
        res = _res4(q1, q2, q3, q4, y)
        for _ in range(n):
            if not res > 1e-12:
                break
            if k != 0.0:
                de1, de2 = (p4 - p2) / b, (p1 - p3) / b
                gam = k * (de1 * de1 - de2 * de2)
                lo, hi = 1.0 - gam, 1.0 + gam
            a1, a2, a3, a4 = _planes(c, m, y1, y2, y3, y4, lo, hi, nn, c0)
            b1, b2, b3, b4 = _planes(c, m, q1, q2, q3, q4, lo, hi, nn, c0)
            s1, s2, s3, s4 = a1 - b1, a2 - b2, a3 - b3, a4 - b4
            accepted = False
            t1, t2, t3, t4 = p1, p2, p3, p4
            u1, u2, u3, u4 = q1, q2, q3, q4
            res_t = res
            for _half in range(3):   # refuse steps that do not reduce the residual
                t1, t2, t3, t4 = p1 + s1, p2 + s2, p3 + s3, p4 + s4
                u1, u2, u3, u4 = radial(c, t1, t2, t3, t4)
                res_t = _res4(u1, u2, u3, u4, y)
                if res_t < res:
                    accepted = True
                    break
                s1, s2, s3, s4 = 0.5 * s1, 0.5 * s2, 0.5 * s3, 0.5 * s4
            if not accepted:
                break
            p1, p2, p3, p4 = t1, t2, t3, t4
            q1, q2, q3, q4 = u1, u2, u3, u4
            res = res_t
        steps = 3
    out[0], out[1], out[2], out[3] = p1, p2, p3, p4
    out[4] = _axial_inv(c, y[4], p1, p2, p3, p4, steps)
    out[5] = y[5] if c[ROLL] != 0.0 else 0.0


# ---------------------------------------------------------------------------
# the fused chains
# ---------------------------------------------------------------------------
@njit
def _front(c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W):
    """FK (unless the rows are given in W[W_S]), p, y: the common front of both chains."""
    S = W[W_S]
    if not have_rows:
        sensor_rows(c, t1, t2, t3, t4 + (-defl), t5, S)
    st, p1, p2, p3, p4, p5, p6 = internal_deviation(c, S, C)
    if st != OK:
        return st
    p = W[W_P]
    p[0], p[1], p[2], p[3], p[4], p[5] = p1, p2, p3, p4, p5, p6
    y = W[W_Y]
    st = measure(c, p, nz, k, y)
    if st != OK:
        return st
    for i in range(6 if c[ROLL] != 0.0 else 5):
        if not math.isfinite(y[i]):
            return NON_FINITE
    return OK


@njit
def tracking_chain(c, m, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, theta, W):
    """Compiled twin of ``SensorTracking.error`` without the fault hooks: one control period.

    ``C``: the marker pose (4×4); θ1…θ5 (rad) the PyBullet angles and ``defl`` link 3's
    deflection (the sensor frame is the FK at θ4 − defl, as ``Session.true_sensor_rows``), or
    ``have_rows`` with the sensor rows already in ``W[W_S]``; ``nz``, ``k``: the sensor's noise
    block and row; ``theta``: the measured angles for J⁻¹. Fills the work array ``W`` (rows p,
    y, p̂, ᴹd, e, sensor frame). Returns OK or the first failing stage (TILT, RANGE,
    NON_FINITE, IMPLAUSIBLE, JOINT), where the Python chain raises (or decides an edge case).
    Held equal to the Python chain by tests/test_sensor_kernel.py.
    """
    st = _front(c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W)
    if st != OK:
        return st
    q = W[W_PHAT]
    invert(c, m, W[W_Y], q)
    lim = c[RAD_LIMIT]
    h1, h2 = math.hypot(q[0], q[1]), math.hypot(q[2], q[3])
    if (h2 if h2 > h1 else h1) >= lim - _EDGE * lim:      # max(h1, h2) as Python's max
        return IMPLAUSIBLE
    b = c[G_B]
    d = W[W_D]                                              # ᴹd (3.2)
    d[0], d[1], d[2] = 0.5 * (q[0] + q[2]), 0.5 * (q[1] + q[3]), q[4]
    d[3], d[4], d[5] = (q[3] - q[1]) / b, (q[0] - q[2]) / b, q[5]
    return joint_error(c, theta, d, W[W_E])


@njit
def recording_chain(c, m, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W, D):
    """Compiled twin of ``SensorTracking.measured_deviation`` without the fault hooks: y as in
    :func:`tracking_chain`, p̂ by the recording inverse (W[W_PHAT]), ᴹD (3.15) into ``D``.
    Returns OK, TILT, RANGE or NON_FINITE. Held equal by tests/test_sensor_kernel.py."""
    st = _front(c, C, t1, t2, t3, t4, t5, defl, have_rows, nz, k, W)
    if st != OK:
        return st
    invert(c, m, W[W_Y], W[W_PHAT])
    deviation_transform(c, W[W_PHAT], D)
    return OK


@njit
def compose_sample(c, t, theta, hand, D, M, E, has_true, C_true, joints, out, C4):
    """The arithmetic of ``Recorder.add`` on arrays: T = ``pose_rows(θ)`` (A1.2), (A1.3), (A1.8),
    then with ``tr400.compose_elements`` C = (T·M)·ᴹD (2.11) if ``hand`` else C = T·E (4.1);
    the stored row [t, p (3), R (9, row-major), joints (5)] and, if ``has_true``, the recording
    error against C_true: |C − C_true|² and the axis angle acos(z_C·z_true) (clamped as
    ``max(-1, min(1, ·))``). ``out``: (3, 18) — C's rows in ``out[0, :12]``, the two errors in
    ``out[0, 12:14]``, scratch in ``out[1]``, the stored row in ``out[2]``; ``C4``: C as 4×4.
    Held equal by tests/test_sensor_kernel.py."""
    T = out[1]
    wrist_rows(c, theta[0], theta[1], theta[2], theta[3], theta[4], T)
    for step in range(2 if hand else 1):
        B = (M if hand else E) if step == 0 else D
        _pose_into(tr400.compose_elements(T[0], T[1], T[2], T[3], T[4], T[5], T[6], T[7], T[8], T[9], T[10], T[11],
                                          B[0, 0], B[0, 1], B[0, 2], B[0, 3], B[1, 0], B[1, 1], B[1, 2], B[1, 3],
                                          B[2, 0], B[2, 1], B[2, 2], B[2, 3]), T)
    R = out[2]
    R[0] = t
    R[1], R[2], R[3] = T[3], T[7], T[11]
    R[4], R[5], R[6] = T[0], T[1], T[2]
    R[7], R[8], R[9] = T[4], T[5], T[6]
    R[10], R[11], R[12] = T[8], T[9], T[10]
    for i in range(5):
        R[13 + i] = joints[i]
    for i in range(12):
        out[0, i] = T[i]
        C4[i // 4, i % 4] = T[i]
    C4[3, 0], C4[3, 1], C4[3, 2], C4[3, 3] = 0.0, 0.0, 0.0, 1.0
    if has_true:
        dx, dy, dz = T[3] - C_true[0, 3], T[7] - C_true[1, 3], T[11] - C_true[2, 3]
        out[0, 12] = dx * dx + dy * dy + dz * dz
        cz = T[2] * C_true[0, 2] + T[6] * C_true[1, 2] + T[10] * C_true[2, 2]
        cz = cz if cz < 1.0 else 1.0        # min(1.0, cz)
        cz = cz if cz > -1.0 else -1.0      # max(-1.0, ·)
        out[0, 13] = math.acos(cz)
