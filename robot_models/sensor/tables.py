"""The model's versions of the dissertation's sensor tables (A5.2, A5.4, Section 10.1).

Everything here is computed from a :class:`DeviationSensor` built from
:class:`SensorParams`; change a parameter and the tables move. Lengths in m unless a
name ends in ``_mm``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .inversion import newton_relative_error, poly_max_error
from .measurement import DeviationSensor
from .params import SensorParams

#: the disc over which Section 10.1's polynomial errors are fitted and evaluated (m): the
#: radius that reproduces the printed 0.3 / 0.04 / 0.012 mm best (7.0-8.0 mm all do
#: within a factor of 2); about the extent of the calibration grid of Table A5.1.
SECTION_10_1_RADIUS = 0.0075
#: the axial range of Fig. 10.2 (m): "as long as y5 stays within <-20 mm, 20 mm>".
SECTION_10_1_AXIAL_RANGE = 0.020
#: the x1 offset of the Table A5.4 calibration, p1 = x1 − 0.57 mm (A5.3), m.
A5_4_X1_OFFSET = 0.57e-3


def _sensor(params: SensorParams | None, **changes) -> DeviationSensor:
    p = dataclasses.replace(params or SensorParams(), noise_std=0.0, gain_error=(0.0,) * 5, **changes)
    return DeviationSensor.from_params(p)


def table_a5_2(params: SensorParams | None = None, n: int = 8) -> list[list[float]]:
    """y1 over x1, x2 = 0…n−1 mm (T[j][i]: x2 = j mm, x1 = i mm), reduction (9.25), parallel parts.

    p1 = x1, p2 = x2 in both planes (no rotation), leakage and misalignment from ``params``.
    """
    s = _sensor(params, reduction="9.25")
    out = []
    for j in range(n):
        row = []
        for i in range(n):
            x1, x2 = i * 1e-3, j * 1e-3
            row.append(s.model_list([x1, x2, x1, x2, 0.0, 0.0])[0])
        out.append(row)
    return out


def table_a5_4(params: SensorParams | None = None, x5_mm=None, x1_mm=None):
    """(y5 over x5 at x1 = 0, y5 over x1 at x5 = 10 mm) as lists of (x_mm, y5).

    p1 = p3 = x1 − 0.57 mm (the offset of that calibration), p2 = p4 = 0, p5 = x5.
    """
    s = _sensor(params, axial_limit=math.inf)
    x5_mm = x5_mm if x5_mm is not None else [0, 2, 6, 10, 14, 18, 22, 26, 30, 34, 38, 42, 46]
    x1_mm = x1_mm if x1_mm is not None else [-7, -6, -5, -4, -3.5, -2, -1, 0, 4, 8]

    def y5(x1, x5):
        p1 = x1 * 1e-3 - A5_4_X1_OFFSET
        return s.model_list([p1, 0.0, p1, 0.0, x5 * 1e-3, 0.0])[4]

    return [(x, y5(0.0, x)) for x in x5_mm], [(x, y5(x, 10.0)) for x in x1_mm]


def inversion_errors(params: SensorParams | None = None) -> dict:
    """Section 10.1's inversion errors on the model's geometry.

    ``newton_rel``: worst relative error of c_r after 1, 2, 3 iterations of (10.5) over the
    whole radial range; ``poly_mm``: worst |p̂ − p| of c_r polynomials of order 0, 2, 4 (10.6)
    over the disc of radius :data:`SECTION_10_1_RADIUS`; ``axial_poly_mm``: the c_a
    polynomials of order 2, 4 (10.7) over ±20 mm.
    """
    p = params or SensorParams()
    g = p.geometry
    out = {"newton_rel": {n: newton_relative_error(g.a1, g.a2, n) for n in (1, 2, 3)},
           "poly_mm": {o: poly_max_error(g.a1, g.a2, SECTION_10_1_RADIUS, o) * 1e3 for o in (0, 2, 4)},
           "poly_radius_m": SECTION_10_1_RADIUS}
    s = _sensor(p, axial_limit=SECTION_10_1_AXIAL_RANGE)
    grid = np.linspace(1e-6, SECTION_10_1_AXIAL_RANGE, 400)
    ys = np.array([s.axial.y(v) for v in grid])
    ax = {}
    for order in (2, 4):
        A = np.vstack([ys ** (2 * k) for k in range(order // 2 + 1)]).T
        coef = np.linalg.lstsq(A * ys[:, None], grid, rcond=None)[0]
        ax[order] = float(np.max(np.abs((A @ coef) * ys - grid))) * 1e3
    out["axial_poly_mm"] = ax
    out["axial_range_m"] = SECTION_10_1_AXIAL_RANGE
    return out


def rotational_coupling_error(params: SensorParams | None = None, delta1: float = 0.1,
                              methods=("newton", "sequential", "iterative")) -> dict:
    """Worst relative radial error of each inverse at a rotational deviation δ1 (rad).

    The marker is tilted by δ1 about x (p4 − p2 = b·δ1) and moved over a grid of radial
    deviations (|d| ≤ 6 mm, in range); the error is max |p̂_i − p_i| / |p_i| over the
    grid for i = 1…4 with |p_i| ≥ 1 mm. "newton" ignores the coupling (Section A5.3: ≈ 3 % at 0.1 rad).
    """
    s = _sensor(params)
    b = s.geometry.b
    half = 0.5 * b * delta1          # δ1 = (p4 − p2)/b (3.2)
    out = {}
    pts = []
    for d1 in (0.0, 0.002, 0.004, 0.006):
        for d2 in (0.0, 0.002, 0.004):
            pts.append([d1, d2 - half, d1, d2 + half, 0.0, 0.0])
    for m in methods:
        worst = 0.0
        for p in pts:
            ph = s.invert(s.model(p), m)
            for i in range(4):
                if abs(p[i]) >= 1e-3:
                    worst = max(worst, abs(ph[i] - p[i]) / abs(p[i]))
        out[m] = worst
    return out
