"""Motion recording: the program C sampled at a fixed rate (80 Hz by default).

Two configurations (Section 4.1):

- **hand-operated tool** (Fig. 2.3): ``C = T·M·ᴹD`` (2.11) — wrist pose from the measured
  joint angles, the sensor mount, and the displacement ᴹD computed from the *measurements*
  with the accurate inverse (Section 2.2: recording needs accuracy, tracking needs speed).
  The recording is exact even while the robot lags, because ᴹD carries the lag.
- **assisted tool operation** (Fig. 4.4): ``C = T·E`` (4.1) — the tool is fixed to the robot,
  E = M·F is constant, the sensor only guides the robot.

Each sample is also compared with where the marker truly was (the operator's C), which gives
the recording error of the report. Samples stream to an optional journal (crash safety).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from robot_models import tr400

from .program import MotionProgram


class Recorder:
    """Collects program samples; ``due(t)`` says when the next one is.

    mode: "hand-operated" or "assisted"; rate_hz: sample rate; M: sensor mount (4×4, frame 5);
    E: tool description for assisted mode (4×4, frame 5; default M, the tool where the sensor is).
    """

    def __init__(self, mode: str, rate_hz: float, arm: tr400.TR400Params, M: np.ndarray,
                 E: np.ndarray | None = None, journal=None):
        if mode not in ("hand-operated", "assisted"):
            raise ValueError(f"unknown recording mode {mode!r}")
        if not rate_hz > 0:
            raise ValueError("recording rate must be positive")
        self.mode = mode
        self.rate_hz = float(rate_hz)
        self.period = 1.0 / self.rate_hz
        self.arm = arm
        self.M = np.asarray(M, dtype=float)
        self.E = self.M.copy() if E is None else np.asarray(E, dtype=float)
        self.journal = journal
        self.next_t = 0.0
        self._t: list[float] = []
        self._pos: list[np.ndarray] = []
        self._R: list[np.ndarray] = []
        self._joints: list[np.ndarray] = []
        self._pos_err: list[float] = []
        self._axis_err: list[float] = []

    def due(self, t: float) -> bool:
        return t >= self.next_t - 1e-9

    def add(self, t: float, theta: np.ndarray, D_measured: np.ndarray | None, C_true: np.ndarray | None,
            joints: np.ndarray | None = None) -> np.ndarray:
        """Record one sample at time t (s).

        ``theta``: the angles T is computed from (rad); ``D_measured``: ᴹD from the accurate
        inverse (hand-operated); ``C_true``: where the marker truly was, for the error figures;
        ``joints``: the joint-sensor readings stored with the sample (default ``theta``).
        """
        joints = theta if joints is None else joints
        T = tr400.wrist_pose(theta, self.arm)
        if self.mode == "hand-operated":
            C = T @ self.M @ D_measured  # (2.11)
        else:
            C = T @ self.E  # (4.1)
        self._t.append(float(t))
        self._pos.append(C[:3, 3].copy())
        self._R.append(C[:3, :3].copy())
        self._joints.append(np.array(joints, dtype=float))
        if C_true is not None:
            self._pos_err.append(float(np.linalg.norm(C[:3, 3] - C_true[:3, 3])))
            c = float(np.dot(C[:3, 2], C_true[:3, 2]))
            self._axis_err.append(math.acos(max(-1.0, min(1.0, c))))
        if self.journal is not None:
            self.journal.append(float(t), C[:3, 3], tr400.quat_from_matrix(C[:3, :3]), joints)
        # next sample on the fixed grid k/rate (the loop may land up to one physics step late)
        k = math.floor(t * self.rate_hz + 1e-6) + 1
        self.next_t = k * self.period
        return C

    def __len__(self) -> int:
        return len(self._t)

    def program(self, **meta) -> MotionProgram:
        n = len(self._t)
        q = Rotation.from_matrix(np.array(self._R)).as_quat() if n else np.zeros((0, 4))
        return MotionProgram(
            t=np.array(self._t), position=np.array(self._pos).reshape(n, 3), quaternion=q.reshape(n, 4),
            joints=np.array(self._joints).reshape(n, 5), mode=self.mode, sample_rate_hz=self.rate_hz,
            base_frame=np.eye(4), tool=np.eye(4) if self.mode == "hand-operated" else self.E,
            sensor_mount=self.M, meta=dict(meta))

    def error_figures(self) -> dict:
        """Recorded vs true marker path: position RMS/max (m), axis RMS (rad)."""
        if not self._pos_err:
            return {"recording_position_error_rms_m": None, "recording_position_error_max_m": None,
                    "recording_axis_error_rms_rad": None}
        e = np.array(self._pos_err)
        a = np.array(self._axis_err)
        return {"recording_position_error_rms_m": float(np.sqrt(np.mean(e**2))),
                "recording_position_error_max_m": float(e.max()),
                "recording_axis_error_rms_rad": float(np.sqrt(np.mean(a**2)))}
