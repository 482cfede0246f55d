"""The session loop's declared interfaces: what it asks of its reference source, its recorder and
its probes (:class:`trainer.engine.session.Session`).

The loop calls these and nothing else of them; a source says what it does not provide by the
defaults of :class:`ReferenceSource` (no sensor reading, no start pose, no figures), never by
lacking an attribute.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable, Protocol

import numpy as np


class InvalidMeasurement(Exception):
    """The sensor's measurements cannot be trusted (lost signals, implausible values); the loop
    stops the robot (a protective stop of kind "sensor")."""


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
    def error(self, session, t: float, theta) -> tuple:
        """(joint errors e (5,) rad, valve feed-forward (5,) or None) at time ``t`` s for the
        joint sensors' angles ``theta`` (rad). May raise SensorRangeError, SingularityError or
        :class:`InvalidMeasurement` (a protective stop)."""

    def start_pose(self) -> np.ndarray | None:
        """The 4×4 pose the sensor frame starts on (the session starts the arm there by IK), or None."""
        return None

    def sensor_reading(self) -> tuple | None:
        """(internal deviation p (6,), deviation vector ᴹd (6,)) of the last period, or None (no sensor)."""
        return None

    def place_marker(self, session, t: float) -> None:
        """Put the marker at its pose at ``t`` (before a recorded sample of an assisted recording)."""

    def measured_deviation(self, session, t: float) -> np.ndarray:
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

__all__ = ["InvalidMeasurement", "Probe", "ReferenceSource", "SampleRecorder"]
