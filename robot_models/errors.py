"""Exceptions raised by the physical models."""


class ModelError(Exception):
    """Base class of every error a model raises on purpose."""


class SingularityError(ModelError):
    """The arm is at (or too close to) a kinematic singularity.

    ``which`` names it: ``"reach"`` (a2*s2 + a3*c3 -> 0, (A1.5) first row),
    ``"elbow"`` (c23 -> 0, (A1.5) second row) or ``"wrist"``.
    """

    def __init__(self, which: str, message: str):
        super().__init__(message)
        self.which = which


class SensorRangeError(ModelError):
    """The tool marker has left (or would touch) the deviation sensor's range (4.3), (4.4)."""


class IKError(ModelError):
    """Numerical inverse kinematics did not converge or the solution breaks a joint limit."""
