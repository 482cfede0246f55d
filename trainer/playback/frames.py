"""Program modification for playback: new work frame B, new tool F, new sensor/dummy mount M.

Frames of Section 2 (Fig. 2.2, 2.4), all 4×4 homogeneous transformations (2.1):

- ``T``  the wrist (frame 5) in the robot base frame, from the joint angles (A1.8);
- ``M``  the sensor frame in the wrist frame (A1.20: R_M = I, p_M = [0, −B, 0]);
- ``ᴹD`` the displacement of the tool marker seen from the sensor frame (Section 3);
- ``C``  the recorded tool-marker pose, C = T·M·ᴹD (2.11), given in the program's base frame;
- ``F``  the tool description: the tool tip (the frame that must follow the program) in the
  marker frame, so the tool tip of the recording is ``C·F`` (Fig. 2.2: ᵀC = M·ᴹD·F);
- ``B``  the work frame the program is referred to at playback (Section 2.3).

Recording gives samples ``C_k`` and the program carries the F it was recorded with
(``MotionProgram.tool``, F_rec) and the frame its samples are in (``base_frame``, B_rec).
At playback the robot carries the tool on the sensor or a dummy with mount ``M'`` and a tool
described by ``F'`` (``ᴹD = I``: the marker frame coincides with the sensor frame). The tool tip
must follow the program referred to B::

    P_k = B · C_k · F_rec                   desired tool-tip pose in the robot base   (2.4)
    T_k · M' · F' = P_k                     the robot's tool tip on it                 (2.11), ᴹD = I
    T_k = P_k · F'⁻¹ · M'⁻¹                 the wrist pose to reach                    (2.5)
    S_k = T_k · M₀ = P_k · (M₀⁻¹ M' F')⁻¹    the sensor pose of ``tr400.sensor_pose`` (M₀ of A1.20)

So ``W = M'·F'`` is the fixed transform from the wrist frame to the tool tip, and
``M₀⁻¹·W`` the ``offset`` after the sensor frame that ``tr400.inverse_kinematics`` takes. The
defaults: B = B_rec (the program stays where it was recorded), F' = F_rec (same tool),
M' = M₀ (the sensor, or a dummy with the same description, Section 2.3); with all three the
sensor frame simply follows the recorded marker, S_k = C_k. Only the tool-tip position and
tool axis (z of P_k) are reached: the TR400 has 5 joints and the roll about the axis is free.

An executed wrist pose T maps back to the program's own frame, comparable sample by sample
with the input C: ``C_exec = B⁻¹ · T · M' · F' · F_rec⁻¹`` (:meth:`ProgramFrames.to_program`).

Flags: ``frame_from_flag("dx,dy,dz,rx,ry,rz")`` in m and degrees; the rotation is
``R = Rz(rz)·Ry(ry)·Rx(rx)``: first about the base x axis, then about the base y axis, then
about the base z axis (fixed axes), then the translation [dx, dy, dz] in the base frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from robot_models import tr400

from trainer.errors import ConfigError


def _numbers(text: str, counts: tuple[int, ...], what: str) -> list[float]:
    if not isinstance(text, str):
        raise ConfigError(f"{what}: expected text like {'/'.join(map(str, counts))} comma-separated numbers")
    parts = [p.strip() for p in text.replace(";", ",").split(",")]
    if len(parts) not in counts:
        raise ConfigError(f"{what} {text!r}: expected {' or '.join(map(str, counts))} comma-separated numbers, got {len(parts)}")
    vals = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise ConfigError(f"{what} {text!r}: {p!r} is not a number") from None
        if not math.isfinite(v):
            raise ConfigError(f"{what} {text!r}: {p!r} is not a finite number")
        vals.append(v)
    return vals


def pose_from_xyz_rpy(dx: float, dy: float, dz: float, rx: float, ry: float, rz: float) -> np.ndarray:
    """4×4 pose: translation [dx, dy, dz] (m), rotation Rz(rz)·Ry(ry)·Rx(rx) (rad, base axes)."""
    R = tr400.rot_z(rz) @ tr400.rot_y(ry) @ tr400.rot_x(rx)
    return tr400.homogeneous(R, [dx, dy, dz])


def frame_from_flag(text: str) -> np.ndarray:
    """B from ``"dx,dy,dz,rx,ry,rz"``: m and degrees, rotations about base x, then y, then z.

    Raises :class:`ConfigError` (exit 2) naming the problem on bad text.
    """
    dx, dy, dz, rx, ry, rz = _numbers(text, (6,), "--frame")
    return pose_from_xyz_rpy(dx, dy, dz, math.radians(rx), math.radians(ry), math.radians(rz))


def tool_from_flag(text: str) -> np.ndarray:
    """F from ``"dx,dy,dz"`` (m, a pure translation in the marker/sensor frame) or the 6-value
    form of :func:`frame_from_flag`. Raises :class:`ConfigError` on bad text."""
    vals = _numbers(text, (3, 6), "--tool")
    if len(vals) == 3:
        return tr400.homogeneous(np.eye(3), vals)
    dx, dy, dz, rx, ry, rz = vals
    return pose_from_xyz_rpy(dx, dy, dz, math.radians(rx), math.radians(ry), math.radians(rz))


def check_pose(H, name: str) -> np.ndarray:
    """A 4×4 homogeneous pose with an orthonormal rotation, else :class:`ConfigError`."""
    H = np.asarray(H, dtype=float)
    if H.shape != (4, 4) or not np.all(np.isfinite(H)):
        raise ConfigError(f"{name}: expected a finite 4x4 pose, got shape {H.shape}")
    R = H[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0 or not np.allclose(H[3], [0, 0, 0, 1]):
        raise ConfigError(f"{name}: not a rigid transformation (rotation not orthonormal or last row not 0 0 0 1)")
    return H


def refer(poses: np.ndarray, B: np.ndarray) -> np.ndarray:
    """B·C for every pose of ``poses`` (N, 4, 4) (2.4)."""
    return np.einsum("ij,njk->nik", B, poses)


@dataclass
class ProgramFrames:
    """The frames of one playback: B, F_rec, F', M' (4×4 each; see the module docstring).

    ``B``: work frame in the robot base; ``F_rec``: tool of the recording (marker → tool tip);
    ``F``: tool at playback (sensor/dummy frame → tool tip); ``M``: mount at playback (frame 5 →
    sensor/dummy frame); ``M0``: the mount that ``tr400.sensor_pose`` uses (A1.20).
    """

    B: np.ndarray = field(default_factory=lambda: np.eye(4))
    F_rec: np.ndarray = field(default_factory=lambda: np.eye(4))
    F: np.ndarray = field(default_factory=lambda: np.eye(4))
    M: np.ndarray = field(default_factory=lambda: tr400.sensor_mount())
    M0: np.ndarray = field(default_factory=lambda: tr400.sensor_mount())

    @classmethod
    def for_program(cls, program, frame=None, tool=None, mount=None,
                    arm: tr400.TR400Params | None = None) -> "ProgramFrames":
        """Frames for ``program`` (a MotionProgram) with the optional replacements B, F', M'."""
        M0 = tr400.sensor_mount(arm)
        F_rec = check_pose(program.tool, "program tool F")
        B = check_pose(program.base_frame if frame is None else frame, "frame B")
        F = F_rec if tool is None else check_pose(tool, "tool F")
        M = M0 if mount is None else check_pose(mount, "mount M")
        return cls(B=B, F_rec=F_rec, F=F, M=M, M0=M0)

    @property
    def wrist_to_tool(self) -> np.ndarray:
        """W = M'·F': the tool tip in the wrist frame 5."""
        return self.M @ self.F

    @property
    def sensor_offset(self) -> np.ndarray:
        """M₀⁻¹·M'·F': the tool tip in the frame of ``tr400.sensor_pose`` (the IK ``offset``)."""
        return tr400.invert_pose(self.M0) @ self.wrist_to_tool

    def desired_tool_poses(self, C: np.ndarray) -> np.ndarray:
        """P = B·C·F_rec (N, 4, 4): where the tool tip must be, robot base frame."""
        return refer(C, self.B) @ self.F_rec

    def to_program(self, T: np.ndarray) -> np.ndarray:
        """Executed wrist poses T (N, 4, 4) → marker poses in the program's frame, B⁻¹·T·M'·F'·F_rec⁻¹."""
        right = self.wrist_to_tool @ tr400.invert_pose(self.F_rec)
        return refer(np.asarray(T, dtype=float), tr400.invert_pose(self.B)) @ right
