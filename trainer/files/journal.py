"""Crash-safe recording journal: ``<target>.journal`` next to the motion file being recorded.

While a program is recorded, each sample is appended to the journal; after a crash (even
``kill -9``) :func:`recover_journal` rebuilds a valid program from it, and
``python main.py recover JOURNAL`` saves that as a motion file.

The journal is append-only UTF-8 text, one record per line, each line ``PAYLOAD #CRC``
where CRC is the CRC-32 of PAYLOAD as 8 hex digits:

- line 1, the header: a JSON object ``{"format": "tr400-journal", "version": 1,
  "target": ..., "created_unix_s": ..., "program": {mode, sample_rate_hz, base_frame,
  tool, sensor_mount, meta}}``;
- then one line per flush, a batch of samples: a JSON array of rows
  ``[t, x, y, z, qx, qy, qz, qw]``, or with the five joint angles appended (s, m, unit
  quaternion scalar-last, rad); floats in shortest round-trip form (exact).

A torn last line (no newline, bad checksum) is ignored on recovery; so is everything from
the first damaged line or invalid sample on (reported in ``meta["recovery"]``). A torn
batch holds only samples of the last flush interval, which the guarantee allows to lose.

Appending is cheap (about 2 µs: a length and a time check, then a list append); samples
are validated (finite, unit quaternions) and written in batches, with ``flush + fsync`` at
least every ``flush_interval_s`` of wall time (0.5 s by default) — by the appending
thread when the deadline has passed and by a background thread, so the bound holds even
when the engine stalls. Every sample appended more than about ``flush_interval_s``
before a crash survives it.
"""
from __future__ import annotations

import json
import math
import os
import threading
import time
import zlib
from pathlib import Path

import numpy as np

from trainer.files.atomic import fsync_dir
from trainer.errors import MotionFileError
from trainer.files.motion_file import (MAX_FILE_BYTES, N_JOINTS, QUAT_TOL, _check_frame, _check_meta, _check_mode,
                          _norm_text, _parse_json, _rows, estimate_rate, save_program,
                          validate_program)
from trainer.files.program import MotionProgram

try:  # optional: faster batch encoding
    import orjson as _orjson
except ImportError:  # pragma: no cover
    _orjson = None

FORMAT = "tr400-journal"
VERSION = 1
SUFFIX = ".journal"
FLUSH_INTERVAL_S = 0.5  # wall time between fsyncs of the journal, at most [s]
_PROGRAM_KEYS = ("mode", "sample_rate_hz", "base_frame", "tool", "sensor_mount", "meta")

__all__ = ["JournalWriter", "recover_journal", "journal_path", "FLUSH_INTERVAL_S"]


def journal_path(target) -> Path:
    """The journal of a motion file being recorded: ``<target>.journal``."""
    return Path(str(target) + SUFFIX)


def _line(payload: str) -> bytes:
    data = payload.encode("utf-8")
    return data + b" #%08x\n" % zlib.crc32(data)


def _program_header(header: dict, source) -> dict:
    """The program fields of a journal header: recognised keys validated, defaults filled in,
    any other key moved into ``meta``."""
    if not isinstance(header, dict):
        raise MotionFileError(f"{source}: journal header must be a dict, got {type(header).__name__}")
    meta = dict(header.get("meta") or {})
    meta.update({k: v for k, v in header.items() if k not in _PROGRAM_KEYS})
    out = {"mode": header.get("mode", "hand-operated"), "sample_rate_hz": header.get("sample_rate_hz"),
           "meta": meta}
    _check_mode(out["mode"], source)
    rate = out["sample_rate_hz"]
    if rate is not None:
        if isinstance(rate, bool) or not isinstance(rate, (int, float, np.floating, np.integer)) \
                or not (math.isfinite(float(rate)) and float(rate) > 0):
            raise MotionFileError(f"{source}: sample_rate_hz: must be a positive number, got {rate!r}")
        out["sample_rate_hz"] = float(rate)
    for name in ("base_frame", "tool", "sensor_mount"):
        H = header.get(name)
        out[name] = np.eye(4).tolist() if H is None else _check_frame(H, source, name).tolist()
    try:
        out["meta"] = json.loads(json.dumps(meta, allow_nan=False, default=_jsonable))
    except (TypeError, ValueError) as exc:
        raise MotionFileError(f"{source}: meta: not JSON-serialisable: {exc}") from None
    return out


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    return str(o)


class JournalWriter:
    """Append-only journal of a recording in progress.

    target_path: the motion file the recording will be saved to; the journal is
    ``<target_path>.journal``. header: ``mode``, ``sample_rate_hz`` [Hz], ``base_frame``,
    ``tool`` (F), ``sensor_mount`` (M) (4x4), ``meta`` (dict); any other key goes into meta.
    An existing journal is never overwritten (MotionFileError: recover it first) unless
    ``overwrite=True``.
    """

    def __init__(self, target_path, header: dict | None = None, *, flush_interval_s: float = FLUSH_INTERVAL_S,
                 background: bool = True, overwrite: bool = False):
        self.target = Path(target_path)
        self.path = journal_path(self.target)
        self.flush_interval_s = float(flush_interval_s)
        try:
            program = _program_header(header or {}, self.path)
        except (TypeError, ValueError) as exc:
            raise MotionFileError(f"{self.path}: bad journal header: {exc}") from None
        head = {"format": FORMAT, "version": VERSION, "target": str(self.target),
                "created_unix_s": time.time(), "program": program}
        flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | (os.O_TRUNC if overwrite else os.O_EXCL)
        try:
            self._fd = os.open(self.path, flags, 0o644)
        except FileExistsError:
            raise MotionFileError(f"{self.path}: a journal of an unfinished recording exists; recover it with "
                                  f"'python main.py recover {self.path}' or remove it") from None
        except OSError as exc:
            raise MotionFileError(f"{self.path}: cannot create journal: {exc.strerror or exc}") from None
        self._pending: list[tuple] = []
        self._lock = threading.Lock()  # guards _pending
        self._io_lock = threading.Lock()  # one writer of the file at a time
        self._error: BaseException | None = None
        self._closed = False
        self._width = None  # 8 or 8 + N_JOINTS, fixed by the first sample
        self._last_t = -math.inf
        self.samples = 0
        self._write(_line(json.dumps(head, allow_nan=False, separators=(",", ":"))))
        os.fsync(self._fd)
        fsync_dir(self.path.parent if str(self.path.parent) else Path("."))
        self._deadline = time.monotonic() + self.flush_interval_s
        self._stop = threading.Event()
        self._thread = None
        if background:
            self._thread = threading.Thread(target=self._run, name=f"journal {self.path.name}", daemon=True)
            self._thread.start()

    # ----------------------------------------------------------------- appending
    def append(self, t, position, quaternion, joints=None) -> None:
        """Add one sample: t [s] (strictly increasing), position (3,) [m], quaternion (4,)
        unit (x, y, z, w), joints (5,) [rad] or None. MotionFileError on a bad sample."""
        if self._closed:
            raise MotionFileError(f"{self.path}: journal is closed")
        if self._error is not None:
            raise self._error
        row = [float(t), *_floats(position), *_floats(quaternion), *(() if joints is None else _floats(joints))]
        n = self.samples
        if len(row) != self._width:
            if self._width is not None:
                raise MotionFileError(f"{self.path}: sample {n}: {len(row)} values, earlier samples had {self._width}")
            if len(row) not in (8, 8 + N_JOINTS):
                raise MotionFileError(f"{self.path}: sample {n}: expected 3 position, 4 quaternion and "
                                      f"optionally {N_JOINTS} joint values, got {len(row)} values")
            self._width = len(row)
        if not row[0] > self._last_t:
            raise MotionFileError(f"{self.path}: sample {n}: time {row[0]!r} not after {self._last_t!r}")
        self._last_t = row[0]
        self.samples = n + 1
        with self._lock:
            self._pending.append(row)
        if time.monotonic() >= self._deadline and self._io_lock.acquire(blocking=False):
            try:
                self._flush_locked()
            finally:
                self._io_lock.release()

    def flush(self) -> None:
        """Write the buffered samples and fsync the journal."""
        with self._io_lock:
            self._flush_locked()
        if self._error is not None:
            raise self._error

    def _flush_locked(self) -> None:
        with self._lock:
            rows, self._pending = self._pending, []
        self._deadline = time.monotonic() + self.flush_interval_s
        if not rows or self._error is not None:
            return
        k, problem = _first_invalid(np.array(rows, dtype=float))
        if problem is not None:  # keep the valid prefix; the next call raises
            self._error = MotionFileError(f"{self.path}: sample {self.samples - len(rows) + k}: {problem}")
            rows = rows[:k]
            if not rows:
                return
        try:
            self._write(_line(_dumps_rows(rows)))
            os.fsync(self._fd)
        except OSError as exc:  # disk full, I/O error: remembered, raised by the next call
            self._error = MotionFileError(f"{self.path}: journal write failed: {exc.strerror or exc}")

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]

    def _run(self) -> None:
        period = self.flush_interval_s / 4
        while not self._stop.wait(period):
            if self._pending and time.monotonic() >= self._deadline:
                with self._io_lock:
                    if not self._closed:
                        self._flush_locked()

    # ----------------------------------------------------------------- ending
    def close(self, final: bool = True) -> None:
        """Flush and close. ``final=True``: the recording was saved by the caller, so the
        journal is deleted — but only if the target file exists (else it is kept and
        MotionFileError raised). ``final=False``: keep the journal for ``recover``.
        Closing twice does nothing."""
        if self._closed:
            return
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with self._io_lock:
            self._flush_locked()
            self._closed = True
            os.close(self._fd)
        if self._error is not None:
            raise self._error
        if final:
            if not self.target.exists():
                raise MotionFileError(f"{self.target}: not saved; keeping the journal {self.path}")
            os.unlink(self.path)
            fsync_dir(self.path.parent if str(self.path.parent) else Path("."))

    def commit(self, program: MotionProgram) -> None:
        """Save ``program`` to the target atomically (verified), then delete the journal."""
        self.flush()
        save_program(program, self.target)
        self.close(final=True)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(final=False)  # a journal left behind means: not committed
        return False


# --------------------------------------------------------------------------- recovery

def _floats(x) -> list:
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in x]


def _dumps_rows(rows: list) -> str:
    """A batch of sample rows as JSON, floats in shortest round-trip form."""
    if _orjson is not None:
        return _orjson.dumps(rows).decode("ascii")
    return json.dumps(rows, separators=(",", ":"), allow_nan=False)


def _first_invalid(arr: np.ndarray):
    """(index, problem) of the first invalid row of a (K, 8 or 13) sample block, or (K, None)."""
    bad = ~np.isfinite(arr).all(axis=1)
    with np.errstate(all="ignore"):
        dev = np.abs(np.sqrt(np.einsum("ij,ij->i", arr[:, 4:8], arr[:, 4:8])) - 1.0)
    bad |= ~(dev <= QUAT_TOL)
    if len(arr) > 1:
        with np.errstate(all="ignore"):
            bad[1:] |= ~(np.diff(arr[:, 0]) > 0)
    if not bad.any():
        return len(arr), None
    k = int(np.argmax(bad))
    if not np.isfinite(arr[k]).all():
        return k, f"non-finite value in {arr[k].tolist()}"
    if not dev[k] <= QUAT_TOL:
        return k, f"not a unit quaternion (|q| = {_norm_text(arr[k, 4:8])}, tolerance {QUAT_TOL:g})"
    return k, "time not increasing"


def _parse_line(raw: bytes):
    """Payload text of a journal line, or None if torn or damaged."""
    if not raw.endswith(b"\n"):
        return None
    payload, sep, crc = raw[:-1].rpartition(b" #")
    if not sep or len(crc) != 8:
        return None
    try:
        if int(crc, 16) != zlib.crc32(payload):
            return None
        return payload.decode("utf-8")
    except ValueError:
        return None


def recover_journal(journal_path, limit: int = 4 * MAX_FILE_BYTES) -> MotionProgram:
    """Rebuild a valid program from a journal, ignoring a torn last line (and anything after
    the first damaged line). ``meta["recovery"]`` says what was kept and dropped.
    MotionFileError if the journal is missing, not a journal, or holds no sample."""
    src = str(journal_path)
    try:
        size = os.stat(journal_path).st_size
        if not os.path.isfile(journal_path):
            raise MotionFileError(f"{src}: not a regular file")
        if size > limit:
            raise MotionFileError(f"{src}: journal too large ({size} bytes; the limit is {limit} bytes)")
        fh = open(journal_path, "rb")
    except MotionFileError:
        raise
    except OSError as exc:
        raise MotionFileError(f"{src}: cannot read journal: {exc.strerror or exc}") from None
    try:
        with fh:
            return _recover(fh, src, limit)
    except MotionFileError:
        raise
    except Exception as exc:  # no other exception may escape
        raise MotionFileError(f"{src}: internal error while reading the journal ({type(exc).__name__}: {exc})") from None


def _recover(fh, src, limit) -> MotionProgram:
    first = fh.readline(1 << 20)
    text = _parse_line(first)
    if text is None:
        raise MotionFileError(f"{src}: not a journal, or its header line is damaged")
    try:
        head = json.loads(text)
    except ValueError:
        raise MotionFileError(f"{src}: journal header is not JSON") from None
    if type(head) is not dict or head.get("format") != FORMAT:
        raise MotionFileError(f"{src}: not a {FORMAT} file")
    if head.get("version") != VERSION:
        raise MotionFileError(f"{src}: journal version {head.get('version')!r} (this program reads {VERSION})")
    prog = head.get("program")
    if type(prog) is not dict:
        raise MotionFileError(f"{src}: journal header has no program description")
    _check_meta(prog.get("meta", {}), src)

    chunks, width, last_t = [], None, -math.inf
    lineno, bad_line, problem = 1, None, None
    for raw in fh:
        lineno += 1
        text = _parse_line(raw)
        if text is None:
            bad_line, problem = lineno, "torn or damaged line (checksum)"
            break
        block = None
        try:
            obj = _parse_json(text, src)
            w = width or (len(obj[0]) if type(obj) is list and obj and type(obj[0]) is list else 0)
            if w in (8, 8 + N_JOINTS):
                block = _rows(obj, src, "samples", w)
        except MotionFileError:
            pass
        if block is None or len(block) == 0:
            bad_line, problem = lineno, "not a batch of samples"
            break
        k, problem = _first_invalid(block)
        if problem is None and not block[0, 0] > last_t:
            k, problem = 0, "time not increasing"
        if k:
            chunks.append(block[:k])
            width, last_t = block.shape[1], float(block[k - 1, 0])
        if problem is not None:
            bad_line = lineno
            problem = f"sample {sum(map(len, chunks))}: {problem}"
            break
    dropped = 0
    if bad_line is not None:
        dropped = 1 + sum(1 for _ in fh)
    if not chunks:
        raise MotionFileError(f"{src}: journal holds no sample" + (f" (line {bad_line}: {problem})" if bad_line else ""))
    arr = np.concatenate(chunks)
    t = arr[:, 0].copy()
    rate = prog.get("sample_rate_hz")
    if rate is None:
        rate = estimate_rate(t)
    meta = dict(prog.get("meta") or {})
    meta["recovery"] = {"journal": src, "samples": int(len(t)), "lines_dropped": dropped,
                        "first_bad_line": bad_line, "problem": problem, "recovered_unix_s": time.time()}
    try:
        program = MotionProgram(
            t=t, position=arr[:, 1:4].copy(), quaternion=arr[:, 4:8].copy(),
            joints=arr[:, 8:].copy() if width == 8 + N_JOINTS else None,
            mode=prog.get("mode", "hand-operated"), sample_rate_hz=rate, meta=meta,
            **{k: np.asarray(prog.get(k, np.eye(4)), dtype=float) for k in ("base_frame", "tool", "sensor_mount")})
    except (TypeError, ValueError) as exc:
        raise MotionFileError(f"{src}: journal header: bad program description ({exc})") from None
    validate_program(program, src)
    return program
