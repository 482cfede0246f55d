"""Servo (infimal) controllers: the experimental structure (A4.1), Table A4.1, and model presets.

Per servo i (Appendix A4.1), at the positional sample time T (5 ms):

    u(k) = i(k) + cp·e(k) + cd·[e(k) − e(k−1)] − ct·Δp(k),   i(k) = i(k−1) + ci·e(k)   servos 1–3
    u(k) = cp·e(k)                                                                 servos 4–5

Δp = p1 − p2 (Pa, measured). The dissertation does not print the sign convention of Δp; the
sign is taken so that ct is the *negative* torque feedback of (8.4), u = −Gτ τ.
Derived figures (A4.3)–(A4.7), from the same numbers the controller runs with:
kp = cp/(T·cd + kh/ku), Ti = T·cp/ci, gτ = ct/(A·a·cos θ0), gv = T·cd, and with E = 1 cm
v_P = E·kp, a_PI = E·kp/Ti (Section 8.3).

Presets (``PRESET_NAMES``):

- ``"1"``…``"6"``: Table A4.1, run literally: the whole of (A4.1) at T, held between samples,
  on servos 1–3 (the table was tuned on servo 3; the experiments used the structure on
  servos 1–3). Servos 4–5 use u = cp·e with cp of ``zn-p`` (the dissertation gives no wrist
  gains). On the printed model these do *not* behave like the experiments (DESIGN.md 4.4).
- ``zn-p``, ``zn-pi``: input scaling (8.2), u = (kh/ku)·v, with the positional loop
  v = kp·(e + ∫e/Ti) tuned by Ziegler–Nichols (5.9), (5.19) on the model's ωx, ωφ (8.1).
- ``fb-p``, ``fb-pi`` (default): internal torque + velocity feedback (8.4),
  u = −gτ·τ̂ + gv·(v − θ̇), gains (8.5) from the model, run every physics step (1 ms inner
  loop); positional loop at T tuned by Ziegler–Nichols on (8.2)'s ωx, ωφ. τ̂ = Δp·D(θ) (7.37).

Integrators stop integrating while the valve is saturated in the direction the error pushes,
or while the proportional part alone would saturate it (conditional integration with
integrator separation: anti-windup for the valve saturation of steps). Units: e rad, θ̇ rad/s, p Pa, u ∈ [−1, 1].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_models import _jit, servo_linear
from robot_models._jit import jit
from robot_models.hydraulics import HydraulicsParams, _five, make_servo
from robot_models.tr400 import TR400Params

from trainer.errors import ConfigError
from trainer.params import PRESET_NAMES, ControlParams  # noqa: F401 (the config section lives with the config)


#: Table A4.1: cp [1/rad], cd [1/rad], ct [1/Pa], ci [1/rad] of the six sub-structures.
TABLE_A41 = {
    "1": (1.69, 0.0, 0.0, 0.0),
    "2": (1.69, 0.0, 0.0, 34e-3),
    "3": (22.5, 0.0, 2.0e-6, 0.0),
    "4": (22.5, 0.0, 2.0e-6, 197e-3),
    "5": (50.6, 144.0, 2.8e-6, 0.0),
    "6": (50.6, 144.0, 2.8e-6, 8.43),
}
#: Sample time of the experiments (A4.1), s: the T in (A4.3), (A4.4), (A4.6).
T_EXPERIMENT = 5e-3

_ZERO5 = _jit.vector([0.0] * 5)


@dataclass(frozen=True)
class ServoGains:
    """One servo's controller. ``kind``: "table" (A4.1 literal), "scaled" (8.2) or "fb" (8.4)."""

    kind: str
    cp: float = 0.0      # 1/rad (table)
    cd: float = 0.0      # 1/rad (table)
    ct: float = 0.0      # 1/Pa (table)
    ci: float = 0.0      # 1/rad (table)
    kp: float = 0.0      # 1/s, positional gain (scaled, fb)
    Ti: float = math.inf  # s, integration time (scaled, fb); inf = P
    scale: float = 0.0   # s/rad, kh/ku: u per rad/s (scaled) (8.2)
    g_tau: float = 0.0   # 1/(N m), torque feedback (fb) (8.4)
    g_v: float = 0.0     # s/rad, velocity feedback (fb) (8.4)


def _design(hyd: HydraulicsParams, arm: TR400Params, feedback: bool) -> list[tuple[float, float, float, float, float]]:
    """Per servo (ωx, ωφ, kh/ku, gτ, gv) of the model: (8.1) or (8.2)/(8.5).

    Servos 2, 3: the 6-state model (Fig. 7.3) at φ = 0. Servos 1, 4, 5 (vanes): the single-joint
    model with the inertia of :func:`servo_linear.joint_inertias` and the same feedback
    multipliers as servo 2 (assumption).
    """
    try:
        crit = servo_linear.critical_values(hyd, arm, feedback=feedback)
    except (ValueError, ArithmeticError) as exc:  # the loop has no -180° crossing: parameters out of range
        raise ConfigError(f"the servo controllers cannot be designed for these hydraulics/arm parameters "
                          f"({exc}); check the hydraulics and arm parameters") from None
    gt23, gv23 = servo_linear.feedback_gains(hyd)
    coefs = servo_linear.servo_design_coefficients(hyd, arm)
    out = []
    for j, c in enumerate(coefs):
        scale = c["kh"] / c["ku"]
        if j in (1, 2):
            wx, wphi = float(crit["omega_x"][j - 1]), float(crit["omega_phi"][j - 1])
            gt, gv = (float(gt23[j - 1]), float(gv23[j - 1])) if feedback else (0.0, 0.0)
        else:
            if feedback:
                gt = servo_linear.FB_TORQUE_MULT[0] * c["kt"] / c["ku"]
                gv = servo_linear.FB_VELOCITY_MULT[0] * c["kh"] / c["ku"]
                kt, kh = c["kt"] + c["ku"] * gt, c["kh"] + c["ku"] * gv
                wx, wphi = servo_linear.single_joint_critical(kt, kh, c["ku"] * gv, c["J"])
            else:
                gt = gv = 0.0
                wx, wphi = servo_linear.single_joint_critical(c["kt"], c["kh"], c["kh"], c["J"])
        out.append((wx, wphi, scale, gt, gv))
    return out


#: preset_gains results by (name, the models' parameters pickled): the design solves the servo
#: models' loop equations thousands of times, and a sweep or a test suite asks again
#: and again for the same few. Gains are frozen, so the cached ones can be handed out as they are.
_GAINS_CACHE: dict = {}
_GAINS_CACHE_SIZE = 64


def preset_gains(name: str, hyd: HydraulicsParams, arm: TR400Params) -> list[ServoGains]:
    """The five servos' gains of preset ``name`` (see the module docstring)."""
    import pickle

    if name not in PRESET_NAMES:
        raise ConfigError(f"unknown controller preset {name!r} (known: {', '.join(PRESET_NAMES)})")
    key = (name, pickle.dumps((hyd, arm), protocol=pickle.HIGHEST_PROTOCOL))
    hit = _GAINS_CACHE.get(key)
    if hit is None:
        hit = tuple(_preset_gains(name, hyd, arm))
        if len(_GAINS_CACHE) >= _GAINS_CACHE_SIZE:
            _GAINS_CACHE.clear()
        _GAINS_CACHE[key] = hit
    return list(hit)


def _preset_gains(name: str, hyd: HydraulicsParams, arm: TR400Params) -> list[ServoGains]:
    """:func:`preset_gains`, designed afresh."""
    if name in TABLE_A41:
        cp, cd, ct, ci = TABLE_A41[name]
        wrist = preset_gains("zn-p", hyd, arm)[3:]
        wrist = [ServoGains("table", cp=g.kp * g.scale) for g in wrist]
        return [ServoGains("table", cp=cp, cd=cd, ct=ct, ci=ci) for _ in range(3)] + wrist
    feedback = name.startswith("fb")
    pi = name.endswith("pi")
    out = []
    for wx, wphi, scale, gt, gv in _design(hyd, arm, feedback):
        kp, Ti = (0.45 * wx, 5.0 / wphi) if pi else (0.5 * wx, math.inf)  # (5.19), (5.9)
        out.append(ServoGains("fb" if feedback else "scaled", kp=kp, Ti=Ti, scale=scale, g_tau=gt, g_v=gv))
    return out


# ---------------------------------------------------------------- the per-step equations
# The controller's state, one flat container (ServoController.state): per servo the inner
# loop's command held between inner updates, the velocity reference v (rad/s), the command
# held over a period, e(k), e(k−1) (rad), the integrator (table: valve units; scaled/fb:
# ∫e dt, rad s), the feed-forward, the command before clipping and after; the step count; 1
# while a positional sample is fresh.
C_UFB, C_V, C_HELD, C_E, C_EPREV, C_I, C_UFF, C_U, C_OUT = 0, 5, 10, 15, 20, 25, 30, 35, 40
C_K, C_FRESH = 45, 46
N_C = 47
# Columns of the inner plan (ServoController.inner_plan), one row per servo: "fb" (8.4) gains
# and the displacement for τ̂ = Δp·D(θ) (A·a or D, is cylinder); "table" (A4.1) gains, uses Δp.
I_FB, I_GTAU, I_GV, I_AD, I_CYL, I_TABLE, I_CP, I_CD, I_CT, I_DP = range(10)
#: the inner plan's last row: [steps per inner-loop update, steps per pressure period (0: off)]
I_GLOBAL = 5
# Columns of the positional plan (ServoController.positional_plan): is table, ci, integrates, Ti,
# kp, has an input scaling, the scaling kh/ku, the proportional gain the anti-windup looks at.
Q_TABLE, Q_CI, Q_INTEG, Q_TI, Q_KP, Q_SCALED, Q_SCALE, Q_PGAIN = range(8)


@jit
def positional_update(e, uff, CS, PP, T, anti_windup):
    """The positional loop at a sample (every ``T`` s): new errors ``e`` (5, rad) and feed-forward
    ``uff`` (5) into the state ``CS``; integrators and the held commands.

    Table i(k) += ci·e (A4.1); scaled/fb ∫e += e·T, v = kp·(e + ∫e/Ti), scaled held = (kh/ku)·v
    (8.2). Anti-windup: no integration while the valve is saturated in the direction e pushes,
    nor while the proportional part alone would saturate it (integrator separation).
    """
    for j in range(5):
        CS[C_EPREV + j] = CS[C_E + j]
        CS[C_E + j] = e[j]
        CS[C_UFF + j] = uff[j]
    for j in range(5):
        q = PP[j]
        ej = e[j]
        if anti_windup:
            u = CS[C_U + j]
            hold = (u >= 1.0 and ej > 0) or (u <= -1.0 and ej < 0) or abs(q[Q_PGAIN] * ej) >= 1.0
        else:
            hold = False
        if q[Q_TABLE] != 0.0:
            if not hold:
                CS[C_I + j] += q[Q_CI] * ej
        else:
            integrates = q[Q_INTEG] != 0.0
            if integrates and not hold:
                CS[C_I + j] += ej * T
            v = q[Q_KP] * (ej + (CS[C_I + j] / q[Q_TI] if integrates else 0.0))
            CS[C_V + j] = v
            if q[Q_SCALED] != 0.0:
                CS[C_HELD + j] = q[Q_SCALE] * v
    CS[C_FRESH] = 1.0


@jit
def _servo_command(CS, IP, j):
    """Servo j's command: the inner loop's or the held one, + feed-forward; kept before and after
    clipping to [−1, 1], which is returned."""
    u = (CS[C_UFB + j] if IP[j][I_FB] != 0.0 else CS[C_HELD + j]) + CS[C_UFF + j]
    CS[C_U + j] = u
    out = 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)
    CS[C_OUT + j] = out
    return out


@jit
def inner_command(theta, dtheta, pm, o, CS, IP):
    """Valve commands (5-tuple in [−1, 1]) for this physics step.

    ``theta`` (5, rad), ``dtheta`` (5, rad/s): the joint sensors; ``pm[o:o+10]``: the measured
    chamber pressures [p1, p2] per servo (Pa); ``CS``: the state; ``IP``: the inner plan.
    "fb" (8.4): u = −gτ·τ̂ + gv·(v − θ̇) with τ̂ = Δp·D(θ) (7.37), D = A·a·cos θ (A3.14) or the
    vane's D, every n_inner steps; "table" (A4.1) at the first step after a positional sample,
    with the measured Δp (and with ``control.pressure_period``, the servos with pressure
    feedback again every n_pressure steps in between, A4.1's 0.5 ms cycle), and "scaled"
    (8.2): held. Then + feed-forward, clipped.
    """
    k = int(CS[C_K])
    CS[C_K] = k + 1
    n_inner, n_pressure = int(IP[I_GLOBAL][0]), int(IP[I_GLOBAL][1])
    if k % n_inner == 0:
        for j in range(5):
            r = IP[j]
            if r[I_FB] != 0.0:
                D = r[I_AD] * math.cos(theta[j]) if r[I_CYL] != 0.0 else r[I_AD]
                tau = (pm[o + 2 * j] - pm[o + 2 * j + 1]) * D
                CS[C_UFB + j] = -r[I_GTAU] * tau + r[I_GV] * (CS[C_V + j] - dtheta[j])
    if n_pressure != 0 and CS[C_FRESH] == 0.0 and k % n_pressure == 0:
        for j in range(5):
            r = IP[j]
            if r[I_TABLE] != 0.0 and r[I_DP] != 0.0 and r[I_CT] != 0.0:
                ej = CS[C_E + j]
                CS[C_HELD + j] = (CS[C_I + j] + r[I_CP] * ej + r[I_CD] * (ej - CS[C_EPREV + j])
                                  - r[I_CT] * (pm[o + 2 * j] - pm[o + 2 * j + 1]))
    if CS[C_FRESH] != 0.0:
        CS[C_FRESH] = 0.0
        for j in range(5):
            r = IP[j]
            if r[I_TABLE] != 0.0:
                ej = CS[C_E + j]
                if r[I_DP] != 0.0:
                    dp = pm[o + 2 * j] - pm[o + 2 * j + 1]
                    CS[C_HELD + j] = (CS[C_I + j] + r[I_CP] * ej + r[I_CD] * (ej - CS[C_EPREV + j])
                                      - r[I_CT] * dp)
                else:
                    CS[C_HELD + j] = r[I_CP] * ej
    return (_servo_command(CS, IP, 0), _servo_command(CS, IP, 1), _servo_command(CS, IP, 2),
            _servo_command(CS, IP, 3), _servo_command(CS, IP, 4))


# Columns of the feed-forward plan (ServoController.feedforward_plan), one row per servo: the
# displacement D(θ) (is cylinder, A·a or D), the valve's kv, "fb" and its gv, gτ, "table" on
# servos 1–3 and its ct.
F_CYL, F_DISP, F_KV, F_FB, F_GV, F_GTAU, F_TABLE, F_CT = range(8)


@jit
def valve_feedforward(theta, dtheta_ref, tau_ref, FP, out):
    """The valve feed-forward of :meth:`ServoController.feedforward` into ``out`` (5): per servo
    u = D(θ)·θ̇_ref/kv (A3.14), (A3.21), D(θ) = A·a·cos θ or the vane's D, + gv·θ̇_ref + gτ·τ_ref
    (8.4) for "fb", + ct·τ_ref/D (A4.1) for "table"; ``theta`` rad, ``dtheta_ref`` rad/s,
    ``tau_ref`` N m (5 each), ``FP`` the plan (columns ``F_*``)."""
    for j in range(5):
        r = FP[j]
        D = r[F_DISP] * math.cos(theta[j]) if r[F_CYL] != 0.0 else r[F_DISP]
        w = dtheta_ref[j]
        tq = tau_ref[j]
        u = D * w / r[F_KV]
        if r[F_FB] != 0.0:
            u += r[F_GV] * w + r[F_GTAU] * tq
        elif r[F_TABLE] != 0.0 and D != 0.0:
            u += r[F_CT] * tq / D
        out[j] = u


def _pressure_steps(period: float, dt: float) -> int:
    """Physics steps per ``control.pressure_period`` (0: the period is off)."""
    if not period:
        return 0
    n = period / dt
    if not (n >= 1 and abs(n - round(n)) < 1e-9):
        raise ConfigError(f"control.pressure_period {period} s is not a whole multiple of the physics step {dt} s")
    return int(round(n))


class ServoController:
    """The five servo controllers of one preset, stepped by the engine.

    Call :meth:`set_error` every control period (positional loop) and :meth:`command` every
    physics step. ``physics_dt``, ``control_period``: s; their ratio must be whole. The state
    lives in one flat container, :attr:`state` (layout ``C_*``), updated in place by
    :func:`positional_update` and :func:`inner_command`.
    """

    def __init__(self, gains: list[ServoGains], hydraulics_params: HydraulicsParams, name: str = "custom",
                 physics_dt: float = 1e-3, control_period: float = 5e-3, params: ControlParams | None = None):
        self.name = name
        self._gains = list(gains)
        self.hyd = hydraulics_params
        self.params = params or ControlParams(preset=name if name in PRESET_NAMES else "fb-pi")
        self.dt = float(physics_dt)
        self.T = float(control_period)
        ratio = self.T / self.dt
        if not (ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise ConfigError(f"control period {self.T} s is not a whole multiple of the physics step {self.dt} s")
        inner = self.params.inner_period / self.dt
        if not (inner >= 1 and abs(inner - round(inner)) < 1e-9):
            raise ConfigError(f"control.inner_period {self.params.inner_period} s is not a whole multiple "
                              f"of the physics step {self.dt} s")
        self.n_inner = int(round(inner))
        self.n_pressure = _pressure_steps(self.params.pressure_period, self.dt)
        self._servos = [make_servo(hydraulics_params.servo_params(j)) for j in range(5)]
        # displacement per servo for the torque estimate τ̂ = Δp·D(θ) (7.37), without a method call
        self._is_cyl = [sv.kind == "cylinder" for sv in self._servos]
        self._disp = [sv.A * sv.a if cyl else sv.D for sv, cyl in zip(self._servos, self._is_cyl)]
        self.reset()

    @classmethod
    def from_preset(cls, name: str, hydraulics_params: HydraulicsParams | None = None,
                    arm_params: TR400Params | None = None, physics_dt: float = 1e-3,
                    control_period: float = 5e-3, params: ControlParams | None = None) -> "ServoController":
        """The controller of preset ``name`` (one of :data:`PRESET_NAMES`) for these models."""
        hyd = hydraulics_params or HydraulicsParams()
        arm = arm_params or TR400Params()
        return cls(preset_gains(str(name), hyd, arm), hyd, name=str(name), physics_dt=physics_dt,
                   control_period=control_period, params=params)

    @property
    def gains(self) -> tuple:
        """The five servos' gains (frozen :class:`ServoGains`); :meth:`set_gains` replaces one."""
        return tuple(self._gains)

    def set_gains(self, j: int, gains: ServoGains) -> None:
        """Replace servo ``j``'s gains (0-based); they act from the next :meth:`set_error`."""
        if not 0 <= int(j) < len(self._gains):
            raise ConfigError(f"servo {int(j) + 1}: there are {len(self._gains)} servos")
        self._gains[int(j)] = gains
        self._plan()

    # ---- state ----
    def reset(self, theta=None) -> None:
        """Zero the integrators and the previous errors; the valves start closed."""
        self.state = _jit.vector([0.0] * N_C)
        self._plan()

    def _plan(self) -> None:
        """The plans (:attr:`inner_plan`, :attr:`positional_plan`) from the current gains, rebuilt
        when a gain is replaced (gains are frozen: :meth:`set_gains` swaps them in), so a new gain
        takes effect at the next :meth:`set_error`."""
        gains = self._gains
        rows, pos = [], []
        for j, g in enumerate(gains):
            fb, table = g.kind == "fb", g.kind == "table"
            rows.append([1.0 if fb else 0.0, g.g_tau if fb else 0.0, g.g_v if fb else 0.0,
                         self._disp[j] if fb else 0.0, 1.0 if fb and self._is_cyl[j] else 0.0,
                         1.0 if table else 0.0, g.cp if table else 0.0, g.cd if table else 0.0,
                         g.ct * self.params.ct_scale if table else 0.0, 1.0 if table and j < 3 else 0.0])
            scaled = g.kind == "scaled"
            pos.append([1.0 if table else 0.0, g.ci, 1.0 if math.isfinite(g.Ti) else 0.0, g.Ti, g.kp,
                        1.0 if scaled else 0.0, g.scale if scaled else 0.0,
                        g.cp if table else g.kp * (g.scale if scaled else g.g_v)])
        rows.append([float(self.n_inner), float(self.n_pressure)] + [0.0] * (len(rows[0]) - 2))
        #: per servo the inner loop's constants (columns ``I_*``; row :data:`I_GLOBAL`: the inner
        #: loop's and the pressure period's steps) and the positional loop's (``Q_*``)
        self.inner_plan = _jit.table(rows)
        self.positional_plan = _jit.table(pos)
        #: per servo the feed-forward's constants (columns ``F_*``, :func:`valve_feedforward`)
        self.feedforward_plan = _jit.table(
            [[1.0 if self._is_cyl[j] else 0.0, self._disp[j], self._servos[j].params.kv,
              1.0 if g.kind == "fb" else 0.0, g.g_v, g.g_tau, 1.0 if g.kind == "table" and j < 3 else 0.0, g.ct]
             for j, g in enumerate(gains)])

    def set_error(self, e, u_ff=None) -> None:
        """New positional sample: joint errors ``e`` (5,) rad; optional valve feedforward (5,)
        (:func:`positional_update`)."""
        positional_update(_jit.operand(e), _ZERO5 if u_ff is None else _jit.operand(u_ff), self.state,
                          self.positional_plan, self.T, self.params.anti_windup)

    def command(self, theta, dtheta, p_meas) -> np.ndarray:
        """Valve commands (5,) in [−1, 1] for this physics step.

        ``theta`` (5,) rad, ``dtheta`` (5,) rad/s (joint sensors), ``p_meas`` (5, 2) Pa measured
        chamber pressures [p1, p2].
        """
        return np.array(self.command_list(theta, dtheta, p_meas))

    def command_list(self, theta, dtheta, p_meas) -> list:
        """:meth:`command` as a list of 5 floats (:func:`inner_command`)."""
        pm = _jit.vector([float(v) for pair in p_meas for v in pair])
        return list(inner_command(_five(theta), _five(dtheta), pm, 0, self.state, self.inner_plan))

    def last_command(self) -> list:
        """The commands of the last step, clipped to [−1, 1], as a list of 5 floats."""
        return _jit.floats(self.state, C_OUT, C_OUT + 5)

    def integrators(self) -> list:
        """The integrators' values now (5 floats; table: valve units, scaled/fb: rad s)."""
        return _jit.floats(self.state, C_I, C_I + 5)

    @property
    def needs_pressure_period(self) -> bool:
        """Whether ``control.pressure_period`` changes this controller's commands (a table servo
        with pressure feedback); :func:`inner_command` runs it in either form."""
        return bool(self.n_pressure) and any(g.kind == "table" and j < 3 and g.ct * self.params.ct_scale
                                             for j, g in enumerate(self.gains))

    def feedforward(self, theta, dtheta_ref, tau_ref=None) -> np.ndarray:
        """Valve feed-forward (5,) for following a joint trajectory (Fig. 2.4, "dynamic modification").

        The valve opening whose flow gives the reference rate, u = D(θ)·θ̇_ref/kv (A3.14),
        (A3.21), plus what the preset's own feedback would take away at zero error: the
        velocity feedback gv·θ̇_ref and the torque feedback gτ·τ_ref of (8.4) ("fb"), or
        ct·Δp_ref of (A4.1) ("table"). ``theta`` rad, ``dtheta_ref`` rad/s, ``tau_ref`` N m
        (the torque the reference motion needs, e.g. M(θ)·θ̈_ref; default 0).
        (:func:`valve_feedforward` with :attr:`feedforward_plan`.)
        """
        out = np.empty(5)
        valve_feedforward(_jit.operand(theta), _jit.operand(dtheta_ref),
                          _ZERO5 if tau_ref is None else _jit.operand(tau_ref),
                          self.feedforward_plan, out)
        return out

    # ---- figures ----
    def describe(self) -> dict:
        """Gains and derived figures per servo: (A4.3)–(A4.7) for the table, kp/Ti/gτ/gv for the rest.

        Keys: ``preset``, ``servos`` (list of 5 dicts with kind, cp, cd, ct, ci, kp [1/s],
        Ti [s, None for P], g_tau [1/(N m)], g_v [s], v_P [m/s], a_PI [m/s², None for P]).
        """
        E, T = self.params.E, T_EXPERIMENT
        servos = []
        for j, g in enumerate(self.gains):
            lin = self._servos[j].linearize(0.0)
            D0 = self._servos[j].geometry(0.0)[2]  # A·a·cos θ0 with θ0 = 0 (A4.7)
            d = {"kind": g.kind}
            if g.kind == "table":
                kp = g.cp / (T * g.cd + lin.kh / lin.ku)          # (A4.3)
                Ti = T * g.cp / g.ci if g.ci > 0 else None        # (A4.4)
                d.update(cp=g.cp, cd=g.cd, ct=g.ct, ci=g.ci, kp=kp, Ti=Ti,
                         g_tau=g.ct / D0, g_v=T * g.cd)           # (A4.5)-(A4.7)
            else:
                kp = g.kp
                Ti = g.Ti if math.isfinite(g.Ti) else None
                d.update(kp=kp, Ti=Ti, g_tau=g.g_tau, g_v=g.g_v, scale=g.scale)
            d["v_P"] = E * kp
            d["a_PI"] = E * kp / Ti if Ti else None
            servos.append(d)
        return {"preset": self.name, "control_period_s": self.T, "inner_period_s": self.n_inner * self.dt,
                "servos": servos}
