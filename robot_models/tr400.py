"""TR400 constants and analytic kinematics (Dessen 1988, Appendix A1 and A2).

Frames (Fig. A1.1): the base frame has **y vertical (up), z horizontal along the reach
at θ1 = 0, x lateral**. θ1 rotates about y; θ2 is link 2's angle from the vertical;
θ3 is link 3's angle from the **horizontal** (absolute, by the parallelogram; positive
θ3 points link 3 down); θ4, θ5 are wrist rotations relative to the preceding link.

- frame 3 (A1.1)-(A1.3): ``R3 = Ry(θ1)·Rx(θ3)``, ``p3 = Ry(θ1)·[D, a2 c2 − a3 s3, a2 s2 + a3 c3]``.
  (The expanded product printed in (A1.2) has a sign slip in element (2,3); the
  factored form is used, which is the one consistent with (A1.3) and (A1.4).)
- frame 5 (A1.7), (A1.8): ``³R₅ = Rx(θ4)·Ry(θ5)``, same origin as frame 3.
- sensor frame (A1.20): ``S = T·M`` with ``M``: R_M = I, p_M = [0, −B, 0] in frame 5.
  The sensor's axis is the z axis of M.

All lengths in m, angles in rad, poses 4×4 homogeneous numpy arrays.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._jit import jit
from .errors import IKError, SingularityError


@dataclass
class TR400Params:
    """Kinematic and inertial constants of the TR400 (A1.3, A2.2) plus stated assumptions."""

    # --- kinematics (A1.3) ---
    a2: float = 0.8        # m, length of link 2 (A1.3)
    a3: float = 1.6        # m, length of link 3 (A1.3)
    D: float = 0.17        # m, lateral offset of joint-5 axis from link-3 neutral axis (A1.3)
    B: float = 0.11        # m, sensor mount offset, p_M = [0, -B, 0] in frame 5 (A1.20)
    # --- link 2 (A2.2) ---
    m2: float = 13.0       # kg, mass of link 2 (A2.2)
    r2: float = 0.34       # m, centre of gravity of link 2 from joint 2 (A2.2)
    J2_cg: float = 2.0     # kg m^2, inertia of link 2 about its centre of gravity (A2.2)
    # --- link 3 (A2.2), mass distribution (A2.2) ---
    m3: float = 28.5       # kg, total mass of link 3 (A2.2)
    m3_inner: float = 13.0  # kg, lumped mass at the inner end (A2.2)
    m3_tip: float = 10.0   # kg, lumped mass at the tip (A2.2)
    mu0: float = 5.0       # kg/m, distributed mass at the inner end (A2.2)
    mu_ratio: float = 0.4  # -, mu' = mu(a3-)/mu(0+) (A2.2)
    ks: float = 500e3      # N m/rad, bending stiffness of link 3 (A2.13)
    g: float = 9.81        # m/s^2, gravity
    # --- ASSUMPTIONS (not in the dissertation; see ASSUMPTIONS below) ---
    theta_min: tuple = (-1.75, -0.35, -0.70, -2.0, -1.4)  # rad, lower joint limits (assumption)
    theta_max: tuple = (1.75, 0.80, 0.60, 2.0, 1.4)        # rad, upper joint limits (assumption)
    m1: float = 60.0       # kg, turret mass (assumption)
    J1_turret: float = 4.0  # kg m^2, turret inertia about the vertical axis (assumption)
    m_wrist: float = 0.6   # kg, wrist links 4+5 together, centred on the wrist point (assumption)
    J_wrist: float = 0.01  # kg m^2, wrist link inertia about each wrist axis (assumption)
    m_sensor: float = 0.4  # kg, sensor housing (assumption; its COM is put on the wrist point)
    home: tuple = (0.0, 0.25, 0.15, 0.0, -0.1)  # rad, home configuration (assumption)

    def validate(self) -> None:
        for name in ("a2", "a3", "B", "m2", "m3", "ks"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if len(self.theta_min) != 5 or len(self.theta_max) != 5:
            raise ValueError("joint limits need 5 values")
        if any(lo >= hi for lo, hi in zip(self.theta_min, self.theta_max)):
            raise ValueError("each lower joint limit must be below the upper one")

    # ---- derived link-3 mass properties (A2.2), (A2.3) ----
    @property
    def m3_distributed(self) -> float:
        """kg, the distributed part of link 3, ∫ μ0[1-(1-μ')r/a3] dr."""
        return self.mu0 * self.a3 * (1.0 - 0.5 * (1.0 - self.mu_ratio))

    def link3_moments(self) -> tuple[float, float, float]:
        """(mass, first moment, second moment) of link 3 about joint 3 along the link.

        The lumped masses and the linear distribution of (A2.2); the printed total
        m3 = 28.5 kg is used for the mass and the inner lumped mass absorbs the small
        difference to m_i + m_t + ∫μ (28.6 kg), as (A2.3) normalises by m3.
        """
        a3, mu0, k = self.a3, self.mu0, 1.0 - self.mu_ratio
        first = self.m3_tip * a3 + mu0 * (a3**2 / 2 - k * a3**2 / 3)
        second = self.m3_tip * a3**2 + mu0 * (a3**3 / 3 - k * a3**3 / 4)
        return self.m3, first, second


# Values the dissertation does not give. They live here, in one place, and are
# assumptions of this project (DESIGN.md 4.1): joint limits, turret and wrist masses,
# the home configuration. The vane actuators' constants are in robot_models.hydraulics.
ASSUMPTIONS = (
    "joint limits theta_min/theta_max",
    "turret mass m1 and inertia J1_turret",
    "wrist and sensor masses m_wrist, m_sensor, J_wrist (centred on the wrist point)",
    "home configuration",
)

# How close to a singularity counts as singular (a dimensionless cosine / m of reach).
SINGULAR_REACH_M = 0.02      # m, a2*s2 + a3*c3 below this: base rotation undefined (A1.5)
SINGULAR_ELBOW = 0.02        # -, |c23| below this: link 2 along link 3 (A1.5)
SINGULAR_WRIST = 0.02        # -, |c5| below this: wrist axes 4 and the tool axis align (A1.13)


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def homogeneous(R: np.ndarray, p) -> np.ndarray:
    """4×4 pose from a 3×3 rotation and a 3-vector (2.1)."""
    H = np.eye(4)
    H[:3, :3] = R
    H[:3, 3] = p
    return H


def invert_pose(H: np.ndarray) -> np.ndarray:
    """Inverse of a homogeneous transformation (2.5): [Rᵀ, −Rᵀp]."""
    R = H[:3, :3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ H[:3, 3]
    return out


def quat_from_matrix(R) -> list[float]:
    """Unit quaternion (x, y, z, w), scalar last, of a 3×3 rotation (Shepperd's method).

    Plain floats: this runs at every control period, where scipy's Rotation would cost far more.
    The sign is chosen with w >= 0.
    """
    r00, r01, r02 = float(R[0][0]), float(R[0][1]), float(R[0][2])
    r10, r11, r12 = float(R[1][0]), float(R[1][1]), float(R[1][2])
    r20, r21, r22 = float(R[2][0]), float(R[2][1]), float(R[2][2])
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, 0.25 * s]
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q = [0.25 * s, (r01 + r10) / s, (r02 + r20) / s, (r21 - r12) / s]
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        q = [(r01 + r10) / s, 0.25 * s, (r12 + r21) / s, (r02 - r20) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q = [(r02 + r20) / s, (r12 + r21) / s, 0.25 * s, (r10 - r01) / s]
    if q[3] < 0.0:
        q = [-v for v in q]
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return [v / n for v in q]


def skew(w) -> np.ndarray:
    """Ω matrix of a rotation vector (A1.23)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def delta_vector(Delta: np.ndarray) -> np.ndarray:
    """Deviation vector d = [d1, d2, d3, δ1, δ2, δ3] from a Δ matrix (2.6), (2.7)."""
    return np.array([Delta[0, 3], Delta[1, 3], Delta[2, 3], Delta[2, 1], Delta[0, 2], Delta[1, 0]])


def sensor_mount(params: TR400Params | None = None) -> np.ndarray:
    """M of (A1.20): R_M = I, p_M = [0, −B, 0] in frame 5."""
    p = params or DEFAULT
    return homogeneous(np.eye(3), [0.0, -p.B, 0.0])


def frame3_pose(theta, params: TR400Params | None = None) -> np.ndarray:
    """Pose of system 3 in the base frame, (A1.1)–(A1.3)."""
    p = params or DEFAULT
    t1, t2, t3 = float(theta[0]), float(theta[1]), float(theta[2])
    Ry = rot_y(t1)
    local = np.array([p.D, p.a2 * math.cos(t2) - p.a3 * math.sin(t3), p.a2 * math.sin(t2) + p.a3 * math.cos(t3)])
    return homogeneous(Ry @ rot_x(t3), Ry @ local)


def _pose_floats(theta, p: TR400Params, sensor: bool) -> np.ndarray:
    """Frame 5 (or the sensor frame) as one 4×4 array, computed with plain floats.

    ``R5 = Ry(θ1)·Rx(θ3)·Rx(θ4)·Ry(θ5) = Ry(θ1)·Rx(θ3 + θ4)·Ry(θ5)`` (A1.2), (A1.8) — the two
    x rotations merge — and ``p3`` of (A1.3); the sensor origin is p3 − B·(y axis of frame 5)
    (A1.20). This runs several times per control period, where numpy on 3×3 arrays costs more
    than the arithmetic.
    """
    r0, r1, r2 = pose_rows(theta, p, sensor)
    return np.array([r0, r1, r2, [0.0, 0.0, 0.0, 1.0]])


def pose_rows(theta, p: TR400Params | None = None, sensor: bool = False) -> tuple[list, list, list]:
    """The top three rows of :func:`wrist_pose` (or :func:`sensor_pose` if ``sensor``) as lists of
    4 plain floats, [R | p] (m): the same numbers without building an array, for per-period code."""
    p = p or DEFAULT
    t1, t2, t3, t4, t5 = (float(v) for v in theta[:5])
    r = pose_elements(t1, t2, t3, t4, t5, p.a2, p.a3, p.D, p.B if sensor else 0.0)
    return [r[0], r[1], r[2], r[3]], [r[4], r[5], r[6], r[7]], [r[8], r[9], r[10], r[11]]


@jit
def pose_elements(t1, t2, t3, t4, t5, a2, a3, D, B):
    """The top three rows [R | p] (12 floats, row by row; m) of frame 5 at θ (A1.2), (A1.3),
    (A1.8), moved by −B along its y axis (the sensor frame (A1.20) for B = the arm's B; frame
    5 itself for B = 0)."""
    c1, s1 = math.cos(t1), math.sin(t1)
    ca, sa = math.cos(t3 + t4), math.sin(t3 + t4)
    c5, s5 = math.cos(t5), math.sin(t5)
    y = a2 * math.cos(t2) - a3 * math.sin(t3)
    z = a2 * math.sin(t2) + a3 * math.cos(t3)
    px, py, pz = c1 * D + s1 * z, y, -s1 * D + c1 * z
    r01, r11, r21 = s1 * sa, ca, c1 * sa
    if B != 0.0:
        px, py, pz = px - B * r01, py - B * r11, pz - B * r21
    return (c1 * c5 - s1 * ca * s5, r01, c1 * s5 + s1 * ca * c5, px,
            sa * s5, r11, -sa * c5, py,
            -s1 * c5 - c1 * ca * s5, r21, -s1 * s5 + c1 * ca * c5, pz)


def compose_rows(A, B) -> tuple[list, list, list]:
    """Top three rows of A·B for poses given as three rows [R | p] of plain floats (lists, or the
    first three rows of 4×4 arrays): pose composition (2.1) without numpy."""
    return _on_rows(compose_elements, A, B)


def _on_rows(elements, A, B) -> tuple[list, list, list]:
    """``elements`` (:func:`compose_elements` or :func:`relative_elements`) on the top three rows of
    A and B, as floats; its 12 results as three rows."""
    r = elements(*(float(v) for v in (*A[0][:4], *A[1][:4], *A[2][:4], *B[0][:4], *B[1][:4], *B[2][:4])))
    return [r[0], r[1], r[2], r[3]], [r[4], r[5], r[6], r[7]], [r[8], r[9], r[10], r[11]]


@jit
def compose_elements(a00, a01, a02, ax, a10, a11, a12, ay, a20, a21, a22, az,
                     b00, b01, b02, bx, b10, b11, b12, by, b20, b21, b22, bz):
    """The top three rows of A·B (12 floats, row by row) from those of A and B (rotation, m): (2.1)."""
    return (a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
            a00 * b02 + a01 * b12 + a02 * b22, a00 * bx + a01 * by + a02 * bz + ax,
            a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
            a10 * b02 + a11 * b12 + a12 * b22, a10 * bx + a11 * by + a12 * bz + ay,
            a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
            a20 * b02 + a21 * b12 + a22 * b22, a20 * bx + a21 * by + a22 * bz + az)


def relative_pose_rows(A, B) -> tuple[list, list, list]:
    """Top three rows of A⁻¹·B (2.5) for poses given as three rows [R | p] of plain floats
    (lists, or the first three rows of 4×4 arrays): the relative pose without numpy, e.g. ᴹD of
    marker and sensor (2.11)."""
    return _on_rows(relative_elements, A, B)


@jit
def relative_elements(a00, a01, a02, ax, a10, a11, a12, ay, a20, a21, a22, az,
                      b00, b01, b02, bx, b10, b11, b12, by, b20, b21, b22, bz):
    """The top three rows of A⁻¹·B (12 floats, row by row) from those of A and B (rotation, m): (2.5)."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    return (a00 * b00 + a10 * b10 + a20 * b20, a00 * b01 + a10 * b11 + a20 * b21,
            a00 * b02 + a10 * b12 + a20 * b22, a00 * dx + a10 * dy + a20 * dz,
            a01 * b00 + a11 * b10 + a21 * b20, a01 * b01 + a11 * b11 + a21 * b21,
            a01 * b02 + a11 * b12 + a21 * b22, a01 * dx + a11 * dy + a21 * dz,
            a02 * b00 + a12 * b10 + a22 * b20, a02 * b01 + a12 * b11 + a22 * b21,
            a02 * b02 + a12 * b12 + a22 * b22, a02 * dx + a12 * dy + a22 * dz)


def wrist_pose(theta, params: TR400Params | None = None) -> np.ndarray:
    """Pose T of frame 5 (the wrist) in the base frame, (A1.1)–(A1.3), (A1.7), (A1.8).

    ``theta``: [θ1…θ5] in rad. Returns a 4×4 pose (m).
    """
    return _pose_floats(theta, params or DEFAULT, sensor=False)


def sensor_pose(theta, params: TR400Params | None = None) -> np.ndarray:
    """Pose T·M of the sensor frame in the base frame (A1.20). ``theta`` in rad, result in m."""
    return _pose_floats(theta, params or DEFAULT, sensor=True)


def _check_singular(theta, p: TR400Params) -> tuple[float, float, float, float]:
    near, reach, c23, s23, c5 = singular_terms(float(theta[1]), float(theta[2]), float(theta[4]), p.a2, p.a3)
    if near == 1:
        raise SingularityError("reach", f"reach singularity: a2*sin(θ2) + a3*cos(θ3) = {reach:.4f} m (wrist on the base axis, A1.5)")
    if near == 2:
        raise SingularityError("elbow", f"elbow singularity: cos(θ2 − θ3) = {c23:.4f} (links 2 and 3 aligned, A1.5)")
    if near == 3:
        raise SingularityError("wrist", f"wrist singularity: cos(θ5) = {c5:.4f} (axis 4 along the tool axis, A1.13)")
    return reach, c23, s23, c5


@jit
def singular_terms(t2, t3, t5, a2, a3):
    """(near, reach, c23, s23, c5) at θ2, θ3, θ5 (rad): which singularity θ is near — 0 none, 1 the
    reach (A1.5), 2 the elbow (A1.5), 3 the wrist (A1.13) (:data:`SINGULAR_REACH_M`, …) — and
    the terms :func:`joint_correction` takes: reach = a2 sin θ2 + a3 cos θ3 (m), cos and
    sin(θ2 − θ3), cos θ5."""
    reach = a2 * math.sin(t2) + a3 * math.cos(t3)
    c23 = math.cos(t2 - t3)
    c5 = math.cos(t5)
    near = 0
    if abs(reach) < SINGULAR_REACH_M:
        near = 1
    elif abs(c23) < SINGULAR_ELBOW:
        near = 2
    elif abs(c5) < SINGULAR_WRIST:
        near = 3
    return near, reach, c23, math.sin(t2 - t3), c5


def joint_error(theta, d_M, params: TR400Params | None = None) -> np.ndarray:
    """Joint corrections e = Δθ for a deviation d_M in sensor coordinates.

    The inverse Jacobian by wrist partitioning (Appendix A1):
    (A1.24) d_M → d_T (frame 5), (A1.10) into system 3, (A1.5) for θ1…θ3 — here with
    the offset D kept, which (A1.5) neglects, so that the result is the exact inverse of
    the Jacobian —, (A1.6) the resulting rotation of system 3, (A1.11)/(A1.12) the
    remaining rotation in frame 5, (A1.13) θ4, θ5 (a least-squares fit: a 5-DOF arm cannot
    roll about the remaining direction).

    ``theta``: [θ1…θ5] rad; ``d_M``: [d1, d2, d3 (m), δ1, δ2, δ3 (rad)] in the sensor frame.
    Returns e, 5 values in rad. Raises :class:`SingularityError` near a singularity.
    """
    return np.array(joint_error_list(theta, d_M, params))


def joint_error_list(theta, d_M, params: TR400Params | None = None) -> list:
    """:func:`joint_error` as a list of 5 plain floats (rad): the engine's per-period call."""
    p = params or DEFAULT
    reach, c23, s23, c5 = _check_singular(theta, p)
    if len(d_M) != 6:
        raise ValueError(f"d_M must have 6 elements, got {len(d_M)}")
    m1, m2, m3, w1, w2, w3 = (float(v) for v in d_M)
    if not all(math.isfinite(v) for v in (m1, m2, m3, w1, w2, w3)):
        raise ValueError("d_M must be finite")
    return list(joint_correction(float(theta[2]), float(theta[3]), float(theta[4]), m1, m2, m3, w1, w2, w3,
                                 p.a2, p.a3, p.D, p.B, reach, c23, s23, c5))


@jit
def joint_correction(t3, t4, t5, m1, m2, m3, w1, w2, w3, a2, a3, D, B, reach, c23, s23, c5):
    """e = Δθ (5-tuple, rad) for ᴹd = (m1, m2, m3 m; w1, w2, w3 rad) at θ3…θ5 (rad), away from the
    singularities: (A1.24), (A1.10), (A1.5) with the offset D, (A1.6), (A1.11)-(A1.13).
    ``reach`` = a2 sin θ2 + a3 cos θ3, ``c23``, ``s23`` = cos, sin(θ2 − θ3), ``c5`` = cos θ5 (checked
    by the caller); arm constants a2, a3, D, B in m."""
    # (A1.24): ᵀv = ᴹv + B̃·ᴹw, ᵀw = ᴹw, with B̃ = [[0,0,-B],[0,0,0],[B,0,0]].
    tv1, tv2, tv3 = m1 - B * w3, m2, m3 + B * w1
    # (A1.10): into system 3 by ³R₅ = Rx(θ4)·Ry(θ5) = [[c5,0,s5],[s4 s5,c4,−s4 c5],[−c4 s5,s4,c4 c5]].
    c4, s4 = math.cos(t4), math.sin(t4)
    s5 = math.sin(t5)
    v1 = c5 * tv1 + s5 * tv3
    v2 = s4 * s5 * tv1 + c4 * tv2 - s4 * c5 * tv3
    v3 = -c4 * s5 * tv1 + s4 * tv2 + c4 * c5 * tv3
    # (A1.5) with the offset D: v1 = r Δθ1; v2 = −D s3 Δθ1 − a2 s23 Δθ2 − a3 Δθ3;
    # v3 = −D c3 Δθ1 + a2 c23 Δθ2.
    s3, c3 = math.sin(t3), math.cos(t3)
    dt1 = v1 / reach
    dt2 = (v3 + D * c3 * dt1) / (a2 * c23)
    dt3 = -(v2 + D * s3 * dt1 + a2 * s23 * dt2) / a3
    # (A1.6): rotation of system 3 caused by Δθ1, Δθ3, then (A1.11) into frame 5 by ⁵R₃ = ³R₅ᵀ.
    q1, q2, q3 = dt3, c3 * dt1, -s3 * dt1
    wb1 = w1 - (c5 * q1 + s4 * s5 * q2 - c4 * s5 * q3)   # (A1.12)
    wb2 = w2 - (c4 * q2 + s4 * q3)
    wb3 = w3 - (s5 * q1 - s4 * c5 * q2 + c4 * c5 * q3)
    return dt1, dt2, dt3, c5 * wb1 + s5 * wb3, wb2   # (A1.13)


def sensor_jacobian(theta, params: TR400Params | None = None) -> np.ndarray:
    """6×5 Jacobian of the sensor frame: d_M (sensor coordinates) per unit Δθ.

    Column i is the twist [v; w] of the sensor frame, expressed in the sensor frame,
    caused by a unit change of θ_i (m/rad and rad/rad). Analytic, from the joint axes.
    """
    p = params or DEFAULT
    th = [float(t) for t in theta]
    S = sensor_pose(th, p)
    R, o = S[:3, :3], S[:3, 3]
    H3 = frame3_pose(th, p)
    Ry = rot_y(th[0])
    elbow = Ry @ np.array([0.0, p.a2 * math.cos(th[1]), p.a2 * math.sin(th[1])])
    x1 = Ry[:, 0]
    R4 = H3[:3, :3] @ rot_x(th[3])
    axes_points = (
        (np.array([0.0, 1.0, 0.0]), np.zeros(3), True),  # θ1 about base y
        (x1, np.zeros(3), False),                        # θ2: translation of link 3 (parallelogram)
        (x1, elbow, True),                               # θ3 about the elbow
        (H3[:3, 0], H3[:3, 3], True),                    # θ4 about x of system 3
        (R4[:, 1], H3[:3, 3], True),                     # θ5 about y after θ4
    )
    J = np.zeros((6, 5))
    for i, (axis, point, rotates) in enumerate(axes_points):
        if i == 1:
            # θ2 swings link 2; link 3 keeps its orientation (θ3 absolute), so the
            # whole forearm translates with the elbow: v = ω × elbow with ω = x1.
            v, w = np.cross(x1, elbow), np.zeros(3)
        else:
            w = axis
            v = np.cross(axis, o - point)
        J[:3, i] = R.T @ v
        J[3:, i] = R.T @ w
    return J


def within_limits(theta, params: TR400Params | None = None, margin: float = 0.0) -> bool:
    p = params or DEFAULT
    return all(lo + margin <= t <= hi - margin for t, lo, hi in zip(theta, p.theta_min, p.theta_max))


def inverse_kinematics(position, axis, guess, params: TR400Params | None = None,
                       tol: float = 1e-10, max_iter: int = 30, offset: np.ndarray | None = None) -> np.ndarray:
    """Numerical 5-DOF inverse kinematics: sensor-frame position and axis (roll free).

    Finds θ with ``sensor_pose(θ)·offset`` at ``position`` (m, base frame) and its z axis
    along ``axis`` (unit vector, base frame), starting from ``guess`` (rad). ``offset`` is an
    optional fixed 4×4 transform after the sensor frame (e.g. a tool description F).
    Damped Newton on the 5×5 system [position (3); axis tilt about sensor x, y (2)]
    with the analytic Jacobian. Raises :class:`IKError` if it does not converge or the
    solution is outside the joint limits.
    """
    p = params or DEFAULT
    target = np.asarray(position, dtype=float)
    zt = np.asarray(axis, dtype=float)
    zt = zt / np.linalg.norm(zt)
    th = np.array(guess, dtype=float)
    off = np.eye(4) if offset is None else np.asarray(offset, dtype=float)
    lo, hi = np.array(p.theta_min), np.array(p.theta_max)
    for _ in range(max_iter):
        S = sensor_pose(th, p) @ off
        R = S[:3, :3]
        ev = R.T @ (target - S[:3, 3])
        ew = R.T @ np.cross(R[:, 2], zt)
        err = np.array([ev[0], ev[1], ev[2], ew[0], ew[1]])
        if float(err @ err) < tol * tol:
            break
        J = sensor_jacobian(th, p)
        if offset is not None:
            J = _offset_jacobian(J, off)
        A = J[[0, 1, 2, 3, 4], :]
        try:
            step = np.linalg.solve(A, err)
        except np.linalg.LinAlgError:
            raise IKError("inverse kinematics: singular Jacobian") from None
        nrm = float(np.max(np.abs(step)))
        if nrm > 0.3:  # damp large steps: stay on the branch of the guess
            step *= 0.3 / nrm
        th = th + step
    else:
        raise IKError(f"inverse kinematics did not converge (residual {math.sqrt(float(err @ err)):.2e})")
    if not within_limits(th, p, margin=-1e-9):
        bad = [i + 1 for i, (t, a, b) in enumerate(zip(th, lo, hi)) if not a - 1e-9 <= t <= b + 1e-9]
        raise IKError(f"inverse kinematics: solution outside the joint limits of θ{bad}")
    return th


def _offset_jacobian(J: np.ndarray, off: np.ndarray) -> np.ndarray:
    """Re-express a sensor-frame twist Jacobian in the frame S·off (adjoint of off⁻¹)."""
    Ro, po = off[:3, :3], off[:3, 3]
    out = np.empty_like(J)
    w = J[3:]
    v = J[:3] + np.cross(w.T, po).T  # velocity of the offset point, sensor coordinates
    out[:3] = Ro.T @ v
    out[3:] = Ro.T @ w
    return out


def home_theta(params: TR400Params | None = None) -> np.ndarray:
    p = params or DEFAULT
    return np.array(p.home, dtype=float)


def inertia_terms(params: TR400Params | None = None) -> dict:
    """Rigid-link inertia coefficients of (7.15)/(7.16), from the A2.2 constants (A2.3).

    J1 = m3 a2² + J1' (θ2), J2 = m3 R² (θ3), J12 = m3 a2 b̄ (coupling, × sin φ),
    J3 = m3 B² and J13 = m3 a2 D̄ for the first elastic mode (A2.15). kg m².
    """
    p = params or DEFAULT
    m, first, second = p.link3_moments()
    a3 = p.a3
    k = 1.0 - p.mu_ratio
    # β(r) = r − r²/a3 (A2.15); m3·∫ i(r) β dr and m3·∫ i(r) β² dr. The lumped masses
    # sit where β = 0 (r = 0 and r = a3), so only the distributed part contributes.
    mu0 = p.mu0
    def mom(k_pow):  # ∫0^a3 μ(r) r^k dr for the distributed part
        return mu0 * (a3 ** (k_pow + 1) / (k_pow + 1) - k * a3 ** (k_pow + 1) / (k_pow + 2))
    D_bar = mom(1) - mom(2) / a3
    B2 = mom(4) / a3**2 - 2 * mom(3) / a3 + mom(2)
    J1p = p.J2_cg + p.m2 * p.r2**2
    return {
        "J1": p.m3 * p.a2**2 + J1p,
        "J2": second,
        "J3": B2,
        "J12": p.a2 * first,
        "J13": p.a2 * D_bar,
        "J1_prime": J1p,
    }


DEFAULT = TR400Params()
