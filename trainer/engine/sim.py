"""The PyBullet world: the TR400 arm, its sensor housing and the tool-marker body.

One :class:`ArmSim` owns one PyBullet client and passes its id on every call. DIRECT
mode by default (GUI optional), fixed time step (1 ms), default joint motors disabled,
joint torques applied each step.

Frames. PyBullet's world is z-up; the dissertation's base frame is y-up. The one
conversion is ``BASE_TO_WORLD`` (a rotation; the base-frame origin — the shoulder,
on the θ1 axis — is the world origin, the floor at world z = −1 m):

    world x = base z (reach),  world y = base x (lateral),  world z = base y (up).

Angles. The URDF is a serial chain; the dissertation's θ3 is absolute (parallelogram).
:func:`theta_to_q` / :func:`q_to_theta` map angles and rates, and
:func:`theta_torque_to_q` maps torques back by virtual work (τ_θ·δθ = τ_q·δq).
"""
from __future__ import annotations

import math
import os
import tempfile

import numpy as np

from robot_models._jit import jit


def _import_pybullet_quietly():
    """``import pybullet`` without the "pybullet build time: …" line its C module prints to
    stderr on import: it would head every command's messages, errors included."""
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        sys.stderr.flush()
        saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    except (OSError, ValueError, AttributeError):  # no real file descriptor 2: import as is
        import pybullet
        return pybullet
    try:
        os.dup2(devnull, 2)
        import pybullet
        return pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


pb = _import_pybullet_quietly()

from robot_models import tr400  # noqa: E402
from robot_models.tr400 import TR400Params  # noqa: E402
from robot_models.urdf import PEDESTAL_HEIGHT_M, marker_urdf, robot_urdf  # noqa: E402

#: Rotation taking base-frame vectors (y up) into PyBullet's world (z up).
BASE_TO_WORLD = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
WORLD_TO_BASE = BASE_TO_WORLD.T

#: Indices of the URDF's movable joints and of the links whose frames matter.
JOINT_INDICES = (0, 1, 2, 3, 4)
LINK_FRAME5 = 4
LINK_SENSOR = 5


def theta_to_q(theta) -> np.ndarray:
    """URDF joint angles q from the dissertation's θ (rad): q3 = θ3 − θ2."""
    t = np.asarray(theta, dtype=float)
    return np.array([t[0], t[1], t[2] - t[1], t[3], t[4]])


def q_to_theta(q) -> np.ndarray:
    """θ from URDF joint angles: θ3 = q2 + q3 (also maps rates)."""
    q = np.asarray(q, dtype=float)
    return np.array([q[0], q[1], q[1] + q[2], q[3], q[4]])


#: dq/dθ, constant: q = Q·θ.
Q_OF_THETA = np.array([
    [1, 0, 0, 0, 0],
    [0, 1, 0, 0, 0],
    [0, -1, 1, 0, 0],
    [0, 0, 0, 1, 0],
    [0, 0, 0, 0, 1],
], dtype=float)


def theta_torque_to_q(tau_theta) -> np.ndarray:
    """URDF joint torques equivalent to torques on θ (virtual work, τ_θ = Qᵀ τ_q).

    τ_q3 = τ_θ3 and τ_q2 = τ_θ2 + τ_θ3.
    """
    t = np.asarray(tau_theta, dtype=float)
    return np.array([t[0], t[1] + t[2], t[2], t[3], t[4]])


def q_torque_to_theta(tau_q) -> np.ndarray:
    """Generalised forces on θ from URDF joint torques: τ_θ = Qᵀ·τ_q."""
    return Q_OF_THETA.T @ np.asarray(tau_q, dtype=float)


def pose_world_to_base(pos, quat_xyzw) -> np.ndarray:
    """4×4 base-frame pose from a PyBullet world position and quaternion (x, y, z, w)."""
    R = np.array(pb.getMatrixFromQuaternion(quat_xyzw)).reshape(3, 3)
    return tr400.homogeneous(WORLD_TO_BASE @ R, WORLD_TO_BASE @ np.asarray(pos, dtype=float))


def pose_base_to_world(H: np.ndarray) -> tuple[list, list]:
    """PyBullet world position and quaternion (x, y, z, w) of a 4×4 base-frame pose."""
    R = BASE_TO_WORLD @ H[:3, :3]
    pos = BASE_TO_WORLD @ H[:3, 3]
    return pos.tolist(), tr400.quat_from_matrix(R)


def gravity_torque(theta, p: TR400Params) -> np.ndarray:
    """Torque on θ that holds the arm against gravity, ∂V/∂θ, V = g Σ m·y (N m).

    This is what the TR400's spring balancing supplies on joints 2 and 3 (Section 1.3);
    joints 1 (vertical axis), 4 and 5 (masses centred on the wrist point) carry none.
    Link 3's cm is on its axis; wrist and sensor masses sit on the wrist point.
    """
    m3, first, _ = p.link3_moments()
    s2, c3 = math.sin(float(theta[1])), math.cos(float(theta[2]))
    # y of the cms: link 2: r2 c2; link 3 and wrist: a2 c2 − (first moment / mass) s3.
    dV2 = -p.g * s2 * (p.m2 * p.r2 + m3 * p.a2)
    dV3 = -p.g * c3 * first
    return np.array([0.0, dV2, dV3, 0.0, 0.0])


@jit
def urdf_torques(t1, t2, t3, t4, t5, th2, th3, g2, g3):
    """The URDF joints' torques (N m) for joint torques τ on θ (N m), spring balance included.

    The balance cancels gravity on links 2 and 3 (:func:`robot_models.tr400.gravity_torque`,
    its constants ``g2``, ``g3`` precomputed: 0 when off); virtual work maps τ on θ to the URDF's
    q (θ3 = q2 + q3): τ_q = [τ1, τ2 + τ3, τ3, τ4, τ5].
    """
    if g2 != 0.0 or g3 != 0.0:
        t2 -= g2 * math.sin(th2)
        t3 -= g3 * math.cos(th3)
    return t1, t2 + t3, t3, t4, t5


class ArmSim:
    """A PyBullet world with the TR400 and a tool marker, stepped at a fixed ``dt``.

    ``gravity``: gravity on; ``spring_balance``: add :func:`gravity_torque` to the applied
    torques (the TR400's springs). State is read and written in θ coordinates.
    """

    def __init__(self, params: TR400Params | None = None, dt: float = 1e-3, gravity: bool = True,
                 spring_balance: bool = True, gui: bool = False, with_marker: bool = True):
        self.params = params or TR400Params()
        self.dt = float(dt)
        if not (0 < self.dt <= 0.01):
            raise ValueError(f"physics time step must be in (0, 10 ms], got {self.dt}")
        self.gravity = bool(gravity)
        self.spring_balance = bool(spring_balance)
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        c = self.client
        pb.setTimeStep(self.dt, physicsClientId=c)
        pb.setGravity(0, 0, -self.params.g if self.gravity else 0.0, physicsClientId=c)
        pb.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1, physicsClientId=c)
        from scipy.spatial.transform import Rotation

        self._base_quat = list(Rotation.from_matrix(BASE_TO_WORLD).as_quat())
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "tr400.urdf")
            with open(path, "w") as fh:
                fh.write(robot_urdf(self.params))
            self.robot = pb.loadURDF(path, [0, 0, 0], self._base_quat, useFixedBase=True,
                                     flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
            self.marker = None
            self._marker_rows = None  # a pose set but not yet handed to PyBullet (set_marker_pose)
            if with_marker:
                mpath = os.path.join(tmp, "marker.urdf")
                with open(mpath, "w") as fh:
                    fh.write(marker_urdf())
                self.marker = pb.loadURDF(mpath, [0, 0, 0], [0, 0, 0, 1], useFixedBase=False,
                                          physicsClientId=c)
                # The marker is moved kinematically each step; it must not feel gravity or collide.
                pb.changeDynamics(self.marker, -1, mass=0.0, physicsClientId=c)
                pb.setCollisionFilterGroupMask(self.marker, -1, 0, 0, physicsClientId=c)
        for j in range(pb.getNumJoints(self.robot, physicsClientId=c)):
            pb.changeDynamics(self.robot, j, linearDamping=0.0, angularDamping=0.0,
                              jointDamping=0.0, physicsClientId=c)
            pb.setCollisionFilterGroupMask(self.robot, j, 0, 0, physicsClientId=c)
        # Disable the default velocity motors so that only our torques act.
        pb.setJointMotorControlArray(self.robot, JOINT_INDICES, pb.VELOCITY_CONTROL,
                                     forces=[0.0] * 5, physicsClientId=c)
        g = gravity_torque([0.0, math.pi / 2, 0.0, 0.0, 0.0], self.params)
        self._g2, self._g3 = -float(g[1]), -float(gravity_torque(np.zeros(5), self.params)[2])
        self.floor_z = -PEDESTAL_HEIGHT_M
        self.time = 0.0
        self.set_theta(tr400.home_theta(self.params))

    # ---- state ----
    def set_theta(self, theta, dtheta=None) -> None:
        """Place the arm at θ (rad) with rates dθ (rad/s, default zero)."""
        q = theta_to_q(theta)
        dq = theta_to_q(np.zeros(5) if dtheta is None else dtheta)
        for j, (qi, dqi) in enumerate(zip(q, dq)):
            pb.resetJointState(self.robot, j, float(qi), float(dqi), physicsClientId=self.client)

    def read_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(θ, dθ/dt) in rad and rad/s."""
        th, dth = self.read_state_lists()
        return np.array(th), np.array(dth)

    def read_state_lists(self) -> tuple[list, list]:
        """(θ, dθ/dt) as two lists of 5 floats (rad, rad/s): the engine's per-step read.

        The same numbers as :meth:`read_state` without the two numpy allocations.
        """
        # each state is (position, velocity, reaction forces, applied torque); unpacking all four
        # by name builds no list per joint (``*_`` would)
        (q1, w1, _, _), (q2, w2, _, _), (q3, w3, _, _), (q4, w4, _, _), (q5, w5, _, _) = pb.getJointStates(
            self.robot, JOINT_INDICES, physicsClientId=self.client)
        # q_to_theta, inlined: this runs every physics step
        return [q1, q2, q2 + q3, q4, q5], [w1, w2, w2 + w3, w4, w5]

    # ---- actuation ----
    def balance_constants(self) -> tuple[float, float]:
        """(g2, g3) of :func:`urdf_torques`: the spring balance's torques (N m), 0 when it is off."""
        if self.spring_balance and self.gravity:
            return self._g2, self._g3
        return 0.0, 0.0

    def apply_torques(self, tau_theta, theta=None) -> None:
        """Joint torques on θ (N m) for the next step; spring balancing is added if on.

        ``theta``: the current θ if the caller has just read it (saves a PyBullet call).
        """
        t1, t2, t3, t4, t5 = (float(v) for v in tau_theta)
        g2, g3 = self.balance_constants()
        if theta is None and (g2 or g3):
            theta, _ = self.read_state_lists()
        th2, th3 = (float(theta[1]), float(theta[2])) if theta is not None else (0.0, 0.0)
        pb.setJointMotorControlArray(self.robot, JOINT_INDICES, pb.TORQUE_CONTROL,
                                     forces=list(urdf_torques(t1, t2, t3, t4, t5, th2, th3, g2, g3)),
                                     physicsClientId=self.client)

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self.client)
        self.time += self.dt

    # ---- poses ----
    def link_pose(self, link_index: int) -> np.ndarray:
        """Base-frame 4×4 pose of a URDF link frame (not its centre of mass)."""
        st = pb.getLinkState(self.robot, link_index, computeForwardKinematics=True, physicsClientId=self.client)
        return pose_world_to_base(st[4], st[5])

    def wrist_pose(self) -> np.ndarray:
        """Frame 5 (T) as PyBullet has it."""
        return self.link_pose(LINK_FRAME5)

    def sensor_pose(self) -> np.ndarray:
        """Sensor frame (T·M) as PyBullet has it."""
        return self.link_pose(LINK_SENSOR)

    def set_marker_pose(self, C: np.ndarray) -> None:
        """Drive the tool-marker body to the base-frame pose C (4×4, or its top three rows as lists).

        The body is massless and collides with nothing, so no physics step depends on where it
        is: the pose is kept and handed to PyBullet only when something reads the body back
        (:meth:`marker_pose`). The record loop sets it every control period and at every
        recorded sample; a PyBullet reset each time would be a call into PyBullet for nothing.
        """
        if self.marker is None:
            raise RuntimeError("this simulation has no marker body")
        self._marker_rows = C  # (as given: a caller hands a pose it no longer changes)

    def _push_marker(self) -> None:
        C, self._marker_rows = self._marker_rows, None
        if C is None:
            return
        rows = (C.tolist() if isinstance(C, np.ndarray) else C)[:3]
        # pose_base_to_world on plain floats: BASE_TO_WORLD only permutes the rows
        # (world x, y, z = base z, x, y), so the numbers are the same
        r0, r1, r2 = rows
        pos = [float(r2[3]), float(r0[3]), float(r1[3])]
        quat = tr400.quat_from_matrix((r2, r0, r1))
        pb.resetBasePositionAndOrientation(self.marker, pos, quat, physicsClientId=self.client)

    def marker_pose(self) -> np.ndarray:
        """The marker body's base-frame pose (4×4), as PyBullet has it."""
        self._push_marker()
        pos, quat = pb.getBasePositionAndOrientation(self.marker, physicsClientId=self.client)
        return pose_world_to_base(pos, quat)

    def marker_deviation(self) -> np.ndarray:
        """The true relative pose ᴹD = (T·M)⁻¹·C of marker and sensor housing (2.11)."""
        return tr400.invert_pose(self.sensor_pose()) @ self.marker_pose()

    # ---- dynamics ----
    def mass_matrix(self, theta=None) -> np.ndarray:
        """5×5 mass matrix in θ coordinates, M_θ = Qᵀ·M_q·Q (kg m²)."""
        if theta is None:
            theta, _ = self.read_state()
        Mq = np.array(pb.calculateMassMatrix(self.robot, list(theta_to_q(theta)), physicsClientId=self.client))
        return Q_OF_THETA.T @ Mq @ Q_OF_THETA

    def close(self) -> None:
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
