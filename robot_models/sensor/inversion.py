"""Inverse measurement functions p̂ = Q⁻¹(y) (Dessen 1988, Section 10).

All methods return p̂ = [p1…p5 (m), p6 (rad)], p6 = y6 if the roll is measured, else 0.
The sensor's known (calibrated) properties are inverted: misalignment α (undone by a
rotation), leakage for reduction (9.25) (:func:`radial.unleak`), the axial model and the
radial→axial coupling (10.8). Gain errors and noise are unknown and stay in p̂.

Radial, per plane (10.1)-(10.6), with K = a1² − a2²:
  (10.1) y = 2a1·q/(K + e²)  ⇔  q = c_r·y,  c_r = (K + e²)/(2a1)            (10.2)
  (10.4) |y|²·c_r² − 2a1·c_r + K = 0.
  Reconstructed: (10.2)-(10.5) print a1 where (10.1) gives 2·a1 (c_r = (K + e²)/a1 would
  make (10.4) unsolvable for |y| > 0.52, inside the range); the factor 2 is restored.

Methods (cost of ``invert`` on an idle 2-core machine, y of 5 values; accuracy on the
default model without noise, radial range e < a1 − a2, |p5| ≤ b/2, tilt ≤ 0.1 rad):

- ``"poly0"``, ``"poly2"``, ``"poly4"``: c_r = c0 + c2|y|² + c4|y|⁴ (10.6), least squares
  on the position error over the disc e ≤ ``poly_fit_radius`` (area-weighted), fitted once
  per geometry and cached. Axial: c_a(y5) (10.7), a polynomial of order ``axial_order`` in
  y5 fitted the same way over |p5| ≤ ``axial_limit``, with the coupling (10.14).
  The cheapest (no iteration). Radial error over a 7.5 mm fit disc: 0.47 / 0.058 / 0.0087 mm (the
  dissertation: 0.3 / 0.04 / 0.012 mm); with the default 10 mm disc ≈ 0.9 / 0.22 / 0.07 mm
  up to 10 mm, more beyond. Axial (order 6 over ±33 mm) ≲ 0.35 mm. Rotational coupling
  ignored. The tracking inverse.
- ``"newton"`` (``iterations``, default 2): Newton's method (10.5) on (10.4) from a fixed
  initial value c0 chosen to minimise the worst relative error over the whole range for
  that number of iterations; then one Newton step on the axial model. Relative
  radial error after 1/2/3 iterations ≈ 9·10⁻³ / 3·10⁻⁵ / 4·10⁻¹⁰ (dissertation: 10⁻³ after
  two). Rotational coupling ignored (≈ 3 % at 0.1 rad).
- ``"sequential"``: the scheme (10.13): p1…p4 from y1…y4 by Newton (3 iterations), then the
  rotational coupling removed approximately as in (10.22) (γ estimated from p̂, y divided
  by 1 ∓ γ, inverted again, twice), then p5 from y5 and p1…p4 by (10.14) plus 2 Newton
  steps on the axial model, then p6. ≲ 3 µm at 0.1 rad tilt.
- ``"iterative"`` (``iterations``, default 4): (10.19) on the radial partition of the full
  coupled model (y1…y4 depend on p1…p4 only, (10.11)), from the decoupled Newton solution;
  the step J⁻¹Δy is taken through the Newton inverse with the coupling at the current
  estimate divided out (the "higher-order approximation" of (10.20)):
  p ← p + P_p(y) − P_p(Q(p)); steps that do not reduce max|Δy| are halved (up to 3 times)
  or refused. Then p5 by (10.14) + 3 axial Newton steps; the costliest. ≲ 10⁻¹⁰ m at 0.1 rad;
  it converges linearly, ~×0.01 per iteration at 0.1 rad tilt, ~×0.1 at 0.24 rad. The
  recording inverse.

Reduction (9.25): y is first mapped back to the (9.26) values (:func:`radial.unleak`). (9.28)
folds near the housing (off the axes y → 0 as e → a1 − a2), so this inverse is good to
e ≈ 7.5 mm only; the experiments' (9.29), the default, is invertible over the whole range.
Non-finite y gives NaN, never an exception.

Every method is written once, in :func:`invert_packed` over the packed parameters
(:mod:`.packed`), compiled or Python as :mod:`robot_models._jit` decides; :class:`SensorInverse`
does the fits, packs each method's constants once and calls it.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar

from robot_models import _jit
from robot_models._jit import jit

from . import packed as pk
from .axial import AxialModel, axial_y_dy
from .packed import (AX_E0, AX_HW, AX_KAPPA, AX_R, AX_S, AX_W, AX_ZC, G_A1, G_B, LEAKAGE, LEAKY, M_C0, M_CA0, M_CODE,
                     M_K, M_N, M_NCA, M_NN, M_NPOLY, M_P5_PEAK, M_POLY0, MIS_C, MIS_S, NEWTON, POLY, ROLL, ROT_K,
                     SEQUENTIAL, G_A2)
from .radial import radial_measurement, unleak


# ---------------------------------------------------------------------------
# Fits (cached per geometry)
# ---------------------------------------------------------------------------
@lru_cache(maxsize=64)
def radial_poly(a1: float, a2: float, radius: float, order: int) -> tuple:
    """Coefficients (c0, c2, …) of c_r(|y|²) (10.6): least squares on the position error.

    Samples e uniformly on [0, radius] weighted by √e (uniform over the disc's area) and by
    |y| (the error that matters is Δc·|y| in metres).
    """
    K = a1 * a1 - a2 * a2
    e = np.linspace(0.0, radius, 600)
    y = 2.0 * a1 * e / (K + e * e)
    c = (K + e * e) / (2.0 * a1)
    A = np.vstack([y ** (2 * k) for k in range(order // 2 + 1)]).T
    w = np.sqrt(e) * y + 1e-12
    coef = np.linalg.lstsq(A * w[:, None], c * w, rcond=None)[0]
    return tuple(float(v) for v in coef)


@jit
def _newton_c(c0: float, y2: float, a1: float, K: float, n: int) -> float:
    c = c0
    for _ in range(n):
        den = 2.0 * y2 * c - 2.0 * a1
        if den == 0.0:
            return math.nan
        c -= (K - 2.0 * a1 * c + y2 * c * c) / den
    return c


@lru_cache(maxsize=64)
def newton_start(a1: float, a2: float, iterations: int) -> float:
    """The fixed initial value c0 of (10.5) minimising the worst relative error of c_r
    after ``iterations`` steps over 0 ≤ e ≤ a1 − a2 (m)."""
    K = a1 * a1 - a2 * a2
    e = np.linspace(0.0, a1 - a2, 801)
    y2 = (2.0 * a1 * e / (K + e * e)) ** 2
    ctrue = (K + e * e) / (2.0 * a1)

    def worst(c0):
        c = np.full_like(y2, c0)
        for _ in range(iterations):
            c = c - (K - 2.0 * a1 * c + y2 * c * c) / (2.0 * y2 * c - 2.0 * a1)
        return float(np.max(np.abs(c / ctrue - 1.0)))

    res = minimize_scalar(worst, bounds=(ctrue[0], ctrue[-1]), method="bounded",
                          options={"xatol": 1e-12})
    return float(res.x)


def newton_relative_error(a1: float, a2: float, iterations: int, radius: float | None = None) -> float:
    """Worst relative error of c_r after ``iterations`` steps of (10.5) from :func:`newton_start`."""
    K = a1 * a1 - a2 * a2
    c0 = newton_start(a1, a2, iterations)
    e = np.linspace(0.0, radius or (a1 - a2), 801)
    y2 = (2.0 * a1 * e / (K + e * e)) ** 2
    c = np.array([_newton_c(c0, v, a1, K, iterations) for v in y2])
    return float(np.max(np.abs(c / ((K + e * e) / (2.0 * a1)) - 1.0)))


def poly_max_error(a1: float, a2: float, radius: float, order: int, fit_radius: float | None = None) -> float:
    """Max |p̂ − p| (m) of the order-``order`` c_r polynomial over the disc e ≤ radius (10.6)."""
    K = a1 * a1 - a2 * a2
    coef = radial_poly(a1, a2, fit_radius or radius, order)
    e = np.linspace(0.0, radius, 2001)
    y = 2.0 * a1 * e / (K + e * e)
    c = np.polynomial.polynomial.polyval(y * y, coef)
    return float(np.max(np.abs(c * y - e)))


def _axial_poly(axial, limit: float, order: int) -> tuple:
    """c_a(y5) (10.7) as a polynomial in y5²: least squares on the position error, |p5| ≤ limit."""
    p = np.linspace(1e-6, limit, 600)
    y = np.array([axial.y(v) for v in p])
    c = p / y
    A = np.vstack([y ** (2 * k) for k in range(order // 2 + 1)]).T
    coef = np.linalg.lstsq(A * y[:, None], c * y, rcond=None)[0]
    return tuple(float(v) for v in coef)


@lru_cache(maxsize=64)
def _axial_fits(axial_params: tuple, limit: float, order: int) -> tuple[tuple, float]:
    """(:func:`_axial_poly`, the p5 (m) where the axial model peaks) for the axial model with these
    constructor parameters (centre, length, half width, fringe, leakage): ~1600 evaluations of the
    model, cached because every session builds a sensor."""
    axial = AxialModel(*axial_params)
    # the axial model rises to a maximum (≈ 49 mm); Newton is kept inside it
    pk = np.linspace(0.0, 0.1, 1001)
    yk = np.array([axial.y(v) for v in pk])
    return _axial_poly(axial, limit, order), float(pk[int(np.argmax(yk))])


@jit
def plane_inverse(u, v, leaky, leakage, nn, c0, a1, K, poly, npoly, ca, sa):
    """(p_i, p_i+1) of one measurement plane from its (y_i, y_i+1), decoupled from rotation.

    ``leaky``: reduction (9.25), the leakage λ = ``leakage`` taken out first (:func:`unleak`);
    |y| held at the housing beyond contact; c_r by ``nn`` Newton steps (10.5) from ``c0``
    (:func:`_newton_c`), or (nn = 0) the polynomial (10.6) ``poly[:npoly]`` in |y|²; then
    q = c_r·y (10.1) and the misalignment (cos α ``ca``, sin α ``sa``) taken back (A5.3). m.
    """
    if leaky:
        u, v = unleak(u, v, leakage, 4)
    y2 = u * u + v * v
    if y2 > 1.0:           # beyond contact (|y| = 1 at e = a1 − a2): hold at the housing
        f = 1.0 / math.sqrt(y2)
        u, v, y2 = u * f, v * f, 1.0
    if nn > 0:
        c = _newton_c(c0, y2, a1, K, nn)
    else:
        c = 0.0
        for i in range(npoly - 1, -1, -1):
            c = c * y2 + poly[i]
    q1, q2 = c * u, c * v
    return ca * q1 + sa * q2, -sa * q1 + ca * q2


@jit
def axial_inverse(y5, p1, p2, p3, p4, kappa, poly, npoly, lim, steps, zc, S, w, B, r, e0):
    """p5 (m) from y5: the coupling (10.14) with κ = ``kappa`` (m⁻²) divided out at the radial
    estimate p1…p4 (m), the odd polynomial (10.7) ``poly[:npoly]`` in y², then ``steps`` Newton
    steps on the axial model (:func:`axial_y_dy` with ``zc``, ``S``, ``w``, ``B``, ``r``, ``e0``),
    kept within ±``lim`` (the model's maximum), NaN passed through."""
    d1, d2 = 0.5 * (p1 + p3), 0.5 * (p2 + p4)
    yt = y5 / (1.0 + kappa * (d1 * d1 + d2 * d2))
    x = yt * yt
    acc = 0.0
    for i in range(npoly - 1, -1, -1):
        acc = acc * x + poly[i]
    p5 = acc * yt
    if yt != yt:
        return yt
    for _ in range(steps):
        p5 = lim if not p5 < lim else p5          # min(lim, p5)
        p5 = p5 if p5 > -lim else -lim            # max(-lim, ·)
        f, df = axial_y_dy(p5, zc, S, w, B, r, e0)
        if not df > 0.0:
            break
        p5 -= (f - yt) / df
    if p5 == p5:
        p5 = lim if not p5 < lim else p5
        p5 = p5 if p5 > -lim else -lim
    return p5


@jit
def _planes(c, m, y1, y2, y3, y4, lo, hi):
    """Both radial planes, p1…p4, from (y1/lo, y2/hi, y3/lo, y4/hi) by the method of ``m``
    (:func:`plane_inverse`): the rotational coupling 1 ∓ γ divided out (10.16), (10.22)
    (lo = hi = 1: decoupled, and the division exact)."""
    leaky, nn, c0, a1, K = c[LEAKY] != 0.0, int(m[M_NN]), m[M_C0], c[G_A1], m[M_K]
    poly, npoly = m[M_POLY0:], int(m[M_NPOLY])
    p1, p2 = plane_inverse(y1 / lo, y2 / hi, leaky, c[LEAKAGE], nn, c0, a1, K, poly, npoly, c[MIS_C], c[MIS_S])
    p3, p4 = plane_inverse(y3 / lo, y4 / hi, leaky, c[LEAKAGE], nn, c0, a1, K, poly, npoly, c[MIS_C], c[MIS_S])
    return p1, p2, p3, p4


@jit
def _coupling(c, p1, p2, p3, p4):
    """(1 − γ, 1 + γ), γ = k·(δ1² − δ2²) (10.9) at the estimate p1…p4, δ from (3.2)."""
    b = c[G_B]
    de1, de2 = (p4 - p2) / b, (p1 - p3) / b
    gam = c[ROT_K] * (de1 * de1 - de2 * de2)
    return 1.0 - gam, 1.0 + gam


@jit
def _radial_q(c, p1, p2, p3, p4):
    """(y1…y4) of Q at p1…p4 (:func:`radial_measurement`) on the measurement constants."""
    return radial_measurement(p1, p2, p3, p4, c[MIS_C], c[MIS_S], c[G_A1], c[G_A2], c[LEAKY] != 0.0, c[LEAKAGE],
                              c[ROT_K], c[G_B])


@jit
def _res4(q1, q2, q3, q4, y):
    """max(|q_i − y_i|, i = 1…4) with Python's max semantics (NaN included)."""
    r = abs(q1 - y[0])
    for v in (abs(q2 - y[1]), abs(q3 - y[2]), abs(q4 - y[3])):
        if v > r:
            r = v
    return r


@jit
def _iterate(c, m, y, p1, p2, p3, p4):
    """(10.19) on the radial partition (y1…y4 depend on p1…p4 only, (10.11)) from p1…p4: the step
    J⁻¹Δy through the Newton inverse with the coupling at the current estimate divided out
    (10.20); steps that do not reduce max|Δy| halved up to 3 times, or refused."""
    q1, q2, q3, q4 = _radial_q(c, p1, p2, p3, p4)
    res = _res4(q1, q2, q3, q4, y)
    for _ in range(int(m[M_N])):
        if not res > 1e-12:                 # converged (or NaN: nothing to improve)
            break
        lo, hi = _coupling(c, p1, p2, p3, p4) if c[ROT_K] != 0.0 else (1.0, 1.0)
        a1, a2, a3, a4 = _planes(c, m, y[0], y[1], y[2], y[3], lo, hi)
        b1, b2, b3, b4 = _planes(c, m, q1, q2, q3, q4, lo, hi)
        s1, s2, s3, s4 = a1 - b1, a2 - b2, a3 - b3, a4 - b4
        accepted = False
        t1, t2, t3, t4 = p1, p2, p3, p4
        u1, u2, u3, u4 = q1, q2, q3, q4
        res_t = res
        for _half in range(3):
            t1, t2, t3, t4 = p1 + s1, p2 + s2, p3 + s3, p4 + s4
            u1, u2, u3, u4 = _radial_q(c, t1, t2, t3, t4)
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
    return p1, p2, p3, p4


@jit
def invert_packed(c, m, y, out):
    """p̂ (6 values) into ``out`` from y (6 values; y6 read only with the roll measured) on the
    measurement constants ``c`` by the method of ``m`` (:mod:`.packed`): poly (10.6), (10.7) and
    newton (10.5), decoupled; sequential (10.13), (10.22), γ divided out twice; iterative (10.19),
    (10.20) (:func:`_iterate`); then p5 by (10.7), (10.14) with 0/1/2/3 axial Newton steps
    (:func:`axial_inverse`), and p6."""
    code = int(m[M_CODE])
    p1, p2, p3, p4 = _planes(c, m, y[0], y[1], y[2], y[3], 1.0, 1.0)
    if code == POLY:
        steps = 0
    elif code == NEWTON:
        steps = 1
    elif code == SEQUENTIAL:
        for _ in range(2 if c[ROT_K] != 0.0 else 0):
            lo, hi = _coupling(c, p1, p2, p3, p4)
            p1, p2, p3, p4 = _planes(c, m, y[0], y[1], y[2], y[3], lo, hi)
        steps = 2
    else:
        p1, p2, p3, p4 = _iterate(c, m, y, p1, p2, p3, p4)
        steps = 3
    out[0], out[1], out[2], out[3] = p1, p2, p3, p4
    out[4] = axial_inverse(y[4], p1, p2, p3, p4, c[AX_KAPPA], m[M_CA0:], int(m[M_NCA]), m[M_P5_PEAK], steps,
                           c[AX_ZC], c[AX_S], c[AX_W], c[AX_HW], c[AX_R], c[AX_E0])
    out[5] = y[5] if c[ROLL] != 0.0 else 0.0


# ---------------------------------------------------------------------------
class SensorInverse:
    """The inverse measurement functions of one :class:`DeviationSensor`: the fits, done here once,
    and each method's packed constants (:func:`.packed.method_constants`) for :func:`invert_packed`."""

    def __init__(self, sensor):
        self.s = sensor
        g = sensor.geometry
        self.a1, self.a2, self.b = g.a1, g.a2, g.b
        self.K = g.a1 * g.a1 - g.a2 * g.a2
        self._poly = {f"poly{o}": radial_poly(g.a1, g.a2, sensor.poly_fit_radius, o) for o in (0, 2, 4)}
        ax = sensor.axial
        self._ca_poly, self._p5_peak = _axial_fits(
            (ax.zc, ax.S, ax.B, ax.w, ax.r),
            max(sensor.axial_limit if math.isfinite(sensor.axial_limit) else 0.5 * g.b, 1e-3), sensor.axial_order)
        self._methods: dict = {}
        self._y = _jit.vector([0.0] * 6)
        self._out = _jit.vector([0.0] * 6)

    def method(self, name: str, n: int | None = None):
        """The packed constants of method ``name`` with ``n`` iterations (as :func:`parse_method`
        gives them), built once."""
        key = (name, n)
        m = self._methods.get(key)
        if m is None:
            code = pk.CODES[name]
            nn = pk.newton_steps(code, n)
            m = self._methods[key] = pk.method_constants(
                name, n, newton_start(self.a1, self.a2, nn) if nn else 0.0, self.K, self._p5_peak, self._ca_poly,
                self._poly[name] if code == POLY else ())
        return m

    # ---- entry point ----
    def invert(self, y, method: str, iterations: int | None = None) -> np.ndarray:
        return np.array(self.invert_list(y, method, iterations))

    def invert_list(self, y, method: str, iterations: int | None = None) -> list:
        """p̂ as a list of 6 floats (see :meth:`DeviationSensor.invert`; :func:`invert_packed`)."""
        yl = y.tolist() if isinstance(y, np.ndarray) else [float(v) for v in y]
        if len(yl) < 5:
            raise ValueError(f"y needs 5 (or 6) values, got {len(yl)}")
        if method not in pk.CODES:   # parse_method has vetted the name
            raise ValueError(f"unknown inversion method {method!r}")
        yv = self._y
        for i in range(6):
            yv[i] = yl[i] if i < len(yl) else 0.0
        invert_packed(self.s.packed, self.method(method, iterations), yv, self._out)
        return _jit.floats(self._out, 0, 6)
