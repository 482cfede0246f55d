"""More printed numbers as rows of the ``reproduce`` table (registered on import): the A2.3
intermediate integrals of link 3, the Section 5.2 example, and the coupling figures of Section
10.2 and A5.3 (10 % axial, 27 % rotational at 0.3 rad)."""
from __future__ import annotations

import cmath
import math

import numpy as np

from trainer.studies.reproduce import ROWS, Row, register_rows


def _a2_3(ctx) -> dict:
    """Link 3's normalised distribution i(r) (A2.3) and its integrals b, R², D, B² (m, m², m, m²)."""
    from robot_models import tr400

    p = ctx.cfg.arm
    m, first, second = p.link3_moments()
    J = tr400.inertia_terms(p)
    return {"i0": (m - p.m3_tip - p.mu0 * p.a3 * (1 - 0.5 * (1 - p.mu_ratio))) / m, "mu": p.mu0 / m,
            "it": p.m3_tip / m, "b": first / m, "R2": second / m, "D": J["J13"] / (p.a2 * m), "B2": J["J3"] / m}


def _example_5_2(ctx) -> dict:
    """Section 5.2's example: a servo with ωx = ωφ = 20 rad/s (α = 1: h(s) = e^{−sT}/s, T = π/40 s),
    Ziegler–Nichols P (5.9) and PI (5.19) found on h, and v_P, a_PI from the low-frequency
    asymptote of N(s) = 1/(1 + h_r h) (5.13)-(5.21), E = 1 cm."""
    E, T = ctx.cfg.control.E, math.pi / 40.0

    def h(w):
        return cmath.exp(-1j * w * T) / (1j * w)

    w_phi = math.pi / (2 * T)                   # −180°: −90° of 1/s and −90° of the delay
    w_x = 1.0 / abs(h(w_phi))
    out = {}
    for name, kp, Ti in (("P", 0.5 * w_x, math.inf), ("PI", 0.45 * w_x, 5.0 / w_phi)):
        w = 1e-4
        hr = kp if not math.isfinite(Ti) else kp * (1 + 1j * w * Ti) / (1j * w * Ti)
        N = abs(1.0 / (1.0 + hr * h(w)))
        out[name] = E / (N / w) if name == "P" else E / (N / w ** 2)
    return out


def _axial_coupling_10(ctx) -> float:
    """Relative change of y5 at p5 = 10 mm between d = 0 and d at the radial range E (10.8)."""
    from robot_models.sensor import tables

    s = tables._sensor(ctx.cfg.sensor, axial_limit=math.inf)
    d = ctx.cfg.control.E
    y0 = s.model_list([0.0, 0.0, 0.0, 0.0, 0.01, 0.0])[4]
    y1 = s.model_list([d, 0.0, d, 0.0, 0.01, 0.0])[4]
    return abs(y1 / y0 - 1.0)


def _rot_03(ctx) -> float:
    from robot_models.sensor import tables

    return tables.rotational_coupling_error(ctx.cfg.sensor, delta1=0.3, methods=("newton",))["newton"]


ROWS_EXTRA = [
    Row("A2.3 i(0)", "(A2.3)", 0.456, "model", lambda c: _a2_3(c)["i0"]),
    Row("A2.3 i dist.", "(A2.3)", 0.175, "model", lambda c: _a2_3(c)["mu"]),
    Row("A2.3 i(a3)", "(A2.3)", 0.351, "model", lambda c: _a2_3(c)["it"]),
    Row("A2.3 b", "(A2.3), (7.15)", 0.696, "model", lambda c: _a2_3(c)["b"]),
    Row("A2.3 R²", "(A2.3), (7.15)", 1.03, "model", lambda c: _a2_3(c)["R2"]),
    Row("A2.3 D", "(A2.15), (7.15)", 0.052, "model", lambda c: _a2_3(c)["D"]),
    Row("A2.3 B²", "(A2.15), (7.15)", 0.017, "model", lambda c: _a2_3(c)["B2"]),
    Row("5.2 v_P", "(5.17), Sec. 5.2", 0.10, "model", lambda c: _example_5_2(c)["P"]),
    Row("5.2 a_PI", "(5.21), Sec. 5.2", 0.36, "model", lambda c: _example_5_2(c)["PI"]),
    Row("10.2 axial coupl.", "(10.8), Sec. 10.2", 0.10, "model", _axial_coupling_10),
    Row("A5.3 rot. 0.3 rad", "(10.9), A5.3", 0.27, "model", _rot_03,
        note="the seed extrapolates its 3 % at 0.1 rad as second order (×9); the model's error at 0.3 rad "
             "grows faster, the tilt moving the measurement planes by ±b·0.15 = ±9.9 mm"),
]

if not any(r.name == "A2.3 b" for r in ROWS):
    register_rows(ROWS_EXTRA)
