"""User-facing messages: :func:`explain` turns any exception into a title, a sentence of what
went wrong and one of what to do — the GUI shows these, never a traceback."""
from __future__ import annotations

from dataclasses import dataclass

from trainer.errors import ConfigError, MotionFileError, PlaybackError, TrainerError


@dataclass
class Message:
    """A user-facing message: ``title``, what happened (``text``), what to do (``advice``)."""

    title: str
    text: str
    advice: str
    level: str = "error"  # "error" | "warning" | "info"


def _writing(doing: str) -> bool:
    return doing.startswith(("saving", "exporting", "autosaving", "writing"))


def explain(exc: BaseException, doing: str = "") -> Message:
    """A :class:`Message` for an exception: never a traceback, always what to do next.

    ``doing`` ("saving the program", "opening …") is said in the text and picks the title of
    a file error (a failed save is not "cannot read")."""
    what = f"while {doing}: " if doing else ""
    text = f"{what}{exc}" if str(exc) else f"{what}{type(exc).__name__}"
    if isinstance(exc, MotionFileError):
        if _writing(doing):
            return Message("Cannot save the program", text,
                           "Choose another file name or folder (File → Save As…).")
        return Message("Cannot read the motion file", text,
                       "Choose another file, or re-save the program from a recording (File → Save As…).")
    if isinstance(exc, PlaybackError):
        return Message("Cannot play this program back", text,
                       "Change the frame, the tool or the velocity scale so that the path stays "
                       "within the robot's reach and limits, then preview again.")
    if isinstance(exc, ConfigError):
        return Message("Invalid setting", text, "Correct the value named above and try again.")
    if isinstance(exc, TrainerError):
        return Message("The engine stopped", text, "Check the settings and start again.")
    if isinstance(exc, FileExistsError):
        return Message("The file exists", text, "Choose another name, or confirm that it may be replaced.")
    if isinstance(exc, OSError):
        title = "Cannot save the file" if _writing(doing) else "Cannot open the file"
        return Message(title, text,
                       "Check that the folder exists and is writable, and that the disk is not full."
                       if _writing(doing) else "Check the file name and that the file can be read.")
    if isinstance(exc, ImportError):
        return Message("A part of the engine is missing", text,
                       "This feature needs an engine module that is not installed or not built yet.")
    return Message("Unexpected error", text,
                   "The run was stopped; your recordings are kept. Start again; if it repeats, "
                   "report the message above (Help → About names the version).")
