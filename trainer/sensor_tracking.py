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

from robot_models import tr400


class InvalidMeasurement(Exception):
    """The sensor's measurements cannot be trusted (lost signals, implausible values)."""


class SensorTracking:
    """Record-mode reference: the robot tracks the operator's marker through the sensor.

    ``operator``: an :class:`trainer.operator.OperatorMotion`; ``sensor``: the measurement model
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

    def marker_pose(self, t: float) -> np.ndarray:
        return self.operator.pose(t)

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
        C = self.marker_at(session, t)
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
        ``last_d`` (the deviation vector ᴹd (3.2)) is a list of floats."""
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
        """ᴹD from the latest measurements through the accurate inverse (for recording)."""
        y = self.measure(session, t)
        p = self.sensor.invert_list(y, method=self.recording_method, iterations=self.recording_iterations)
        return self._sm.deviation_transform(p, self.sensor.geometry)

    @property
    def duration(self) -> float:
        return self.operator.duration
