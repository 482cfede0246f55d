"""The sensor's parameters packed into flat float containers, for the functions that measure and
invert (:func:`robot_models.sensor.measurement.measure_packed`,
:func:`robot_models.sensor.inversion.invert_packed`) and the record chain built on them.

Those functions are the sensor's one implementation of the measurement y = Q(p) with its range
checks, gain errors and noise, and of every inverse p̂ = Q⁻¹(y): plain functions over floats and
these containers, compiled or run as Python as :mod:`robot_models._jit` decides. The objects
(:class:`DeviationSensor`, :class:`SensorInverse`) pack their parameters once, here, and call
them; nothing else holds a second copy of the orchestration.

Two containers:

- the **measurement constants** (:func:`measurement_constants`, ``DeviationSensor.packed``):
  geometry, misalignment, reduction, couplings, axial model, ranges, gains, noise on/off;
- the **method constants** (:func:`method_constants`) of one inversion method: which method,
  its iteration counts, Newton's start value, K = a1² − a2², the axial fit c_a (10.7) and,
  for the polynomial methods, c_r (10.6).

The functions never raise: they return a status (:data:`OK` or the reason), and the objects
turn a status into the exception with its message.
"""
from __future__ import annotations

from robot_models import _jit

# ---- the measurement constants ----
G_A1, G_A2, G_B = 0, 1, 2                            # m, A5.1
MIS_C, MIS_S = 3, 4                                  # cos α, sin α of the misalignment (A5.3)
LEAKY = 5                                            # 1: reduction (9.25) (y by (9.28)), 0: (9.29)
LEAKAGE = 6                                          # λ = a1/h0 (9.28)
ROT_K = 7                                            # rad⁻², k of (10.9)
AX_KAPPA = 8                                         # m⁻², κ of (10.8)
AX_ZC, AX_S, AX_HW, AX_W, AX_R, AX_E0 = 9, 10, 11, 12, 13, 14   # the axial model (9.32)-(9.37)
AX_LIMIT = 15                                        # m, |p5| limit (4.4)
RAD_LIMIT2 = 16                                      # m², (a1 − a2)², the radial limit (4.3) squared
ROLL = 17                                            # 1: y6 = p6 measured (Section 3.1)
GAINS_ON = 18                                        # 1: gain errors applied
GAIN0 = 19                                           # 6 relative gain errors
NOISE_ON = 25                                        # 1: additive noise (rows of a block drawn by the sensor)
N_MEASUREMENT = 26

# ---- the method constants ----
M_CODE, M_N, M_NN, M_C0, M_K, M_P5_PEAK, M_NCA, M_NPOLY = 0, 1, 2, 3, 4, 5, 6, 7
M_CA0 = 8                                            # c_a coefficients (10.7), up to M_CA_MAX
M_CA_MAX = 8
M_POLY0 = M_CA0 + M_CA_MAX                           # c_r coefficients (10.6), if any
POLY, NEWTON, SEQUENTIAL, ITERATIVE = 0, 1, 2, 3
CODES = {"poly0": POLY, "poly2": POLY, "poly4": POLY, "newton": NEWTON, "sequential": SEQUENTIAL,
         "iterative": ITERATIVE}

# ---- statuses ----
OK, TILT, RANGE, NON_FINITE, IMPLAUSIBLE, JOINT, NEED_NOISE = 0, 1, 2, 3, 4, 5, 6


def measurement_constants(sensor) -> "list | object":
    """The measurement constants of ``sensor`` (a :class:`DeviationSensor`), as :func:`_jit.vector`."""
    g, ax = sensor.geometry, sensor.axial
    c = [0.0] * N_MEASUREMENT
    c[G_A1], c[G_A2], c[G_B] = g.a1, g.a2, g.b
    c[MIS_C], c[MIS_S] = sensor._ca, sensor._sa
    c[LEAKY] = 1.0 if sensor.reduction == "9.25" else 0.0
    c[LEAKAGE] = sensor.leakage
    c[ROT_K] = sensor.rotational_coupling
    c[AX_KAPPA] = sensor.axial_coupling
    c[AX_ZC], c[AX_S], c[AX_HW], c[AX_W], c[AX_R], c[AX_E0] = ax.zc, ax.S, ax.B, ax.w, ax.r, ax._e0
    c[AX_LIMIT] = sensor.axial_limit
    c[RAD_LIMIT2] = g.radial_limit * g.radial_limit
    c[ROLL] = 1.0 if sensor.roll else 0.0
    c[GAINS_ON] = 1.0 if any(v != 0.0 for v in sensor.gain_error) else 0.0
    for i, v in enumerate(sensor.gain_error):
        c[GAIN0 + i] = v
    c[NOISE_ON] = 1.0 if sensor.noise_std > 0.0 else 0.0
    return _jit.vector(c)


def method_constants(name: str, n: int | None, c0: float, K: float, p5_peak: float, ca_poly: tuple,
                     poly: tuple = ()) -> "list | object":
    """The method constants of one inversion method (``name``, ``n`` as :func:`parse_method` gives
    them): Newton's start value ``c0`` (10.5) for its iterations per plane, K = a1² − a2² (m²),
    the axial model's peak ``p5_peak`` (m), the c_a fit ``ca_poly`` (10.7) and, for the
    polynomial methods, the c_r fit ``poly`` (10.6)."""
    code = CODES[name]
    if len(ca_poly) > M_CA_MAX:
        raise ValueError(f"the c_a polynomial (10.7) takes up to {M_CA_MAX} coefficients, got {len(ca_poly)}")
    m = [0.0] * (M_POLY0 + max(len(poly), 1))
    m[M_CODE], m[M_N], m[M_NN], m[M_C0] = code, _iterations(code, n), newton_steps(code, n), c0
    m[M_K], m[M_P5_PEAK], m[M_NCA], m[M_NPOLY] = K, p5_peak, len(ca_poly), len(poly)
    for i, v in enumerate(ca_poly):
        m[M_CA0 + i] = v
    for i, v in enumerate(poly):
        m[M_POLY0 + i] = v
    return _jit.vector(m)


def newton_steps(code: int, n: int | None) -> int:
    """Newton steps (10.5) per radial plane of a method (0: the c_r polynomial (10.6))."""
    if code == POLY:
        return 0
    if code == NEWTON:
        return n or 2
    return 3 if code == SEQUENTIAL else 2


def _iterations(code: int, n: int | None) -> int:
    """Iterations of (10.19) (``iterative``, default 4), or Newton's (``newton``, default 2)."""
    if code == ITERATIVE:
        return n or 4
    return (n or 2) if code == NEWTON else 0


__all__ = ["measurement_constants", "method_constants", "newton_steps", "CODES", "OK", "TILT", "RANGE",
           "NON_FINITE", "IMPLAUSIBLE", "JOINT", "NEED_NOISE"]
