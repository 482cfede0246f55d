"""The output policy of every command: checked before any work starts.

A command names its outputs (``--out``, ``--report``, ``--plot``, ``--junit``, ``--json``,
files in ``--out-dir``...) and its inputs (programs, operator files, tool files, scenarios,
journals) and calls :func:`check_outputs` first. It refuses, with one line naming the flag and
the file (:class:`OutputError`, exit 2):

- an empty name, or a folder where a file is wanted;
- an existing file, unless ``force`` (``--force``);
- an output that is the same file as one of the inputs, or as another output — even with
  ``force`` (compared with :func:`os.path.samefile` when both exist, by resolved path otherwise,
  so a symbolic or hard link to an input is caught);
- an output whose folder does not exist or is not writable;
- an image output (``--plot``) whose suffix is not an image format.

Nothing is created here: the checks only read the file system.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from trainer.errors import ConfigError

#: suffixes ``--plot``/``analyze --out`` accept (formats matplotlib writes without extra packages)
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


class OutputError(ConfigError):
    """An output that would destroy a file or cannot be written; the message names flag and file."""


@dataclass(frozen=True)
class Output:
    """One file a command will write: ``flag`` names it in messages (e.g. ``--report``)."""

    flag: str
    path: str
    image: bool = False     # must end in an image suffix
    may_exist: bool = False  # written in place deliberately (e.g. --update-baseline of its own file)


def _same(a: str, b: str) -> bool:
    try:
        if os.path.exists(a) and os.path.exists(b):
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def check_outputs(outputs, inputs=(), force: bool = False) -> None:
    """Refuse (:class:`OutputError`) any output that would destroy a file or cannot be written.

    outputs: :class:`Output` items or ``(flag, path)`` pairs; a ``None`` path is skipped.
    inputs: ``(what, path)`` pairs of the files the command reads (``None`` skipped).
    force: allow replacing an existing file that is not an input or another output.
    """
    outs = [o if isinstance(o, Output) else Output(*o) for o in outputs]
    outs = [o for o in outs if o.path is not None]
    ins = [(what, str(p)) for what, p in inputs if p is not None and str(p) != ""]
    for i, o in enumerate(outs):
        path = str(o.path)
        name = f"{o.flag} {path}" if o.flag else path
        if path.strip() == "":
            raise OutputError(f"{o.flag} '': empty file name; name a file")
        for what, p in ins:
            if _same(path, p):
                raise OutputError(f"{name}: is the {what} (an input); name another file")
        for other in outs[:i]:
            if _same(path, str(other.path)):
                raise OutputError(f"{name}: is also {other.flag}; give each output its own file")
        if o.image and not path.lower().endswith(IMAGE_SUFFIXES):
            raise OutputError(f"{name}: not an image file name (use one of {', '.join(IMAGE_SUFFIXES)})")
        if os.path.isdir(path):
            raise OutputError(f"{name}: is a folder, name a file")
        if os.path.lexists(path):
            if not os.path.isfile(path):
                raise OutputError(f"{name}: exists and is not a regular file; not replaced")
            if not (force or o.may_exist):
                raise OutputError(f"{name}: exists; not overwritten (use --force, or name another file)")
        folder = os.path.dirname(path) or "."
        if not os.path.isdir(folder):
            raise OutputError(f"{name}: folder {folder} does not exist")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"{name}: folder {folder} is not writable")


def check_out_dir(flag: str, path, inputs=(), create: bool = True) -> None:
    """An output folder (``--out-dir``): refused if the name is empty, names a file or an input;
    an existing folder must be writable; a new one needs an existing, writable parent (the
    caller creates it when ``create``). The files it will hold go through :func:`check_outputs`."""
    if path is None:
        return
    path = str(path)
    if path.strip() == "":
        raise OutputError(f"{flag} '': empty folder name; name a folder")
    if os.path.lexists(path) and not os.path.isdir(path):
        raise OutputError(f"{flag} {path}: exists and is not a folder")
    for what, p in inputs:
        if p is not None and _same(path, str(p)):
            raise OutputError(f"{flag} {path}: is the {what} (an input); name another folder")
    if os.path.isdir(path):
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f"{flag} {path}: folder is not writable")
        return
    parent = os.path.dirname(os.path.abspath(path))
    if not create or not os.path.isdir(parent):
        raise OutputError(f"{flag} {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{flag} {path}: folder {parent} is not writable")
