"""Record-mode reference (Fig. 2.3): the robot tracks the operator's marker through the sensor.

Each control period the :class:`SensorTracking` source moves the tool marker to the operator's
pose C(t), takes the true relative pose ᴹD of marker and housing, turns it into the internal
deviation p, the measurements y (with noise), the cheap inverse p̂, the deviation vector ᴹd (3.2)
and the joint errors e = J⁻¹·ᴹd (A1.24, A1.14), optionally through a coordination matrix S (6.17).
At each recorded sample it gives ᴹD through the accurate inverse (2.11).

Both run the one record chain (:mod:`trainer.record.record_chain`, compiled or not as
:mod:`robot_models._jit` decides); this module hands it the session's state and turns the status
it returns into the exception the session stops on, with the models' own message.
"""
from __future__ import annotations

import numpy as np

from robot_models import _jit, tr400
from robot_models.sensor import packed as pk

from trainer.record import record_chain as rc

from trainer.engine.loop import InvalidMeasurement, ReferenceSource  # noqa: F401 (InvalidMeasurement: re-exported)


class _Reading:
    """An attribute of :class:`SensorTracking`'s last reading: a list of floats, kept in ``_<name>``,
    turned into a list from the chain's work array when asked after a one-call period (``_settle``)."""

    def __set_name__(self, owner, name: str) -> None:
        self.slot = "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        if obj._in_W:
            obj._settle()
        return getattr(obj, self.slot)

    def __set__(self, obj, value) -> None:
        setattr(obj, self.slot, value)


class SensorTracking(ReferenceSource):
    """Record-mode reference: the robot tracks the operator's marker through the sensor.

    (``session`` in the methods below: the loop's :class:`~trainer.engine.loop.LoopContext`.)

    ``operator``: an :class:`trainer.record.operators.OperatorMotion`; ``sensor``: the measurement model
    (``robot_models.sensor.DeviationSensor``); ``S``: optional 5×5 coordination matrix (6.17).
    """

    def __init__(self, operator, sensor, tracking_method: str, recording_method: str, S=None,
                 tracking_iterations: int | None = None, recording_iterations: int | None = None):
        from robot_models import sensor as sensor_mod
        from robot_models.sensor.inversion import SensorInverse
        from robot_models.sensor.params import parse_method

        self.operator = operator
        self.sensor = sensor
        self.tracking_method = tracking_method
        self.recording_method = recording_method
        self.tracking_iterations = tracking_iterations
        self.recording_iterations = recording_iterations
        self.S = None if S is None else np.asarray(S, dtype=float)
        self._sm = sensor_mod
        self._last_y, self._last_p, self._last_d = None, np.zeros(6), np.zeros(6)
        self._in_W = False  # whether last_p, last_y, last_d are still only in the work array (sensed)
        self.C = None
        if sensor._inverse is None:
            sensor._inverse = SensorInverse(sensor)
        self._m_track = sensor._inverse.method(*parse_method(tracking_method, tracking_iterations))
        self._m_rec = sensor._inverse.method(*parse_method(recording_method, recording_iterations))
        self._arm = self._a = None
        self._W = rc.work_array()
        self._WS = self._W[rc.W_S]  # the sensor frame's row, handed to the loop (share_sensor_frame)
        self._Wl = self._W
        self._D = _jit.block(np.zeros((4, 4)))

    #: the last reading, lists of floats — ``last_p``: the true internal deviation p (6) of the last
    #: measurement; ``last_y``: the measurements y (5 or 6) as the sensor (and the faults) gave them;
    #: ``last_d``: the deviation vector ᴹd (3.2) (6) of the last tracking
    last_p, last_y, last_d = _Reading(), _Reading(), _Reading()

    def _settle(self, failed: int = pk.OK) -> None:
        """The reading left in the work array by a chain that ended OK (:meth:`sensed`,
        :meth:`measured_deviation`) as the lists ``last_p``, ``last_y``, ``last_d``: when asked,
        or when a chain run on it since (status ``failed``) did not end OK. A chain writes p and
        ᴹd only where they become the last ones, and y also where it is not finite: the y before
        it, kept in the row's spare columns (``W[W_Y][6:12]``, :func:`rc.record_period`), is then
        the last one."""
        self._in_W = False
        Wl = self._W.tolist() if _jit.ENABLED else self._W
        self._last_p, self._last_d = Wl[rc.W_P][:6], Wl[rc.W_D][:6]
        y = Wl[rc.W_Y]
        n = self.sensor.n_outputs
        self._last_y = y[6:6 + n] if failed == pk.NON_FINITE else y[:n]

    @property
    def compiled(self) -> bool:
        """Whether the record chain runs compiled (:mod:`robot_models._jit`)."""
        return _jit.enabled()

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
        if session.faulted:
            C = session.modify_marker(t, C)
        self.C = C
        return C

    # ---- the chain ----
    def _front(self, session, C, chain, method=None, extra=None, lazy=False):
        """Run ``chain`` on the session's state with the marker at C: :func:`rc.measure_front`, or a
        whole chain with its inversion ``method`` and its ``extra`` argument (θ or the ᴹD output).
        Returns the status, with the sensor's noise and the session's sensor frame kept as the
        models keep them (a new noise block drawn when due, the used row taken). ``lazy``: on OK,
        the reading stays in the work array until asked for (:meth:`_settle`)."""
        W = self._W
        if self._in_W:
            if lazy:  # the last good y kept (_settle)
                W[rc.W_Y][6:12] = W[rc.W_Y][0:6]
            else:
                self._settle()
        rows = self._prepare(session, C)
        Cx = C if _jit.ENABLED else C.tolist()
        th = session.joint_state()[0]
        defl = session.link3_deflection()
        sensor = self.sensor
        head = (self._a, sensor.packed) if method is None else (self._a, sensor.packed, method)
        tail = (W,) if extra is None else (extra, W)
        state = (Cx, th[0], th[1], th[2], th[3], th[4], defl, rows is not None)
        nz, k = sensor.noise_row()
        st = chain(*head, *state, nz, k, *tail)
        if st == pk.NEED_NOISE:
            nz, k = sensor.draw_noise()
            st = chain(*head, *state, nz, k, *tail)
        self._after_chain(session, st, k, rows is not None, lazy)
        return st

    def _prepare(self, session, C):
        """Before a chain: the arm's constants, the session's sensor frame into the work array if it
        is known (returned; None if not), the marker put at C."""
        arm = session.arm
        if arm is not self._arm:
            self._a, self._arm = rc.arm_constants(arm), arm
        rows = session.known_sensor_rows()
        if rows is not None:
            r0, r1, r2 = rows
            self._W[rc.W_S][:] = [*r0, *r1, *r2]
        session.set_marker_pose(C)
        return rows

    def _after_chain(self, session, st: int, k: int, had_rows: bool, lazy: bool) -> None:
        """After a chain with status ``st`` on noise row ``k``: the row taken where the models take it,
        the sensor frame shared with the loop (unless it ``had_rows``), ``last_p`` as the models keep
        it; ``lazy``: on OK the reading stays in the work array (:meth:`_settle`); else its rows as
        lists of floats, ``_Wl``."""
        sensor = self.sensor
        if lazy and st == pk.OK:
            if k >= 0:
                sensor.take_noise_row()
            if not had_rows:
                session.share_sensor_frame(self._WS)
            self._in_W = True
            return
        if self._in_W:
            self._settle(st)
        W = self._W
        self._Wl = Wl = W.tolist() if _jit.ENABLED else W     # the rows as lists of floats, read once
        if not had_rows:
            S = Wl[rc.W_S]
            session.share_sensor_rows((S[0:4], S[4:8], S[8:12]))
        if st != pk.TILT:
            self._last_p = Wl[rc.W_P][:6]
            if st != pk.RANGE and k >= 0:
                sensor.take_noise_row()

    def _keep_tracking(self, st: int, with_y: bool = True) -> None:
        """``last_y`` (``with_y``) and ``last_d`` after the tracking chain ended with ``st`` (from ``_Wl``):
        y where it was measured and inverted, ᴹd where it was formed."""
        Wl = self._Wl
        if with_y and st in (pk.OK, pk.IMPLAUSIBLE, pk.JOINT):
            self._last_y = Wl[rc.W_Y][:self.sensor.n_outputs]
        if st == pk.JOINT or st == pk.OK:
            self._last_d = Wl[rc.W_D][:6]

    def _raise(self, session, st: int, theta=None) -> None:
        """The exception of a failed chain, with the models' own message."""
        W = self._W
        if st == pk.TILT:     # internal_deviation_rows raises, naming the tilt
            S = _jit.floats(W[rc.W_S], 0, 12)
            self._sm.internal_deviation_rows(tr400.relative_pose_rows((S[0:4], S[4:8], S[8:12]), self.C.tolist()),
                                             self.sensor.geometry)
        if st == pk.RANGE:    # check_range raises, naming the plane and the excess
            self.sensor.check_range(_jit.floats(W[rc.W_P], 0, 6))
        if st == pk.NON_FINITE:
            raise InvalidMeasurement("sensor signals lost (non-finite measurement)")
        if st == pk.IMPLAUSIBLE:
            lim = self.sensor.geometry.radial_limit
            raise InvalidMeasurement("implausible measurement: the inverted deviation is outside the "
                                     f"sensor's {lim * 1e3:.0f} mm radial range")
        if st == pk.JOINT:    # joint_error_list raises, naming the singularity
            tr400.joint_error_list(theta, _jit.floats(W[rc.W_D], 0, 6), session.arm)
        raise RuntimeError(f"record chain: status {st} not raised")   # not reached: every status has its error

    def sensing_kernel(self, session, t: float):
        """The period in one call as the loop takes it (:func:`rc.record_period` and its chain's
        arguments), the marker put at C(t); None with faults injected or a coordination
        matrix S (those periods go through :meth:`error`)."""
        if session.faulted or self.S is not None:
            return None
        # (as the chain's call is bound to a float64 C-contiguous 4×4 pose: robot_models._jit.direct)
        self.C = C = np.ascontiguousarray(self.marker_pose(t), dtype=float)
        rows = self._prepare(session, C)
        W, sensor = self._W, self.sensor
        nz, k = sensor.noise_row()
        if k < 0 and sensor.noise_std > 0:  # a new noise block is due (drawn here, not on the chain's word)
            nz, k = sensor.draw_noise()
        self._k = k
        self._have_rows = rows is not None
        return rc.record_period, (self._a, sensor.packed, self._m_track, C if _jit.ENABLED else C.tolist(),
                                 rows is not None, nz, k, W)

    def sensed(self, session, status: int) -> None:
        """After the loop ran :meth:`sensing_kernel`'s chain with ``status``: the noise row taken and
        the sensor frame shared with the loop; a failed status raises the models' exception, as
        :meth:`error` does."""
        self._after_chain(session, status, self._k, self._have_rows, lazy=True)
        if status != pk.OK:
            self._keep_tracking(status)
            th = list(session.joint_state()[0])
            th[2] += session.link3_deflection()  # the joint sensors' angles (7.40), for the message
            self._raise(session, status, np.array(th))

    def measure(self, session, t: float) -> list:
        """Move the marker to C(t); return the measurements y (raises SensorRangeError).

        ᴹD = (T·M)⁻¹·C (2.11), p (3.5)-(3.15), y = Q(p) + noise (:func:`rc.measure_front`); the
        fault hooks see y as an array. ``last_p`` (true p) and ``last_y`` are lists of floats.
        """
        return self._measure_at(session, t, self.marker_at(session, t))

    def _measure_at(self, session, t: float, C: np.ndarray) -> list:
        """:meth:`measure` with the marker pose C(t) already taken (:meth:`marker_at`); the
        (faulted) y is left in the work array for the rest of the chain."""
        st = self._front(session, C, rc.measure_front)
        if st != pk.OK:
            self._raise(session, st)
        W, n = self._W, self.sensor.n_outputs
        y = _jit.floats(W[rc.W_Y], 0, n)
        if session.faulted:
            y = session.modify_measurement(t, y)
            W[rc.W_Y][:n] = y
        if rc.finite_y(self.sensor.packed, W[rc.W_Y]) != pk.OK:
            self._raise(session, pk.NON_FINITE)
        self.last_y = y
        return y

    def error(self, session, t: float, theta: np.ndarray):
        """Joint errors e (5 floats, rad) from the measurements at t, through the tracking inverse;
        ``last_d`` (the deviation vector ᴹd (3.2)) is a list of floats.

        Without faults one call of :func:`rc.tracking_chain`; with faults the front, the faults'
        hooks on y, then :func:`rc.tracking_back`.
        """
        C = self.marker_at(session, t)
        th = _jit.vector(theta)
        W = self._W
        if session.faulted:
            self._measure_at(session, t, C)
            st = rc.tracking_back(self._a, self.sensor.packed, self._m_track, th, W)
            self._Wl = W.tolist() if _jit.ENABLED else W
            self._keep_tracking(st, with_y=False)  # (y: the faulted one, _measure_at)
        else:
            st = self._front(session, C, rc.tracking_chain, self._m_track, th)
            self._keep_tracking(st)
        if st != pk.OK:
            self._raise(session, st, theta)
        e = self._Wl[rc.W_E][:5]
        if self.S is not None:
            e = self.S @ np.array(e)
        return e, None

    def measured_deviation(self, session, t: float) -> np.ndarray:
        """ᴹD (4×4) from the latest measurements through the accurate inverse (for recording):
        without faults one call of :func:`rc.recording_chain`."""
        C = self.marker_at(session, t)
        W, D = self._W, self._D
        if session.faulted:
            self._measure_at(session, t, C)
            rc.deviation_into(self.sensor.packed, self._m_rec, W[rc.W_Y], W[rc.W_PHAT], D)
        else:
            st = self._front(session, C, rc.recording_chain, self._m_rec, D, lazy=True)
            if st != pk.OK:
                self._raise(session, st)
        return np.array(D)

    @property
    def duration(self) -> float:
        return self.operator.duration
