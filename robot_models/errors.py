"""Exceptions raised by the physical models.

Every error here (and in ``trainer.errors``) pickles with its fields: errors cross process
boundaries (the GUI plans playbacks in a worker process), and Python's default rebuilds an
exception by calling ``type(*args)``, which fails for a constructor with more parameters than
the message (``SingularityError(which, message)``) and kills the worker pool.
"""


def _rebuild(cls, args):
    exc = cls.__new__(cls, *args)
    exc.args = args
    return exc


def reduce_with_fields(self):
    """``__reduce__`` of an exception: its class, ``args`` and ``__dict__`` (its fields), without
    calling its ``__init__``."""
    return _rebuild, (type(self), self.args), self.__dict__


class ModelError(Exception):
    """Base class of every error a model raises on purpose."""

    __reduce__ = reduce_with_fields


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
