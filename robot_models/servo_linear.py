"""Linearised servo analysis of servos 2 and 3 (Dessen 1988, Sections 5.2, 7, 8).

The 6-state model of Fig. 7.3: states ``x = [q1, q2, q̇1, q̇2, τ1, τ2]`` (rad, rad/s, N m),
inputs ``u = [u1, u2]`` (valve commands of servos 2 and 3), from

- (7.28): [q̈1, q̈2] = N(φ)·[τ1, τ2], N the inverse of M's upper-left 2×2 block (A2.18);
- (7.31): τ̇1 = −kt τ1 − kh q̇1 + ku u1 (servo 2, rigid link 2);
- (7.33): τ̇2 = −kst τ2 − ksh q̇2 + ksu u2 (servo 3 through link 3's quasi-static spring
  ks, (7.29): kst = ks kt/(ks + kh), ksh = ks kh/(ks + kh), ksu = ks ku/(ks + kh)).

kt, kh, ku come from :meth:`robot_models.hydraulics.CylinderServo.linearize`, the inertias
from :func:`robot_models.tr400.inertia_terms`. Infimal (speed) controllers:

- input scaling (8.2): u = (kh/ku)·v, v the velocity reference;
- internal feedback (8.4): u = −Gτ τ + Gv (v − q̇), gains (8.5) = kt/ku·[2, 3.6] and kh/ku·[10, 20].

The supremal positional P controller v = kp·(q0 − q) and its Ziegler–Nichols critical gain ωx
and frequency ωφ (5.7), (5.8), from which P: kp = 0.5 ωx (5.9), PI: kp = 0.45 ωx,
Ti = 5/ωφ (5.19), v_P = 0.5 E ωx (5.17) and a_PI = 0.09 E ωx ωφ (5.21), (8.3), (8.6).
numpy/scipy only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import tr400
from .hydraulics import CylinderServo, HydraulicsParams, make_servo
from .tr400 import TR400Params

#: (8.5) torque and velocity feedback as multiples of kt/ku and kh/ku, servos 2, 3.
FB_TORQUE_MULT = (2.0, 3.6)
FB_VELOCITY_MULT = (10.0, 20.0)
#: Sensor range E of Section 5.2 used in v_P, a_PI (m).
E_SENSOR = 0.01


@dataclass(frozen=True)
class ServoCoefficients:
    """Linear coefficients of one servo as the positional loop sees it (SI).

    τ̇ = −kt τ − kh q̇ + ku u, q̈ = τ/J (single joint); for servo 3 these are the elastic
    kst, ksh, ksu of (7.33). ``scale`` = kh/ku of the rigid servo (8.2).
    """

    kt: float
    kh: float
    ku: float
    scale: float


def servo_coefficients(hyd: HydraulicsParams | None = None, arm: TR400Params | None = None,
                       theta0: float = 0.0) -> tuple[ServoCoefficients, ServoCoefficients]:
    """(servo 2, servo 3) coefficients: (7.31) and (7.33) at θ0 (rad)."""
    hyd = hyd or HydraulicsParams()
    arm = arm or TR400Params()
    out = []
    for j in (1, 2):
        lin = CylinderServo(hyd.servo_params(j)).linearize(theta0)
        kt, kh, ku = lin.kt, lin.kh, lin.ku
        if j == 2 and hyd.link3_elastic:
            f = arm.ks / (arm.ks + kh)
            kt, kh, ku = f * kt, f * kh, f * ku
        out.append(ServoCoefficients(kt=kt, kh=kh, ku=ku, scale=lin.kh / lin.ku))
    return out[0], out[1]


def feedback_gains(hyd: HydraulicsParams | None = None, theta0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(Gτ, Gv) diagonals of (8.5) from the model: kt/ku·[2, 3.6] (1/(N m)), kh/ku·[10, 20] (s)."""
    hyd = hyd or HydraulicsParams()
    gt, gv = [], []
    for i, j in enumerate((1, 2)):
        lin = CylinderServo(hyd.servo_params(j)).linearize(theta0)
        gt.append(FB_TORQUE_MULT[i] * lin.kt / lin.ku)
        gv.append(FB_VELOCITY_MULT[i] * lin.kh / lin.ku)
    return np.array(gt), np.array(gv)


class TwoLinkServoModel:
    """The 6-state linearised model of servos 2, 3 (Fig. 7.3) at link angle difference φ (rad).

    ``feedback``: False for input scaling (8.2), True for internal feedback (8.4)/(8.5).
    """

    def __init__(self, hyd: HydraulicsParams | None = None, arm: TR400Params | None = None,
                 phi: float = 0.0, feedback: bool = False, theta0: float = 0.0):
        self.hyd = hyd or HydraulicsParams()
        self.arm = arm or TR400Params()
        self.phi = float(phi)
        self.feedback = bool(feedback)
        self.coef = servo_coefficients(self.hyd, self.arm, theta0)
        J = tr400.inertia_terms(self.arm)
        s = math.sin(self.phi)
        M = np.array([[J["J1"], J["J12"] * s], [J["J12"] * s, J["J2"]]])
        self.N = np.linalg.inv(M)  # (A2.18)
        self.G_tau, self.G_v = feedback_gains(self.hyd, theta0) if feedback else (np.zeros(2), np.zeros(2))

    def velocity_servo(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) with the infimal controller closed: x = [q1, q2, q̇1, q̇2, τ1, τ2], input v (2,) rad/s."""
        A = np.zeros((6, 6))
        B = np.zeros((6, 2))
        A[0, 2] = A[1, 3] = 1.0
        A[2:4, 4:6] = self.N
        for i, c in enumerate(self.coef):
            r = 4 + i
            A[r, r] = -c.kt
            A[r, 2 + i] = -c.kh
            if self.feedback:
                # u = −gτ τ + gv (v − q̇)
                A[r, r] += -c.ku * self.G_tau[i]
                A[r, 2 + i] += -c.ku * self.G_v[i]
                B[r, i] = c.ku * self.G_v[i]
            else:
                # u = (kh/ku)(0) · v  (8.2)
                B[r, i] = c.ku * c.scale
        return A, B

    def closed_loop(self, kp, Ti=None) -> np.ndarray:
        """System matrix of the positional loop v = kp (e + ∫e/Ti), e = q0 − q, reference 0.

        ``kp``: (2,) 1/s; ``Ti``: (2,) s or None (P). PI adds two integrator states.
        """
        A, B = self.velocity_servo()
        kp = np.asarray(kp, dtype=float)
        C = np.zeros((2, 6))
        C[0, 0] = C[1, 1] = 1.0
        if Ti is None:
            return A - B @ np.diag(kp) @ C
        Ti = np.asarray(Ti, dtype=float)
        # z = ∫e dt, v = kp (−q + z/Ti)
        Acl = np.zeros((8, 8))
        Acl[:6, :6] = A - B @ np.diag(kp) @ C
        Acl[:6, 6:] = B @ np.diag(kp / Ti)
        Acl[6:, :6] = -C
        return Acl

    def poles(self, kp, Ti=None) -> np.ndarray:
        """Closed-loop poles (1/s), Figs. 8.1–8.4."""
        return np.linalg.eigvals(self.closed_loop(kp, Ti))

    def loop_response(self, servo: int, w: float) -> complex:
        """h(jω) from v_i to q_i with the other positional loop open (kp = 0) (5.5), (5.8)."""
        A, B = self.velocity_servo()
        i = servo
        x = np.linalg.solve(1j * w * np.eye(6) - A, B[:, i])
        return complex(x[i])

    def critical(self, servo: int) -> tuple[float, float]:
        """Ziegler–Nichols (ωx, ωφ) of servo index 0 (joint 2) or 1 (joint 3), 1/s and rad/s.

        ωφ: the −180° frequency of h(jω) (imaginary part zero, real part negative);
        ωx = 1/|h(jωφ)|, the critical proportional gain (5.7), (5.8).
        """
        def im(logw):
            return self.loop_response(servo, math.exp(logw)).imag

        grid = np.linspace(math.log(1.0), math.log(1e5), 600)
        vals = [im(g) for g in grid]
        for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
            if fa * fb < 0:
                lw = brentq(im, a, b, xtol=1e-12)
                h = self.loop_response(servo, math.exp(lw))
                if h.real < 0:
                    w_phi = math.exp(lw)
                    return 1.0 / abs(h), w_phi
        raise ValueError("no −180° crossing found")


def critical_values(hyd: HydraulicsParams | None = None, arm: TR400Params | None = None,
                    feedback: bool = False, phi: float = 0.0) -> dict:
    """ωx, ωφ (servos 2, 3) and the performance figures v_P, a_PI (5.17), (5.21), E = 1 cm.

    Servo 3 of (8.1) (71.3, 83.8 here vs the printed 78, 87) is an inconsistency in the
    dissertation's own numbers, not a deviation from its model. At φ = 0, M(0) is diagonal
    (7.16), so the two servos decouple. How the other loop is set (open, at 0.5 ωx or ωx,
    under ZN-PI, or both gains raised together) then changes nothing, and (7.25) equals (7.28).
    Servo 3 is b/(s(J2 s² + J2 kt' s + kh')), which gives ωx = kt'·kh'/b and ωφ² = kh'/J2. With
    (8.2), kt' = kst, so ωx = kst; with (8.4)/(8.5), ωx_fb = 4.6·1.05·kst and ωφ_fb = √21·ωφ.
    These ratios hold whatever β, kλ, ks or J2 are. Servo 2 passes this test: printed
    400/121 = 3.31 (model 3.30), 421/127 = 3.31 (√11 = 3.32). Servo 3 does not: printed
    345/78 = 4.42 (model 4.83), 384/87 = 4.41 (4.58). The printed 8.2 pair needs kst = 71.4,
    which is what A2.2/A3.3 give (71.3), but the printed 8.1 pair needs kst = 78. So no
    parameter value fits both pairs (ks ≈ 615e3 fits 8.1 but puts 8.2's a_PI[3] at +13 %).
    Other hypotheses, tried numerically and rejected:
    - φ = 0.6 (Fig. 8.1's second configuration) moves servo 2 by 8–12 % and the 8.2 rows
      by 15–38 %.
    - The full 8-state model (7.19)/(7.20) with (7.32) gives (71.1, 83.7), and its 8.2 pair
      drops by 6 %.
    - Measuring θ3 = q2 + τ2/ks, instead of q2 per (7.49), leaves ωφ alone and raises ωx
      to 121. kr (7.48) only reaches the orientational servos.
    - A servo-3 workpoint θ0 = 0.4 gives ωx = 78, but ωφ stays at 84 and the 8.2 rows rise by up to 16 %.
    The (8.1) servo-3 rows are therefore left at their model values (−8.6 %, −3.7 %,
    a_PI −11.9 %).
    """
    m = TwoLinkServoModel(hyd, arm, phi=phi, feedback=feedback)
    wx, wphi = zip(*(m.critical(i) for i in (0, 1)))
    wx, wphi = np.array(wx), np.array(wphi)
    return {"omega_x": wx, "omega_phi": wphi, "v_P": 0.5 * E_SENSOR * wx,
            "a_PI": 0.09 * E_SENSOR * wx * wphi}


def single_joint_critical(kt: float, kh: float, b: float, J: float) -> tuple[float, float]:
    """(ωx, ωφ) of h(s) = b / (s (J s² + J kt s + kh)): ωφ = √(kh/J), ωx = kt·kh/b (5.7), (5.8).

    For the input-scaled servo b = kh (so ωx = kt); with internal feedback kt, kh are the
    closed inner-loop values and b = ku·gv.
    """
    w_phi = math.sqrt(kh / J)
    return kt * kh / b, w_phi


def joint_inertias(arm: TR400Params | None = None, theta=None) -> np.ndarray:
    """Approximate diagonal inertias (kg m²) each servo sees at θ (rad), for controller design.

    Joint 1 (about the vertical): turret + links 2, 3 and wrist/sensor masses at their
    horizontal radii; joints 2, 3: J1, J2 of (A2.3); joints 4, 5: the wrist links (assumption:
    link 4 carries link 5, the sensor's mass sits on the wrist point as in the URDF).
    """
    p = arm or TR400Params()
    th = tr400.home_theta(p) if theta is None else np.asarray(theta, dtype=float)
    s2, c3 = math.sin(th[1]), math.cos(th[2])
    m3, first, second = p.link3_moments()
    J = tr400.inertia_terms(p)
    # horizontal radius along the reach: link 2 cm r2 s2; link 3 point r: a2 s2 + r c3
    j1 = p.J1_turret + p.J2_cg * s2**2 + p.m2 * (p.r2 * s2) ** 2
    j1 += m3 * (p.a2 * s2) ** 2 + 2 * p.a2 * s2 * c3 * first + c3**2 * second
    reach = p.a2 * s2 + p.a3 * c3
    j1 += (p.m_wrist + p.m_sensor) * (reach**2 + p.D**2) + m3 * p.D**2
    return np.array([j1, J["J1"], J["J2"], 2 * p.J_wrist, p.J_wrist])


def servo_design_coefficients(hyd: HydraulicsParams | None = None, arm: TR400Params | None = None,
                              theta0=None) -> list[dict]:
    """Per servo (5): rigid kt, kh, ku at θ0 = 0, the positional-loop coefficients (elastic for
    servo 3) and the inertia — what the model-consistent presets are designed from."""
    hyd = hyd or HydraulicsParams()
    arm = arm or TR400Params()
    Js = joint_inertias(arm, theta0)
    c2, c3 = servo_coefficients(hyd, arm)
    out = []
    for j in range(5):
        lin = make_servo(hyd.servo_params(j)).linearize(0.0)
        eff = {1: c2, 2: c3}.get(j)
        kt, kh, ku = (eff.kt, eff.kh, eff.ku) if eff else (lin.kt, lin.kh, lin.ku)
        out.append({"kt": lin.kt, "kh": lin.kh, "ku": lin.ku, "kt_eff": kt, "kh_eff": kh,
                    "ku_eff": ku, "J": float(Js[j])})
    return out
