"""Section 10.1's inversion errors as functions of the choices the seed does not print.

The seed prints: two Newton iterations of (10.5) give a relative error of c_r of about 10⁻³;
c_r polynomials (10.6) of order 0, 2, 4 give largest position errors of 0.3, 0.04, 0.012 mm
("least-squares curve fits", Fig. 10.1). Not printed: the Newton starting value and the range
the error is taken over; the polynomials' fit range, weighting and evaluation range. These are
``analysis.inv_*`` parameters (:class:`trainer.studies.analysis.params.AnalysisParams`);
:func:`search` scans them for the values that reproduce the printed errors.

All on the ideal radial mapping y = 2·a1·e/(K + e²), K = a1² − a2² (9.26), which the inverses invert;
e, radii in m.
"""
from __future__ import annotations

import numpy as np

PRINTED_POLY_MM = {0: 0.3, 2: 0.04, 4: 0.012}  # Section 10.1, Fig. 10.1
PRINTED_NEWTON_2 = 1e-3                        # Section 10.1
WEIGHTINGS = ("area", "position", "sqrt", "uniform")


def _mapping(a1: float, a2: float, e):
    K = a1 * a1 - a2 * a2
    return 2.0 * a1 * e / (K + e * e), (K + e * e) / (2.0 * a1)


def newton_error(a1: float, a2: float, iterations: int, start: str = "c0", radius: float = 0.010) -> float:
    """Worst relative error of c_r after ``iterations`` of (10.5) over e ∈ [0, radius]; ``start``
    "c0" (K/(2 a1), c_r at zero deviation) or "optimal" (the constant start with the least worst error)."""
    from robot_models.sensor.inversion import _newton_c, newton_start

    K = a1 * a1 - a2 * a2
    c0 = K / (2.0 * a1) if start == "c0" else newton_start(a1, a2, iterations)
    e = np.linspace(0.0, radius, 801)
    y, c_true = _mapping(a1, a2, e)
    c = np.array([_newton_c(c0, v, a1, K, iterations) for v in y * y])
    return float(np.max(np.abs(c / c_true - 1.0)))


def poly_coefficients(a1: float, a2: float, order: int, fit_radius: float, weighting: str = "area") -> np.ndarray:
    """Least-squares c_r(|y|²) coefficients (10.6) on e ∈ [0, fit_radius], weighted by ``weighting``."""
    e = np.linspace(0.0, fit_radius, 600)
    y, c = _mapping(a1, a2, e)
    A = np.vstack([y ** (2 * k) for k in range(order // 2 + 1)]).T
    w = {"area": np.sqrt(e) * y, "position": y, "sqrt": np.sqrt(e), "uniform": np.ones_like(e)}[weighting] + 1e-12
    return np.linalg.lstsq(A * w[:, None], c * w, rcond=None)[0]


def poly_error(a1: float, a2: float, order: int, fit_radius: float, eval_radius: float,
               weighting: str = "area") -> float:
    """Largest |p̂ − p| (m) over e ∈ [0, eval_radius] of the order-``order`` polynomial."""
    coef = poly_coefficients(a1, a2, order, fit_radius, weighting)
    e = np.linspace(0.0, eval_radius, 2001)
    y, _ = _mapping(a1, a2, e)
    return float(np.max(np.abs(np.polynomial.polynomial.polyval(y * y, coef) * y - e)))


def search(a1: float, a2: float) -> dict:
    """The choices that come closest to the printed errors.

    ``newton``: for each start, the range at which two iterations give the printed 10⁻³ (bisection;
    None if none in (0, 12 mm]). ``poly``: over weightings × fit radius × evaluation radius
    (4–12 mm, 0.5 mm steps), the choice with the least worst |log(ours/printed)| of the three orders,
    its errors (mm), and whether all three are within 10 %.
    """
    from scipy.optimize import brentq

    newton = {}
    for start in ("c0", "optimal"):
        f = lambda R, s=start: np.log(newton_error(a1, a2, 2, s, R) / PRINTED_NEWTON_2)  # noqa: E731
        try:
            newton[start] = float(brentq(f, 0.003, 0.012, xtol=1e-6))
        except ValueError:
            newton[start] = None
    best = None
    P = np.array([PRINTED_POLY_MM[o] for o in (0, 2, 4)])
    radii = np.arange(0.004, 0.01201, 0.0005)
    for w in WEIGHTINGS:
        for rf in radii:
            coefs = [poly_coefficients(a1, a2, o, rf, w) for o in (0, 2, 4)]
            for re in radii:
                e = np.linspace(0.0, re, 801)
                y, _ = _mapping(a1, a2, e)
                errs = np.array([np.max(np.abs(np.polynomial.polynomial.polyval(y * y, c) * y - e)) for c in coefs]) * 1e3
                worst = float(np.max(np.abs(np.log(errs / P))))
                if best is None or worst < best["worst_log_ratio"]:
                    best = {"weighting": w, "fit_radius_m": float(rf), "eval_radius_m": float(re),
                            "errors_mm": dict(zip((0, 2, 4), (float(v) for v in errs))), "worst_log_ratio": worst}
    best["all_within_10pct"] = bool(all(abs(best["errors_mm"][o] / PRINTED_POLY_MM[o] - 1) <= 0.10 for o in (0, 2, 4)))
    return {"newton_range_m": newton, "poly": best}
