"""Record-mode reference (Fig. 2.3): the robot tracks the operator's marker through the sensor.

Each control period the :class:`SensorTracking` source moves the tool marker to the operator's
pose C(t), takes the true relative pose ᴹD of marker and housing, turns it into the internal
deviation p, the measurements y (with noise), the cheap inverse p̂, the deviation vector ᴹd (3.2)
and the joint errors e = J⁻¹·ᴹd (A1.24, A1.14), optionally through a coordination matrix S (6.17).
At each recorded sample it gives ᴹD through the accurate inverse (2.11).
"""
from __future__ import annotations

import math

import numpy as np

from robot_models import _jit, tr400

from trainer.engine.loop import InvalidMeasurement, ReferenceSource  # noqa: F401 (InvalidMeasurement: re-exported)


class SensorTracking(ReferenceSource):
    """Record-mode reference: the robot tracks the operator's marker through the sensor.

    ``operator``: an :class:`trainer.record.operators.OperatorMotion`; ``sensor``: the measurement model
    (``robot_models.sensor.DeviationSensor``); ``S``: optional 5×5 coordination matrix (6.17).
    """

    def __init__(self, operator, sensor, tracking_method: str, recording_method: str, S=None,
                 tracking_iterations: int | None = None, recording_iterations: int | None = None):
        from robot_models import sensor as sensor_mod

        self.operator = operator
        self.sensor = sensor
        self.tracking_method = tracking_method
        self.recording_method = recording_method
        self.tracking_iterations = tracking_iterations
        self.recording_iterations = recording_iterations
        self.S = None if S is None else np.asarray(S, dtype=float)
        self._sm = sensor_mod
        self.last_y = None
        self.last_p = np.zeros(6)
        self.last_d = np.zeros(6)
        self.C = None
        self._kernel = None
        if _jit.enabled():   # the one switch (TR400_JIT); off: the Python chain below
            from trainer.record import sensor_kernel
            if sensor_kernel.supported(sensor):
                self._kernel = _CompiledChain(self, sensor_kernel)

    @property
    def compiled(self) -> bool:
        """Whether error() and measured_deviation() run the compiled chain (trainer.record.sensor_kernel)."""
        return self._kernel is not None

    def marker_pose(self, t: float) -> np.ndarray:
        return self.operator.pose(t)

    def start_pose(self) -> np.ndarray:
        """The operator's first marker pose (the session starts the sensor centred on it)."""
        return self.marker_pose(0.0)

    def sensor_reading(self) -> tuple:
        """(p, ᴹd) of the last period (6 + 6 values)."""
        return self.last_p, self.last_d

    def place_marker(self, session, t: float) -> None:
        self.marker_at(session, t)

    def marker_at(self, session, t: float) -> np.ndarray:
        """Where the marker truly is at t (the operator's pose, after any injected fault); kept in ``C``."""
        C = self.marker_pose(t)
        for f in session.faults:
            C = f.modify_marker(session, t, C)
        self.C = C
        return C

    def measure(self, session, t: float) -> list:
        """Move the marker to C(t); return the measurements y (raises SensorRangeError).

        The chain runs on plain floats (lists): ᴹD = (T·M)⁻¹·C (2.11) from the rows of the two
        poses, p (3.5)-(3.15), y = Q(p) + noise; the fault hooks see y as an array, as before.
        ``last_p`` (true p) and ``last_y`` are lists of floats.
        """
        return self._measure_at(session, t, self.marker_at(session, t))

    def _measure_at(self, session, t: float, C: np.ndarray) -> list:
        """:meth:`measure` with the marker pose C(t) already taken (:meth:`marker_at`)."""
        C_rows = C.tolist()
        session.sim.set_marker_pose(C_rows)
        D = tr400.relative_pose_rows(session.true_sensor_rows(), C_rows)
        p = self._sm.internal_deviation_rows(D, self.sensor.geometry)
        self.last_p = p
        y = self.sensor.measure_list(p)
        if session.faults:
            y = np.array(y)
            for f in session.faults:
                y = f.modify_measurement(session, t, y)
            y = [float(v) for v in y]
        if not all(map(math.isfinite, y)):
            raise InvalidMeasurement("sensor signals lost (non-finite measurement)")
        self.last_y = y
        return y

    def error(self, session, t: float, theta: np.ndarray):
        """Joint errors e (5 floats, rad) from the measurements at t, through the tracking inverse;
        ``last_d`` (the deviation vector ᴹd (3.2)) is a list of floats.

        Compiled (``self.compiled``, no faults): one call of ``sensor_kernel.tracking_chain``;
        where it reports a failure, the Python chain below runs and raises as it always did.
        """
        kernel = self._kernel
        if kernel is not None and not session.faults:
            C = self.marker_at(session, t)
            e = kernel.error(session, C, theta)
            if e is not None:
                return e, None
            y = self._measure_at(session, t, C)
        else:
            y = self.measure(session, t)
        p_hat = self.sensor.invert_list(y, method=self.tracking_method, iterations=self.tracking_iterations)
        lim = self.sensor.geometry.a1 - self.sensor.geometry.a2
        if max(math.hypot(p_hat[0], p_hat[1]), math.hypot(p_hat[2], p_hat[3])) >= lim:
            raise InvalidMeasurement("implausible measurement: the inverted deviation is outside the "
                                     f"sensor's {lim * 1e3:.0f} mm radial range")
        d = self._sm.deviation_vector_list(p_hat, self.sensor.geometry)
        self.last_d = d
        e = tr400.joint_error_list(theta, d, session.cfg.arm)
        if self.S is not None:
            e = self.S @ np.array(e)
        return e, None

    def measured_deviation(self, session, t: float) -> np.ndarray:
        """ᴹD from the latest measurements through the accurate inverse (for recording).

        Compiled (no faults): one call of ``sensor_kernel.recording_chain``, else (or where it
        reports a failure) the Python chain.
        """
        kernel = self._kernel
        if kernel is not None and not session.faults:
            C = self.marker_at(session, t)
            D = kernel.measured_deviation(session, C)
            if D is not None:
                return D
            y = self._measure_at(session, t, C)
        else:
            y = self.measure(session, t)
        p = self.sensor.invert_list(y, method=self.recording_method, iterations=self.recording_iterations)
        return self._sm.deviation_transform(p, self.sensor.geometry)

    @property
    def duration(self) -> float:
        return self.operator.duration


class _CompiledChain:
    """The compiled record chain of one :class:`SensorTracking` (``trainer.record.sensor_kernel``).

    It takes the marker pose C, the PyBullet angles and link 3's deflection from the session
    (the sensor frame is computed in the kernel, as ``Session.true_sensor_rows`` does, and handed
    back to the session's cache), and the noise row the sensor's ``measure_list`` would add next
    (the same block, the same sequence; when a new block is due, the Python chain draws it).
    Its methods return None where the Python chain must run instead (a failure to raise, or
    the noise block to refill); they then leave the sensor's state as it was.
    """

    def __init__(self, ref: SensorTracking, sk):
        self.ref, self.sk = ref, sk
        sensor = ref.sensor
        self.m_track = sk.method_constants(sensor, ref.tracking_method, ref.tracking_iterations)
        self.m_rec = sk.method_constants(sensor, ref.recording_method, ref.recording_iterations)
        self.n = sensor.n_outputs
        self.noise = sensor.noise_std > 0.0
        self.arm = None
        self.c = None
        self.W = sk.work_array()
        self._nz_src = None
        self._nz = np.zeros((1, 6))

    def _setup(self, session, C):
        """(constants, noise block, row, rows cached?) for one call, or None (Python must run)."""
        s = self.ref.sensor
        if self.noise:
            pending = s.pending_noise()
            if pending is None:
                return None
            buf, k = pending
            if buf is not self._nz_src:
                self._nz, self._nz_src = np.array(buf), buf
        else:
            k = 0
        arm = session.cfg.arm
        if arm is not self.arm:
            self.c, self.arm = self.sk.sensor_constants(s, arm), arm
        rows = session.known_sensor_rows()
        if rows is not None:
            r0, r1, r2 = rows
            self.W[self.sk.W_S] = [*r0, *r1, *r2]
        session.sim.set_marker_pose(C)
        return k, rows is not None

    def _done(self, session, W, have_rows) -> None:
        ref, sk = self.ref, self.sk
        ref.last_p = W[sk.W_P][:6]
        ref.last_y = W[sk.W_Y][:self.n]
        if self.noise:
            ref.sensor.take_noise_row()
        if not have_rows:
            S = W[sk.W_S]
            session.share_sensor_rows((S[0:4], S[4:8], S[8:12]))

    def error(self, session, C: np.ndarray, theta):
        """e as ``SensorTracking.error`` gives it, or None."""
        setup = self._setup(session, C)
        if setup is None:
            return None
        k, have_rows = setup
        if type(theta) is not np.ndarray or theta.dtype != np.float64:
            theta = np.asarray(theta, dtype=float)
        th = session.joint_state()[0]
        st = self.sk.tracking_chain(self.c, self.m_track, C, th[0], th[1], th[2], th[3], th[4],
                                    session.bank.link3_deflection(), have_rows, self._nz, k, theta, self.W)
        if st:
            return None
        W = self.W.tolist()
        self._done(session, W, have_rows)
        self.ref.last_d = W[self.sk.W_D][:6]
        e = W[self.sk.W_E][:5]
        if self.ref.S is not None:
            e = self.ref.S @ np.array(e)
        return e

    def measured_deviation(self, session, C: np.ndarray):
        """ᴹD (4×4) as ``SensorTracking.measured_deviation`` gives it, or None."""
        setup = self._setup(session, C)
        if setup is None:
            return None
        k, have_rows = setup
        th = session.joint_state()[0]
        D = np.empty((4, 4))
        st = self.sk.recording_chain(self.c, self.m_rec, C, th[0], th[1], th[2], th[3], th[4],
                                     session.bank.link3_deflection(), have_rows, self._nz, k, self.W, D)
        if st:
            return None
        self._done(session, self.W.tolist(), have_rows)
        return D
