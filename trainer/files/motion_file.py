"""The program file format ``*.motion.json`` and the samples CSV.

A motion file is one JSON object::

    {"format": "tr400-motion", "version": 1 | 2, "robot": "TR400",
     "mode": "hand-operated" | "assisted", "sample_rate_hz": 80.0,
     "base_frame": 4x4, "tool": 4x4 (F), "sensor_mount": 4x4 (M),
     "samples": {"t": [...], "position": [[x, y, z], ...],
                 "quaternion": [[qx, qy, qz, qw], ...], "joints": [[θ1..θ5], ...],
                 "spray": [...]},                                   (version 2, optional)
     "process": {"flow_m3_s": ..., "transfer_efficiency": ..., ...}, (version 2, optional)
     "meta": {...}}

Samples are poses C of the tool-marker frame in the base frame (y up, z reach, x lateral):
t in s (strictly increasing), position in m, unit quaternion scalar-last (x, y, z, w) as
``scipy.spatial.transform.Rotation`` uses, joints (optional) in rad. ``robot`` is optional
on load. Floats are written with ``repr`` precision, so a save/load round trip is exact.

Version 2 adds the paint process: ``samples.spray``, the gun trigger of each sample (flow
fraction 0…1, 0/1 for an on/off gun, held until the next sample), and ``process``, the gun
parameters (``robot_models.paint.PaintParams.process``: numbers, and a ``gun`` name). Both
are optional; a program with neither is written as version 1. Version 1 files still load: no
trigger (the gun counts as on throughout; the film report says that this was assumed).

The CSV (``t,x,y,z,qx,qy,qz,qw``, optionally a ninth column ``spray``; s, m, unit
quaternion scalar-last, flow fraction) carries the samples only; it is also the operator file of record mode (:func:`load_operator_file`).

Loading is strict: anything wrong raises :class:`trainer.errors.MotionFileError` whose
message names the file, the field and the sample index — and no other exception escapes
the loaders. Files larger than :data:`MAX_FILE_BYTES` are refused before they are read.
Saving is atomic (temporary file, fsync, rename; :mod:`trainer.files.atomic`) and verified
(the file is read back and compared with the program, bit for bit).
"""
from __future__ import annotations

import itertools
import json
import math
import os
import re
import reprlib

import numpy as np

from trainer.files.atomic import atomic_write_bytes, atomic_write_text, json_default
from trainer.errors import MotionFileError
from trainer.files.program import MODES, MotionProgram, nominal_rate_hz

try:  # optional accelerator of the JSON parser; see _parse_json
    import orjson as _orjson
except ImportError:  # pragma: no cover
    _orjson = None

FORMAT = "tr400-motion"
VERSION = 2          # the version written when a program has a trigger or a process
VERSIONS = (1, 2)    # the versions read
ROBOT = "TR400"
MAX_FILE_BYTES = 4 * 1024 ** 3  # size limit of motion files, operator CSVs and journals [bytes]
#: bytes one sample can take in a motion file or journal, at most (14 floats of at most 24
#: characters, separators, indentation): a recording is refused before it starts when
#: rate x duration x this would pass MAX_FILE_BYTES / 2 (see max_recording_samples)
MAX_SAMPLE_BYTES = 480
QUAT_TOL = 1e-6  # accepted | |q| - 1 | of a stored quaternion (motion files, journals) [-]
CSV_QUAT_TOL = 1e-3  # accepted | |q| - 1 | in a CSV (other tools print few digits); renormalised [-]
FRAME_TOL = 1e-6  # accepted max |RᵀR - I| of a 4x4 frame's rotation; bottom row within 1e-9 [-]
CSV_HEADER = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
CSV_HEADER_SPRAY = CSV_HEADER + ("spray",)
N_JOINTS = 5

_TOP_KEYS = {"format", "version", "robot", "mode", "sample_rate_hz", "base_frame", "tool",
             "sensor_mount", "samples", "meta", "process"}
_REQUIRED_KEYS = ("format", "version", "mode", "sample_rate_hz", "base_frame", "tool",
                  "sensor_mount", "samples")
_SAMPLE_KEYS = {"t", "position", "quaternion", "joints", "spray"}
_FRAMES = ("base_frame", "tool", "sensor_mount")
_NUMBER = (float, int)


class _Reject(Exception):
    """Raised inside the JSON decoder's hooks (duplicate key, NaN literal)."""


# --------------------------------------------------------------------------- reading bytes

def read_limited(path, what: str = "file", limit: int | None = None) -> bytes:
    """The bytes of ``path``; MotionFileError if missing, not a regular file or over the limit.

    The size is checked before reading, and at most ``limit + 1`` bytes are ever read, so
    memory stays bounded whatever the file.
    """
    limit = MAX_FILE_BYTES if limit is None else limit
    try:
        st = os.stat(path)
        if not os.path.isfile(path):
            raise MotionFileError(f"{path}: not a regular {what}")
        if st.st_size > limit:
            raise MotionFileError(f"{path}: {what} too large ({st.st_size} bytes; the limit is {limit} bytes)")
        with open(path, "rb") as fh:  # read what stat said, plus whatever it grew by, up to the limit
            chunks = [fh.read(st.st_size + 1)]
            total = len(chunks[0])
            while total > st.st_size and total <= limit and chunks[-1]:
                chunks.append(fh.read(min(1 << 20, limit + 1 - total)))
                total += len(chunks[-1])
            data = b"".join(chunks)
    except MotionFileError:
        raise
    except OSError as exc:
        raise MotionFileError(f"{path}: cannot read {what}: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise MotionFileError(f"{path}: {what} too large (more than {limit} bytes)")
    return data


def _decode(data: bytes, source) -> str:
    if not isinstance(data, (bytes, bytearray)):
        raise MotionFileError(f"{source}: expected bytes, got {type(data).__name__}")
    try:
        text = bytes(data).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MotionFileError(f"{source}: not valid UTF-8 text (byte {exc.start}: {exc.reason})") from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        raise MotionFileError(f"{source}: binary data (NUL byte at character {text.index(chr(0))})")
    if not text.strip():
        raise MotionFileError(f"{source}: empty file")
    return text


def _no_duplicates(pairs):
    obj = {}
    for key, value in pairs:
        if key in obj:
            raise _Reject(f"duplicated key {key!r} in a JSON object")
        obj[key] = value
    return obj


def _no_constant(name):
    raise _Reject(f"non-finite number {name} (JSON has no NaN or Infinity)")


def _parse_json(text: str, source):
    """Parse JSON text strictly: no duplicated keys, no NaN/Infinity literals.

    The standard library parser (with hooks) is the reference. When orjson is installed it
    is tried first, as an accelerator only (about 6x faster on sample arrays). Its result is
    used when it parses and :func:`_orjson_agrees` finds no possible difference; anything
    else goes through the reference parser, which also words the error messages.
    """
    if _orjson is not None and _shallow(text):
        try:
            obj = _orjson.loads(text)
            if _orjson_agrees(obj, text):
                return obj
        except (ValueError, RecursionError):
            pass
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except _Reject as exc:
        raise MotionFileError(f"{source}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise MotionFileError(f"{source}: not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise MotionFileError(f"{source}: JSON nested too deeply") from None
    except ValueError as exc:  # e.g. an integer with more digits than Python converts
        raise MotionFileError(f"{source}: not valid JSON: {exc}") from None


_BRACKETS = bytes(set(range(256)) - set(b'[]{}"\\'))
MAX_DEPTH = 64  # deepest JSON nesting handed to orjson (which crashes on very deep input)


def _shallow(text: str) -> bool:
    """Whether ``text`` nests at most MAX_DEPTH deep and has no backslash (so quotes toggle
    strings exactly): the condition to hand it to orjson. Vectorised over its brackets."""
    marks = text.encode("utf-8", "surrogatepass").translate(None, _BRACKETS)
    if b"\\" in marks:
        return False
    b = np.frombuffer(marks, dtype=np.uint8)
    outside = (np.cumsum(b == ord('"')) & 1) == 0
    step = (outside & ((b == ord("[")) | (b == ord("{")))).astype(np.int64)
    step -= outside & ((b == ord("]")) | (b == ord("}")))
    return len(step) == 0 or int(np.cumsum(step).max()) <= MAX_DEPTH


_STRING_TOKEN = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"(\s*:)?')  # a JSON string; group 1: it is a key


def _orjson_agrees(obj, text) -> bool:
    """Whether orjson's parse of ``text`` is what the reference parser would return.

    orjson keeps the last of duplicated keys and turns integers beyond 64 bits into floats.
    Objects are allowed only at the top, in ``samples`` and inside ``meta`` (anywhere else
    the document is rejected by type anyway), so: the keys of those objects must number as
    many as the key tokens in the text, and ``meta`` must hold no float ≥ 2**63.
    """
    if type(obj) is not dict:
        return True
    keys = len(obj)
    if type(obj.get("samples")) is dict:
        keys += len(obj["samples"])
    stack, big = [obj.get("meta")], False
    while stack:
        o = stack.pop()
        if type(o) is dict:
            keys += len(o)
            stack.extend(o.values())
        elif type(o) is list:
            stack.extend(o)
        elif type(o) is float and abs(o) >= 2.0**63:  # (every such float is integral)
            big = True
    return not big and keys == sum(1 for m in _STRING_TOKEN.finditer(text) if m.group(1))


# --------------------------------------------------------------------------- validation

def _fail(source, field, msg, index=None):
    where = field if index is None else f"{field}[{index}]"
    raise MotionFileError(f"{source}: {where}: {msg}")


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother, _REPR.maxlist = 2, 36, 36, 4


def _describe(value) -> str:
    """A short repr of a (possibly huge or deeply nested) value for a message."""
    return _REPR.repr(value)


def _number(obj, source, field, positive=False) -> float:
    if type(obj) not in _NUMBER:
        _fail(source, field, f"expected a number, got {type(obj).__name__} {_describe(obj)}")
    try:
        value = float(obj)
    except OverflowError:
        _fail(source, field, "number out of range")
    if not math.isfinite(value):
        _fail(source, field, f"non-finite number {value}")
    if positive and not value > 0:
        _fail(source, field, f"must be positive, got {value}")
    return value


def _rows(obj, source, field, width: int | None) -> np.ndarray:
    """A JSON list of numbers (width None) or of lists of ``width`` numbers, as a float array.

    Type and shape are checked with set operations over the whole list (fast); the offending
    sample is located only when something is wrong.
    """
    if type(obj) is not list:
        _fail(source, field, f"expected a list, got {type(obj).__name__}")
    if width is None:
        flat = obj
    else:
        if set(map(type, obj)) - {list}:
            i = next(i for i, r in enumerate(obj) if type(r) is not list)
            _fail(source, field, f"expected a list of {width} numbers, got {type(obj[i]).__name__} "
                  f"{_describe(obj[i])}", i)
        if set(map(len, obj)) - {width}:
            i = next(i for i, r in enumerate(obj) if len(r) != width)
            _fail(source, field, f"expected {width} numbers, got {len(obj[i])}", i)
        flat = list(itertools.chain.from_iterable(obj))
    if set(map(type, flat)) - {float, int}:
        k = next(k for k, v in enumerate(flat) if type(v) not in _NUMBER)
        i = k if width is None else k // width
        _fail(source, field, f"expected a number, got {type(flat[k]).__name__} {_describe(flat[k])}", i)
    try:
        arr = np.array(flat, dtype=float)
    except OverflowError:
        k = next(k for k, v in enumerate(flat) if type(v) is int and abs(v) > 1e308)
        _fail(source, field, "number out of range", k if width is None else k // width)
    return arr if width is None else arr.reshape(len(obj), width)


def _check_finite(arr: np.ndarray, source, field):
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad.reshape(len(arr), -1).any(axis=1)))
        _fail(source, field, f"non-finite number in {arr[i].tolist()}", i)


def _check_frame(H, source, field) -> np.ndarray:
    """A 4x4 homogeneous pose: finite, bottom row (0, 0, 0, 1), proper orthonormal rotation."""
    H = np.asarray(H, dtype=float)
    if H.shape != (4, 4):
        _fail(source, field, f"expected a 4x4 matrix, got shape {H.shape}")
    if not np.isfinite(H).all():
        _fail(source, field, "non-finite number")
    if np.abs(H[3] - (0.0, 0.0, 0.0, 1.0)).max() > 1e-9:
        _fail(source, field, f"bottom row must be [0, 0, 0, 1], got {H[3].tolist()}")
    R = H[:3, :3]
    with np.errstate(all="ignore"):  # huge entries overflow to inf/nan, which fail the checks below
        err = float(np.abs(R.T @ R - np.eye(3)).max())
        det = float(np.linalg.det(R)) if err <= FRAME_TOL else 1.0
    if not err <= FRAME_TOL:
        _fail(source, field, f"rotation part not orthonormal (max |RᵀR - I| = {err:.3g}, tolerance {FRAME_TOL:g})")
    if not det > 0:
        _fail(source, field, "rotation part is a reflection (det < 0)")
    return H


def _frame_from_json(obj, source, field) -> np.ndarray:
    if type(obj) is not list or len(obj) != 4:
        _fail(source, field, "expected a 4x4 matrix (a list of 4 rows of 4 numbers)")
    return _check_frame(_rows(obj, source, field, 4), source, field)


def _check_mode(mode, source):
    if mode not in MODES:
        _fail(source, "mode", f"expected one of {', '.join(MODES)}, got {_describe(mode)}")


def _check_meta(obj, source, field="meta", depth=0):
    """Meta must be a JSON object of finite JSON values (depth ≤ 64)."""
    if depth > 64:
        _fail(source, field, "nested too deeply")
    if isinstance(obj, dict):
        for k, v in obj.items():
            if not isinstance(k, str):
                _fail(source, field, f"key {_describe(k)} is not a string")
            _check_meta(v, source, f"{field}.{k}", depth + 1)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _check_meta(v, source, f"{field}[{i}]", depth + 1)
    elif isinstance(obj, float):
        if not math.isfinite(obj):
            _fail(source, field, f"non-finite number {obj}")
    elif obj is not None and not isinstance(obj, (str, int, bool)):
        _fail(source, field, f"not a JSON value: {type(obj).__name__}")


def _check_samples(t, position, quaternion, joints, source, quat_tol=QUAT_TOL):
    """Shapes agree, every number finite, time strictly increasing, quaternions unit."""
    n = len(t)
    if n == 0:
        _fail(source, "samples.t", "no samples")
    for name, arr, width in (("position", position, 3), ("quaternion", quaternion, 4), ("joints", joints, N_JOINTS)):
        if arr is None:
            continue
        if arr.ndim != 2 or arr.shape[1] != width:
            _fail(source, f"samples.{name}", f"expected shape (N, {width}), got {arr.shape}")
        if arr.shape[0] != n:
            _fail(source, f"samples.{name}", f"{arr.shape[0]} samples, but samples.t has {n}")
    _check_finite(t.reshape(n, 1), source, "samples.t")
    for name, arr in (("position", position), ("quaternion", quaternion), ("joints", joints)):
        if arr is not None:
            _check_finite(arr, source, f"samples.{name}")
    if n > 1:
        with np.errstate(all="ignore"):
            dt = np.diff(t)
        if not (dt > 0).all():
            i = int(np.argmax(~(dt > 0))) + 1
            _fail(source, "samples.t", f"time not strictly increasing ({t[i - 1]!r} then {t[i]!r})", i)
    with np.errstate(all="ignore"):  # huge components overflow to inf: not unit
        dev = np.abs(np.sqrt(np.einsum("ij,ij->i", quaternion, quaternion)) - 1.0)
    if not (dev <= quat_tol).all():
        i = int(np.argmax(~(dev <= quat_tol)))
        _fail(source, "samples.quaternion",
              f"not a unit quaternion (|q| = {_norm_text(quaternion[i])}, "
              f"tolerance {quat_tol:g})", i)


def _check_spray(spray, n, source, field="samples.spray"):
    """The trigger: (n,) finite flow fractions in [0, 1]."""
    if spray.ndim != 1:
        _fail(source, field, f"expected a list of numbers, got shape {spray.shape}")
    if len(spray) != n:
        _fail(source, field, f"{len(spray)} samples, but samples.t has {n}")
    bad = ~((spray >= 0.0) & (spray <= 1.0))
    if bad.any():
        i = int(np.argmax(bad))
        _fail(source, field, f"expected a flow fraction in [0, 1], got {spray[i]!r}", i)


# robot_models.paint.PROCESS_FIELDS's keys (not imported: reading a file loads no compiled code)
_PROCESS_NUMBERS = ("flow_m3_s", "transfer_efficiency", "footprint_radius_m", "standoff_m", "beta")


def _check_process(proc, source):
    """The gun parameters: an object; the known parameters positive numbers (efficiency ≤ 1)."""
    if type(proc) is not dict:
        _fail(source, "process", f"expected an object, got {type(proc).__name__}")
    _check_meta(proc, source, "process")
    for key in _PROCESS_NUMBERS:
        if key in proc:
            _number(proc[key], source, f"process.{key}", positive=True)
    if "transfer_efficiency" in proc and proc["transfer_efficiency"] > 1:
        _fail(source, "process.transfer_efficiency", f"must be at most 1, got {proc['transfer_efficiency']}")


RATE_SLACK = 0.01  # relative slack on the declared period beyond the intervals' spread (rates printed rounded)


def rate_problem(t: np.ndarray, rate: float) -> str | None:
    """Why ``rate`` [Hz] is not the nominal rate of sample times ``t`` [s], or None if it is.

    The nominal rate is 1 / median sample interval (:func:`estimate_rate`). A recording's
    intervals jitter around the period by up to one physics step (12 and 13 ms at 80 Hz on 1 ms
    steps; mostly 1 ms at 900 Hz): the declared period 1/rate is consistent if it lies between
    the intervals' quartiles, or is the mean interval, each within :data:`RATE_SLACK` (the mean
    also within the uncertainty of its span's ends, 2·q75/(N−1): a recording of two samples, 13 ms
    apart at 80 Hz, is consistent). A pause does not change either for long; a single sample
    gives no rate (any is accepted).
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 2 or not (math.isfinite(rate) and rate > 0):
        return None
    dt = np.diff(t)
    with np.errstate(all="ignore"):
        period = 1.0 / rate
        q25, med, q75 = (float(v) for v in np.percentile(dt, [25, 50, 75]))
        mean = float(t[-1] - t[0]) / (len(t) - 1)
        # the span's two ends each sit up to about an interval off the nominal grid (times on
        # physics steps): the mean interval is known to 2·q75/(N−1), which a short program needs
        span_slack = 2.0 * q75 / (len(t) - 1)
        if (q25 * (1 - RATE_SLACK) <= period <= q75 * (1 + RATE_SLACK)
                or abs(period - mean) <= RATE_SLACK * mean + span_slack):
            return None
        given = 1.0 / med if med > 0 else math.inf
    return (f"declares {rate:.6g} Hz, but the sample times give {given:.6g} Hz (1 / median interval of "
            f"{med:.6g} s)")


def estimate_rate(t: np.ndarray) -> float:
    """Sample rate [Hz] of sample times t [s]: 1 / median Δt to 9 significant digits; 80 Hz
    (the default recording rate) for a single sample or a degenerate spacing."""
    return nominal_rate_hz(t)


def _norm_text(q) -> str:
    with np.errstate(all="ignore"):
        return f"{float(np.sqrt(np.dot(q, q))):.12g}"


def validate_program(program: MotionProgram, source="program") -> None:
    """Check a :class:`MotionProgram` against the rules a motion file obeys (MotionFileError)."""
    def arr(name, value, ndim):
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            _fail(source, name, f"not numeric: {exc}")
        if a.ndim != ndim:
            _fail(source, name, f"expected {ndim} dimension(s), got shape {a.shape}")
        return a

    t = arr("samples.t", program.t, 1)
    position = arr("samples.position", program.position, 2)
    quaternion = arr("samples.quaternion", program.quaternion, 2)
    joints = None if program.joints is None else arr("samples.joints", program.joints, 2)
    _check_samples(t, position, quaternion, joints, source)
    if program.spray is not None:
        _check_spray(arr("samples.spray", program.spray, 1), len(t), source)
    if program.process is not None:
        _check_process(program.process, source)
    _check_mode(program.mode, source)
    if isinstance(program.sample_rate_hz, (bool, np.bool_)):
        _fail(source, "sample_rate_hz", "expected a number, got bool")
    try:
        rate = float(program.sample_rate_hz)
    except (TypeError, ValueError):
        _fail(source, "sample_rate_hz", f"expected a number, got {_describe(program.sample_rate_hz)}")
    if not (math.isfinite(rate) and rate > 0):
        _fail(source, "sample_rate_hz", f"must be a positive finite number, got {rate}")
    for name in _FRAMES:
        _check_frame(getattr(program, name), source, name)
    if not isinstance(program.meta, dict):
        _fail(source, "meta", f"expected an object, got {type(program.meta).__name__}")


# --------------------------------------------------------------------------- JSON <-> program

def program_from_json(obj, source="<motion>") -> MotionProgram:
    """Build a :class:`MotionProgram` from a parsed motion-file object; strict (MotionFileError)."""
    try:
        return _program_from_json(obj, source)
    except MotionFileError:
        raise
    except Exception as exc:  # a bug here must still not escape as anything else
        raise MotionFileError(f"{source}: internal error while reading ({type(exc).__name__}: {exc})") from None


def _program_from_json(obj, source) -> MotionProgram:
    if type(obj) is not dict:
        raise MotionFileError(f"{source}: not a motion file (top level is a JSON {type(obj).__name__}, not an object)")
    for key in _REQUIRED_KEYS:
        if key not in obj:
            _fail(source, key, "missing")
    unknown = sorted(set(obj) - _TOP_KEYS)
    if unknown:
        _fail(source, unknown[0], "unknown key")
    if obj["format"] != FORMAT:
        _fail(source, "format", f"expected {FORMAT!r}, got {_describe(obj['format'])}")
    if type(obj["version"]) is not int or obj["version"] not in VERSIONS:
        _fail(source, "version", f"expected 1 or 2, got {_describe(obj['version'])} (this program reads versions 1 and 2)")
    if obj["version"] == 1:
        if "process" in obj:
            _fail(source, "process", "unknown key in a version 1 file (the paint process is version 2)")
        if type(obj["samples"]) is dict and "spray" in obj["samples"]:
            _fail(source, "samples.spray", "unknown key in a version 1 file (the trigger is version 2)")
    if "robot" in obj and obj["robot"] != ROBOT:
        _fail(source, "robot", f"expected {ROBOT!r}, got {_describe(obj['robot'])}")
    _check_mode(obj["mode"], source)
    rate = _number(obj["sample_rate_hz"], source, "sample_rate_hz", positive=True)
    frames = {name: _frame_from_json(obj[name], source, name) for name in _FRAMES}
    samples = obj["samples"]
    if type(samples) is not dict:
        _fail(source, "samples", f"expected an object, got {type(samples).__name__}")
    for key in ("t", "position", "quaternion"):
        if key not in samples:
            _fail(source, f"samples.{key}", "missing")
    unknown = sorted(set(samples) - _SAMPLE_KEYS)
    if unknown:
        _fail(source, f"samples.{unknown[0]}", "unknown key")
    t = _rows(samples["t"], source, "samples.t", None)
    position = _rows(samples["position"], source, "samples.position", 3)
    quaternion = _rows(samples["quaternion"], source, "samples.quaternion", 4)
    joints = samples.get("joints")
    joints = None if joints is None else _rows(joints, source, "samples.joints", N_JOINTS)
    _check_samples(t, position, quaternion, joints, source)
    spray = samples.get("spray")
    if spray is not None:
        spray = _rows(spray, source, "samples.spray", None)
        _check_spray(spray, len(t), source)
    process = obj.get("process")
    if process is not None:
        _check_process(process, source)
    meta = obj.get("meta", {})
    if type(meta) is not dict:
        _fail(source, "meta", f"expected an object, got {type(meta).__name__}")
    _check_meta(meta, source)
    problem = rate_problem(t, rate)
    if problem:
        _fail(source, "sample_rate_hz", problem)
    return MotionProgram(t=t, position=position, quaternion=quaternion, joints=joints, mode=obj["mode"],
                         sample_rate_hz=rate, meta=meta, spray=spray, process=process, **frames)


def program_to_json(program: MotionProgram, source="program") -> dict:
    """The motion-file object of ``program`` (validated first; MotionFileError if invalid)."""
    validate_program(program, source)
    try:
        meta = json.loads(json.dumps(program.meta, allow_nan=False, default=json_default))
    except (TypeError, ValueError) as exc:
        _fail(source, "meta", f"not JSON-serialisable: {exc}")
    paint = program.spray is not None or program.process is not None
    obj = {
        "format": FORMAT, "version": VERSION if paint else 1, "robot": ROBOT, "mode": program.mode,
        "sample_rate_hz": float(program.sample_rate_hz),
        **{name: np.asarray(getattr(program, name), dtype=float).tolist() for name in _FRAMES},
        "samples": {
            "t": np.asarray(program.t, dtype=float).tolist(),
            "position": np.asarray(program.position, dtype=float).tolist(),
            "quaternion": np.asarray(program.quaternion, dtype=float).tolist(),
        },
        "meta": meta,
    }
    if program.joints is not None:
        obj["samples"]["joints"] = np.asarray(program.joints, dtype=float).tolist()
    if program.spray is not None:
        obj["samples"]["spray"] = np.asarray(program.spray, dtype=float).tolist()
    if program.process is not None:
        try:
            obj["process"] = json.loads(json.dumps(program.process, allow_nan=False, default=json_default))
        except (TypeError, ValueError) as exc:
            _fail(source, "process", f"not JSON-serialisable: {exc}")
    return obj


def dumps_program(program: MotionProgram, source="program") -> str:
    """The text of the motion file of ``program``: a header, then one sample row per line."""
    obj = program_to_json(program, source)
    samples = obj.pop("samples")
    meta = obj.pop("meta")
    process = obj.pop("process", None)
    compact = dict(separators=(", ", ": "), allow_nan=False)
    lines = ["{"]
    lines += [f"  {json.dumps(k)}: {json.dumps(v, **compact)}," for k, v in obj.items()]
    lines.append('  "samples": {')
    keys = list(samples)
    for j, key in enumerate(keys):
        rows = json.dumps(samples[key], separators=(",", ":"), allow_nan=False)
        if key not in ("t", "spray"):
            rows = rows.replace("],[", "],\n      [").replace("[[", "[\n      [", 1)
            rows = rows[:-2] + "]\n    ]" if rows.endswith("]]") else rows
        lines.append(f"    {json.dumps(key)}: {rows}" + ("," if j < len(keys) - 1 else ""))
    lines.append("  },")
    if process is not None:
        lines.append(f'  "process": {json.dumps(process, **compact)},')
    lines.append(f'  "meta": {json.dumps(meta, indent=2, allow_nan=False)}'.replace("\n", "\n  "))
    lines.append("}")
    return "\n".join(lines) + "\n"


def parse_program_bytes(data: bytes, source="<motion>") -> MotionProgram:
    """Parse the bytes of a motion file (strict; only MotionFileError escapes)."""
    try:
        if len(data) > MAX_FILE_BYTES:
            raise MotionFileError(f"{source}: file too large ({len(data)} bytes; the limit is {MAX_FILE_BYTES} bytes)")
        return program_from_json(_parse_json(_decode(data, source), source), source)
    except MotionFileError:
        raise
    except Exception as exc:
        raise MotionFileError(f"{source}: internal error while reading ({type(exc).__name__}: {exc})") from None


def max_recording_samples() -> int:
    """The most samples a recording may hold: its file stays under half the loader's limit
    even at :data:`MAX_SAMPLE_BYTES` per sample, so whatever is recorded can be loaded."""
    return MAX_FILE_BYTES // 2 // MAX_SAMPLE_BYTES


def load_program(path) -> MotionProgram:
    """Read and validate a ``*.motion.json`` file (MotionFileError naming file, field, sample)."""
    return parse_program_bytes(read_limited(path, "motion file"), str(path))


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def save_program(program: MotionProgram, path) -> None:
    """Save ``program`` to ``path`` atomically (temp file, fsync, rename). Before the rename the
    temporary file is read back with :func:`load_program` and checked to equal ``program`` bit
    for bit, so an existing file is only ever replaced by one that loads. MotionFileError if
    invalid, too large to load, or not verified (the old file is then untouched)."""
    text = dumps_program(program, str(path))
    data = text.encode("utf-8")
    if len(data) > MAX_FILE_BYTES:
        raise MotionFileError(f"{path}: not saved: {len(data)} bytes is over the loader's limit of "
                              f"{MAX_FILE_BYTES} bytes")

    def verify(tmp):
        try:
            back = load_program(tmp)
        except MotionFileError as exc:
            raise MotionFileError(f"{path}: not saved: the written file does not load "
                                  f"({str(exc).replace(str(tmp) + ': ', '')})") from None
        ok = all(_same(getattr(back, k), getattr(program, k))
                 for k in ("t", "position", "quaternion", "joints", "spray", *_FRAMES))
        ok = ok and back.mode == program.mode and back.sample_rate_hz == float(program.sample_rate_hz)
        ok = ok and back.meta == json.loads(json.dumps(program.meta, allow_nan=False, default=json_default))
        ok = ok and back.process == (None if program.process is None else
                                     json.loads(json.dumps(program.process, allow_nan=False, default=json_default)))
        if not ok:
            raise MotionFileError(f"{path}: not saved: the written file does not read back as the program "
                                  "(verification failed)")

    try:
        atomic_write_bytes(path, data, verify=verify)
    except OSError as exc:
        raise MotionFileError(f"{path}: cannot save: {exc.strerror or exc}") from None


# --------------------------------------------------------------------------- CSV

def export_csv(program: MotionProgram, path) -> None:
    """Write the samples as CSV ``t,x,y,z,qx,qy,qz,qw`` (s, m, unit quaternion scalar-last),
    with a ninth column ``spray`` when the program has a trigger; floats at repr precision
    (exact round trip), atomically."""
    validate_program(program, str(path))
    cols = [np.asarray(program.t, dtype=float), np.asarray(program.position, dtype=float),
            np.asarray(program.quaternion, dtype=float)]
    if program.spray is not None:
        cols.append(np.asarray(program.spray, dtype=float))
    rows = np.column_stack(cols).tolist()
    header = CSV_HEADER if program.spray is None else CSV_HEADER_SPRAY
    text = ",".join(header) + "\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows)
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise MotionFileError(f"{path}: cannot save: {exc.strerror or exc}") from None


def parse_csv_bytes(data: bytes, source="<csv>", *, mode="hand-operated", sample_rate_hz=None,
                    base_frame=None, tool=None, sensor_mount=None, meta=None) -> MotionProgram:
    """Parse CSV samples (header ``t,x,y,z,qx,qy,qz,qw``, optionally ``,spray``) into a program;
    only MotionFileError escapes.

    Quaternions within :data:`CSV_QUAT_TOL` of unit length are accepted and, if off by more
    than :data:`QUAT_TOL`, renormalised. ``sample_rate_hz`` defaults to 1 / median Δt to 9
    significant digits (80 Hz for a single sample).
    """
    try:
        return _parse_csv(data, source, mode, sample_rate_hz, base_frame, tool, sensor_mount, meta)
    except MotionFileError:
        raise
    except Exception as exc:
        raise MotionFileError(f"{source}: internal error while reading ({type(exc).__name__}: {exc})") from None


def _parse_csv(data, source, mode, sample_rate_hz, base_frame, tool, sensor_mount, meta):
    if len(data) > MAX_FILE_BYTES:
        raise MotionFileError(f"{source}: file too large ({len(data)} bytes; the limit is {MAX_FILE_BYTES} bytes)")
    lines = _decode(data, source).split("\n")
    header = tuple(h.strip() for h in lines[0].rstrip("\r").split(","))
    if header not in (CSV_HEADER, CSV_HEADER_SPRAY):
        raise MotionFileError(f"{source}: line 1: header must be {','.join(CSV_HEADER)!r} "
                              f"(optionally with ',spray'), got {_describe(lines[0].rstrip())}")
    data_lines = lines[1:]
    while data_lines and not data_lines[-1].strip():
        data_lines.pop()
    rows = _csv_rows_fast(data_lines, header)
    if rows is not None:
        line_of = list(range(2, len(rows) + 2))
    else:
        rows, line_of = _csv_rows(data_lines, source, header)
    if not rows:
        raise MotionFileError(f"{source}: no samples (only a header)")
    arr = np.array(rows, dtype=float)
    t, position, quaternion = arr[:, 0].copy(), arr[:, 1:4].copy(), arr[:, 4:8].copy()
    spray = arr[:, 8].copy() if len(header) == len(CSV_HEADER_SPRAY) else None
    try:
        _check_samples(t, position, quaternion, None, source, quat_tol=CSV_QUAT_TOL)
        if spray is not None:
            _check_spray(spray, len(t), source)
    except MotionFileError as exc:  # say the line too
        msg = str(exc)
        for field in ("samples.t[", "samples.position[", "samples.quaternion[", "samples.spray["):
            if field in msg:
                i = int(msg.split(field, 1)[1].split("]", 1)[0])
                msg = f"{msg} (line {line_of[i]})"
                break
        raise MotionFileError(msg) from None
    norm = np.sqrt(np.einsum("ij,ij->i", quaternion, quaternion))
    off = np.abs(norm - 1.0) > QUAT_TOL
    quaternion[off] /= norm[off, None]
    if sample_rate_hz is None:
        sample_rate_hz = estimate_rate(t)
    else:  # a rate given by the caller: the file written from it must load
        problem = rate_problem(t, float(sample_rate_hz))
        if problem:
            _fail(source, "sample_rate_hz", problem)
    program = MotionProgram(t=t, position=position, quaternion=quaternion, mode=mode,
                            sample_rate_hz=sample_rate_hz,
                            base_frame=np.eye(4) if base_frame is None else np.asarray(base_frame, dtype=float),
                            tool=np.eye(4) if tool is None else np.asarray(tool, dtype=float),
                            sensor_mount=np.eye(4) if sensor_mount is None else np.asarray(sensor_mount, dtype=float),
                            meta={"source_csv": str(source)} if meta is None else dict(meta), spray=spray)
    validate_program(program, source)
    return program


def _csv_rows_fast(lines, header=CSV_HEADER):
    """The rows as lists of numbers via orjson (lines joined into one JSON array), or None when
    anything is unusual (then the line-by-line parser decides and words the error)."""
    if _orjson is None or not lines:
        return None
    text = "[[" + "],[".join(lines) + "]]"
    if text.count(",") != len(lines) * len(header) - 1 or not _shallow(text):
        return None
    try:
        rows = _orjson.loads(text)
    except ValueError:
        return None
    if len(rows) != len(lines) or set(map(len, rows)) != {len(header)}:
        return None
    if set(map(type, itertools.chain.from_iterable(rows))) - {float, int}:
        return None
    return rows


def _csv_rows(lines, source, header=CSV_HEADER):
    """Line-by-line CSV parser: rows of floats and their line numbers; MotionFileError naming
    the line, sample and column of the first bad value. Blank lines are skipped."""
    rows, line_of = [], []
    for lineno, line in enumerate(lines, start=2):
        line = line.rstrip("\r")
        if not line.strip():
            continue
        sample = len(rows)
        if line.count(",") != len(header) - 1:  # counted before splitting: bounded memory
            raise MotionFileError(f"{source}: line {lineno} (sample {sample}): expected {len(header)} "
                                  f"values, got {line.count(',') + 1}")
        fields = line.split(",")
        try:
            if "_" in line:
                raise ValueError
            rows.append([float(f) for f in fields])
        except ValueError:
            for name, f in zip(header, fields):
                try:
                    if "_" in f:
                        raise ValueError
                    float(f)
                except ValueError:
                    raise MotionFileError(f"{source}: line {lineno} (sample {sample}): column {name}: "
                                          f"not a number: {_describe(f.strip())}") from None
        line_of.append(lineno)
    return rows, line_of


def import_csv(path, **kw) -> MotionProgram:
    """Read a samples CSV (see :func:`parse_csv_bytes` for the keyword arguments)."""
    return parse_csv_bytes(read_limited(path, "CSV file"), str(path), **kw)


def load_operator_file(path, what: str = "operator file") -> MotionProgram:
    """An operator motion for record mode, or a program to play back (``what`` names it in
    messages): a motion file or a CSV, told apart by content (a JSON object starts with ``{``).
    MotionFileError on anything wrong."""
    return parse_operator_bytes(read_limited(path, what), str(path))


def parse_operator_bytes(data: bytes, source="<operator>") -> MotionProgram:
    """The bytes of an operator file: a motion file if they start with ``{``, else a CSV."""
    if bytes(data[:4096]).lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"{"):
        return parse_program_bytes(data, source)
    return parse_csv_bytes(data, source)
