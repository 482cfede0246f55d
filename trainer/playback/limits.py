"""Joint velocity and torque (acceleration) limits of the TR400 from its hydraulics.

Every servo moves a displacement D_j(θ) (m³/rad) of oil per radian:

- joints 2, 3 — cylinder through a lever, d = a·sin θ: ``D = A·a·cos θ`` (A3.14);
- joints 1, 4, 5 — single-vane rotary actuators: ``D`` constant (VaneParams.D, assumption).

**Velocity** (flow limit): the valve passes at most q = kv at |u| = 1 with p1 = p2 = ps/2
(A3.20), (A3.21), so ``θ̇max = kv / D(θ)`` — for joints 2, 3 ``kv/(A·a·cos θ)``.
**Torque** (pressure limit): |p1 − p2| ≤ ps, so ``τmax = ps·D(θ)`` — ``ps·A·a·cos θ`` (A3.9),
(A3.14). The acceleration this allows is τmax over the inertia: the plan constrains the torque
``τ = M(θ)·θ̈`` with the rigid mass matrix (Coriolis and centrifugal terms neglected, as (7.13));
:meth:`LimitModel.amax` is the decoupled figure τmax_j / M_jj.
**Tracking** (bandwidth): a servo reaches its flow-limited speed no faster than in 1/ω_b,
``|θ̈_j| ≤ ω_b·θ̇max_j`` (:meth:`LimitModel.track_amax`, LimitParams.tracking_bandwidth). For the
wrist (joints 4, 5) this is the limit that binds: their small vanes give torque for accelerations
far beyond what the oil flow and the position loop can follow, and a time-optimal timing under
the pressure limit alone turns the tool axis away from the program.

Both at once are not available: under load the valve passes only q = kv·u·√(1 − p_L/ps)
((A3.16), (A3.17) with p1 + p2 = ps). The plan therefore uses fractions f_v of the flow limit and
f_p of the pressure limit with f_v² + f_p ≤ 1 (defaults 0.7² + 0.45 = 0.94: what the servo can
deliver together, with a little left for the position feedback) — assumptions of this project.
On top, the user's ``scale`` K multiplies velocities by K and torques by K² (a speed override:
the time-optimal motion under the scaled limits is the unscaled one slowed down by K).

Mass matrix (kg·m²), rigid links, gravity spring-balanced (Section 1.3):
- M11: turret J1_turret + link 2 (m2 at r2, J2_cg) + link 3 ((A2.2) moments) + wrist/sensor
  masses, each at its horizontal distance from the base axis (an estimate; θ1's inertia is not
  in the dissertation);
- M22 = J1, M33 = J2, M23 = J12·sin(θ2 − θ3) of (7.15), (7.16) (φ = θ2 − θ3 the angle between the
  links' normals), plus the wrist/sensor masses at the tip of link 3;
- M44 = M55 = J_wrist (TR400Params, assumption).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_models import tr400

MIN_COS = 1e-3   # -, |cos θ| floor of the lever geometry (θ far outside the joint limits anyway)


@dataclass
class LimitParams:
    """Share of the hydraulic limits a plan may use (assumptions, see the module docstring)."""

    flow_fraction: float = 0.7       # -, f_v: share of the no-load valve flow kv (A3.21) (assumption)
    pressure_fraction: float = 0.45  # -, f_p: share of the stall torque ps·D (A3.9) (assumption)
    #: 1/s per joint, ω_b: the servos' tracking bandwidth; |θ̈_j| ≤ ω_b·θ̇max_j — the servo takes
    #: at least 1/ω_b to reach its flow-limited speed (assumption: the order of the servos' kt,
    #: ≈ 100 s⁻¹, VaneParams; lower for the wrist, whose vanes are stiff in torque but small in flow)
    tracking_bandwidth: tuple = (100.0, 100.0, 100.0, 60.0, 60.0)

    def validate(self) -> None:
        if not 0 < self.flow_fraction <= 1 or not 0 < self.pressure_fraction <= 1:
            raise ValueError("flow_fraction and pressure_fraction must be in (0, 1]")
        if len(self.tracking_bandwidth) != 5 or not all(w > 0 for w in self.tracking_bandwidth):
            raise ValueError("tracking_bandwidth: five positive numbers (1/s)")


@dataclass
class JointLimits:
    """Limits at one or more configurations: ``vmax`` (5,) or (n,5) rad/s, ``amax`` (5,) or (n,5) rad/s²."""

    vmax: np.ndarray
    amax: np.ndarray


class LimitModel:
    """Configuration-dependent limits from ``HydraulicsParams`` (robot_models.hydraulics) and the arm.

    ``scale``: the user's speed scale K (> 0): vmax × K, τmax × K².
    """

    def __init__(self, hydraulics=None, arm: tr400.TR400Params | None = None,
                 params: LimitParams | None = None, scale: float = 1.0):
        if hydraulics is None:
            from robot_models.hydraulics import HydraulicsParams
            hydraulics = HydraulicsParams()
        self.arm = arm or tr400.DEFAULT
        self.params = params or LimitParams()
        self.params.validate()
        if not scale > 0:
            raise ValueError("the limit scale must be positive")
        self.scale = float(scale)
        sp = [hydraulics.servo_params(j) for j in range(5)]
        self._cyl = np.array([j in (1, 2) for j in range(5)])
        # per joint: displacement factor (A·a for cylinders, D for vanes), kv, ps
        self._disp = np.array([p.A * p.a if j in (1, 2) else p.D for j, p in enumerate(sp)], dtype=float)
        self._kv = np.array([p.kv for p in sp], dtype=float)
        self._ps = np.array([p.ps for p in sp], dtype=float)
        it = tr400.inertia_terms(self.arm)
        self._J1, self._J2, self._J12 = it["J1"], it["J2"], it["J12"]

    def scaled(self, scale: float) -> "LimitModel":
        """The same model with another user scale."""
        new = object.__new__(LimitModel)
        new.__dict__.update(self.__dict__)
        if not scale > 0:
            raise ValueError("the limit scale must be positive")
        new.scale = float(scale)
        return new

    def displacement(self, theta) -> np.ndarray:
        """D_j(θ) (n,5) m³/rad: A·a·|cos θ| for joints 2, 3 (A3.14), the vane's D for 1, 4, 5."""
        th = np.atleast_2d(np.asarray(theta, dtype=float))
        cosf = np.where(self._cyl, np.maximum(np.abs(np.cos(th)), MIN_COS), 1.0)
        return self._disp * cosf

    def vmax(self, theta) -> np.ndarray:
        """θ̇max (n,5) rad/s = K·f_v·kv/D(θ) (A3.21)."""
        return self.scale * self.params.flow_fraction * self._kv / self.displacement(theta)

    def tau_max(self, theta) -> np.ndarray:
        """τmax (n,5) N·m = K²·f_p·ps·D(θ) (A3.9), (A3.14)."""
        return self.scale**2 * self.params.pressure_fraction * self._ps * self.displacement(theta)

    def mass_matrix(self, theta) -> np.ndarray:
        """M(θ) (n,5,5) kg·m², rigid, see the module docstring ((7.15), (7.16), (A2.3))."""
        a = self.arm
        th = np.atleast_2d(np.asarray(theta, dtype=float))
        n = th.shape[0]
        s2, c3 = np.sin(th[:, 1]), np.cos(th[:, 2])
        m3, first, second = a.link3_moments()
        mw = a.m_wrist + a.m_sensor
        A = a.a2 * s2  # horizontal distance of the elbow from the base axis
        reach = A + a.a3 * c3
        M = np.zeros((n, 5, 5))
        M[:, 0, 0] = (a.J1_turret + a.m2 * (a.r2 * s2) ** 2 + a.J2_cg * s2**2
                      + m3 * A**2 + 2 * A * c3 * first + c3**2 * second + mw * (reach**2 + a.D**2))
        M[:, 1, 1] = self._J1 + mw * a.a2**2
        M[:, 2, 2] = self._J2 + mw * a.a3**2
        M[:, 1, 2] = M[:, 2, 1] = (self._J12 + mw * a.a2 * a.a3) * np.sin(th[:, 1] - th[:, 2])
        M[:, 3, 3] = M[:, 4, 4] = a.J_wrist
        return M

    def amax(self, theta) -> np.ndarray:
        """Decoupled acceleration limit τmax_j / M_jj (n,5) rad/s²."""
        M = self.mass_matrix(theta)
        return self.tau_max(theta) / np.einsum("nii->ni", M)

    def acceleration_rows(self, q, qs, qss) -> tuple[np.ndarray, np.ndarray]:
        """Rows (a, b) (n, m) of the acceleration limits along a path: |a·s̈ + b·ṡ²| ≤ 1.

        At θ = q (n,5) with θ' = qs, θ'' = qss (per s): θ̈ = θ'·s̈ + θ''·ṡ², and the rows are the
        torque M(θ)·θ̈ over τmax (5 rows, the pressure limit) and θ̈ over what the servo can
        track, :meth:`track_amax` (5 rows, the bandwidth).
        """
        M = self.mass_matrix(q)
        tmax = self.tau_max(q)
        at = self.track_amax(q)
        a = np.concatenate([np.einsum("nij,nj->ni", M, qs) / tmax, qs / at], axis=1)
        b = np.concatenate([np.einsum("nij,nj->ni", M, qss) / tmax, qss / at], axis=1)
        return a, b

    def track_amax(self, theta) -> np.ndarray:
        """|θ̈| the servos can track (n,5) rad/s²: ω_b·θ̇max (LimitParams.tracking_bandwidth)."""
        return np.asarray(self.params.tracking_bandwidth, dtype=float) * self.vmax(theta)

    def at(self, theta) -> JointLimits:
        """:class:`JointLimits` at the configurations θ (n,5)."""
        return JointLimits(vmax=self.vmax(theta), amax=self.amax(theta))
