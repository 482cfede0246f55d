"""Servos 2 and 3 of Fig. 7.3 with a preset's controller, as python-control systems (Sections 5.2, 7, 8).

Plant: :class:`robot_models.servo_linear.TwoLinkServoModel` — the 6-state model, states
``x = [q1, q2, q̇1, q̇2, τ1, τ2]`` (rad, rad/s, N m), (7.28), (7.31), (7.33) — wrapped in
``control.ss`` with input the valve commands ``u`` (2,) and the whole state as output.
q1 is joint 2, q2 joint 3 (link 3's neutral axis). The configuration q = [q1, q2] enters
through the inertia coupling at φ = q1 − q2 (7.16); the hydraulic coefficients kt, kh, ku
are taken at θ0 = 0, as the dissertation's controllers are (8.2).

The controller of a preset, as a continuous-time equivalent, per servo:

    u = b·v − gv·q̇ − gτ·τ                 infimal (speed) controller
    v = kp·(e + ∫e dt / Ti),  e = q0 − q     supremal positional P (Ti = ∞) or PI

- ``zn-p``, ``zn-pi``: input scaling (8.2), b = kh/ku, gv = gτ = 0;
- ``fb-p``, ``fb-pi``: internal feedback (8.4) with the gains (8.5), b = gv;
- Table A4.1 ``"1"``…``"6"``: the continuous equivalent of (A4.1) at T = 5 ms. The sum
  i(k) becomes ci/T·∫e dt; cd·[e(k) − e(k−1)] ≈ T·cd·ė, taken on the measured rate only
  (−T·cd·q̇: the reference's derivative is left out so that N(s) stays proper; the poles do
  not depend on it); ct·Δp = (ct/D0)·τ with D0 = A·a·cos 0. In the form above: gv = T·cd
  (A4.6), gτ = ct/D0 (A4.5), b = kh/ku + gv, so that kp = cp/b (A4.3), Ti = T·cp/ci (A4.4) —
  the numbers Section 8.3 quotes.

Not modelled: the 5 ms sampling and hold of the positional loop, the 1 ms inner loop of the
``fb-*`` presets, valve saturation. (Those are what the time-domain ``step`` experiment
shows.) The 1-DOF transfer function of Section 5.2 is h(s) = q_i/v_i with the other servo's
positional loop open, as in :meth:`TwoLinkServoModel.critical`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from robot_models import servo_linear
from robot_models.hydraulics import CylinderServo, HydraulicsParams
from robot_models.tr400 import TR400Params

from trainer.engine.control import PRESET_NAMES, T_EXPERIMENT, preset_gains
from trainer.errors import TrainerError


class AnalysisError(TrainerError):
    """A figure that cannot be computed for these parameters (e.g. no −180° crossing)."""

    exit_code = 2


STATE_NAMES = ("q1", "q2", "dq1", "dq2", "tau1", "tau2")


@dataclass(frozen=True)
class LoopGains:
    """Continuous-equivalent controller of servos 2, 3 (index 0, 1) of one preset (module docstring).

    Arrays are (2,): ``b`` s/rad (valve command per rad/s of v), ``g_tau`` 1/(N m), ``g_v``
    s/rad, ``kp`` 1/s, ``Ti`` s (``inf`` = P).
    """

    preset: str
    kind: str            # "table" (A4.1), "scaled" (8.2) or "fb" (8.4)
    b: np.ndarray
    g_tau: np.ndarray
    g_v: np.ndarray
    kp: np.ndarray
    Ti: np.ndarray

    @property
    def is_pi(self) -> bool:
        return bool(np.all(np.isfinite(self.Ti)))

    def scaled(self, factor: float) -> "LoopGains":
        """The same controller with the positional gains kp × ``factor`` (Ti unchanged)."""
        return replace(self, kp=self.kp * float(factor))

    def with_positional(self, kp, Ti=None) -> "LoopGains":
        """The same infimal controller with positional gains ``kp`` (2,) 1/s, ``Ti`` (2,) s or None (P)."""
        Ti = np.full(2, math.inf) if Ti is None else np.asarray(Ti, dtype=float) * np.ones(2)
        return replace(self, kp=np.asarray(kp, dtype=float) * np.ones(2), Ti=Ti)

    def label(self) -> str:
        """One line for a legend: preset, kp and Ti of servos 2, 3."""
        ti = "P" if not self.is_pi else "Ti = [" + ", ".join(f"{1e3 * t:.3g}" for t in self.Ti) + "] ms"
        return f"preset {self.preset}: kp = [{self.kp[0]:.3g}, {self.kp[1]:.3g}] 1/s, {ti}"

    def as_dict(self) -> dict:
        return {"preset": self.preset, "kind": self.kind, "b_s_per_rad": self.b.tolist(),
                "g_tau_per_nm": self.g_tau.tolist(), "g_v_s": self.g_v.tolist(), "kp_per_s": self.kp.tolist(),
                "Ti_s": [None if not math.isfinite(t) else float(t) for t in self.Ti]}


def loop_gains(preset: str, hyd: HydraulicsParams | None = None, arm: TR400Params | None = None,
               ct_scale: float = 1.0) -> LoopGains:
    """Continuous equivalents of preset ``preset`` (one of :data:`trainer.engine.control.PRESET_NAMES`) on servos 2, 3;
    ``ct_scale``: the unit Table A4.1's ct acts in (``control.ct_scale``)."""
    hyd = hyd or HydraulicsParams()
    arm = arm or TR400Params()
    gains = preset_gains(str(preset), hyd, arm)[1:3]   # raises ConfigError for an unknown name
    kind = gains[0].kind
    b, gt, gv, kp, Ti = (np.zeros(2) for _ in range(5))
    for i, (j, g) in enumerate(zip((1, 2), gains)):
        servo = CylinderServo(hyd.servo_params(j))
        lin = servo.linearize(0.0)
        if g.kind == "table":
            gv[i] = T_EXPERIMENT * g.cd                              # (A4.6)
            gt[i] = g.ct * ct_scale / servo.geometry(0.0)[2]         # (A4.5), D0 = A a cos 0
            b[i] = lin.kh / lin.ku + gv[i]
            kp[i] = g.cp / b[i]                                      # (A4.3)
            Ti[i] = T_EXPERIMENT * g.cp / g.ci if g.ci > 0 else math.inf  # (A4.4)
        elif g.kind == "scaled":
            b[i], kp[i], Ti[i] = g.scale, g.kp, g.Ti                 # (8.2)
        else:
            b[i], gt[i], gv[i], kp[i], Ti[i] = g.g_v, g.g_tau, g.g_v, g.kp, g.Ti  # (8.4), (8.5)
    return LoopGains(str(preset), kind, b, gt, gv, kp, Ti)


class ServoPair:
    """The Fig. 7.3 model at configuration ``q`` (2,) rad with the controller ``gains``.

    All transfer functions are python-control ``StateSpace`` objects; signal units rad, rad/s,
    N m, valve units. ``servo`` arguments are 2 or 3 (the TR400 servo numbers).
    """

    def __init__(self, gains: LoopGains, hyd: HydraulicsParams | None = None, arm: TR400Params | None = None,
                 q=(0.0, 0.0)):
        import control

        self.gains = gains
        self.hyd = hyd or HydraulicsParams()
        self.arm = arm or TR400Params()
        self.q = tuple(float(v) for v in q)
        self.phi = self.q[0] - self.q[1]
        model = servo_linear.TwoLinkServoModel(self.hyd, self.arm, phi=self.phi, feedback=False)
        A, B = model.velocity_servo()                     # B = ku·(kh/ku) per column (8.2)
        Bu = B / np.array([c.scale for c in model.coef])  # back to valve units: ku
        self.model = model
        self.plant = control.ss(A, Bu, np.eye(6), np.zeros((6, 2)), inputs=["u1", "u2"],
                                outputs=list(STATE_NAMES), name="servos_2_3")

    # ---- infimal level ----
    def velocity_servo(self):
        """H(s) = G(s)/s (5.5): v (2,) rad/s → q (2,) rad, the infimal controller closed."""
        import control

        g = self.gains
        K = np.zeros((2, 6))
        for i in range(2):
            K[i, 2 + i] = g.g_v[i]
            K[i, 4 + i] = g.g_tau[i]
        inner = control.feedback(self.plant, K)           # u = w − K·y
        return inner[0:2, :] * static_gain(np.diag(g.b))   # w = b·v

    def h(self, servo: int):
        """SISO h(s) = g(s)/s of servo 2 or 3 (5.6), the other positional loop open."""
        i = _index(servo)
        return self.velocity_servo()[i, i]

    # ---- supremal level ----
    def controller(self, factor: float = 1.0):
        """Diagonal positional controller e (2,) rad → v (2,) rad/s: kp·(1 + 1/(Ti s)) (5.18), kp × ``factor``."""
        import control

        g = self.gains
        kp = g.kp * float(factor)
        pi = [i for i in range(2) if math.isfinite(g.Ti[i])]
        if not pi:
            return static_gain(np.diag(kp))
        n = len(pi)
        A = np.zeros((n, n))
        B = np.zeros((n, 2))
        C = np.zeros((2, n))
        for k, i in enumerate(pi):
            B[k, i] = 1.0                    # z' = e
            C[i, k] = kp[i] / g.Ti[i]
        return control.ss(A, B, C, np.diag(kp))

    def open_loop(self, factor: float = 1.0):
        """H0(s) = H(s)·C(s) (5.10), 2×2."""
        return self.velocity_servo() * self.controller(factor)

    def closed_loop(self, factor: float = 1.0):
        """q/q0 (2×2); its diagonal is h11, h22 of Section 8.1."""
        import control

        return control.feedback(self.open_loop(factor), static_gain(np.eye(2)))

    def error_transfer(self, factor: float = 1.0):
        """N(s) = e/q0 = (I + H0(s))⁻¹ (5.13), 2×2."""
        import control

        return control.feedback(static_gain(np.eye(2)), self.open_loop(factor))

    def poles(self, factor: float = 1.0) -> np.ndarray:
        """Closed-loop poles (1/s), sorted by real part, largest first."""
        import control

        p = np.asarray(control.poles(self.closed_loop(factor)))
        return p[np.argsort(-p.real, kind="stable")]

    def zeros(self, factor: float = 1.0) -> dict:
        """Zeros (1/s) of h11 = q1/q10 and h22 = q2/q20 (Section 8.1), cancelling pairs removed."""
        return {k: v["zeros"] for k, v in self.channels(factor).items()}

    def channels(self, factor: float = 1.0) -> dict:
        """{"h11": {"poles", "zeros"}, "h22": ...}: each diagonal channel of q/q0 with the
        pole-zero pairs it cancels (modes it does not see, e.g. the other servo at φ = 0) removed."""
        import control

        cl = self.closed_loop(factor)
        p = np.asarray(control.poles(cl))
        out = {}
        for i, name in enumerate(("h11", "h22")):
            z = np.asarray(control.zeros(cl[i, i]))
            pp, zz = cancel_pairs(p, z)
            out[name] = {"poles": pp, "zeros": zz}
        return out


def cancel_pairs(poles, zeros, rtol: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """Remove each zero with a pole within ``rtol``·max(1, |p|) of it, and that pole (minimal realisation)."""
    left = list(np.asarray(poles, dtype=complex))
    kept = []
    for z in np.asarray(zeros, dtype=complex):
        if left:
            d = np.abs(np.asarray(left) - z)
            k = int(np.argmin(d))
            if d[k] <= rtol * max(1.0, abs(left[k])):
                left.pop(k)
                continue
        kept.append(z)
    return np.asarray(left, dtype=complex), np.asarray(kept, dtype=complex)


def siso_poles(sys) -> np.ndarray:
    """Poles of a SISO system without the modes it cancels (e.g. the other servo's, seen through H[i, i])."""
    import control

    return cancel_pairs(np.asarray(control.poles(sys)), np.asarray(control.zeros(sys)))[0]


def static_gain(D):
    """A state-space system with no states and feed-through ``D`` (nout, nin)."""
    import control

    D = np.atleast_2d(np.asarray(D, dtype=float))
    ny, nu = D.shape
    return control.ss(np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0)), D)


def _index(servo: int) -> int:
    if servo not in (2, 3):
        raise AnalysisError(f"servo must be 2 or 3 (the Fig. 7.3 model), not {servo!r}")
    return servo - 2


def is_stable(poles, tol: float = 1e-9) -> bool:
    """True if every pole has a negative real part (a pole within ``tol``·max|p| of the axis counts as unstable)."""
    p = np.asarray(poles)
    scale = max(1.0, float(np.max(np.abs(p)))) if p.size else 1.0
    return bool(np.all(p.real < -tol * scale))


@dataclass(frozen=True)
class Critical:
    """Ziegler–Nichols figures of h(s) = g(s)/s (5.7), (5.8).

    ``omega_x`` 1/s: the critical proportional gain, 1/|h(jωφ)|; ``omega_phi`` rad/s: the −180°
    frequency; ``alpha`` = ωx/ωφ = |g(jωφ)|⁻¹.
    """

    omega_x: float
    omega_phi: float

    @property
    def alpha(self) -> float:
        return self.omega_x / self.omega_phi

    def p_gains(self) -> tuple[float, float]:
        """(kp, Ti) of the Ziegler–Nichols P controller (5.9): 0.5 ωx, ∞."""
        return 0.5 * self.omega_x, math.inf

    def pi_gains(self) -> tuple[float, float]:
        """(kp, Ti) of the Ziegler–Nichols PI controller (5.19): 0.45 ωx, 5/ωφ."""
        return 0.45 * self.omega_x, 5.0 / self.omega_phi


def critical(h, w_min: float = 0.1, w_max: float = 1e5) -> Critical:
    """(ωx, ωφ) of the SISO loop h(s): python-control's gain margin at the lowest −180° crossing."""
    import control

    w = np.logspace(math.log10(w_min), math.log10(w_max), 1500)
    gm, _pm, _sm, wpc, _wgc, _wms = control.stability_margins(control.frd(h, w), returnall=True)
    gm, wpc = np.atleast_1d(gm), np.atleast_1d(wpc)
    ok = np.isfinite(gm) & np.isfinite(wpc) & (gm > 0) & (wpc > 0)
    if not np.any(ok):
        raise AnalysisError(f"h(jω) has no −180° crossing between {w_min:g} and {w_max:g} rad/s: "
                            "no Ziegler–Nichols critical gain (5.7)")
    k = int(np.argmin(np.where(ok, wpc, np.inf)))
    return Critical(float(gm[k]), float(wpc[k]))


def siso_error_transfer(h, kp: float, Ti: float = math.inf):
    """N(s) = 1/(1 + h_r(s) h(s)) (5.13) with h_r = kp (5.9) or kp (1 + Ti s)/(Ti s) (5.18)."""
    import control

    hr = control.tf([kp], [1]) if not math.isfinite(Ti) else control.tf([kp * Ti, kp], [Ti, 0])
    return control.feedback(static_gain(np.eye(1)), control.ss(hr) * h)


def tracking_limits(N, E: float, w_low: float = 1e-3) -> dict:
    """Low-frequency asymptotes of an error transfer N(s) and what they allow with |e| < E (m).

    ``slope_1_s`` = |N(jω)/(jω)| and ``slope_2_s2`` = |N(jω)/(jω)²| at ``w_low`` rad/s;
    ``v_P`` = E/slope_1 (5.16), (5.17) m/s (meaningful for +20 dB/dec), ``a_PI`` = E/slope_2
    (5.20), (5.21) m/s² (for +40 dB/dec); ``low_slope_db_per_dec`` the measured slope.
    """
    n1 = complex(np.squeeze(N(1j * w_low)))
    n2 = complex(np.squeeze(N(1j * 10 * w_low)))
    slope = 20 * math.log10(abs(n2) / abs(n1))
    s1 = abs(n1) / w_low
    s2 = abs(n1) / w_low**2
    return {"low_slope_db_per_dec": slope, "slope_1_s": s1, "slope_2_s2": s2, "v_P": E / s1, "a_PI": E / s2}


def frequency_grid(w_min: float, w_max: float, n: int = 600) -> np.ndarray:
    """Log-spaced frequencies (rad/s)."""
    return np.logspace(math.log10(w_min), math.log10(w_max), n)


def magnitude(sys, w) -> np.ndarray:
    """|sys(jω)| on ``w`` (rad/s) via control.frequency_response; (n,) for SISO, (nout, nin, n) else."""
    import control

    return np.asarray(control.frequency_response(sys, w).magnitude)


__all__ = ["PRESET_NAMES", "AnalysisError", "LoopGains", "loop_gains", "ServoPair", "Critical", "critical",
           "siso_error_transfer", "tracking_limits", "is_stable", "cancel_pairs", "siso_poles", "static_gain", "frequency_grid", "magnitude"]
