"""Atomic file writes: temporary file in the same folder, fsync, rename.

A crash at any moment leaves either the old file or the new one, never a mixture. The
temporary file is named ``.NAME.tr400-PID-XXXXXXXX.tmp`` (a marker and the writing process's
pid): the writer removes it itself on any error; a write killed before its rename leaves it
behind, and the next write of the same file removes such a leftover only when its name matches
that pattern exactly and its pid is no longer alive (:func:`_remove_stale_tmp`). Nobody else's
file is ever removed.
"""
from __future__ import annotations

import json
import os
import re
import secrets
from pathlib import Path

TMP_MARKER = "tr400"


def tmp_name(name: str) -> str:
    """A fresh temporary-file name for ``name``: ``.NAME.tr400-PID-RANDOM.tmp``."""
    return f".{name}.{TMP_MARKER}-{os.getpid()}-{secrets.token_hex(4)}.tmp"


class AtomicFile:
    """A file written piece by piece that appears at ``path`` only when complete: ``write`` puts
    the pieces in a temporary file beside it (named by :func:`tmp_name`), ``commit(verify)``
    fsyncs it, lets ``verify(tmp_path)`` refuse it, renames it over ``path`` and fsyncs the
    folder; ``discard()`` (also on any error in ``commit``) removes it. For a file written while
    it is being made (the MCAP log of a run), so that it is not held in memory to the end."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.folder = self.path.parent if str(self.path.parent) else Path(".")
        self.tmp = self.folder / tmp_name(self.path.name)
        fd = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # an ordinary file (umask applies)
        self._fh = os.fdopen(fd, "wb")
        self._hinted = 0  # bytes handed to start_writeback so far
        self.done = False

    def write(self, data) -> None:
        """Append ``data`` (bytes-like)."""
        self._fh.write(data)

    def start_writeback(self) -> None:
        """Ask the OS to start writing what was written so far to the disk, in the background (a
        hint: POSIX_FADV_DONTNEED starts the writeback of the dirty pages on Linux), so that
        ``commit``'s fsync, which still makes it durable, has less left to wait for."""
        if hasattr(os, "posix_fadvise"):
            self._fh.flush()
            end = self._fh.tell()
            os.posix_fadvise(self._fh.fileno(), self._hinted, end - self._hinted, os.POSIX_FADV_DONTNEED)
            self._hinted = end

    def commit(self, verify=None) -> None:
        try:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            if verify is not None:
                verify(self.tmp)
            os.replace(self.tmp, self.path)
        except BaseException:
            self.discard()
            raise
        self.done = True
        _remove_stale_tmp(self.folder, self.path.name)
        fsync_dir(self.folder)  # make the rename itself durable

    def discard(self) -> None:
        """Remove the temporary file (nothing, once committed)."""
        if self.done:
            return
        self.done = True
        try:
            self._fh.close()
        except OSError:
            pass  # its buffered bytes could not be written: the file goes anyway
        try:
            os.unlink(self.tmp)
        except FileNotFoundError:
            pass


def atomic_write_bytes(path: str | os.PathLike, data, verify=None) -> None:
    """Write ``data`` (bytes-like, or a list or tuple of bytes-like pieces written one after the
    other) to ``path`` atomically. ``verify(tmp_path)``, if given, is called on the complete,
    fsynced temporary file *before* it replaces ``path`` (it raises to refuse)."""
    f = AtomicFile(path)
    try:
        for piece in data if isinstance(data, (list, tuple)) else (data,):
            f.write(piece)
    except BaseException:
        f.discard()
        raise
    f.commit(verify)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # someone else's live process (or not a pid we can judge): not ours to touch
    return True


def _remove_stale_tmp(folder: Path, name: str) -> None:
    """Delete the temporary files of earlier writes of ``name`` that were killed (best effort):
    only names made by :func:`tmp_name` whose process is gone."""
    pattern = re.compile(rf"\.{re.escape(name)}\.{TMP_MARKER}-(\d+)-[0-9a-f]{{8}}\.tmp")
    prefix = f".{name}.{TMP_MARKER}-"
    try:
        entries = os.listdir(folder)
    except OSError:
        return
    for entry in entries:
        if not entry.startswith(prefix):
            continue
        m = pattern.fullmatch(entry)
        if m is None or int(m.group(1)) == os.getpid() or _pid_alive(int(m.group(1))):
            continue
        try:
            os.unlink(folder / entry)
        except OSError:
            pass


def fsync_dir(folder) -> None:
    """fsync a folder, so that a rename or a new file in it survives a crash (best effort)."""
    try:
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def atomic_write_text(path: str | os.PathLike, text: str, verify=None) -> None:
    atomic_write_bytes(path, text.encode("utf-8"), verify=verify)


def write_json(path: str | os.PathLike, obj) -> None:
    """Write ``obj`` as indented JSON atomically (used for reports)."""
    atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False, default=json_default) + "\n")


def json_default(o):
    """``json.dumps``'s ``default`` for numpy values: arrays as lists, numpy scalars as numbers."""
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
