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

from robot_models import _jit, tr400

from trainer.files.program import MotionProgram
from trainer.record import record_chain


#: samples per storage block of the recorder (see :class:`_SampleStore`)
BLOCK_SAMPLES = 4096


class _SampleStore:
    """The recorded samples, compactly: 13 float64 per sample (t, position, quaternion, joints).

    Samples go into a block of rows ``[t, x, y, z, R (9, row-major), θ1…θ5]``; a full block is
    turned into ``[t, x, y, z, qx, qy, qz, qw, θ1…θ5]`` with scipy's ``Rotation`` (the same
    numbers as converting all rotations at the end) and kept. 104 bytes per sample: one hour
    at 80 Hz is 30 MB, where lists of small arrays took about five times that.
    """

    RAW = 18    # t, p (3), R (9), joints (5)

    def __init__(self, block: int = BLOCK_SAMPLES):
        self.block = int(block)
        self._done: list[np.ndarray] = []
        self._raw = np.empty((self.block, self.RAW))
        self._k = 0
        self.n = 0

    def append(self, row: list) -> None:
        self._raw[self._k] = row
        self._k += 1
        self.n += 1
        if self._k == self.block:
            self._done.append(self._compact(self._raw))
            self._k = 0

    @staticmethod
    def _compact(raw: np.ndarray) -> np.ndarray:
        out = np.empty((len(raw), 13))
        out[:, :4] = raw[:, :4]
        if len(raw):
            out[:, 4:8] = Rotation.from_matrix(raw[:, 4:13].reshape(-1, 3, 3)).as_quat()
        out[:, 8:] = raw[:, 13:]
        return out

    def array(self) -> np.ndarray:
        """(n, 13): t, position (3), quaternion (4, x y z w), joints (5)."""
        return np.concatenate(self._done + [self._compact(self._raw[:self._k])])


class Recorder:
    """Collects program samples; ``due(t)`` says when the next one is.

    mode: "hand-operated" or "assisted"; rate_hz: sample rate; M: sensor mount (4×4, frame 5);
    E: tool description for assisted mode (4×4, frame 5; default M, the tool where the sensor is).
    Memory: 104 bytes per sample (:class:`_SampleStore`); the error figures are running sums.
    trigger: the gun trigger read with each sample, ``trigger(t)`` → flow fraction 0…1 (the
    program's ``spray``), or None (no trigger recorded).
    """

    def __init__(self, mode: str, rate_hz: float, arm: tr400.TR400Params, M: np.ndarray,
                 E: np.ndarray | None = None, journal=None, trigger=None):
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
        self._trigger = trigger
        self._spray: list[float] = []
        self.next_t = 0.0
        self._store = _SampleStore()
        self._n_err = 0            # samples with a true marker pose
        self._sum_pos_err2 = 0.0   # m², Σ |C − C_true|²
        self._max_pos_err = 0.0    # m
        self._sum_axis_err2 = 0.0  # rad², Σ angle(z_C, z_true)²
        # the pose arithmetic of a sample: trainer.record.record_chain.compose_sample
        self._a = record_chain.arm_constants(arm)
        self._out = _jit.block(np.zeros((3, 18)))
        self._C4 = _jit.block(np.zeros((4, 4)))
        self._Mx, self._Ex = _jit.block(self.M), _jit.block(self.E)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`add` runs compiled (:mod:`robot_models._jit`)."""
        return _jit.enabled()

    def due(self, t: float) -> bool:
        return t >= self.next_t - 1e-9

    def add(self, t: float, theta: np.ndarray, D_measured: np.ndarray | None, C_true: np.ndarray | None,
            joints: np.ndarray | None = None) -> np.ndarray:
        """Record one sample at time t (s).

        ``theta``: the angles T is computed from (rad); ``D_measured``: ᴹD from the accurate
        inverse (hand-operated); ``C_true``: where the marker truly was, for the error figures;
        ``joints``: the joint-sensor readings stored with the sample (default ``theta``).
        Returns C (4×4), composed by :func:`trainer.record.record_chain.compose_sample`.
        """
        joints = theta if joints is None else joints
        if self._trigger is not None:
            self._spray.append(float(self._trigger(t)))
        hand = self.mode == "hand-operated"
        out, C4 = self._out, self._C4
        t = float(t)
        has_true = C_true is not None
        record_chain.compose_sample(self._a, t, _jit.vector(theta), hand, _jit.block(np.asarray(D_measured, dtype=float))
                                    if hand else self._Ex, self._Mx, self._Ex, has_true,
                                    _jit.block(C_true) if has_true else self._Mx, _jit.vector(joints), out, C4)
        self._store.append(out[2])
        head = _jit.floats(out[0], 0, 14)
        if has_true:
            self._count_error(head[12], head[13])
        if self.journal is not None:
            self.journal.append(t, [head[3], head[7], head[11]],
                                tr400.quat_from_matrix((head[0:4], head[4:8], head[8:12])), _jit.floats(out[2], 13, 18))
        self._schedule_next(t)
        return np.array(C4)

    def _count_error(self, e2: float, axis: float) -> None:
        """One sample's recording error: |C − C_true|² (m²) and the axis angle (rad)."""
        self._n_err += 1
        self._sum_pos_err2 += e2
        self._max_pos_err = max(self._max_pos_err, math.sqrt(e2))
        self._sum_axis_err2 += axis * axis

    def _schedule_next(self, t: float) -> None:
        """The next sample on the fixed grid k/rate (the loop may land up to one physics step late)."""
        k = math.floor(t * self.rate_hz + 1e-6) + 1
        self.next_t = k * self.period

    def __len__(self) -> int:
        return self._store.n

    def program(self, **meta) -> MotionProgram:
        a = self._store.array()
        return MotionProgram(
            t=a[:, 0].copy(), position=a[:, 1:4].copy(), quaternion=a[:, 4:8].copy(),
            joints=a[:, 8:13].copy(), mode=self.mode, sample_rate_hz=self.rate_hz,
            base_frame=np.eye(4), tool=np.eye(4) if self.mode == "hand-operated" else self.E,
            sensor_mount=self.M, meta=dict(meta),
            spray=None if self._trigger is None else np.array(self._spray))

    def error_figures(self) -> dict:
        """Recorded vs true marker path: position RMS/max (m), axis RMS (rad)."""
        n = self._n_err
        if not n:
            return {"recording_position_error_rms_m": None, "recording_position_error_max_m": None,
                    "recording_axis_error_rms_rad": None}
        return {"recording_position_error_rms_m": math.sqrt(self._sum_pos_err2 / n),
                "recording_position_error_max_m": self._max_pos_err,
                "recording_axis_error_rms_rad": math.sqrt(self._sum_axis_err2 / n)}
