"""Crash-safe recording journal: ``<target>.journal`` next to the motion file being recorded.

While a program is recorded, each sample is appended to the journal; after a crash (even
``kill -9``) :func:`recover_journal` rebuilds a valid program from it, and
``python main.py recover JOURNAL`` saves that as a motion file.

The journal is append-only UTF-8 text, one record per line, each line ``PAYLOAD #CRC``
where CRC is the CRC-32 of PAYLOAD as 8 hex digits:

- line 1, the header: a JSON object ``{"format": "tr400-journal", "version": 2,
  "target": ..., "created_unix_s": ..., "host": ..., "pid": ..., "program": {mode,
  sample_rate_hz, base_frame, tool, sensor_mount, meta, process}}`` (``process``: the gun of a
  recording with a trigger, as in a version-2 motion file);
- then one line per write, a batch: ``{"seq": K, "first": I, "last": J, "wall_unix_s": W,
  "cpu_s": C, "rows": [...]}`` (W, C: wall clock and the process's CPU time at the write) — batch K (0, 1, 2, ...) holds samples I..J, each row ``[t, x, y, z, qx, qy,
  qz, qw]``, or with the five joint angles appended (s, m, unit quaternion scalar-last, rad),
  and, in a recording with a trigger, the gun's flow fraction 0…1 last (``spray``); floats in
  shortest round-trip form (exact). A journal with the trigger recovers as a version-2 program
  (its ``samples.spray`` and ``process``). Version-1 journals (a bare row list per line)
  are still read.

**Live lock.** The writer holds an OS advisory lock (``flock``) on the journal for its whole
life; :func:`live_writer` tells whether a journal is being written (and by which host/pid), so
``recover`` and a second recording to the same file refuse it. A journal that never got a
sample is removed by the writer that made it.

**Loss bounds.** Samples reach the file (``write``: to the OS, surviving a SIGKILL) at least
every ``record_interval_s`` of *recorded* time (the sample times), whatever the speed of the
simulation, and are fsynced (surviving a power loss) at least every ``flush_interval_s`` of
wall time — by the appending thread, and by a background thread when the engine stalls. So a
killed process loses at most ``record_interval_s`` (+ one sample period) of recording, a power
loss at most ``flush_interval_s`` of wall time.

**Integrity.** Recovery checks the sequence numbers and sample indices: a torn or damaged last
line is the crash's loss and is ignored; a missing, damaged, duplicated or reordered batch in
the middle is a *gap*. By default the contiguous prefix before the first gap is kept and the
gap described (``meta["recovery"]["gaps"]``); ``allow_gaps=True`` keeps every intact batch in
sequence order with the gaps listed.
"""
from __future__ import annotations

import json
import math
import os
import socket
import threading
import time
import zlib
from pathlib import Path

import numpy as np

from trainer.files.atomic import fsync_dir
from trainer.errors import MotionFileError
from trainer.files.motion_file import (MAX_FILE_BYTES, N_JOINTS, QUAT_TOL, _check_frame, _check_meta, _check_mode,
                          _check_process, _norm_text, _parse_json, _rows, estimate_rate, save_program,
                          validate_program)
from trainer.files.program import MotionProgram

try:  # optional: faster batch encoding
    import orjson as _orjson
except ImportError:  # pragma: no cover
    _orjson = None

try:
    import fcntl
except ImportError:  # pragma: no cover  (not POSIX: no live lock)
    fcntl = None

FORMAT = "tr400-journal"
VERSION = 2
SUFFIX = ".journal"
FLUSH_INTERVAL_S = 0.5  # promised bound: wall time between a sample's append and its fsync [s]
RECORD_INTERVAL_S = 0.25  # recorded (sample) time between writes of the journal to the OS, at most [s]
_PROGRAM_KEYS = ("mode", "sample_rate_hz", "base_frame", "tool", "sensor_mount", "meta", "process")
#: row widths: t + position + quaternion, + joints, each + the trigger (spray) last
_WIDTHS = (8, 8 + N_JOINTS, 9, 9 + N_JOINTS)

__all__ = ["JournalWriter", "recover_journal", "journal_path", "live_writer", "EmptyJournalError",
           "FLUSH_INTERVAL_S", "RECORD_INTERVAL_S"]


class EmptyJournalError(MotionFileError):
    """A journal with a valid header and no sample: a recording that never got going."""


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
    if header.get("process") is not None:
        _check_process(header["process"], source)
        out["process"] = header["process"]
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


def live_writer(path) -> dict | None:
    """``{"pid", "host"}`` of the process holding the live lock of journal ``path``, or None
    if no process holds it (the writer died or finished; also None when the file is missing)."""
    if fcntl is None:
        return None
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            head = _header_of(fd)
            return {"pid": head.get("pid"), "host": head.get("host")}
        except OSError:  # a file system without locks: cannot tell
            return None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _header_of(fd) -> dict:
    try:
        with os.fdopen(os.dup(fd), "rb") as fh:
            fh.seek(0)
            text = _parse_line(fh.readline(1 << 20))
        head = json.loads(text) if text else {}
        return head if type(head) is dict else {}
    except (OSError, ValueError):
        return {}


def live_message(path, who: dict) -> str:
    host = who.get("host")
    where = f" on {host}" if host and host != socket.gethostname() else ""
    return (f"{path}: a recording is still writing it: pid {who.get('pid', '?')}{where}; "
            "wait for it to end (or stop it), then try again")


class JournalWriter:
    """Append-only journal of a recording in progress.

    target_path: the motion file the recording will be saved to; the journal is
    ``<target_path>.journal``. header: ``mode``, ``sample_rate_hz`` [Hz], ``base_frame``,
    ``tool`` (F), ``sensor_mount`` (M) (4x4), ``meta`` (dict); any other key goes into meta.
    flush_interval_s [s of wall time]: fsync bound; record_interval_s [s of recorded time]:
    write bound (see the module docstring). An existing journal is never overwritten
    (MotionFileError: a live recording's pid, or recover it first) unless ``overwrite=True`` —
    except one that holds no sample and no live writer, which is replaced.
    """

    def __init__(self, target_path, header: dict | None = None, *, flush_interval_s: float = FLUSH_INTERVAL_S,
                 background: bool = True, overwrite: bool = False, record_interval_s: float = RECORD_INTERVAL_S):
        self.target = Path(target_path)
        self.path = journal_path(self.target)
        self.flush_interval_s = float(flush_interval_s)
        self.record_interval_s = float(record_interval_s)
        try:
            program = _program_header(header or {}, self.path)
        except (TypeError, ValueError) as exc:
            raise MotionFileError(f"{self.path}: bad journal header: {exc}") from None
        head = {"format": FORMAT, "version": VERSION, "target": str(self.target),
                "created_unix_s": time.time(), "host": socket.gethostname(), "pid": os.getpid(),
                "program": program}
        self._fd = self._open(overwrite)
        self._pending: list[tuple] = []
        self._lock = threading.Lock()  # guards _pending
        self._io_lock = threading.Lock()  # one writer of the file at a time
        self._error: BaseException | None = None
        self._closed = False
        self._width = None  # 8 or 8 + N_JOINTS, fixed by the first sample
        self._last_t = -math.inf
        self._write_at_t = math.inf  # recorded time at which the pending samples must be written
        self._seq = 0  # next batch's sequence number
        self._written = 0  # samples written to the file
        self._dirty = False  # written since the last fsync
        self.samples = 0
        try:
            self._write(_line(json.dumps(head, allow_nan=False, separators=(",", ":"))))
            os.fsync(self._fd)
        except OSError as exc:
            os.close(self._fd)
            _unlink(self.path)
            raise MotionFileError(f"{self.path}: cannot write journal: {exc.strerror or exc}") from None
        fsync_dir(self.path.parent if str(self.path.parent) else Path("."))
        # fsync a little before the promised bound: the background thread wakes every 1/8 of it
        self._sync_every = 0.75 * self.flush_interval_s
        self._deadline = time.monotonic() + self._sync_every
        self._stop = threading.Event()
        self._thread = None
        if background:
            self._thread = threading.Thread(target=self._run, name=f"journal {self.path.name}", daemon=True)
            self._thread.start()

    def _open(self, overwrite: bool) -> int:
        """Create the journal file and take its live lock; refuse a journal another writer
        holds or one with samples (unless ``overwrite``); replace one that holds no sample."""
        for attempt in (0, 1):
            flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | (os.O_TRUNC if overwrite else os.O_EXCL)
            try:
                fd = os.open(self.path, flags, 0o644)
            except FileExistsError:
                who = live_writer(self.path)
                if who is not None:
                    raise MotionFileError(live_message(self.path, who)) from None
                if attempt == 0 and _holds_no_sample(self.path):
                    _unlink(self.path)  # a failed start's leftover: nothing to lose
                    continue
                raise MotionFileError(f"{self.path}: a journal of an unfinished recording exists; recover it with "
                                      f"'python main.py recover {self.path}' or remove it") from None
            except OSError as exc:
                raise MotionFileError(f"{self.path}: cannot create journal: {exc.strerror or exc}") from None
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:  # only with overwrite: another writer has it
                    who = _header_of(fd)
                    os.close(fd)
                    raise MotionFileError(live_message(self.path, who)) from None
                except OSError:
                    pass  # a file system without locks: the journal still works
            return fd
        raise AssertionError("unreachable")

    # ----------------------------------------------------------------- appending
    def append(self, t, position, quaternion, joints=None, spray=None) -> None:
        """Add one sample: t [s] (strictly increasing), position (3,) [m], quaternion (4,)
        unit (x, y, z, w), joints (5,) [rad] or None, spray: the gun's flow fraction 0…1 or None
        (no trigger; the first sample decides for all). MotionFileError on a bad sample."""
        if self._closed:
            raise MotionFileError(f"{self.path}: journal is closed")
        if self._error is not None:
            raise self._error
        row = [float(t), *_floats(position), *_floats(quaternion), *(() if joints is None else _floats(joints)),
               *(() if spray is None else (float(spray),))]
        n = self.samples
        if len(row) != self._width:
            if self._width is not None:
                raise MotionFileError(f"{self.path}: sample {n}: {len(row)} values, earlier samples had {self._width}")
            if len(row) not in _WIDTHS:
                raise MotionFileError(f"{self.path}: sample {n}: expected 3 position, 4 quaternion, "
                                      f"optionally {N_JOINTS} joint values and a spray, got {len(row)} values")
            self._width = len(row)
        if not row[0] > self._last_t:
            raise MotionFileError(f"{self.path}: sample {n}: time {row[0]!r} not after {self._last_t!r}")
        if n == 0:
            self._write_at_t = row[0] + self.record_interval_s
        self._last_t = row[0]
        self.samples = n + 1
        with self._lock:
            self._pending.append(row)
        if (row[0] >= self._write_at_t or time.monotonic() >= self._deadline) \
                and self._io_lock.acquire(blocking=False):
            try:
                self._flush_locked(sync=time.monotonic() >= self._deadline)
            finally:
                self._io_lock.release()

    def flush(self) -> None:
        """Write the buffered samples and fsync the journal."""
        with self._io_lock:
            self._flush_locked(sync=True)
        if self._error is not None:
            raise self._error

    def _flush_locked(self, sync: bool) -> None:
        """Write the pending samples as one batch; fsync too when ``sync``."""
        with self._lock:
            rows, self._pending = self._pending, []
        if self._error is not None:
            return
        if rows:
            first = self._written
            k, problem = _first_invalid(np.array(rows, dtype=float))
            if problem is not None:  # keep the valid prefix; the next call raises
                self._error = MotionFileError(f"{self.path}: sample {first + k}: {problem}")
                rows = rows[:k]
        if rows:
            batch = {"seq": self._seq, "first": first, "last": first + len(rows) - 1,
                     "wall_unix_s": round(time.time(), 4), "cpu_s": round(time.process_time(), 6)}
            try:
                self._write(_line(_dumps_batch(batch, rows)))
            except OSError as exc:  # disk full, I/O error: remembered, raised by the next call
                self._error = MotionFileError(f"{self.path}: journal write failed: {exc.strerror or exc}")
                return
            self._seq += 1
            self._written = first + len(rows)
            self._write_at_t = rows[-1][0] + self.record_interval_s
            self._dirty = True
        if sync:
            self._deadline = time.monotonic() + self._sync_every
            if self._dirty:
                try:
                    os.fsync(self._fd)
                    self._dirty = False
                except OSError as exc:
                    self._error = MotionFileError(f"{self.path}: journal write failed: {exc.strerror or exc}")

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]

    def _run(self) -> None:
        period = self.flush_interval_s / 8
        while not self._stop.wait(period):
            if (self._pending or self._dirty) and time.monotonic() >= self._deadline:
                with self._io_lock:
                    if not self._closed:
                        self._flush_locked(sync=True)

    # ----------------------------------------------------------------- ending
    def close(self, final: bool = True) -> None:
        """Flush and close (the live lock goes with the file). ``final=True``: the recording
        was saved by the caller, so the journal is deleted — but only if the target file
        exists (else it is kept and MotionFileError raised). ``final=False``: keep the journal
        for ``recover`` — unless it holds no sample, when there is nothing to recover and it is
        removed. Closing twice does nothing."""
        if self._closed:
            return
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with self._io_lock:
            self._flush_locked(sync=True)
            self._closed = True
            # an empty journal holds nothing to recover; a final one was saved (if the target is
            # there). Removed while still locked: no recorder or recover can take it in between.
            remove = self._written == 0 or (final and self.target.exists())
            if remove:
                _unlink(self.path)
            os.close(self._fd)
        if remove:
            fsync_dir(self.path.parent if str(self.path.parent) else Path("."))
        if self._error is not None:
            raise self._error
        if final and not remove:
            raise MotionFileError(f"{self.target}: not saved; keeping the journal {self.path}")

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


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _holds_no_sample(path) -> bool:
    """True if ``path`` is a journal whose header is intact and which holds no batch line."""
    try:
        with open(path, "rb") as fh:
            head = _parse_line(fh.readline(1 << 20))
            if head is None:
                return False
            obj = json.loads(head)
            if type(obj) is not dict or obj.get("format") != FORMAT:
                return False
            return all(_parse_line(raw) is None for raw in fh)  # no intact line after the header
    except (OSError, ValueError):
        return False


# --------------------------------------------------------------------------- recovery

def _floats(x) -> list:
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in x]


def _dumps_batch(batch: dict, rows: list) -> str:
    """A batch line's payload: ``batch`` (seq, first, last, wall) with its sample rows as JSON,
    floats in shortest round-trip form."""
    head = json.dumps(batch, separators=(",", ":"))[:-1]
    if _orjson is not None:
        body = _orjson.dumps(rows).decode("ascii")
    else:
        body = json.dumps(rows, separators=(",", ":"), allow_nan=False)
    return f'{head},"rows":{body}}}'


def _has_spray(width: int) -> bool:
    """Whether rows of this width carry the trigger (last)."""
    return width in (9, 9 + N_JOINTS)


def _first_invalid(arr: np.ndarray):
    """(index, problem) of the first invalid row of a (K, 8, 9, 13 or 14) sample block, or (K, None)."""
    bad = ~np.isfinite(arr).all(axis=1)
    with np.errstate(all="ignore"):
        dev = np.abs(np.sqrt(np.einsum("ij,ij->i", arr[:, 4:8], arr[:, 4:8])) - 1.0)
        spray_bad = ~((arr[:, -1] >= 0.0) & (arr[:, -1] <= 1.0)) if _has_spray(arr.shape[1]) else np.zeros(len(arr), bool)
    bad |= ~(dev <= QUAT_TOL) | spray_bad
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
    if spray_bad[k]:
        return k, f"spray {float(arr[k, -1])!r} is not a flow fraction in [0, 1]"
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


def recover_journal(journal_path, limit: int = 4 * MAX_FILE_BYTES, *, allow_gaps: bool = False) -> MotionProgram:
    """Rebuild a valid program from a journal.

    A torn or damaged last line is the crash's loss and ignored. A gap — a missing, damaged,
    duplicated or reordered batch with intact batches after it — ends what is kept by default
    (the contiguous prefix); with ``allow_gaps`` every intact batch is kept, in sequence
    order. ``meta["recovery"]`` says what was kept and dropped, and lists the gaps
    (``"gaps"``: each with the missing samples, the time range around them and the cause).
    MotionFileError if the journal is missing or not a journal; EmptyJournalError if it holds
    no sample."""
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
            return _recover(fh, src, allow_gaps)
    except MotionFileError:
        raise
    except Exception as exc:  # no other exception may escape
        raise MotionFileError(f"{src}: internal error while reading the journal ({type(exc).__name__}: {exc})") from None


def _read_header(fh, src) -> dict:
    text = _parse_line(fh.readline(1 << 20))
    if text is None:
        raise MotionFileError(f"{src}: not a journal, or its header line is damaged")
    try:
        head = json.loads(text)
    except ValueError:
        raise MotionFileError(f"{src}: journal header is not JSON") from None
    if type(head) is not dict or head.get("format") != FORMAT:
        raise MotionFileError(f"{src}: not a {FORMAT} file")
    if head.get("version") not in (1, VERSION):
        raise MotionFileError(f"{src}: journal version {head.get('version')!r} (this program reads 1 and {VERSION})")
    prog = head.get("program")
    if type(prog) is not dict:
        raise MotionFileError(f"{src}: journal header has no program description")
    _check_meta(prog.get("meta", {}), src)
    return head


def _batch(text: str, src, version: int, width):
    """(seq, first, rows array) of a batch line, or None if it is not a batch."""
    try:
        obj = _parse_json(text, src)
    except MotionFileError:
        return None
    if version == 1:
        seq = first = None
        rows = obj
    else:
        if type(obj) is not dict:
            return None
        seq, first, last, rows = obj.get("seq"), obj.get("first"), obj.get("last"), obj.get("rows")
        if not all(type(v) is int and v >= 0 for v in (seq, first, last)):
            return None
    w = width or (len(rows[0]) if type(rows) is list and rows and type(rows[0]) is list else 0)
    if w not in _WIDTHS:
        return None
    try:
        block = _rows(rows, src, "samples", w)
    except MotionFileError:
        return None
    if len(block) == 0 or (version != 1 and last - first + 1 != len(block)):
        return None
    return seq, first, block


def _recover(fh, src, allow_gaps: bool) -> MotionProgram:
    head = _read_header(fh, src)
    prog = head["program"]
    version = head["version"]
    # every line after the header: (lineno, seq, first, block) or (lineno, None, None, problem)
    entries, width, lineno = [], None, 1
    for raw in fh:
        lineno += 1
        text = _parse_line(raw)
        got = None if text is None else _batch(text, src, version, width)
        if got is None:
            entries.append((lineno, None, None, "torn or damaged line (checksum)" if text is None
                            else "not a batch of samples"))
            continue
        seq, first, block = got
        if version == 1:  # no sequence numbers: the line order is the sequence
            seq = sum(1 for e in entries if e[1] is not None)
            first = sum(len(e[3]) for e in entries if e[1] is not None)
        width = block.shape[1]
        entries.append((lineno, seq, first, block))
    intact = [e for e in entries if e[1] is not None]
    if not intact:
        problem = entries[0][3] if entries else None
        raise EmptyJournalError(f"{src}: journal holds no sample" + (f" (line {entries[0][0]}: {problem})"
                                                                     if problem else ""))
    if allow_gaps:
        chunks, gaps, problem, bad_line = _all_batches(entries, src)
    else:
        chunks, gaps, problem, bad_line = _prefix(entries, src)
    arr = np.concatenate(chunks)
    t = arr[:, 0].copy()
    rate = prog.get("sample_rate_hz")
    if rate is None:
        rate = estimate_rate(t)
    used = sum(len(c) for c in chunks)
    meta = dict(prog.get("meta") or {})
    meta["recovery"] = {"journal": src, "samples": int(used),
                        "lines_dropped": sum(1 for e in entries if e[0] >= bad_line) if bad_line else 0,
                        "first_bad_line": bad_line, "problem": problem, "gaps": gaps,
                        "allow_gaps": bool(allow_gaps), "recovered_unix_s": time.time()}
    spray = arr[:, -1].copy() if _has_spray(width) else None
    try:
        program = MotionProgram(
            t=t, position=arr[:, 1:4].copy(), quaternion=arr[:, 4:8].copy(),
            joints=arr[:, 8:8 + N_JOINTS].copy() if width >= 8 + N_JOINTS else None,
            mode=prog.get("mode", "hand-operated"), sample_rate_hz=rate, meta=meta,
            spray=spray, process=prog.get("process"),
            **{k: np.asarray(prog.get(k, np.eye(4)), dtype=float) for k in ("base_frame", "tool", "sensor_mount")})
    except (TypeError, ValueError) as exc:
        raise MotionFileError(f"{src}: journal header: bad program description ({exc})") from None
    validate_program(program, src)
    return program


def _gap(kept_n: int, t_before, entries_after, cause: str) -> dict:
    """A gap after ``kept_n`` samples (last kept time ``t_before``): what was lost before the next
    intact batch, and what of the journal the cut left out."""
    nxt = next((e for e in entries_after if e[1] is not None), None)
    gap = {"after_sample": kept_n - 1, "after_t_s": t_before, "cause": cause}
    if nxt is not None:
        gap.update({"missing_samples": [kept_n, nxt[2] - 1] if nxt[2] > kept_n else [],
                    "before_t_s": float(nxt[3][0, 0])})
    return gap


def _prefix(entries, src):
    """The contiguous prefix: batches in file order while seq and first sample follow on.
    Returns (chunks, gaps, problem, first bad line)."""
    chunks, n, seq, last_t = [], 0, 0, -math.inf
    for i, (lineno, s, first, block) in enumerate(entries):
        later = entries[i + 1:]
        if s is None:
            cause = block
        elif s != seq or first != n:
            cause = (f"batch {s} (samples {first}..{first + len(block) - 1}) where batch {seq} (from sample {n}) "
                     + ("belongs: batches missing" if s > seq else "belongs: a duplicated or reordered batch"))
        else:
            k, problem = _first_invalid(block)
            if problem is None and not block[0, 0] > last_t:
                k, problem = 0, "time not increasing"
            if k:
                chunks.append(block[:k])
                n, last_t = n + k, float(block[k - 1, 0])
            if problem is None:
                seq += 1
                continue
            cause = f"sample {n}: {problem}"
        lost_later = any(e[1] is not None for e in later) or s is not None
        if not chunks:
            raise MotionFileError(f"{src}: nothing before the first gap (line {lineno}: {cause}); "
                                  "'recover --allow-gaps' keeps the intact batches after it")
        if not lost_later:  # a torn last line: the crash's own loss, not a gap
            return chunks, [], cause, lineno
        return chunks, [_gap(n, last_t, entries[i:], cause)], cause, lineno
    return chunks, [], None, None


def _all_batches(entries, src):
    """Every intact batch, in sequence order, duplicates dropped; the holes listed as gaps."""
    by_seq = {}
    for e in entries:
        if e[1] is not None and e[1] not in by_seq:
            by_seq[e[1]] = e
    chunks, gaps, n, last_t = [], [], 0, -math.inf
    bad_lines = [e[0] for e in entries if e[1] is None]
    for s in sorted(by_seq):
        lineno, _, first, block = by_seq[s]
        k, problem = _first_invalid(block)
        if problem is None and not block[0, 0] > last_t:
            k, problem = 0, "time not increasing"
        block = block[:k]
        if not len(block):
            continue
        if first != n:
            gaps.append({"after_sample": n - 1, "after_t_s": last_t if chunks else None,
                         "missing_samples": [n, first - 1] if first > n else [],
                         "before_t_s": float(block[0, 0]), "cause": f"batch before {s} missing or damaged"})
        chunks.append(block)
        n, last_t = first + len(block), float(block[-1, 0])
    if not chunks:
        raise MotionFileError(f"{src}: journal holds no valid sample")
    problem = None if not gaps and not bad_lines else f"{len(gaps)} gap(s), {len(bad_lines)} damaged line(s)"
    return chunks, gaps, problem, (bad_lines[0] if bad_lines else None)
