"""Atomic file writes: temporary file in the same folder, fsync, rename.

A crash at any moment leaves either the old file or the new one, never a mixture. A write
killed before its rename leaves its temporary file (``.NAME.XXXX.tmp``) behind; the next
successful write of the same file removes such leftovers once they are clearly abandoned
(:data:`STALE_TMP_AGE_S`).
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; a saved program is an ordinary file
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _remove_stale_tmp(folder, path.name)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    fsync_dir(folder)  # make the rename itself durable


#: s: a sibling temporary file older than this belongs to a write that was killed (a live
#: write renames its file within seconds), so the next write of the same file removes it
STALE_TMP_AGE_S = 600.0


def _remove_stale_tmp(folder: Path, name: str) -> None:
    """Delete abandoned ``.NAME.*.tmp`` files of earlier, killed writes (best effort)."""
    import glob
    import time

    now = time.time()
    for p in folder.glob(f".{glob.escape(name)}.*.tmp"):  # a file may be called "run[1].motion.json"
        try:
            if now - p.stat().st_mtime > STALE_TMP_AGE_S:
                p.unlink()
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


def _read_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _read_umask()  # read once, at import: os.umask is process-wide and not thread-safe


def _umask() -> int:
    return _UMASK


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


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
