"""The session loop's declared interfaces: what it asks of its reference source, its recorder and
its probes (:class:`trainer.engine.session.Session`).

The loop calls these and nothing else of them; a source says what it does not provide by the
defaults of :class:`ReferenceSource` (no sensor reading, no start pose, no figures), never by
lacking an attribute. A source sees the loop through a :class:`LoopContext`: what it reads
(joint state, sensor frame, link 3's deflection, the arm, the period), what it may do (place the
marker, share the sensor frame it computed, ask for a valve feed-forward) and the fault hooks on
what it measures; not the session.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable, Protocol

import numpy as np


class InvalidMeasurement(Exception):
    """The sensor's measurements cannot be trusted (lost signals, implausible values); the loop
    stops the robot (a protective stop of kind "sensor")."""


class LoopContext:
    """What a reference source sees of the session loop (built once per session, no per-period
    allocation): the entries below and nothing else.

    - ``arm``: the arm's parameters (:class:`robot_models.tr400.TR400Params`); ``dt``: the physics
      step (s); ``n_sub``: physics steps per control period; ``telemetry``: the ring buffer (a
      source may fill in a column of rows already written, e.g. playback's path error);
    - ``joint_state()``: (θ, θ̇) now, two lists of 5 floats (rad, rad/s), read only;
    - ``true_sensor_rows()`` / ``true_sensor_pose()``: where the sensor housing truly is (three
      rows [R | p] of floats / 4×4); ``known_sensor_rows()``: those rows if already computed for
      this physics state, else None; ``share_sensor_rows(rows)``: rows a source computed itself;
      ``share_sensor_frame(R)``: the same as one flat container of 12 floats [R | p] row by row (the
      source's own array, read only if asked, before the state changes);
    - ``link3_deflection()``: link 3's quasi-static deflection τ3/ks (rad, (7.29));
    - ``set_marker_pose(C)``: put the tool-marker body at C (4×4 or its three top rows);
    - ``feedforward(theta, dtheta_ref, tau_ref)``: the controller's valve feed-forward (5,);
    - ``faulted``: whether faults are injected; ``modify_marker(t, C)``, ``modify_measurement(t,
      y)``: the faults' changes to the marker pose and to the sensor's measurements.
    """

    __slots__ = ("arm", "dt", "n_sub", "telemetry", "joint_state", "true_sensor_rows", "true_sensor_pose",
                 "known_sensor_rows", "share_sensor_rows", "share_sensor_frame", "link3_deflection", "set_marker_pose",
                 "feedforward", "_session")

    def __init__(self, session):
        self._session = session  # for the fault hooks, which take the session
        self.arm, self.dt, self.n_sub, self.telemetry = session.cfg.arm, session.dt, session.n_sub, session.telemetry
        self.joint_state = session.joint_state
        self.true_sensor_rows = session.true_sensor_rows
        self.true_sensor_pose = session.true_sensor_pose
        self.known_sensor_rows = session.known_sensor_rows
        self.share_sensor_rows = session.share_sensor_rows
        self.share_sensor_frame = session.share_sensor_frame
        self.link3_deflection = session.bank.link3_deflection
        self.set_marker_pose = session.sim.set_marker_pose
        self.feedforward = session.ctrl.feedforward

    @property
    def faulted(self) -> bool:
        """Whether faults are injected (their hooks below then change what the source measures)."""
        return bool(self._session.faults)

    def modify_marker(self, t: float, C: np.ndarray) -> np.ndarray:
        """The marker pose C (4×4) at ``t`` s after the injected faults."""
        s = self._session
        for f in s.faults:
            C = f.modify_marker(s, t, C)
        return C

    def modify_measurement(self, t: float, y) -> list:
        """The sensor's measurements ``y`` at ``t`` s after the injected faults (a list of floats)."""
        s = self._session
        if not s.faults:
            return y
        y = np.array(y)
        for f in s.faults:
            y = f.modify_measurement(s, t, y)
        return [float(v) for v in y]


class ReferenceSource(ABC):
    """The source of joint errors, asked once per control period.

    Record mode: :class:`trainer.record.tracking.SensorTracking`; playback:
    :class:`trainer.playback.run.TrajectoryTracking`; the step experiment:
    :class:`trainer.studies.step.StepReference`.
    """

    #: simulated seconds a run lasts by default (None: the caller gives it)
    duration: float | None = None
    #: the marker's (record) or executed tool's (playback) pose now, 4×4 in the base frame, or None
    C: np.ndarray | None = None
    #: distance of the tool from the programmed path now (m; 0 where there is no path)
    path_error: float = 0.0

    @abstractmethod
    def error(self, ctx: LoopContext, t: float, theta) -> tuple:
        """(joint errors e (5,) rad, valve feed-forward (5,) or None) at time ``t`` s for the
        joint sensors' angles ``theta`` (rad). May raise SensorRangeError, SingularityError or
        :class:`InvalidMeasurement` (a protective stop)."""

    #: whether :meth:`joint_targets` gives this source's periods (a joint-space reference)
    gives_joint_targets: bool = False

    def joint_targets(self, ctx: LoopContext, t: float) -> tuple | None:
        """A joint-space reference's targets at ``t``, for the loop to take the period in one call
        (:func:`trainer.engine.period.tracking_period`, the same functions as :meth:`error` and the
        loop's steps): (θ_ref (B, 5) rad, θ̇_ref (B, 5) rad/s, τ_ref (B, 5) N m, the row i of them
        for ``t``, the tool offset W (top three rows of the sensor frame → tool), a 4×4 array C
        the loop writes the tool pose C = sensor pose·W into). The errors are θ_ref − θ of the
        joint sensors, the valve feed-forward the controller's for θ̇_ref and τ_ref, and there is
        no sensor reading. None: take this period through :meth:`error`. After the period the
        loop calls :meth:`took_targets`."""
        return None

    def sensing_kernel(self, ctx: LoopContext, t: float) -> tuple | None:
        """A sensing source's period at ``t`` in one compiled call: (``kernel``, ``args``), the marker
        put at its pose. ``kernel(args, *rest)`` is the source's chain composed with
        :func:`trainer.engine.period.control_tail`, ``rest`` the latter's arguments but the errors
        (as :func:`trainer.record.record_chain.record_period`): the chain puts e (rad) into ``E``
        and the source's telemetry columns (its reading p and ᴹd, the marker's and the tool's
        position) into ``row``; it returns (the chain's status, control_tail's status, the lowest
        and highest chamber pressure, the five joint torques, p1…p5). Then the loop calls
        :meth:`sensed`. None: take this period through :meth:`error`."""
        return None

    def sensed(self, ctx: LoopContext, status: int) -> None:
        """After the loop ran :meth:`sensing_kernel`'s chain with ``status`` (its errors e are in the
        loop's hands): a non-zero status raises what :meth:`error` raises there."""
        raise NotImplementedError("a source whose sensing_kernel gives a chain says what it sensed")

    def took_targets(self, ctx: LoopContext) -> None:
        """The loop ran the period on the last :meth:`joint_targets`: their C holds the tool pose
        now; the telemetry's next committed row is this period's."""

    def start_pose(self) -> np.ndarray | None:
        """The 4×4 pose the sensor frame starts on (the session starts the arm there by IK), or None."""
        return None

    def sensor_reading(self) -> tuple | None:
        """(internal deviation p (6,), deviation vector ᴹd (6,)) of the last period, or None (no sensor)."""
        return None

    def place_marker(self, ctx: LoopContext, t: float) -> None:
        """Put the marker at its pose at ``t`` (before a recorded sample of an assisted recording)."""

    def measured_deviation(self, ctx: LoopContext, t: float) -> np.ndarray:
        """ᴹD as the sensor measures it at ``t`` (hand-operated recording, (2.11))."""
        raise InvalidMeasurement("this reference has no sensor to measure the deviation with")

    def figures(self) -> dict:
        """The source's own report figures at the end of a run (e.g. playback's path errors)."""
        return {}


class SampleRecorder(Protocol):
    """What the loop asks of a recorder (:class:`trainer.record.recorder.Recorder`)."""

    mode: str        # "hand-operated" or "assisted" (Section 2.2)
    next_t: float    # s, the time of the next sample

    def add(self, t: float, theta, D_measured, C_true, joints=None) -> None: ...

    def __len__(self) -> int: ...

    def error_figures(self) -> dict: ...

    def program(self, **meta): ...


#: A probe, called with the session after every physics step (e.g. the step experiment's 1 ms data).
Probe = Callable[[object], None]

__all__ = ["InvalidMeasurement", "LoopContext", "Probe", "ReferenceSource", "SampleRecorder"]
