"""A recorded motion program: the samples of the tool-marker pose C in the base frame.

This is the in-memory form of a ``*.motion.json`` file (``trainer.files.motion_file`` reads and
writes it). Poses are of the tool-marker frame in the TR400 base frame (y up, z reach,
x lateral), SI units; quaternions scalar-last (x, y, z, w) as scipy uses.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

MODES = ("hand-operated", "assisted")
DEFAULT_RATE_HZ = 80.0  # Hz, the recording rate, taken for a program of one sample


def nominal_rate_hz(t) -> float:
    """The nominal sample rate [Hz] of sample times t [s]: 1 / median interval to 9 significant
    digits; :data:`DEFAULT_RATE_HZ` for a single sample or a degenerate spacing."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        return DEFAULT_RATE_HZ
    with np.errstate(all="ignore"):
        rate = 1.0 / float(np.median(np.diff(t)))
    return float(f"{rate:.9g}") if math.isfinite(rate) and rate > 0 else DEFAULT_RATE_HZ


@dataclass
class MotionProgram:
    """Samples of a program.

    t: (N,) s, strictly increasing; position: (N, 3) m; quaternion: (N, 4) unit, (x, y, z, w);
    joints: (N, 5) rad or None; base_frame, tool (F), sensor_mount (M): 4×4 poses the
    program is referred to; mode: ``"hand-operated"`` (C = T·M·ᴹD, 2.11) or ``"assisted"``
    (C = T·E, 4.1); meta: free-form JSON-able dict. spray: (N,) gun trigger, flow fraction
    0…1 (held from each sample to the next), or None: no trigger recorded (the gun counts as on
    throughout); process: the gun parameters (``robot_models.paint.PaintParams.process``) or None.
    sample_rate_hz: the nominal rate, 1 / median interval (the motion-file loader refuses a rate
    the times disagree with); None (the default): taken from t.
    """

    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    joints: np.ndarray | None = None
    mode: str = "hand-operated"
    sample_rate_hz: float | None = None
    base_frame: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    sensor_mount: np.ndarray = field(default_factory=lambda: np.eye(4))
    meta: dict = field(default_factory=dict)
    spray: np.ndarray | None = None
    process: dict | None = None

    def __post_init__(self):
        if self.sample_rate_hz is None:
            self.sample_rate_hz = nominal_rate_hz(self.t)

    def __len__(self) -> int:
        return int(len(self.t))

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def poses(self) -> np.ndarray:
        """(N, 4, 4) homogeneous poses C of the samples."""
        n = len(self.t)
        H = np.zeros((n, 4, 4))
        H[:, :3, :3] = Rotation.from_quat(self.quaternion).as_matrix()
        H[:, :3, 3] = self.position
        H[:, 3, 3] = 1.0
        return H

    @classmethod
    def from_poses(cls, t, poses, joints=None, **kw) -> "MotionProgram":
        poses = np.asarray(poses, dtype=float)
        q = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
        return cls(t=np.asarray(t, dtype=float), position=poses[:, :3, 3].copy(), quaternion=q,
                   joints=None if joints is None else np.asarray(joints, dtype=float), **kw)
