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
at dt = 1 ms where explicit Euler is not. Plain Python floats: 5 small servos, no numpy.
The engine runs a compiled twin of this step (``trainer/servo_kernel.py``, Numba), held
bit-identical to it by ``tests/test_servo_kernel.py``; this module stays the model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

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

    # geometry: overridden
    def geometry(self, theta: float) -> tuple[float, float, float]:
        """(V1, V2 in m^3, D in m^3/rad) at actuator angle θ (rad)."""
        raise NotImplementedError

    def pressure_rates(self, p1: float, p2: float, x: float, theta: float, dtheta: float) -> tuple[float, float]:
        """(ṗ1, ṗ2) in Pa/s of (A3.1), (A3.2) with the valve flows (A3.16), (A3.17).

        ``x``: spool position in [−1, 1]; ``theta``, ``dtheta``: actuator angle (rad), rate (rad/s).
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

    def geometry(self, theta):
        d = self.a * math.sin(theta)
        A = self.A
        return (max(A * (self.half + d), self.v_min), max(A * (self.half - d), self.v_min),
                A * self.a * math.cos(theta))


class VaneServo(_Servo):
    """Single-vane rotary actuator, joints 1, 4, 5: V1,2 = V/2 ± D θ, τ = D (p1 − p2) (assumptions)."""

    kind = "vane"

    def __init__(self, params: VaneParams | None = None):
        super().__init__(params or VaneParams())
        p = self.params
        self.D, self.half = float(p.D), 0.5 * float(p.V_total)
        self.v_min = p.min_volume_frac * p.V_total

    def geometry(self, theta):
        d = self.D * theta
        return max(self.half + d, self.v_min), max(self.half - d, self.v_min), self.D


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
    """

    def __init__(self, params: HydraulicsParams | None = None, ks: float = 500e3):
        self.params = params or HydraulicsParams()
        self.params.validate()
        self.servos = [make_servo(self.params.servo_params(j)) for j in range(5)]
        self.ks = float(ks)
        self.inv_ks = [0.0] * 5
        if self.params.link3_elastic:
            self.inv_ks[ELASTIC_SERVO] = 1.0 / self.ks
        self._valve_cache: dict = {}
        self._vc, self._vc_dt = None, None
        self._update = _compile_update(self.servos, self.inv_ks)
        self._supply = float(self.params.ps)
        self._noise, self._noise_rng, self._noise_k = None, None, 0
        self._p1 = [0.0] * 5
        self._p2 = [0.0] * 5
        self._x = [0.0] * 5
        self._v = [0.0] * 5
        self._tau = [0.0] * 5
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
        for j, s in enumerate(self.servos):
            ta = th[j] + tau[j] * self.inv_ks[j]
            D = s.geometry(ta)[2]
            dp = tau[j] / D
            ps = s.ps
            p1 = min(max(0.5 * (ps + dp), 0.0), ps)
            p2 = min(max(0.5 * (ps - dp), 0.0), ps)
            self._p1[j], self._p2[j] = p1, p2
            self._tau[j] = D * (p1 - p2)
            # spool that makes the valve flow equal the leakage
            ql = s.k_leak * (p1 - p2)
            g = _g(ps - p1, s.pt) if ql >= 0 else _g(p1, s.pt)
            x = ql / (s.c_scale * g) if g > 0 else 0.0
            x = min(max(x, -1.0), 1.0)
            self.hold_command[j] = x
            self._x[j], self._v[j] = x, 0.0

    @property
    def supply_pressure(self) -> float:
        """Supply pressure now, Pa (nominal: ``params.ps``)."""
        return self._supply

    def set_supply_pressure(self, ps: float) -> None:
        """Change the supply pressure (Pa, 0 ≤ ps ≤ nominal), e.g. a pump fault; clamps stay at nominal."""
        ps = min(max(float(ps), 0.0), float(self.params.ps))
        self._supply = ps
        self._update = _compile_update(self.servos, self.inv_ks, supply=ps)

    @property
    def pressures(self) -> np.ndarray:
        """True chamber pressures, (5, 2) Pa: [p1, p2] per servo."""
        return np.array(self.pressure_list())

    def pressure_list(self) -> list:
        """True chamber pressures as 5 lists [p1, p2] of floats (Pa): :attr:`pressures` without numpy."""
        p1, p2 = self._p1, self._p2
        return [[p1[0], p2[0]], [p1[1], p2[1]], [p1[2], p2[2]], [p1[3], p2[3]], [p1[4], p2[4]]]

    def chamber_pressures(self) -> tuple[list, list]:
        """True chamber pressures as two lists of 5 floats (Pa): ([p1 per servo], [p2 per servo])."""
        return self._p1[:], self._p2[:]

    #: how many physics steps of sensor noise are drawn from the generator at once
    NOISE_BLOCK = 512

    def measured_pressures(self, rng: np.random.Generator) -> np.ndarray:
        """Chamber pressures as the pressure sensors read them, (5, 2) Pa, with Gaussian noise.

        The noise is drawn from ``rng`` in blocks of :data:`NOISE_BLOCK` steps (one numpy call
        per block instead of one per 1 ms step); the sequence is the same for the same seed.
        """
        return np.array(self.measured_pressure_list(rng))

    def _draw_noise(self, rng: np.random.Generator) -> np.ndarray:
        """A new block of pressure-sensor noise from ``rng``: :data:`NOISE_BLOCK` steps × 5 × 2 (Pa).

        Kept as the array: a step takes its row with one ``tolist`` (turning the whole block into
        nested lists cost more than the rows it saved)."""
        std = self.params.pressure_noise_std
        self._noise = buf = rng.normal(0.0, std, size=(self.NOISE_BLOCK, 5, 2))
        self._noise_rng, self._noise_k = rng, 0
        return buf

    def measured_pressure_list(self, rng: np.random.Generator) -> list:
        """:meth:`measured_pressures` as 5 lists [p1, p2] of floats (Pa): the engine's per-step read."""
        p1, p2 = self._p1, self._p2
        if self.params.pressure_noise_std > 0:
            buf = self._noise
            k = self._noise_k
            if buf is None or self._noise_rng is not rng or k >= len(buf):
                buf = self._draw_noise(rng)
                k = 0
            self._noise_k = k + 1
            (a0, b0), (a1, b1), (a2, b2), (a3, b3), (a4, b4) = buf[k].tolist()
            return [[p1[0] + a0, p2[0] + b0], [p1[1] + a1, p2[1] + b1], [p1[2] + a2, p2[2] + b2],
                    [p1[3] + a3, p2[3] + b3], [p1[4] + a4, p2[4] + b4]]
        return [[p1[0], p2[0]], [p1[1], p2[1]], [p1[2], p2[2]], [p1[3], p2[3]], [p1[4], p2[4]]]

    @property
    def torques(self) -> np.ndarray:
        """Joint torques τ of the last step, (5,) N m."""
        return np.array(self._tau)

    @property
    def spools(self) -> np.ndarray:
        """Spool positions x, (5,) in [−1, 1]."""
        return np.array(self._x)

    def link3_deflection(self) -> float:
        """Quasi-static deflection q3 = τ3/ks of link 3 (7.29), rad (0 if not elastic)."""
        return self._tau[ELASTIC_SERVO] * self.inv_ks[ELASTIC_SERVO]

    def actuator_angles(self, theta) -> np.ndarray:
        """Lever/actuator angles (what joint-angle sensors read, (7.40)): θ with θ3 + τ3/ks. rad."""
        out = np.array(theta, dtype=float)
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
        (see :data:`_SERVO_UPDATE` for the equations; the five updates are unrolled with the
        servos' constants inlined, which is what makes the step take a few µs).
        """
        return np.array(self.step_list(u, theta, dtheta, dt))

    def step_list(self, u, theta, dtheta, dt: float) -> list:
        """:meth:`step` returning τ as a list of 5 floats (N m); lists in are used as they are."""
        uu = u if type(u) is list else [float(v) for v in u]
        th = theta if type(theta) is list else [float(v) for v in theta]
        dth = dtheta if type(dtheta) is list else [float(v) for v in dtheta]
        if dt != self._vc_dt:
            self._vc = [self._valve(j, dt) for j in range(5)]
            self._vc_dt = dt
        tau = self._tau
        self._update(uu, th, dth, dt, self._p1, self._p2, self._x, self._v, tau, self._vc)
        return tau[:]


#: One servo's linearised-implicit update, the body of :meth:`ServoBank.step` (Python source,
#: formatted per servo with its constants; ``{j}`` is the servo index).
#:   spool x (clipped u, or the exact ZOH step of (A3.22)); chamber volumes V1, V2 and
#:   displacement D at the actuator angle θa = θ + τ/ks (7.40); valve flows q1, q2 (A3.16),
#:   (A3.17) with G = ∓∂q/∂p; f = ṗ of (A3.1), (A3.2); then (I − dt·J) δp = dt·f, with the
#:   elastic term of servo 3 in J through τ̇/ks; clamp to [0, ps] (cavitation, relief).
_SERVO_UPDATE = """
    x = uu[{j}]
    if x > 1.0: x = 1.0
    elif x < -1.0: x = -1.0
{valve}    X[{j}] = x
    p1 = P1[{j}]; p2 = P2[{j}]
    ta = th[{j}]{elastic_angle}
{geometry}    if V1 < {vmin!r}: V1 = {vmin!r}
    if V2 < {vmin!r}: V2 = {vmin!r}
    c = {cs!r} * x
    if x >= 0.0:
        r1 = {ps!r} - p1; r2 = p2
    else:
        r1 = p1; r2 = {ps!r} - p2
    s1 = (r1 if r1 > 0.0 else -r1) + {pt!r}
    s2 = (r2 if r2 > 0.0 else -r2) + {pt!r}
    i1 = 1.0 / sqrt(s1); i2 = 1.0 / sqrt(s2)
    ac = 0.5 * (c if c > 0.0 else -c)
    G1 = ac * (s1 + {pt!r}) * i1 / s1
    G2 = ac * (s2 + {pt!r}) * i2 / s2
    ql = {kl!r} * (p1 - p2)
    qm = D * dth[{j}]
    c1 = {beta!r} * dt / V1
    c2 = {beta!r} * dt / V2
    b1 = c1 * (c * r1 * i1 - ql - qm)
    b2 = c2 * (ql + qm - c * r2 * i2)
    H = {kl!r}{elastic_H}
    m11 = 1.0 + c1 * (G1 + H); m12 = c1 * H
    m21 = c2 * H; m22 = 1.0 + c2 * (G2 + H)
    det = m11 * m22 - m12 * m21
    p1 += (m22 * b1 + m12 * b2) / det
    p2 += (m11 * b2 + m21 * b1) / det
    if p1 < 0.0: p1 = 0.0
    elif p1 > {pmax!r}: p1 = {pmax!r}
    if p2 < 0.0: p2 = 0.0
    elif p2 > {pmax!r}: p2 = {pmax!r}
    P1[{j}] = p1; P2[{j}] = p2
    TAU[{j}] = D * (p1 - p2)
"""

_VALVE_UPDATE = """    a11, a12, e1, a21, a22, e2 = vc[{j}]
    x0 = X[{j}]; v0 = V[{j}]
    V[{j}] = a21 * x0 + a22 * v0 + e2 * x
    x = a11 * x0 + a12 * v0 + e1 * x
    if x > 1.0: x = 1.0; V[{j}] = 0.0
    elif x < -1.0: x = -1.0; V[{j}] = 0.0
"""


def _compile_update(servos, inv_ks, supply=None):
    """Build ``_update(uu, th, dth, dt, P1, P2, X, V, TAU, vc)``: the five servo updates unrolled.

    ``supply``: the supply pressure now (Pa; default each servo's ps); the clamps stay at the
    nominal ps (relief valve).
    """
    lines = ["def _update(uu, th, dth, dt, P1, P2, X, V, TAU, vc):"]
    for j, s in enumerate(servos):
        if s.kind == "cylinder":
            geometry = (f"    d = {s.a!r} * sin(ta)\n    V1 = {s.A!r} * ({s.half!r} + d)\n"
                        f"    V2 = {s.A!r} * ({s.half!r} - d)\n    D = {s.A * s.a!r} * cos(ta)\n")
        else:
            geometry = (f"    d = {s.D!r} * ta\n    V1 = {s.half!r} + d\n    V2 = {s.half!r} - d\n"
                        f"    D = {s.D!r}\n")
        iks = inv_ks[j]
        lines.append(_SERVO_UPDATE.format(
            j=j, vmin=s.v_min, cs=s.c_scale, ps=s.ps if supply is None else min(float(supply), s.ps), pmax=s.ps, pt=s.pt, kl=s.k_leak, beta=s.beta,
            geometry=geometry,
            valve=_VALVE_UPDATE.format(j=j) if s.params.valve_dynamics else "",
            elastic_angle=f" + TAU[{j}] * {iks!r}" if iks else "",
            elastic_H=f" + D * D * {iks!r} / dt" if iks else ""))
    src = "\n".join(lines)
    ns = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos}
    exec(compile(src, "<robot_models.hydraulics ServoBank update>", "exec"), ns)
    return ns["_update"]
