"""The coordinated 2-DOF example of Section 6.3 (Dessen 1988, (6.21)–(6.38)).

Two identical servos (the dissertation calls them "servos 3 and 4", with a sensor offset a4
from the wrist) track a translational and a rotational tool-marker motion y0 = [y10, y20]
(m, rad). Each servo is the second-order speed loop of (6.21) with Ω = ω0 I, 2Z = I, so
H(s) = I h(s), h(s) = 1/(s (1 + s/ω0 + (s/ω0)²)) (6.31), in the state-space form (6.22):

    x = [x1, x2, x3] (each 2,):  x1' = u,  x2' = Ω² x1 − 2ZΩ x2 − Ω² x3,  x3' = x2,  q = x3

(q the joint angles, rad). The sensor sees the deviation ᴹd = y0 − J_eM q, J_eM of (6.30);
the coordinating controller feeds the joint-space error back, u = S J_eM⁻¹ ᴹd (6.17), so the
error e = ᴹd (translational m, rotational rad) obeys (6.33):

    x' = A x + B y0,  e = D x + E y0,
    A = [[0, 0, −S J_eM⁻¹ J_eM], [Ω², −Ω, −Ω²], [0, I, 0]] = [[0, 0, −S], ...],
    B = [S J_eM⁻¹; 0; 0],  D = [0, 0, −J_eM],  E = I

and N(s) = D (sI − A)⁻¹ B + E (6.34). (The printed (6.33) is garbled; this is what (6.22),
(6.23) and the text define.) At low frequencies N(s) ≈ s·N'(0) with N'(0) = −D A⁻² B; the
sensor's ranges E1, E2 then allow the steady velocities v = E1/|N'11|, w = E2/|N'22|.
S0 (6.38) and S1 (6.37) are the printed matrices; (6.36) gives S from c0, c1. Note that the
translational slope is sensitive to S1's lower-left element: (6.36) with c1 = 1.6 gives 60.6,
not the printed 60, and N'11 = 1/188 s instead of 1/160 s (the cancellation at a3/a4 = 6.4).
"""
from __future__ import annotations

import numpy as np

from trainer.studies.analysis.params import AnalysisParams


def jacobians(p: AnalysisParams) -> tuple[np.ndarray, np.ndarray]:
    """(J_Mp, J_eM) of (6.30): J_Mp maps the deviation ᴹd to the coil signals p2, p4 (b, m);
    J_eM maps joint errors (rad) to ᴹd = [translation m, rotation rad]."""
    J_Mp = np.array([[1.0, p.b / 2], [1.0, -p.b / 2]])
    J_eM = np.array([[p.a3 + p.a4, p.a4], [1.0, 1.0]])
    return J_Mp, J_eM


def matrix(values) -> np.ndarray:
    """A 2×2 matrix from four numbers row by row (the ``analysis.S0``/``S1`` form)."""
    return np.asarray(values, dtype=float).reshape(2, 2)


def s_from_c(c0: float, c1: float, p: AnalysisParams) -> np.ndarray:
    """S = c0 ω0 [[1, 0], [c1 a4/b, 1]] (6.36), 1/s."""
    return c0 * p.omega0 * np.array([[1.0, 0.0], [c1 * p.a4 / p.b, 1.0]])


def c_from_s(S: np.ndarray, p: AnalysisParams) -> tuple[float, float]:
    """(c0, c1) of (6.36) for a lower-triangular S with equal diagonal."""
    c0 = S[0, 0] / p.omega0
    return c0, S[1, 0] * p.b / (S[0, 0] * p.a4)


def h_example(p: AnalysisParams):
    """h(s) = 1/(s (1 + s/ω0 + (s/ω0)²)) of (6.31) as a python-control transfer function."""
    import control

    w0 = p.omega0
    return control.tf([1.0], [1 / w0**2, 1 / w0, 1.0, 0.0])


def matrices(S: np.ndarray, p: AnalysisParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, D, E) of (6.33) for the coordinating matrix S (2×2, 1/s)."""
    _, J_eM = jacobians(p)
    Om = p.omega0 * np.eye(2)
    Z2 = np.zeros((2, 2))
    I2 = np.eye(2)
    A = np.block([[Z2, Z2, -S], [Om @ Om, -Om, -Om @ Om], [Z2, I2, Z2]])  # 2Z = I
    B = np.vstack([S @ np.linalg.inv(J_eM), Z2, Z2])
    D = np.hstack([Z2, Z2, -J_eM])
    return A, B, D, I2


def error_system(S: np.ndarray, p: AnalysisParams):
    """N(s) = D (sI − A)⁻¹ B + E (6.34): y0 = [y10 m, y20 rad] → e = [e1 m, e2 rad], a control.ss."""
    import control

    A, B, D, E = matrices(S, p)
    return control.ss(A, B, D, E, inputs=["y10", "y20"], outputs=["e1", "e2"])


def low_frequency_slopes(S: np.ndarray, p: AnalysisParams) -> np.ndarray:
    """N'(0) = −D A⁻² B (2×2, s): N(s) ≈ s·N'(0) at low frequencies; N(0) = 0."""
    A, B, D, _ = matrices(S, p)
    Ainv = np.linalg.inv(A)
    return -D @ Ainv @ Ainv @ B


def steady_limits(S: np.ndarray, p: AnalysisParams) -> dict:
    """Steady tracking limits of Section 6.3: v = E1/|N'11| (m/s), w = E2/|N'22| (rad/s), and N'(0) (s)."""
    n = low_frequency_slopes(S, p)
    return {"v": p.E1 / abs(n[0, 0]), "w": p.E2 / abs(n[1, 1]), "slopes_s": n,
            "stable": bool(np.all(np.linalg.eigvals(matrices(S, p)[0]).real < 0))}


def critical_points(S: np.ndarray) -> np.ndarray:
    """−ϱ_i = −1/σ_i, σ_i the eigenvalues of S (Section 6.2's corollary), s."""
    return -1.0 / np.linalg.eigvals(S)


def stability_limit(p: AnalysisParams) -> float:
    """The real-axis crossing of h(jω) of (6.31): −1/ω0 (s); stable for 0 < c0 < 1."""
    return -1.0 / p.omega0


def example_matrices(p: AnalysisParams) -> dict:
    """{"S0": S0, "S1": S1} from the parameters (1/s)."""
    return {"S0": matrix(p.S0), "S1": matrix(p.S1)}


__all__ = ["jacobians", "matrix", "s_from_c", "c_from_s", "h_example", "matrices", "error_system",
           "low_frequency_slopes", "steady_limits", "critical_points", "stability_limit", "example_matrices"]
