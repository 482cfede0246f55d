"""Exceptions of the engine. They are caught at the edges (CLI, GUI) and turned into messages.

``exit_code`` is what the CLI returns for each kind: 2 for bad input (flags, values, files),
3 for a program that cannot be played back, 1 for a failure of the engine itself.
Every error pickles with its fields (``robot_models.errors.reduce_with_fields``): errors cross
the GUI's worker-process boundary.
"""
from robot_models.errors import reduce_with_fields


class TrainerError(Exception):
    exit_code = 1
    __reduce__ = reduce_with_fields


class ConfigError(TrainerError):
    """A bad parameter value or ``--set`` override; the message names it.

    ``parameter``: the engine's name of the value when the message starts with it (e.g.
    ``rate_hz``); the edges say it in their own terms with :meth:`named` (the CLI: its flag).
    """

    exit_code = 2

    def __init__(self, message: str = "", parameter: str | None = None):
        super().__init__(message)
        self.parameter = parameter

    def named(self, names: dict) -> str:
        """The message with :attr:`parameter` called by its name in ``names`` where it starts the
        message or the part after a context's "…: " (unchanged if absent)."""
        msg = str(self)
        p = self.parameter
        if p and p in names:
            if msg.startswith(p):
                return names[p] + msg[len(p):]
            k = msg.find(f": {p} ")
            if k >= 0:
                return msg[:k + 2] + names[p] + msg[k + 2 + len(p):]
        return msg


class MotionFileError(TrainerError):
    """A motion file (or operator CSV) that cannot be read; the message names file, field and sample."""

    exit_code = 2


class PlaybackError(TrainerError):
    """A program that cannot be played back (unreachable samples, singularities, infeasible timing)."""

    exit_code = 3


class ExchangeFileError(TrainerError):
    """A file of another tool (MCAP, ROS 2 bag, trajectory YAML) that cannot be read as asked; the
    message names the file and, where it applies, the topic and message."""

    exit_code = 2
