"""Radial measurement functions of one sensor subsystem (Dessen 1988, Section 9.3).

Inputs are the marker's crossing (q1, q2) of one measurement plane, in the frame of
that plane's measurement solenoids (m); outputs are the dimensionless reduced
measurements (y1, y2) (or (y3, y4) for the second plane).

With e² = q1² + q2² and g = a1/(u·e) = 2·a1/(a1² − a2² + e²) (9.27) — the form used here,
finite at e = 0 where u and v of (9.12) are not —:

- reduction (9.29) (leakage-corrected) gives (9.26)/(10.1): y_i = g·q_i;
- reduction (9.25) with a leakage field H0 in every solenoid gives (9.28):
  y_i = g·q_i / {1 + λ·(u/v)·[1 − (g·q_i)²]},  λ = a1/h0 (relative leakage), and
  u/v = 1/√(1 − (g·e)²).

Reconstructed: the bracket of (9.28) prints as [1 − (a1/(u e p1))²]; derived again from
(9.24) + H0 and (9.25) it is [1 − (a1·p1/(u e))²], which is what reproduces Table A5.2.

:func:`radial_measurement` is Q's radial part, both planes from p1…p4: the misalignment, one of
the two reductions per plane, the rotational coupling (10.9).
"""
from __future__ import annotations

import math

from robot_models._jit import jit


@jit
def radial_ideal(q1: float, q2: float, a1: float, a2: float) -> tuple[float, float]:
    """(9.26) = (10.1): (y1, y2) of the leakage-corrected reduction (9.29). Lengths in m."""
    g = 2.0 * a1 / (a1 * a1 - a2 * a2 + q1 * q1 + q2 * q2)
    return g * q1, g * q2


@jit
def radial_leaky(q1: float, q2: float, a1: float, a2: float, leakage: float) -> tuple[float, float]:
    """(9.28): (y1, y2) of the plain reduction (9.25) with relative leakage λ = a1/h0 (A5.3).

    Valid inside the housing, e < a1 − a2 (there u/v is finite).
    """
    y1, y2 = radial_ideal(q1, q2, a1, a2)
    r = 1.0 - (y1 * y1 + y2 * y2)
    if not r > 0.0:          # at or beyond contact: no field solution
        return math.nan, math.nan
    w = leakage / math.sqrt(r)   # λ·u/v, since g·e = |y|
    return y1 / (1.0 + w * (1.0 - y1 * y1)), y2 / (1.0 + w * (1.0 - y2 * y2))


@jit
def unleak(y1: float, y2: float, leakage: float, iterations: int = 4) -> tuple[float, float]:
    """The ideal (9.26) values from (9.28) ones: fixed-point inverse of :func:`radial_leaky`.

    y_i = ỹ_i·{1 + λ(1 − y_i²)/√(1 − |y|²)} iterated from y = ỹ·(1 + λ); it contracts by
    about λ·|y|² per step (≤ 0.2 over e ≤ 10 mm), so 4 steps leave ≲ 10⁻³ relative error at
    the edge of the range and much less inside. Cost: one square root per step.
    """
    z1, z2 = y1 * (1.0 + leakage), y2 * (1.0 + leakage)
    for _ in range(iterations):
        r = 1.0 - (z1 * z1 + z2 * z2)
        w = leakage / math.sqrt(r) if r > 1e-12 else leakage * 1e6
        z1, z2 = y1 * (1.0 + w * (1.0 - z1 * z1)), y2 * (1.0 + w * (1.0 - z2 * z2))
    return z1, z2


@jit
def radial_measurement(p1, p2, p3, p4, ca, sa, a1, a2, leaky, leakage, k_rot, b):
    """(y1, y2, y3, y4) of Q (10.10) from p1…p4 (m): the misalignment α (cos ``ca``, sin ``sa``)
    (A5.3), per plane (9.26) (:func:`radial_ideal`) or, ``leaky``, (9.28) with λ = ``leakage``
    (:func:`radial_leaky`); the rotational coupling (10.9) with k = ``k_rot`` (rad⁻²), ``b`` m."""
    q1, q2 = ca * p1 - sa * p2, sa * p1 + ca * p2
    q3, q4 = ca * p3 - sa * p4, sa * p3 + ca * p4
    if leaky:
        y1, y2 = radial_leaky(q1, q2, a1, a2, leakage)
        y3, y4 = radial_leaky(q3, q4, a1, a2, leakage)
    else:
        y1, y2 = radial_ideal(q1, q2, a1, a2)
        y3, y4 = radial_ideal(q3, q4, a1, a2)
    if k_rot != 0.0:
        de1, de2 = (p4 - p2) / b, (p1 - p3) / b
        gam = k_rot * (de1 * de1 - de2 * de2)
        y1, y3 = y1 * (1.0 - gam), y3 * (1.0 - gam)
        y2, y4 = y2 * (1.0 + gam), y4 * (1.0 + gam)
    return y1, y2, y3, y4
