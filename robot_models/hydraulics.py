"""Hydraulic servos of the TR400 (Dessen 1988, Appendix A3, Section 7.2).

Joints 2 and 3: a linear cylinder through a lever (Fig. 7.2); joints 1, 4 and 5: single-vane
rotary actuators (same structure, a vane displacement instead of A·a; constants are
assumptions). Each servo has two chamber pressures p1, p2 as state (A3.1), (A3.2):

    ṗ1 = β/V1 · ( q1 − kλ(p1 − p2) − D·θ̇a)        V1 = A(L/2 + a sin θa)   (A3.3)
    ṗ2 = β/V2 · (−q2 + kλ(p1 − p2) + D·θ̇a)        V2 = A(L/2 − a sin θa)
    τ  = D·(p1 − p2),   D = A·a·cos θa                                    (A3.9), (A3.14)

with square-root orifice flow of a 4-way spool valve from supply ps to tank (0 Pa)
(A3.16), (A3.17), scaled so that at p1 = p2 = ps/2 the flow is q = kv·x (A3.20), (A3.21);
x is the spool position, = u clipped to [−1, 1], or the output of the optional second-order
valve dynamics (A3.22). Pressures are clamped to [0, ps] (cavitation, relief).

Link 3's elasticity (7.29), (7.33), (7.40): the quasi-static deflection q3 = τ3/ks. The
PyBullet arm is rigid and its θ3 is the angle q2 of link 3's neutral axis — the angle the
tool follows (7.46), (7.49). The lever of servo 3 sits at the *actuator angle*
``θa3 = θ3 + τ3/ks`` (7.40); that is what the cylinder geometry and the chamber flows use,
and what a joint-angle sensor on servo 3 reads. The tool's orientation additionally turns by
δ1 = −τ3/ks about x of system 3 (A2.14, :func:`tip_rotation`). The engine applies τ to the
rigid θ3 as usual; nothing else is needed for (7.33) to hold.

Integration (DESIGN.md 4.5): one linearised-implicit (Rosenbrock-Euler) step per physics
step: δp = (I − dt·J)⁻¹·dt·f(p) with the 2×2 Jacobian J of the pressure equations, including
the spool flows' pressure dependence and, for servo 3, the elastic term through τ. Stable
at dt = 1 ms where explicit Euler is not. The step is written once, as functions over floats
and flat containers (:func:`servo_update`, :func:`bank_update`, :func:`pressure_readings`,
:func:`chamber_geometry`), compiled by Numba or run as Python (:mod:`robot_models._jit`);
:class:`ServoBank` holds the state and hands its parameters to them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from robot_models import _jit
from robot_models._jit import jit

#: Joint index (0-based) of the servo driving link 3 (elastic, (7.29)).
ELASTIC_SERVO = 2


@dataclass
class CylinderParams:
    """Translational actuator + 4-way valve of joints 2 and 3 (A3.3 unless said otherwise)."""

    beta: float = 1e9            # Pa, oil bulk modulus (A3.3)
    L: float = 0.33              # m, cylinder length, LA = V1 + V2 (A3.3)
    A: float = 10e-4             # m^2, piston area, 10 cm^2 (A3.3)
    k_leak: float = 1e-11        # m^3/(s Pa), leakage kλ, 1 ml/s/bar (A3.3), (A3.5)
    a: float = 0.17              # m, lever arm, d = a sin θ (A3.3), (A3.14)
    kv: float = 333e-6           # m^3/s, valve flow at |u| = 1, p1 = p2 = ps/2: 20 l/min (A3.3), (A3.21)
    ps: float = 7e6              # Pa, supply pressure; tank 0 Pa (assumption: not in the dissertation)
    valve_dynamics: bool = False  # second-order spool dynamics (A3.22); off as in Section 7.2
    omega_v: float = 1000.0      # rad/s, valve bandwidth ωv (A3.22)
    zeta_v: float = 0.7          # -, valve damping (assumption: (A3.22) prints none)
    p_transition: float = 1e4    # Pa, laminar region of the orifice near zero drop (assumption, numerics)
    min_volume_frac: float = 0.02  # -, smallest chamber volume / (A·L): dead volume (assumption)

    def validate(self) -> None:
        for name in ("beta", "L", "A", "a", "kv", "ps", "omega_v", "p_transition"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if self.k_leak < 0 or self.zeta_v < 0:
            raise ValueError("k_leak and zeta_v must not be negative")


@dataclass
class VaneParams:
    """Single-vane rotary actuator + valve (joints 1, 4, 5). All values are assumptions.

    Chosen so that the vane servos have bandwidths and flow-limited speeds of the same order
    as the cylinders (kt ≈ 100 s⁻¹, speed kv/D ≈ 2.8–3 rad/s) and torques that move the
    arm: D·ps ≈ 840 N·m for the turret, 14 N·m for the wrist.
    """

    D: float = 1.2e-4            # m^3/rad, vane displacement, τ = D (p1 − p2) (assumption)
    V_total: float = 4.4e-4      # m^3, both chambers together, at mid-stroke V1 = V2 = V_total/2 (assumption)
    k_leak: float = 1.1e-11      # m^3/(s Pa), leakage across the vane (assumption)
    kv: float = 333e-6           # m^3/s, valve flow at |u| = 1, p = ps/2 (assumption: as A3.3)
    beta: float = 1e9            # Pa, bulk modulus (A3.3)
    ps: float = 7e6              # Pa, supply pressure (assumption)
    valve_dynamics: bool = False  # (A3.22)
    omega_v: float = 1000.0      # rad/s (A3.22)
    zeta_v: float = 0.7          # - (assumption)
    p_transition: float = 1e4    # Pa (assumption, numerics)
    min_volume_frac: float = 0.02  # - (assumption)

    def validate(self) -> None:
        for name in ("D", "V_total", "kv", "beta", "ps", "omega_v", "p_transition"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if self.k_leak < 0:
            raise ValueError("k_leak must not be negative")


def _wrist_vane() -> VaneParams:
    # Wrist joints 4, 5 (J ≈ 0.01–0.02 kg m²): small vane, ±2 rad stroke (assumptions).
    return VaneParams(D=2e-6, V_total=1e-5, k_leak=2.5e-13, kv=6e-6)


#: Parameter sets selectable with ``hydraulics.parameters``.
PARAMETER_SETS = ("printed",)


@dataclass
class HydraulicsParams:
    """The hydraulics section of the configuration: all five servos.

    ``beta``, ``ps``, ``valve_dynamics`` and ``k_leak_scale`` are top-level and apply to every
    servo (so ``--set hydraulics.beta=5e8`` changes the oil everywhere); the per-servo
    sections hold geometry and valve sizes. :meth:`servo_params` gives the effective
    parameters of one servo.
    """

    parameters: str = "printed"   # parameter set: "printed" = the dissertation's A3.3 constants
    beta: float = 1e9             # Pa, oil bulk modulus of every servo (A3.3)
    ps: float = 7e6               # Pa, supply pressure (assumption)
    k_leak_scale: float = 1.0     # -, multiplies every servo's leakage kλ (1 = A3.3)
    valve_dynamics: bool = False  # second-order valve dynamics on every servo (A3.22)
    omega_v: float = 1000.0       # rad/s, valve bandwidth (A3.22)
    link3_elastic: bool = True    # link 3 quasi-static deflection τ3/ks in servo 3 (7.29), (7.33)
    pressure_noise_std: float = 1e4  # Pa, std of each chamber-pressure measurement (assumption: 0.1 bar)
    cylinder: CylinderParams = field(default_factory=CylinderParams)   # joints 2, 3 (A3.3)
    vane1: VaneParams = field(default_factory=VaneParams)              # joint 1 (assumption)
    vane_wrist: VaneParams = field(default_factory=_wrist_vane)        # joints 4, 5 (assumption)

    def validate(self) -> None:
        if self.parameters not in PARAMETER_SETS:
            raise ValueError(f"unknown parameter set {self.parameters!r} (known: {', '.join(PARAMETER_SETS)})")
        for name in ("beta", "ps", "omega_v"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if self.k_leak_scale < 0 or self.pressure_noise_std < 0:
            raise ValueError("k_leak_scale and pressure_noise_std must not be negative")
        self.cylinder.validate()
        self.vane1.validate()
        self.vane_wrist.validate()

    def servo_params(self, joint: int) -> CylinderParams | VaneParams:
        """Effective parameters of servo ``joint`` (0-based) with the top-level values applied."""
        base = self.cylinder if joint in (1, 2) else (self.vane1 if joint == 0 else self.vane_wrist)
        return replace(base, beta=self.beta, ps=self.ps, k_leak=base.k_leak * self.k_leak_scale,
                       valve_dynamics=self.valve_dynamics, omega_v=self.omega_v)


@dataclass(frozen=True)
class Linearization:
    """Coefficients of (A3.15)/(7.30): τ̇ = −kt τ − kh θ̇ + kq q = −kt τ − kh θ̇ + ku u (SI)."""

    kt: float   # 1/s
    kh: float   # N m/rad (per rad/s of θ̇: N m s/rad /s)
    kq: float   # N m/m^3
    ku: float   # N m/s, = kq·kv
    theta0: float  # rad, the workpoint

    def __getitem__(self, key):
        return getattr(self, key)


# ---------------------------------------------------------------- the per-step equations
# A servo's constants, one flat row (ServoBank.step_constants, _Servo.k): geometry, valve, oil,
# the elastic link and the exact ZOH discretisation of the valve dynamics (A3.22).
(K_CYL, K_AREA, K_LEVER, K_HALF, K_DISP, K_VMIN, K_CS, K_PS, K_PMAX, K_PT, K_KL, K_BETA, K_IKS, K_VALVE,
 K_A11, K_A12, K_E1, K_A21, K_A22, K_E2) = range(20)
N_K = 20

# The bank's state, one flat container (ServoBank.state): chamber pressures p1, p2 (Pa), spool
# x and its rate, torque τ (N m) per servo; this step's pressure readings [p1, p2] per servo
# (Pa); the row of the pressure-noise block the next reading takes.
S_P1, S_P2, S_X, S_V, S_TAU, S_PM, S_NK = 0, 5, 10, 15, 20, 25, 35
N_S = 36


@jit
def chamber_geometry(theta, k):
    """(V1, V2 in m^3, D in m^3/rad) at actuator angle θ (rad) of the servo with constants ``k``.

    Cylinder through a lever (A3.3), (A3.14): V1,2 = A·(L/2 ± a sin θ), D = A·a·cos θ; vane
    (assumption): V1,2 = V/2 ± D θ. Never below the dead volume.
    """
    if k[K_CYL] != 0.0:
        d = k[K_LEVER] * math.sin(theta)
        V1 = k[K_AREA] * (k[K_HALF] + d)
        V2 = k[K_AREA] * (k[K_HALF] - d)
        D = k[K_DISP] * math.cos(theta)
    else:
        d = k[K_DISP] * theta
        V1 = k[K_HALF] + d
        V2 = k[K_HALF] - d
        D = k[K_DISP]
    vmin = k[K_VMIN]
    if V1 < vmin:
        V1 = vmin
    if V2 < vmin:
        V2 = vmin
    return V1, V2, D


@jit
def spool_update(u, x, v, k):
    """The spool's (x, ẋ) after one step for the valve command ``u`` (clipped to [−1, 1]): x = u, or
    with the valve dynamics on, the exact ZOH step of (A3.22) (``k``'s discretisation), stopped
    at the spool's ends."""
    xc = u
    if xc > 1.0:
        xc = 1.0
    elif xc < -1.0:
        xc = -1.0
    if k[K_VALVE] == 0.0:
        return xc, v
    v_new = k[K_A21] * x + k[K_A22] * v + k[K_E2] * xc
    x = k[K_A11] * x + k[K_A12] * v + k[K_E1] * xc
    if x > 1.0:
        return 1.0, 0.0
    if x < -1.0:
        return -1.0, 0.0
    return x, v_new


@jit
def servo_update(u, theta, dtheta, dt, p1, p2, x, v, tau, k):
    """One servo's linearised-implicit step of ``dt`` s; returns the new (p1, p2, x, v, τ).

    ``u``: valve command (clipped to [−1, 1]); ``theta``, ``dtheta``: rigid joint angle (rad)
    and rate (rad/s); ``p1``, ``p2`` (Pa), spool ``x``, its rate ``v``, torque ``tau`` (N m):
    the state before the step; ``k``: the servo's constants row.

    Spool (:func:`spool_update`); V1, V2, D at θa = θ + τ/ks (7.40); flows (A3.16), (A3.17) with
    G = ∓∂q/∂p; f = ṗ of (A3.1), (A3.2); (I − dt·J)·δp = dt·f, servo 3's elastic term in J
    through τ̇/ks; clamp to [0, ps] (cavitation, relief); τ = D·(p1 − p2) (A3.9).
    """
    x, v = spool_update(u, x, v, k)
    iks = k[K_IKS]
    ta = theta
    if iks != 0.0:
        ta = theta + tau * iks
    V1, V2, D = chamber_geometry(ta, k)
    ps = k[K_PS]
    pt = k[K_PT]
    kl = k[K_KL]
    c = k[K_CS] * x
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
    qm = D * dtheta
    c1 = k[K_BETA] * dt / V1
    c2 = k[K_BETA] * dt / V2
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
    pmax = k[K_PMAX]
    if p1 < 0.0:
        p1 = 0.0
    elif p1 > pmax:
        p1 = pmax
    if p2 < 0.0:
        p2 = 0.0
    elif p2 > pmax:
        p2 = pmax
    return p1, p2, x, v, D * (p1 - p2)


@jit
def bank_update(u, theta, dtheta, dt, S, K):
    """The five servos' step (:func:`servo_update`) on the bank's state ``S`` in place.

    ``u``, ``theta``, ``dtheta``: 5 valve commands, rigid joint angles (rad), rates (rad/s);
    ``K``: the five constants rows.
    """
    for j in range(5):
        p1, p2, x, v, tau = servo_update(u[j], theta[j], dtheta[j], dt, S[S_P1 + j], S[S_P2 + j],
                                         S[S_X + j], S[S_V + j], S[S_TAU + j], K[j])
        S[S_P1 + j] = p1
        S[S_P2 + j] = p2
        S[S_X + j] = x
        S[S_V + j] = v
        S[S_TAU + j] = tau


@jit
def pressure_readings(S, NZ, noisy):
    """The pressure sensors: this step's readings p + noise into ``S`` (the PM slots), Pa.

    ``NZ``: the noise block, one row of 10 per step ([p1, p2] per servo), its next row at S's
    NK slot; ``noisy``: False reads the pressures as they are.
    """
    if noisy:
        n = int(S[S_NK])
        S[S_NK] = n + 1
        row = NZ[n]
        for j in range(5):
            S[S_PM + 2 * j] = S[S_P1 + j] + row[2 * j]
            S[S_PM + 2 * j + 1] = S[S_P2 + j] + row[2 * j + 1]
    else:
        for j in range(5):
            S[S_PM + 2 * j] = S[S_P1 + j]
            S[S_PM + 2 * j + 1] = S[S_P2 + j]


# ---------------------------------------------------------------- orifice flow
def _g(dp: float, pt: float) -> float:
    """Regularised square-root orifice law g(Δp) ≈ sign(Δp)·√|Δp| (A3.16); linear below ``pt``."""
    return dp / math.sqrt(abs(dp) + pt)


def _dg(dp: float, pt: float) -> float:
    """dg/dΔp (1/√Pa)."""
    s = abs(dp) + pt
    return (0.5 * abs(dp) + pt) / (s * math.sqrt(s))


class _Servo:
    """Shared model of one valve-controlled double-chamber actuator (cylinder or vane)."""

    kind = "servo"

    def __init__(self, params):
        params.validate()
        self.params = params
        p = params
        self.ps = float(p.ps)
        self.beta = float(p.beta)
        self.k_leak = float(p.k_leak)
        self.kv = float(p.kv)
        self.pt = float(p.p_transition)
        #: spool-opening scale: c = kv·x / g(ps/2), so that q = kv·x at p1 = p2 = ps/2 (A3.20), (A3.21)
        self.c_scale = self.kv / _g(0.5 * self.ps, self.pt)

    def _shape(self) -> list:
        """The geometry part of the constants row: [is cylinder, A, a, half, D or A·a, V min]."""
        raise NotImplementedError

    def constants(self, supply: float | None = None, inv_ks: float = 0.0, valve=(0.0,) * 6) -> list:
        """This servo's constants row for :func:`servo_update` (plain floats).

        ``supply``: the supply pressure now (Pa, default ps; the clamps stay at the nominal ps:
        relief valve); ``inv_ks``: 1/ks of an elastic link (rad/(N m), 0: rigid); ``valve``: the
        valve dynamics' discretisation (:func:`_valve_discretization`) for the step.
        """
        ps = self.ps if supply is None else min(float(supply), self.ps)
        return [*self._shape(), self.c_scale, ps, self.ps, self.pt, self.k_leak, self.beta, float(inv_ks),
                1.0 if self.params.valve_dynamics else 0.0, *valve]

    def geometry(self, theta: float) -> tuple[float, float, float]:
        """(V1, V2 in m^3, D in m^3/rad) at actuator angle θ (rad): :func:`chamber_geometry`."""
        return chamber_geometry(float(theta), self.k)

    def pressure_rates(self, p1: float, p2: float, x: float, theta: float, dtheta: float) -> tuple[float, float]:
        """(ṗ1, ṗ2) in Pa/s of (A3.1), (A3.2) with the valve flows (A3.16), (A3.17).

        ``x``: spool position in [−1, 1]; ``theta``, ``dtheta``: actuator angle (rad), rate (rad/s).
        The explicit rates (for :meth:`linearize`); the engine's step solves them implicitly
        (:func:`servo_update`).
        """
        V1, V2, D = self.geometry(theta)
        c = self.c_scale * x
        ps, pt = self.ps, self.pt
        if x >= 0.0:
            q1, q2 = c * _g(ps - p1, pt), c * _g(p2, pt)
        else:
            q1, q2 = c * _g(p1, pt), c * _g(ps - p2, pt)
        ql = self.k_leak * (p1 - p2)
        qm = D * dtheta
        return self.beta / V1 * (q1 - ql - qm), self.beta / V2 * (-q2 + ql + qm)

    def torque(self, p1: float, p2: float, theta: float) -> float:
        """τ = D·(p1 − p2) (A3.9), (A3.14), N m."""
        return self.geometry(theta)[2] * (p1 - p2)

    def linearize(self, theta0: float = 0.0) -> Linearization:
        """kt, kh, kq, ku of (A3.15) at θ0, by differentiating the nonlinear model.

        Workpoint p1 = p2 = ps/2, spool closed, θ̇ = 0 (A3.18)–(A3.21). τ̇ = D·(ṗ1 − ṗ2), and
        the derivatives are taken by central differences of :meth:`pressure_rates`, which is
        smooth there (the flows are linear in x and the spool-flow terms vanish at x = 0).
        """
        p0 = 0.5 * self.ps
        D = self.geometry(theta0)[2]

        def taudot(dp=0.0, dth=0.0, x=0.0):
            r1, r2 = self.pressure_rates(p0 + 0.5 * dp, p0 - 0.5 * dp, x, theta0, dth)
            return D * (r1 - r2)

        hp, hv, hx = 1e3, 1e-4, 1e-4
        # τ = D·Δp → ∂τ̇/∂τ = (∂τ̇/∂Δp)/D
        kt = -(taudot(dp=hp) - taudot(dp=-hp)) / (2 * hp) / D
        kh = -(taudot(dth=hv) - taudot(dth=-hv)) / (2 * hv)
        ku = (taudot(x=hx) - taudot(x=-hx)) / (2 * hx)
        kq = ku / self.kv
        return Linearization(kt=kt, kh=kh, kq=kq, ku=ku, theta0=float(theta0))

    def max_speed(self, theta0: float = 0.0) -> float:
        """Flow-limited speed (rad/s) at |u| = 1 and p1 = p2 = ps/2: kv/D, (8.1) with u = 1."""
        return self.kv / self.geometry(theta0)[2]


class CylinderServo(_Servo):
    """Cylinder through a lever, joints 2, 3: d = a sin θ, τ = f·a cos θ (A3.14)."""

    kind = "cylinder"

    def __init__(self, params: CylinderParams | None = None):
        super().__init__(params or CylinderParams())
        p = self.params
        self.A, self.a, self.half = float(p.A), float(p.a), 0.5 * float(p.L)
        self.v_min = p.min_volume_frac * p.A * p.L
        #: the constants row at nominal supply, rigid (what :meth:`geometry` hands to :func:`chamber_geometry`)
        self.k = _jit.vector(self.constants())

    def _shape(self) -> list:
        return [1.0, self.A, self.a, self.half, self.A * self.a, self.v_min]


class VaneServo(_Servo):
    """Single-vane rotary actuator, joints 1, 4, 5: V1,2 = V/2 ± D θ, τ = D (p1 − p2) (assumptions)."""

    kind = "vane"

    def __init__(self, params: VaneParams | None = None):
        super().__init__(params or VaneParams())
        p = self.params
        self.D, self.half = float(p.D), 0.5 * float(p.V_total)
        self.v_min = p.min_volume_frac * p.V_total
        self.k = _jit.vector(self.constants())

    def _shape(self) -> list:
        return [0.0, 0.0, 0.0, self.half, self.D, self.v_min]


def tip_rotation(tau3: float, ks: float) -> float:
    """Rotation δ1 of link 3's tip about x of system 3 from its bending, −τ3/ks (A2.14), rad."""
    return -tau3 / ks


def _valve_discretization(omega: float, zeta: float, dt: float) -> tuple:
    """Exact ZOH discretisation of ẍ = ω²(u − x) − 2ζω ẋ: x' = a11 x + a12 v + b1 u, v' = …"""
    from scipy.linalg import expm

    M = np.zeros((3, 3))
    M[0, 1] = 1.0
    M[1, 0] = -omega**2
    M[1, 1] = -2 * zeta * omega
    M[1, 2] = omega**2
    E = expm(M * dt)
    return tuple(float(v) for v in (E[0, 0], E[0, 1], E[0, 2], E[1, 0], E[1, 1], E[1, 2]))


def make_servo(params) -> _Servo:
    return CylinderServo(params) if isinstance(params, CylinderParams) else VaneServo(params)


class ServoBank:
    """The five servos of the arm: state (chamber pressures, spools) and the 1 ms update.

    ``params``: :class:`HydraulicsParams`; ``ks``: link-3 bending stiffness (N m/rad, A2.2),
    used for servo 3 when ``params.link3_elastic``.

    The state lives in one flat container, :attr:`state` (layout ``S_*``), which the step
    functions (:func:`bank_update`, :func:`pressure_readings`) update in place; the methods
    below read it and step it.
    """

    #: how many physics steps of sensor noise are drawn from the generator at once
    NOISE_BLOCK = 512

    def __init__(self, params: HydraulicsParams | None = None, ks: float = 500e3):
        self.params = params or HydraulicsParams()
        self.params.validate()
        self.servos = [make_servo(self.params.servo_params(j)) for j in range(5)]
        self.ks = float(ks)
        self.inv_ks = [0.0] * 5
        if self.params.link3_elastic:
            self.inv_ks[ELASTIC_SERVO] = 1.0 / self.ks
        self._valve_cache: dict = {}
        self._K, self._K_key = None, None
        self._supply = float(self.params.ps)
        self._noise, self._noise_rng = _jit.block(np.zeros((1, 10))), None
        self.state = _jit.vector([0.0] * N_S)
        self.reset(np.zeros(5))

    # ---- state ----
    def reset(self, theta, tau_hold=None) -> None:
        """Start in equilibrium at rigid joint angles θ (rad) holding torques ``tau_hold`` (N m, default 0).

        p1 + p2 = ps, p1 − p2 = τ/D. With leakage the hold needs a spool opening
        :attr:`hold_command` (valve flow = leakage); the spools start there.
        """
        th = [float(t) for t in theta]
        tau = [0.0] * 5 if tau_hold is None else [float(t) for t in tau_hold]
        self.hold_command = [0.0] * 5
        S = self.state
        for j, s in enumerate(self.servos):
            ta = th[j] + tau[j] * self.inv_ks[j]
            D = s.geometry(ta)[2]
            dp = tau[j] / D
            ps = s.ps
            p1 = min(max(0.5 * (ps + dp), 0.0), ps)
            p2 = min(max(0.5 * (ps - dp), 0.0), ps)
            S[S_P1 + j], S[S_P2 + j] = p1, p2
            S[S_TAU + j] = D * (p1 - p2)
            # spool that makes the valve flow equal the leakage
            ql = s.k_leak * (p1 - p2)
            g = _g(ps - p1, s.pt) if ql >= 0 else _g(p1, s.pt)
            x = ql / (s.c_scale * g) if g > 0 else 0.0
            x = min(max(x, -1.0), 1.0)
            self.hold_command[j] = x
            S[S_X + j], S[S_V + j] = x, 0.0

    @property
    def supply_pressure(self) -> float:
        """Supply pressure now, Pa (nominal: ``params.ps``)."""
        return self._supply

    def set_supply_pressure(self, ps: float) -> None:
        """Change the supply pressure (Pa, 0 ≤ ps ≤ nominal), e.g. a pump fault; clamps stay at nominal."""
        self._supply = min(max(float(ps), 0.0), float(self.params.ps))

    def step_constants(self, dt: float):
        """The five servos' constants rows for :func:`servo_update` at step ``dt`` s and the supply
        pressure now (built again only when either changes)."""
        key = (dt, self._supply)
        if key != self._K_key:
            self._K = _jit.table([s.constants(self._supply, self.inv_ks[j], self._valve(j, dt))
                                  for j, s in enumerate(self.servos)])
            self._K_key = key
        return self._K

    @property
    def pressures(self) -> np.ndarray:
        """True chamber pressures, (5, 2) Pa: [p1, p2] per servo."""
        return np.array(self.pressure_list())

    def pressure_list(self) -> list:
        """True chamber pressures as 5 lists [p1, p2] of floats (Pa): :attr:`pressures` without numpy."""
        p1, p2 = self.chamber_pressures()
        return [[p1[0], p2[0]], [p1[1], p2[1]], [p1[2], p2[2]], [p1[3], p2[3]], [p1[4], p2[4]]]

    def chamber_pressures(self) -> tuple[list, list]:
        """True chamber pressures as two lists of 5 floats (Pa): ([p1 per servo], [p2 per servo])."""
        return _jit.floats(self.state, S_P1, S_P1 + 5), _jit.floats(self.state, S_P2, S_P2 + 5)

    @property
    def noisy(self) -> bool:
        """Whether the pressure sensors add noise (``params.pressure_noise_std`` > 0)."""
        return self.params.pressure_noise_std > 0

    def noise_rows(self, rng: np.random.Generator):
        """(the pressure-noise block, rows of it left) for the next readings; a new block of
        :data:`NOISE_BLOCK` steps × 10 is drawn from ``rng`` when this one is used up (one numpy
        call per block instead of one per 1 ms step; the same sequence for the same seed)."""
        if not self.noisy:
            return self._noise, 1 << 30
        k = int(self.state[S_NK])
        if self._noise_rng is not rng or k >= len(self._noise):
            std = self.params.pressure_noise_std
            self._noise = _jit.block(rng.normal(0.0, std, size=(self.NOISE_BLOCK, 5, 2)).reshape(self.NOISE_BLOCK, 10))
            self._noise_rng, k = rng, 0
            self.state[S_NK] = 0.0
        return self._noise, len(self._noise) - k

    def noise_block(self):
        """(the pressure-noise block, rows of it left), drawing nothing."""
        if not self.noisy:
            return self._noise, 1 << 30
        return self._noise, len(self._noise) - int(self.state[S_NK])

    def read_pressures(self, rng: np.random.Generator) -> None:
        """Take this step's pressure readings (:func:`pressure_readings`) into the state."""
        NZ, _ = self.noise_rows(rng)
        pressure_readings(self.state, NZ, self.noisy)

    def readings(self) -> list:
        """The last pressure readings as 5 lists [p1, p2] of floats (Pa)."""
        pm = _jit.floats(self.state, S_PM, S_PM + 10)
        return [pm[0:2], pm[2:4], pm[4:6], pm[6:8], pm[8:10]]

    def reading(self, j: int) -> tuple[float, float]:
        """Servo ``j``'s last pressure readings (p1, p2) as floats (Pa)."""
        S = self.state
        return float(S[S_PM + 2 * j]), float(S[S_PM + 2 * j + 1])

    def measured_pressures(self, rng: np.random.Generator) -> np.ndarray:
        """Chamber pressures as the pressure sensors read them, (5, 2) Pa, with Gaussian noise
        (:meth:`noise_rows`)."""
        return np.array(self.measured_pressure_list(rng))

    def measured_pressure_list(self, rng: np.random.Generator) -> list:
        """:meth:`measured_pressures` as 5 lists [p1, p2] of floats (Pa): the engine's per-step read."""
        self.read_pressures(rng)
        return self.readings()

    @property
    def torques(self) -> np.ndarray:
        """Joint torques τ of the last step, (5,) N m."""
        return np.array(self.torque_list())

    def torque_list(self) -> list:
        """:attr:`torques` as a list of 5 floats (N m)."""
        return _jit.floats(self.state, S_TAU, S_TAU + 5)

    @property
    def spools(self) -> np.ndarray:
        """Spool positions x, (5,) in [−1, 1]."""
        return np.array(_jit.floats(self.state, S_X, S_X + 5))

    def link3_deflection(self) -> float:
        """Quasi-static deflection q3 = τ3/ks of link 3 (7.29), rad (0 if not elastic)."""
        return float(self.state[S_TAU + ELASTIC_SERVO]) * self.inv_ks[ELASTIC_SERVO]

    def actuator_angles(self, theta) -> np.ndarray:
        """Lever/actuator angles (what joint-angle sensors read, (7.40)): θ with θ3 + τ3/ks. rad."""
        return np.array(self.actuator_angle_list(theta), dtype=float)

    def actuator_angle_list(self, theta) -> list:
        """:meth:`actuator_angles` as a list of 5 floats (rad)."""
        out = [float(v) for v in theta]
        out[ELASTIC_SERVO] += self.link3_deflection()
        return out

    def _valve(self, j: int, dt: float):
        key = (j, dt)
        if key not in self._valve_cache:
            sp = self.servos[j].params
            self._valve_cache[key] = _valve_discretization(sp.omega_v, sp.zeta_v, dt)
        return self._valve_cache[key]

    # ---- the 1 ms update ----
    def step(self, u, theta, dtheta, dt: float) -> np.ndarray:
        """Advance the pressures by ``dt`` s and return the joint torques τ, (5,) N m.

        ``u``: (5,) valve commands (clipped to [−1, 1]); ``theta``, ``dtheta``: (5,) rigid joint
        angles (rad) and rates (rad/s) from the arm. One linearised-implicit step per servo
        (:func:`servo_update`).
        """
        return np.array(self.step_list(u, theta, dtheta, dt))

    def step_list(self, u, theta, dtheta, dt: float) -> list:
        """:meth:`step` returning τ as a list of 5 floats (N m)."""
        bank_update(_five(u), _five(theta), _five(dtheta), float(dt), self.state, self.step_constants(dt))
        return self.torque_list()


def _five(values) -> tuple:
    """Five floats as a tuple (what the step functions take in either form)."""
    a, b, c, d, e = values
    return float(a), float(b), float(c), float(d), float(e)
