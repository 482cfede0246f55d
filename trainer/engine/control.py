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

from robot_models import servo_linear
from robot_models.hydraulics import HydraulicsParams, make_servo
from robot_models.tr400 import TR400Params

from trainer.errors import ConfigError

PRESET_NAMES = ("1", "2", "3", "4", "5", "6", "zn-p", "zn-pi", "fb-p", "fb-pi")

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


@dataclass
class ControlParams:
    """The servo-controller section of the configuration."""

    preset: str = "fb-pi"        # one of PRESET_NAMES (Table A4.1 "1".."6", zn-p, zn-pi, fb-p, fb-pi)
    inner_period: float = 1e-3   # s, period of the inner (pressure, velocity) loops of fb-* presets (DESIGN 4.5)
    anti_windup: bool = True     # conditional integration while the valve saturates
    E: float = 0.01              # m, sensor range E of (5.14) used for v_P, a_PI (Section 5.2)
    playback_period: float = 1e-3  # s, joint-space positional loop in playback (assumption: no Jacobian or
                                   # sensor to wait for; Table A4.1 presets keep their 5 ms; see playback_run)
    pressure_period: float = 0.0   # s, Table A4.1 presets: Δp re-read and u re-set every pressure_period
                                   # between positional samples (A4.1: "a cycle time of 0.5 ms is easily
                                   # obtained"); 0 = only at the positional sample (the literal reading)
    ct_scale: float = 1.0          # -, the unit in which Table A4.1's ct acts: ct·ct_scale per Pa of Δp (A4.1),
                                   # (A4.5); 1 = the printed Pa⁻¹ (identified set: see trainer/parameter_sets)

    def validate(self) -> None:
        if self.preset not in PRESET_NAMES:
            raise ValueError(f"unknown preset {self.preset!r} (known: {', '.join(PRESET_NAMES)})")
        if not self.inner_period > 0:
            raise ValueError("inner_period must be positive")
        if not self.playback_period > 0:
            raise ValueError("playback_period must be positive")
        if not self.E > 0:
            raise ValueError("E must be positive")
        if self.pressure_period < 0:
            raise ValueError("pressure_period must not be negative (0: at the positional sample)")
        if not self.ct_scale >= 0:
            raise ValueError("ct_scale must not be negative")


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
                          f"({exc}); check the --set values") from None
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
#: models' loop equations thousands of times (~30 ms), and a sweep or a test suite asks again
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
    physics step. ``physics_dt``, ``control_period``: s; their ratio must be whole.
    """

    def __init__(self, gains: list[ServoGains], hydraulics_params: HydraulicsParams, name: str = "custom",
                 physics_dt: float = 1e-3, control_period: float = 5e-3, params: ControlParams | None = None):
        self.name = name
        self.gains = gains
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

    def set_gains(self, j: int, gains: ServoGains) -> None:
        """Replace servo ``j``'s gains (0-based); they act from the next :meth:`set_error`."""
        if not 0 <= int(j) < len(self.gains):
            raise ConfigError(f"servo {int(j) + 1}: there are {len(self.gains)} servos")
        self.gains[int(j)] = gains
        self._plan()

    # ---- state ----
    def reset(self, theta=None) -> None:
        """Zero the integrators and the previous errors; the valves start closed."""
        self._e = [0.0] * 5
        self._e_prev = [0.0] * 5
        self._i = [0.0] * 5          # table: i(k) (valve units); scaled/fb: ∫e dt (rad s)
        self._uff = [0.0] * 5
        self._fresh = False
        self._held = [0.0] * 5       # table/scaled: the command held over the period
        self._v = [0.0] * 5          # fb: velocity reference (rad/s)
        self._u = [0.0] * 5          # last command (before clipping)
        self._u_fb = [0.0] * 5       # fb: inner-loop command held between inner updates
        self._k = 0
        self._plan()

    def _plan(self) -> None:
        """Per-period and per-step constants from the current gains, rebuilt when a gain is
        replaced (gains are frozen: :meth:`set_gains` swaps them in), so a new
        gain takes effect at the next :meth:`set_error`.

        ``_fb_servos``: (j, gτ, gv, A·a or D, is cylinder) of the "fb" servos (8.4);
        ``_table_servos``: (j, cp, cd, ct, uses Δp) of the "table" servos (A4.1);
        ``_is_fb``: per servo, whether its command is the inner loop's; ``_pos_plan``: per servo
        (j, is table, ci, integrates, Ti, kp, scale or None, proportional gain for anti-windup).
        """
        gains = self.gains
        self._planned = list(gains)
        self._fb_servos = [(j, g.g_tau, g.g_v, self._disp[j], self._is_cyl[j])
                           for j, g in enumerate(gains) if g.kind == "fb"]
        cts = self.params.ct_scale
        self._table_servos = [(j, g.cp, g.cd, g.ct * cts, j < 3) for j, g in enumerate(gains) if g.kind == "table"]
        self._is_fb = [g.kind == "fb" for g in gains]
        self._pos_plan = [(j, g.kind == "table", g.ci, math.isfinite(g.Ti), g.Ti, g.kp,
                           g.scale if g.kind == "scaled" else None,
                           g.cp if g.kind == "table" else g.kp * (g.scale if g.kind == "scaled" else g.g_v))
                          for j, g in enumerate(gains)]

    def set_error(self, e, u_ff=None) -> None:
        """New positional sample: joint errors ``e`` (5,) rad; optional valve feedforward (5,).

        Integrators and the positional loop's output: table i(k) += ci·e (A4.1); scaled/fb
        ∫e += e·T, v = kp·(e + ∫e/Ti), scaled held = (kh/ku)·v (8.2). Anti-windup: no integration
        while the valve is saturated in the direction e pushes, nor while the proportional part
        alone would saturate it (integrator separation).
        """
        ee = [float(v) for v in e]
        self._e_prev = self._e
        self._e = ee
        self._uff = [0.0] * 5 if u_ff is None else [float(v) for v in u_ff]
        planned = self._planned
        gains = self.gains
        if (gains[0] is not planned[0] or gains[1] is not planned[1] or gains[2] is not planned[2]
                or gains[3] is not planned[3] or gains[4] is not planned[4]):
            self._plan()
        T, integ, uu, anti_windup = self.T, self._i, self._u, self.params.anti_windup
        for j, table, ci, integrates, Ti, kp, scale, p_gain in self._pos_plan:
            ej = ee[j]
            if anti_windup:
                u = uu[j]
                hold = (u >= 1.0 and ej > 0) or (u <= -1.0 and ej < 0) or abs(p_gain * ej) >= 1.0
            else:
                hold = False
            if table:
                if not hold:
                    integ[j] += ci * ej
            else:
                if integrates and not hold:
                    integ[j] += ej * T
                v = kp * (ej + (integ[j] / Ti if integrates else 0.0))
                self._v[j] = v
                if scale is not None:
                    self._held[j] = scale * v
        self._fresh = True

    def command(self, theta, dtheta, p_meas) -> np.ndarray:
        """Valve commands (5,) in [−1, 1] for this physics step.

        ``theta`` (5,) rad, ``dtheta`` (5,) rad/s (joint sensors), ``p_meas`` (5, 2) Pa measured
        chamber pressures [p1, p2].
        """
        return np.array(self.command_list([float(v) for v in theta], [float(v) for v in dtheta],
                                          [[float(pj[0]), float(pj[1])] for pj in p_meas]))

    def command_list(self, theta: list, dtheta: list, p_meas) -> list:
        """:meth:`command` on plain floats: ``theta``, ``dtheta`` lists of 5 floats, ``p_meas``
        5 pairs [p1, p2] (Pa); returns a list of 5 floats. The engine's per-step call.

        "fb" (8.4): u = −gτ·τ̂ + gv·(v − θ̇) with τ̂ = Δp·D(θ) (7.37), D = A·a·cos θ (A3.14) or the
        vane's D, every ``n_inner`` steps; "table" (A4.1) and "scaled" (8.2): the command
        computed at the positional sample, held. Then + feed-forward, clipped to [−1, 1].
        """
        k = self._k
        self._k = k + 1
        u_fb = self._u_fb
        if k % self.n_inner == 0:
            v = self._v
            cos = math.cos
            for j, g_tau, g_v, ad, cyl in self._fb_servos:
                pj = p_meas[j]
                D = ad * cos(theta[j]) if cyl else ad
                tau = (pj[0] - pj[1]) * D
                u_fb[j] = -g_tau * tau + g_v * (v[j] - dtheta[j])
        held = self._held
        if self.n_pressure and not self._fresh and k % self.n_pressure == 0:
            self._table_pressure_update(p_meas)
        if self._fresh:
            self._fresh = False
            e, e_prev, integ = self._e, self._e_prev, self._i
            for j, cp, cd, ct, uses_dp in self._table_servos:
                if uses_dp:
                    dp = p_meas[j][0] - p_meas[j][1]
                    ej = e[j]
                    held[j] = (integ[j] + cp * ej + cd * (ej - e_prev[j]) - ct * dp)
                else:
                    held[j] = cp * e[j]
        uu, uff, is_fb = self._u, self._uff, self._is_fb
        out = [0.0] * 5
        for j in range(5):
            u = (u_fb[j] if is_fb[j] else held[j]) + uff[j]
            uu[j] = u
            out[j] = 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)
        return out

    @property
    def needs_pressure_period(self) -> bool:
        """Whether ``control.pressure_period`` changes this controller's commands (a table servo
        with pressure feedback): the compiled servo step lacks it, such runs take the Python one."""
        return bool(self.n_pressure) and any(uses_dp and ct for _, _, _, ct, uses_dp in self._table_servos)

    def _table_pressure_update(self, p_meas) -> None:
        """Between positional samples: the table servos' command (A4.1) with the errors of the
        last sample and this step's Δp (``control.pressure_period``, the 0.5 ms cycle of A4.1)."""
        held, e, e_prev, integ = self._held, self._e, self._e_prev, self._i
        for j, cp, cd, ct, uses_dp in self._table_servos:
            if uses_dp and ct:
                ej = e[j]
                held[j] = integ[j] + cp * ej + cd * (ej - e_prev[j]) - ct * (p_meas[j][0] - p_meas[j][1])

    def feedforward(self, theta, dtheta_ref, tau_ref=None) -> np.ndarray:
        """Valve feed-forward (5,) for following a joint trajectory (Fig. 2.4, "dynamic modification").

        The valve opening whose flow gives the reference rate, u = D(θ)·θ̇_ref/kv (A3.14),
        (A3.21), plus what the preset's own feedback would take away at zero error: the
        velocity feedback gv·θ̇_ref and the torque feedback gτ·τ_ref of (8.4) ("fb"), or
        ct·Δp_ref of (A4.1) ("table"). ``theta`` rad, ``dtheta_ref`` rad/s, ``tau_ref`` N m
        (the torque the reference motion needs, e.g. M(θ)·θ̈_ref; default 0).
        """
        out = np.zeros(5)
        # plain floats: this runs every 1 ms step of a playback
        th = theta.tolist() if isinstance(theta, np.ndarray) else [float(v) for v in theta]
        wr = dtheta_ref.tolist() if isinstance(dtheta_ref, np.ndarray) else [float(v) for v in dtheta_ref]
        tr = ([0.0] * 5 if tau_ref is None else
              tau_ref.tolist() if isinstance(tau_ref, np.ndarray) else [float(v) for v in tau_ref])
        cos, disp, is_cyl = math.cos, self._disp, self._is_cyl
        for j, g in enumerate(self.gains):
            sv = self._servos[j]
            D = disp[j] * cos(th[j]) if is_cyl[j] else disp[j]  # D(θ) of the servo's geometry (A3.14)
            w = wr[j]
            tq = tr[j]
            u = D * w / sv.params.kv
            if g.kind == "fb":
                u += g.g_v * w + g.g_tau * tq
            elif g.kind == "table" and j < 3 and D:
                u += g.ct * tq / D
            out[j] = u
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
