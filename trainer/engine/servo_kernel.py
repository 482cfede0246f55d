"""The 1 ms servo step as one compiled call: pressure sensors, servo controller, hydraulics, torques.

Compiled twin (Numba, :mod:`trainer.engine.jit`) of what :meth:`trainer.engine.session.Session.control_step`
does on every physics step between two PyBullet calls:

1. the pressure sensors: p_meas = p + noise (:meth:`ServoBank.measured_pressure_list`);
2. the joint sensors read the lever angle θ3 + τ3/ks (7.40);
3. the controller's inner loop (:meth:`ServoController.command_list`): "fb" (8.4)
   u = −gτ·Δp·D(θ) + gv·(v − θ̇) every ``n_inner`` steps, "table" (A4.1) with the measured Δp
   at the first step after a positional sample, "scaled" (8.2) held; + feed-forward; clipped;
4. the five linearised-implicit servo updates (:data:`robot_models.hydraulics._SERVO_UPDATE`:
   valve (A3.22), volumes and D (A3.3), (A3.14), flows (A3.16), (A3.17), (I − dt·J)·δp = dt·f
   of (A3.1), (A3.2), clamps) and τ = D·(p1 − p2) (A3.9);
5. the spring balance and the virtual-work map to the URDF's joint torques
   (:meth:`trainer.engine.sim.ArmSim.apply_torques`).

The Python objects (:class:`ServoBank`, :class:`ServoController`) stay the state's owners and the
models' source of truth: :class:`FastServoLoop` copies their state into one float64 array before a
control period's physics steps and back after them (:meth:`FastServoLoop.load_period`,
:meth:`FastServoLoop.store_period`, :meth:`FastServoLoop.flush`), so everything that runs between
periods (positional loop, supervision, telemetry, a recorded sample, a protective stop) sees the
objects as before. The twin is held
equal to the models — same floating-point operations in the same order, bit-identical runs — by
``tests/test_servo_kernel.py``. With ``TR400_JIT=0`` or without Numba the engine runs the models.
"""
from __future__ import annotations

import math

import numpy as np

from trainer.engine.jit import njit

# ---- layout of the state array S (float64) ----
P1, P2, X, V, TAU = 0, 5, 10, 15, 20          # hydraulics: chamber pressures (Pa), spool, spool rate, τ (N m)
UFB, VREF, HELD, E, EPREV, INTEG, UFF, UU = 25, 30, 35, 40, 45, 50, 55, 60  # controller (see ServoController.reset)
PM = 65                                       # out: measured pressures [p1, p2] per servo (Pa), 10 values
UOUT = 75                                     # out: the clipped valve commands (5)
K, FRESH, NK = 80, 81, 82                     # controller step count, fresh sample flag, noise row
PM_READY = 83                                 # 1: PM holds this step's readings already
N_STATE = 84

# ---- columns of the per-servo constants C[j] ----
(C_CYL, C_AREA, C_LEVER, C_HALF, C_DISP, C_VMIN, C_CS, C_PS, C_PMAX, C_PT, C_KL, C_BETA, C_IKS, C_VALVE,
 C_A11, C_A12, C_E1, C_A21, C_A22, C_E2,
 C_ISFB, C_GTAU, C_GV, C_AD, C_FBCYL, C_ISTAB, C_CP, C_CD, C_CT, C_USEDP) = range(30)
N_CONST = 30
# ---- the global constants: row GROW of C ----
GROW = 5
G_NINNER, G_DT, G_G2, G_G3, G_NOISE = range(5)


@njit
def servo_step(t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, S, C, NZ):
    """One physics step of the servos at rigid θ = (t1…t5) rad, θ̇ = (w1…w5) rad/s.

    Updates S in place (see the module docstring and the layout constants) and returns the five
    URDF joint torques (N m) to apply, spring balance included.
    """
    th = (t1, t2, t3, t4, t5)
    dth = (w1, w2, w3, w4, w5)
    # 1. pressure sensors (ServoBank.measured_pressure_list)
    if S[PM_READY] != 0.0:
        S[PM_READY] = 0.0
    elif C[GROW, G_NOISE] != 0.0:
        k = int(S[NK])
        S[NK] = k + 1
        for j in range(5):
            S[PM + 2 * j] = S[P1 + j] + NZ[k, j, 0]
            S[PM + 2 * j + 1] = S[P2 + j] + NZ[k, j, 1]
    else:
        for j in range(5):
            S[PM + 2 * j] = S[P1 + j]
            S[PM + 2 * j + 1] = S[P2 + j]
    # 2.-3. the controller (ServoController.command_list) on the joint sensors' angles (7.40)
    kc = int(S[K])
    S[K] = kc + 1
    if kc % int(C[GROW, G_NINNER]) == 0:
        for j in range(5):
            if C[j, C_ISFB] != 0.0:
                thm = th[j]
                if C[j, C_IKS] != 0.0:
                    thm = thm + S[TAU + j] * C[j, C_IKS]
                D = C[j, C_AD] * math.cos(thm) if C[j, C_FBCYL] != 0.0 else C[j, C_AD]
                tau = (S[PM + 2 * j] - S[PM + 2 * j + 1]) * D
                S[UFB + j] = -C[j, C_GTAU] * tau + C[j, C_GV] * (S[VREF + j] - dth[j])
    if S[FRESH] != 0.0:
        S[FRESH] = 0.0
        for j in range(5):
            if C[j, C_ISTAB] != 0.0:
                ej = S[E + j]
                if C[j, C_USEDP] != 0.0:
                    dp = S[PM + 2 * j] - S[PM + 2 * j + 1]
                    S[HELD + j] = (S[INTEG + j] + C[j, C_CP] * ej + C[j, C_CD] * (ej - S[EPREV + j])
                                   - C[j, C_CT] * dp)
                else:
                    S[HELD + j] = C[j, C_CP] * ej
    for j in range(5):
        u = (S[UFB + j] if C[j, C_ISFB] != 0.0 else S[HELD + j]) + S[UFF + j]
        S[UU + j] = u
        S[UOUT + j] = 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)
    # 4. the hydraulics (robot_models.hydraulics._SERVO_UPDATE, term for term)
    dt = C[GROW, G_DT]
    for j in range(5):
        x = S[UOUT + j]
        if x > 1.0:
            x = 1.0
        elif x < -1.0:
            x = -1.0
        if C[j, C_VALVE] != 0.0:
            x0 = S[X + j]
            v0 = S[V + j]
            S[V + j] = C[j, C_A21] * x0 + C[j, C_A22] * v0 + C[j, C_E2] * x
            x = C[j, C_A11] * x0 + C[j, C_A12] * v0 + C[j, C_E1] * x
            if x > 1.0:
                x = 1.0
                S[V + j] = 0.0
            elif x < -1.0:
                x = -1.0
                S[V + j] = 0.0
        S[X + j] = x
        p1 = S[P1 + j]
        p2 = S[P2 + j]
        iks = C[j, C_IKS]
        ta = th[j]
        if iks != 0.0:
            ta = th[j] + S[TAU + j] * iks
        vmin = C[j, C_VMIN]
        if C[j, C_CYL] != 0.0:
            d = C[j, C_LEVER] * math.sin(ta)
            V1 = C[j, C_AREA] * (C[j, C_HALF] + d)
            V2 = C[j, C_AREA] * (C[j, C_HALF] - d)
            D = C[j, C_DISP] * math.cos(ta)
        else:
            d = C[j, C_DISP] * ta
            V1 = C[j, C_HALF] + d
            V2 = C[j, C_HALF] - d
            D = C[j, C_DISP]
        if V1 < vmin:
            V1 = vmin
        if V2 < vmin:
            V2 = vmin
        ps = C[j, C_PS]
        pt = C[j, C_PT]
        kl = C[j, C_KL]
        c = C[j, C_CS] * x
        if x >= 0.0:
            r1 = ps - p1
            r2 = p2
        else:
            r1 = p1
            r2 = ps - p2
        s1 = (r1 if r1 > 0.0 else -r1) + pt
        s2 = (r2 if r2 > 0.0 else -r2) + pt
        i1 = 1.0 / math.sqrt(s1)
        i2 = 1.0 / math.sqrt(s2)
        ac = 0.5 * (c if c > 0.0 else -c)
        G1 = ac * (s1 + pt) * i1 / s1
        G2 = ac * (s2 + pt) * i2 / s2
        ql = kl * (p1 - p2)
        qm = D * dth[j]
        c1 = C[j, C_BETA] * dt / V1
        c2 = C[j, C_BETA] * dt / V2
        b1 = c1 * (c * r1 * i1 - ql - qm)
        b2 = c2 * (ql + qm - c * r2 * i2)
        H = kl
        if iks != 0.0:
            H = kl + D * D * iks / dt
        m11 = 1.0 + c1 * (G1 + H)
        m12 = c1 * H
        m21 = c2 * H
        m22 = 1.0 + c2 * (G2 + H)
        det = m11 * m22 - m12 * m21
        p1 += (m22 * b1 + m12 * b2) / det
        p2 += (m11 * b2 + m21 * b1) / det
        pmax = C[j, C_PMAX]
        if p1 < 0.0:
            p1 = 0.0
        elif p1 > pmax:
            p1 = pmax
        if p2 < 0.0:
            p2 = 0.0
        elif p2 > pmax:
            p2 = pmax
        S[P1 + j] = p1
        S[P2 + j] = p2
        S[TAU + j] = D * (p1 - p2)
    # 5. spring balance and virtual work (ArmSim.apply_torques)
    f1, f2, f3, f4, f5 = S[TAU], S[TAU + 1], S[TAU + 2], S[TAU + 3], S[TAU + 4]
    if C[GROW, G_G2] != 0.0 or C[GROW, G_G3] != 0.0:
        f2 -= C[GROW, G_G2] * math.sin(th[1])
        f3 -= C[GROW, G_G3] * math.cos(th[2])
    return f1, f2 + f3, f3, f4, f5


class FastServoLoop:
    """The compiled servo step bound to one session's bank, controller and arm.

    ``bank``: :class:`robot_models.hydraulics.ServoBank`; ``ctrl``:
    :class:`trainer.engine.control.ServoController`; ``sim``: :class:`trainer.engine.sim.ArmSim`; ``dt``: s.
    Per control period: :meth:`load_period`, the kernel per physics step
    (``kernel(θ…, θ̇…, S, C, NZ)``), :meth:`store_period`; :meth:`flush` before Python code
    steps the models.
    """

    kernel = staticmethod(servo_step)

    def __init__(self, bank, ctrl, sim, dt: float):
        self.bank, self.ctrl, self.sim, self.dt = bank, ctrl, sim, float(dt)
        self.S = np.zeros(N_STATE)
        self.C = np.zeros((6, N_CONST))
        self.NZ = np.zeros((1, 5, 2))
        self._key = None
        self._noise_list = None
        self.hidden = False  # True: S holds state the objects do not have yet (see flush)

    # ---- constants ----
    def _constants(self) -> None:
        """C (rows 0-4: the servos, row GROW: the globals) from the bank's servos, the controller's
        plan and the arm; rebuilt when the supply pressure or the plan changes."""
        bank, ctrl, sim = self.bank, self.ctrl, self.sim
        # the controller rebuilds its plan lists only when a gain is replaced: identity tells
        key = self._key
        if (key is not None and key[0] == bank._supply and key[1] is ctrl._fb_servos
                and key[2] is ctrl._table_servos and key[3] is ctrl._is_fb and key[4] == ctrl.n_inner):
            return
        self._key = (bank._supply, ctrl._fb_servos, ctrl._table_servos, ctrl._is_fb, ctrl.n_inner)
        C = np.zeros((6, N_CONST))
        for j, s in enumerate(bank.servos):
            r = C[j]
            if s.kind == "cylinder":
                # the template's constants: A·(L/2 ± a sin θa), (A·a)·cos θa
                r[C_CYL], r[C_AREA], r[C_LEVER], r[C_HALF], r[C_DISP] = 1.0, s.A, s.a, s.half, s.A * s.a
            else:
                r[C_CYL], r[C_HALF], r[C_DISP] = 0.0, s.half, s.D
            r[C_VMIN], r[C_CS], r[C_PT], r[C_KL], r[C_BETA] = s.v_min, s.c_scale, s.pt, s.k_leak, s.beta
            r[C_PS] = min(bank._supply, s.ps)   # _compile_update(supply=…): the flows see the supply now
            r[C_PMAX] = s.ps                    # the clamps stay at the nominal ps (relief valve)
            r[C_IKS] = bank.inv_ks[j]
            r[C_VALVE] = 1.0 if s.params.valve_dynamics else 0.0
            r[C_A11:C_E2 + 1] = bank._valve(j, self.dt)
        for j, g_tau, g_v, ad, cyl in ctrl._fb_servos:
            C[j, C_ISFB], C[j, C_GTAU], C[j, C_GV], C[j, C_AD], C[j, C_FBCYL] = 1.0, g_tau, g_v, ad, float(cyl)
        for j, cp, cd, ct, uses_dp in ctrl._table_servos:
            C[j, C_ISTAB], C[j, C_CP], C[j, C_CD], C[j, C_CT], C[j, C_USEDP] = 1.0, cp, cd, ct, float(uses_dp)
        for j, fb in enumerate(ctrl._is_fb):
            if fb and C[j, C_ISFB] == 0.0:
                raise AssertionError("controller plan: an inner-loop servo without its gains")
        G = C[GROW]
        G[G_NINNER], G[G_DT] = ctrl.n_inner, self.dt
        if sim.spring_balance and sim.gravity:
            G[G_G2], G[G_G3] = sim._g2, sim._g3
        G[G_NOISE] = 1.0 if bank.params.pressure_noise_std > 0 else 0.0
        self.C = C

    # ---- noise ----
    def refill_noise(self, rng) -> int:
        """Make the bank's pressure-noise block current for ``rng`` (drawing a new one exactly when
        :meth:`ServoBank.measured_pressure_list` would); returns the rows left in it."""
        bank = self.bank
        if bank.params.pressure_noise_std <= 0:
            return 1 << 30
        if bank._noise is None or bank._noise_rng is not rng or bank._noise_k >= len(bank._noise):
            bank._draw_noise(rng)
        if bank._noise is not self._noise_list:
            self._noise_list = self.NZ = bank._noise
        return len(bank._noise) - bank._noise_k

    def sync_noise(self, rng) -> int:
        """:meth:`refill_noise` while S holds the noise row (during a period's steps, or between
        periods while hidden): the row goes to the bank, a new block is drawn if it is used up,
        and S follows; returns the rows left."""
        bank = self.bank
        bank._noise_k = int(self.S[NK])
        left = self.refill_noise(rng)
        self.S[NK] = bank._noise_k
        return left

    # ---- state in and out ----
    # Between two periods the Python side reads the pressures, torques and commands (supervision,
    # telemetry, the positional loop) and writes the positional loop's results (set_error). Only
    # those cross every period (load_period / store_period, ~30 values each way); the rest — spools,
    # inner-loop commands, the step count, the noise row — stay in S ("hidden") until Python code
    # is about to step the models itself (a protective stop, faults, probes): flush() first. A
    # recorded sample needs only the pressures, torques and noise row (store_pressures).
    def load(self) -> None:
        """Copy all of the bank's and the controller's state into S."""
        self._constants()
        b, c = self.bank, self.ctrl
        self.S[:] = [*b._p1, *b._p2, *b._x, *b._v, *b._tau, *c._u_fb, *c._v, *c._held, *c._e, *c._e_prev,
                     *c._i, *c._uff, *c._u, *([0.0] * 15), float(c._k), 1.0 if c._fresh else 0.0,
                     float(b._noise_k), 0.0]
        self.hidden = False

    def load_period(self) -> None:
        """Before a period's steps: the positional loop's new state (set_error) into S; all of it
        if Python code has stepped the models since the last :meth:`store_period`."""
        if not self.hidden:
            self.load()
            return
        self._constants()
        c = self.ctrl
        # VREF … UFF are contiguous: v, held, e, e_prev, i, uff
        self.S[VREF:UU] = [*c._v, *c._held, *c._e, *c._e_prev, *c._i, *c._uff]
        self.S[FRESH] = 1.0 if c._fresh else 0.0

    def store_period(self) -> tuple[list, list]:
        """After a period's steps: pressures, torques and commands into the objects (the hidden
        rest stays in S); returns (p_meas as 5 pairs, clipped u)."""
        s = self.S.tolist()
        b, c = self.bank, self.ctrl
        b._p1[:], b._p2[:], b._tau[:], c._u[:] = s[0:5], s[5:10], s[20:25], s[60:65]
        c._held[:], c._fresh = s[35:40], s[FRESH] != 0.0
        self.hidden = True
        pm = s[PM:PM + 10]
        return [pm[0:2], pm[2:4], pm[4:6], pm[6:8], pm[8:10]], s[UOUT:UOUT + 5]

    def flush(self) -> None:
        """All of S into the objects (before Python code steps the models)."""
        s = self.S.tolist()
        b, c = self.bank, self.ctrl
        b._p1[:], b._p2[:], b._x[:], b._v[:], b._tau[:] = s[0:5], s[5:10], s[10:15], s[15:20], s[20:25]
        c._u_fb[:], c._v[:], c._held[:], c._e[:], c._e_prev[:] = s[25:30], s[30:35], s[35:40], s[40:45], s[45:50]
        c._i[:], c._uff[:], c._u[:] = s[50:55], s[55:60], s[60:65]
        c._k, c._fresh, b._noise_k = int(s[K]), s[FRESH] != 0.0, int(s[NK])
        self.hidden = False

    def store_pressures(self) -> None:
        """Mid-period: the chamber pressures, torques and noise row into the bank (a recorded
        sample reads them and takes this step's pressure readings through the bank)."""
        s = self.S.tolist()
        b = self.bank
        b._p1[:], b._p2[:], b._tau[:], b._noise_k = s[0:5], s[5:10], s[20:25], int(s[NK])
        self.hidden = True

    def set_measured_pressures(self, p_meas) -> None:
        """This step's pressure readings, taken by the bank (a recorded sample needs them before the
        step): the next kernel call uses them instead of reading the sensors itself."""
        (a0, b0), (a1, b1), (a2, b2), (a3, b3), (a4, b4) = p_meas
        self.S[PM:PM + 10] = [a0, b0, a1, b1, a2, b2, a3, b3, a4, b4]
        self.S[PM_READY] = 1.0


def make_fast_servo_loop(bank, ctrl, sim, dt: float, enabled: bool | None = None) -> FastServoLoop | None:
    """A :class:`FastServoLoop` if compiled kernels are on (``enabled``: None → :func:`trainer.engine.jit.enabled`)
    and the controller is the plain :class:`~trainer.engine.control.ServoController`; else None."""
    from trainer.engine import jit
    from trainer.engine.control import ServoController

    if enabled is None:
        enabled = jit.enabled()
    if not enabled or type(ctrl) is not ServoController:
        return None
    return FastServoLoop(bank, ctrl, sim, dt)


__all__ = ["FastServoLoop", "make_fast_servo_loop", "servo_step"]
