"""A run as an MCAP file (``record``/``playback --mcap run.mcap``) for Foxglove and PlotJuggler.

Encodings, chosen per channel for what reads it and for what it costs the loop:

* ``/telemetry`` — one message per telemetry row (every control period): all the columns of
  :data:`trainer.engine.telemetry.COLUMNS` (deviation p1–p6 and the measured d1–d6, joint
  errors e1–e5, angles θ1–θ5, speeds, chamber pressures pa/pb, valve commands u1–u5, marker and
  tool positions, path error, radial deviation) plus the load pressures pl = pa − pb, as named
  ``float64`` fields of the message definition ``tr400_msgs/msg/Telemetry`` (schema encoding
  ``ros2msg``, message encoding ``cdr``). Foxglove and PlotJuggler decode it from the definition
  stored in the file (no ROS needed) and plot ``/telemetry.theta2`` and the like. CDR of a
  struct of doubles is the 4-byte encapsulation header and the row's bytes, so a whole batch is
  encoded by numpy; JSON or protobuf cost tens of µs a row in Python — most of the loop's budget.
* ``/tf`` (``tf2_msgs/msg/TFMessage``, CDR): one per program sample — the tool (the recorded or
  executed pose C) and the sensor and, in record, the marker as they were at that sample —
  and ``/tf_static`` (``world`` z-up → ``tr400_base`` y-up, as the simulation places it);
  ``/program/path`` and ``/executed/path`` (``geometry_msgs/msg/PoseArray``, CDR). These are the
  ROS 2 messages Foxglove's 3D panel and PlotJuggler know; their layout is fixed, so they too are
  encoded by numpy (:mod:`trainer.exchange.cdr_batch`, checked against ``rosbags``' serializer).
* ``/log`` (``foxglove.Log``: start, the protective-stop reason, end), ``/safety`` (state at
  start and at a stop), ``/report`` (the run's figures, as ``--report`` writes them) and
  ``/robot_description`` (the URDF, ``{"data": …}``) — JSON with JSON schemas (Foxglove's own
  for the log). JSON rather than protobuf: no generated code or protobuf runtime, readable
  with a few lines of Python; these messages are few, so their encoding costs nothing that counts.

Times are simulated time, ns from the run's start. The writer subscribes to the session's
telemetry (:attr:`Telemetry.subscribers`); in the loop it only counts rows and, at recording
instants, keeps the sensor and marker pose rows. Rows go out in batches read back from the
telemetry ring a little behind the loop, because playback measures ``path_err`` for a row after
the row is committed (``Telemetry.set_column``). The file is built by
:class:`trainer.exchange.mcap_blocks.BlockMcapWriter` — a batch of messages of one layout is one
numpy array of MCAP records, not a Python call per message — and each chunk, once full, is
written to the file's temporary beside it (:class:`trainer.files.atomic.AtomicFile`), so that
the run's end has only the last rows, the poses, the summary and the fsync left, and a long run
is not held in memory; the file appears at its name, atomically, when the run is written. The
sensor's and marker's poses are turned into quaternions and /tf messages at the end, when the
program (the tool poses) is known. Chunks are not compressed by default: the telemetry's
doubles shrink by under a tenth with lz4, and the compression cost more of the loop than
writing the bytes (``benchmarks/mcap.py --compression``).
(A writer process of its own was tried: on this shared 2-core machine its start-up and the
lack of a free core made the run slower, not faster.)
"""
from __future__ import annotations

import functools
import json
import time
import weakref

import numpy as np

from trainer.engine.telemetry import COLUMNS, cols
from trainer.exchange.cdr_batch import BASE_FRAME, HEADER as _CDR_HEADER, ns as _ns, pose_array, tf_messages

try:  # orjson is a dependency; the standard library does the same, slower
    import orjson

    def _dumps(obj) -> bytes:
        """Strict JSON (a NaN becomes null, as JavaScript's JSON.parse in Foxglove needs)."""
        from trainer.files.atomic import json_default

        return orjson.dumps(obj, default=json_default, option=orjson.OPT_SERIALIZE_NUMPY)
except ImportError:  # pragma: no cover
    def _dumps(obj) -> bytes:
        from trainer.files.atomic import json_default

        return json.dumps(obj, separators=(",", ":"), default=json_default).encode()

WORLD_FRAME = "world"

#: rows kept back from encoding: playback writes a row's path error a few recording periods late
_LAG_ROWS = 200
#: rows encoded per batch: few, large batches cost the loop less than many small ones (each batch
#: evicts the loop's own data from the caches, which the loop then pays to bring back)
BATCH_ROWS = 1024
#: a piece of the file this large (a chunk's records) is sent on to the disk at once
_WRITEBACK_BYTES = 256 << 10

#: the /telemetry message's fields, in order: the telemetry columns (``t`` as ``t_s``), then pl1–pl5
TELEMETRY_FIELDS = ["t_s"] + list(COLUMNS[1:]) + [f"pl{i + 1}" for i in range(5)]
TELEMETRY_TYPE = "tr400_msgs/msg/Telemetry"
#: the ros2msg definition (units: see trainer.engine.telemetry.COLUMNS; pl = pa − pb in Pa)
TELEMETRY_MSGDEF = "".join(f"float64 {f}\n" for f in TELEMETRY_FIELDS)
_PA, _PB = cols("pa", 5), cols("pb", 5)

_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}

#: JSON schemas of the JSON channels. foxglove.Log is Foxglove's own, as the @foxglove/schemas
#: package (2.1.0, jsonschema) defines it (https://docs.foxglove.dev/docs/visualization/message-schemas/log);
#: tests/test_mcap_log.py compares the two where tests/foxglove is installed.
_LEVEL = [("UNKNOWN", 0, "Unknown"), ("DEBUG", 1, "Debug"), ("INFO", 2, "Info"), ("WARNING", 3, "Warning"),
          ("ERROR", 4, "Error"), ("FATAL", 5, "Fatal")]
JSON_SCHEMAS = {
    "foxglove.Log": {
        "title": "foxglove.Log", "description": "A log message",
        "$comment": "Generated by https://github.com/foxglove/foxglove-sdk", "type": "object",
        "properties": {
            "timestamp": {"type": "object", "title": "time",
                          "properties": {"sec": {"type": "integer", "minimum": 0},
                                         "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}},
                          "description": "Timestamp of log message"},
            "level": {"title": "foxglove.LogLevel", "description": "Log level",
                      "oneOf": [{"title": t, "const": v, "description": f"{d} log level"} for t, v, d in _LEVEL]},
            "message": {"type": "string", "description": "Log message"},
            "name": {"type": "string", "description": "Process or node name"},
            "file": {"type": "string", "description": "Filename"},
            "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"}},
        "required": ["timestamp", "level", "message", "name", "file", "line"]},
    "tr400.Safety": {
        "title": "tr400.Safety", "type": "object",
        "properties": {"t_s": {"type": "number"}, "state": {"type": "string"},
                       "stop_kind": {"type": ["string", "null"]}, "reason": {"type": ["string", "null"]}}},
    "tr400.Report": {
        "title": "tr400.Report", "type": "object",
        "description": "the run's figures, as --report writes them (SI units; keys end in the unit)"},
    "tr400.RobotDescription": {
        "title": "tr400.RobotDescription", "type": "object",
        "properties": {"data": {"type": "string", "description": "URDF (robot_models.urdf)"}}},
}
TF_TYPE = "tf2_msgs/msg/TFMessage"
POSES_TYPE = "geometry_msgs/msg/PoseArray"
#: topic → schema name; JSON unless in ROS2_TYPES
TOPICS = {"/telemetry": TELEMETRY_TYPE, "/tf": TF_TYPE, "/tf_static": TF_TYPE, "/program/path": POSES_TYPE,
          "/executed/path": POSES_TYPE, "/log": "foxglove.Log", "/safety": "tr400.Safety",
          "/report": "tr400.Report", "/robot_description": "tr400.RobotDescription"}
ROS2_TYPES = (TELEMETRY_TYPE, TF_TYPE, POSES_TYPE)


@functools.lru_cache(maxsize=None)
def _msgdef(name: str) -> str:
    """The ros2msg text of a message type (its dependencies appended, as ROS 2 writes MCAP)."""
    if name == TELEMETRY_TYPE:
        return TELEMETRY_MSGDEF
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE).generate_msgdef(name, ros_version=2)[0]


LOG_INFO, LOG_ERROR = 2, 4
_NO_MARKER = np.full((4, 4), np.nan).tobytes()


def _stamp(t: float) -> dict:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _quats(R: np.ndarray, valid: bool = False) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotations (..., 3, ≥3). ``valid``: the matrices are
    rotations to rounding (forward kinematics, the operator's marker), so scipy's orthogonalising
    check is skipped (it is nine tenths of the conversion's time and gives the same numbers)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(R, dtype=float)[..., :3, :3], assume_valid=valid).as_quat()


TELEMETRY_BYTES = 4 + 8 * len(TELEMETRY_FIELDS)  #: one /telemetry message


def telemetry_cdr(rows: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """The /telemetry messages of telemetry rows (n, N_COLUMNS), CDR of TELEMETRY_FIELDS, as the
    rows of an (n, TELEMETRY_BYTES) ``uint8`` array — ``out`` if given (rows need not be contiguous)."""
    rows = np.asarray(rows, dtype=float)
    if out is None:
        out = np.empty((len(rows), TELEMETRY_BYTES), dtype=np.uint8)
    out[:, :4] = np.frombuffer(_CDR_HEADER, dtype=np.uint8)
    values = out[:, 4:].view("<f8")  # the doubles, in place (unaligned in memory: numpy copes)
    n_col = rows.shape[1]
    values[:, :n_col] = rows
    np.subtract(rows[:, _PA], rows[:, _PB], out=values[:, n_col:])
    return out


def program_in_base(program) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A program's samples in the TR400 base frame: t (s), positions (m), quaternions (x, y, z, w)
    (the base frame's rotation composed with the samples' quaternions, not through matrices)."""
    from scipy.spatial.transform import Rotation

    B = np.asarray(program.base_frame, dtype=float)
    pos = np.asarray(program.position, dtype=float) @ B[:3, :3].T + B[:3, 3]
    q = Rotation.from_quat(program.quaternion)
    # composing with the identity gives q's own numbers: skip scipy's composition, which costs
    # more than the rest of the conversion (a recorded program's base frame is the identity)
    quat = (q if np.array_equal(B[:3, :3], np.eye(3)) else Rotation.from_matrix(B[:3, :3]) * q).as_quat()
    return np.asarray(program.t, dtype=float), pos, quat


class McapFile:
    """The MCAP being built (:class:`trainer.exchange.mcap_blocks.BlockMcapWriter`): channels
    registered when first used (so a file lists only what the run has), messages added per kind,
    many at once where they have one layout; kept in memory, or streamed to its file as it is
    made (``stream_to``); ``save`` writes it (the rest of it) atomically."""

    def __init__(self, compression: str = "none", name: str = "tr400"):
        from trainer.exchange.mcap_blocks import BlockMcapWriter

        self.name = name
        self._w = BlockMcapWriter(compression=compression, library="tr400-trainer")
        self._atomic = None       # the file being written, when streaming (stream_to)
        self._write_error = None  # an OSError of a write while streaming, raised by save
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}

    def _channel_id(self, topic) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            name = TOPICS[topic]
            if name not in self._schemas:
                if name in ROS2_TYPES:
                    enc, data = "ros2msg", _msgdef(name).encode()
                else:
                    enc, data = "jsonschema", json.dumps(JSON_SCHEMAS[name]).encode()
                self._schemas[name] = self._w.register_schema(name=name, encoding=enc, data=data)
            cid = self._channels[topic] = self._w.register_channel(
                topic=topic, message_encoding="cdr" if name in ROS2_TYPES else "json", schema_id=self._schemas[name])
            self.counts[topic] = 0
        return cid

    def _add_block(self, topic, log_ns, block: np.ndarray) -> None:
        """Messages of one size: the rows of ``block`` at ``log_ns`` (int ns)."""
        self._w.add_block(self._channel_id(topic), log_ns, block)
        self.counts[topic] += len(block)

    def message(self, topic, t, msg) -> None:
        """One message: ``bytes`` as they are, else JSON of ``msg``."""
        cid = self._channel_id(topic)
        self._w.add_message(cid, _ns(t), msg if isinstance(msg, bytes) else _dumps(msg))
        self.counts[topic] += 1

    def log(self, t, level, text) -> None:
        self.message("/log", t, {"timestamp": _stamp(t), "level": level, "message": text, "name": self.name,
                                 "file": "", "line": 0})

    def telemetry(self, rows: np.ndarray) -> None:
        """``/telemetry``: one message per telemetry row."""
        def encode(out, lo, hi):  # straight into the records (no copy of the batch in between)
            telemetry_cdr(rows[lo:hi], out)

        self._w.add_encoded(self._channel_id("/telemetry"), np.round(rows[:, 0] * 1e9).astype(np.int64), len(rows),
                            TELEMETRY_BYTES, encode)
        self.counts["/telemetry"] += len(rows)

    def poses(self, topic, t, positions, quats) -> None:
        self.message(topic, t, pose_array(BASE_FRAME, _ns(t), positions, quats))

    def tf(self, tt: np.ndarray, pos: np.ndarray, quat: np.ndarray, caught) -> None:
        """``/tf``: one ``TFMessage`` per program sample — the tool (the sample's pose C), and the
        sensor and marker as they were when the sample was taken (stamped then). ``caught``:
        (sample indices (m,), their times (m,) s, sensor rows (m, 3, 4), marker rows (m, 3, 4),
        NaN where there was no marker). Samples of one kind (tool; tool and sensor; tool, sensor
        and marker) share a layout; the messages go out in sample order, a block per run of one kind."""
        n = len(tt)
        ks, kt, S, C = caught
        keep = ks < n
        ks, kt, S, C = ks[keep], kt[keep], S[keep], C[keep]
        stamps = np.tile(np.round(np.asarray(tt) * 1e9).astype(np.int64)[:, None], (1, 3))
        xyz = np.zeros((n, 3, 3))
        q = np.zeros((n, 3, 4))
        q[:, :, 3] = 1.0
        xyz[:, 0], q[:, 0] = pos, quat
        kinds = np.zeros(n, dtype=int)  # 0: tool; 1: tool, sensor; 2: tool, sensor, marker
        if len(ks):
            stamps[ks, 1] = stamps[ks, 2] = np.round(kt * 1e9).astype(np.int64)
            xyz[ks, 1], q[ks, 1] = S[:, :, 3], _quats(S, valid=True)
            kinds[ks] = 1
            held = ~np.isnan(C[:, 0, 0])
            if held.any():
                km = ks[held]
                xyz[km, 2], q[km, 2] = C[held, :, 3], _quats(C[held], valid=True)
                kinds[km] = 2
        blocks = {}
        for kind, children in enumerate((("tool",), ("tool", "sensor"), ("tool", "sensor", "marker"))):
            idx = np.flatnonzero(kinds == kind)
            if len(idx):
                k = len(children)
                blocks[kind] = (idx, tf_messages(BASE_FRAME, children, stamps[idx, :k], xyz[idx, :k], q[idx, :k]))
        row_in_block = np.zeros(n, dtype=int)
        for idx, _ in blocks.values():
            row_in_block[idx] = np.arange(len(idx))
        starts = np.flatnonzero(np.r_[True, kinds[1:] != kinds[:-1]])
        for a, b in zip(starts, np.r_[starts[1:], n]):
            r = row_in_block[a]
            self._add_block("/tf", stamps[a:b, 0], blocks[kinds[a]][1][r:r + b - a])

    def stream_to(self, path) -> None:
        """Write the file to ``path`` as it is made: the finished chunks go to a temporary file
        beside it (:class:`trainer.files.atomic.AtomicFile`) at once, not kept in memory; ``save``
        writes the rest and puts the file in place. A write that fails (a full disk) does not
        stop the run: ``save`` raises it."""
        from trainer.files.atomic import AtomicFile

        self._atomic = AtomicFile(path)
        self._w.stream_to(self._write)

    def _write(self, b) -> None:
        if self._write_error is None:
            try:
                self._atomic.write(b)
                if len(b) >= _WRITEBACK_BYTES:  # a chunk's records: to the disk while the run goes on
                    self._atomic.start_writeback()
            except OSError as exc:
                self._write_error = exc

    def discard(self) -> None:
        """Give up a file being streamed: its temporary file is removed (nothing once saved)."""
        if self._atomic is not None:
            self._atomic.discard()

    def save(self, path) -> dict:
        """Finish the file and write it to ``path`` atomically; the message counts per topic."""
        from trainer.files.atomic import atomic_write_bytes

        parts = self._w.finish_parts()
        self._w = None
        if self._atomic is None:
            atomic_write_bytes(path, parts)
        else:
            if self._write_error is not None:
                self.discard()
                raise self._write_error
            self._atomic.commit()
        return dict(self.counts)


class McapRunLog:
    """Writes one run to ``path``. ``attach(session)`` before the run, ``finish(result)`` after.

    ``program_path``: (N, 4, 4) poses of the program's path in the base frame (playback: the
    desired tool path); for a record run the recorded program is written as the path instead.
    ``batch_rows``: telemetry rows encoded per batch in the loop.
    """

    def __init__(self, path, program_path: np.ndarray | None = None, name: str = "tr400", compression: str = "none",
                 batch_rows: int = BATCH_ROWS):
        self.path = str(path)
        self.name = name
        self._file = McapFile(compression, name)
        self.counts: dict[str, int] = {}
        self._program_path = program_path
        self._session = None
        self._tel = None
        self._rec = None
        self._encoded = 0     # telemetry rows handed to the file
        self._batch_rows = int(batch_rows)
        # at each recording instant: the sample's index, t (s), the sensor's pose rows [R | p] (12
        # floats) and the marker's pose (4×4 float64 as bytes; NaN for no marker) — flat lists of
        # numbers and bytes, which cost the loop least to keep and the garbage collector nothing to walk
        self._pose_k, self._pose_t, self._pose_S, self._pose_C = [], [], [], []
        #: s of this process's wall-clock time spent on the MCAP (batches, finish; benchmarks/mcap.py)
        self.write_wall_s = 0.0

    def attach(self, session) -> None:
        """Subscribe to ``session``'s telemetry; write what is known at the start."""
        from robot_models.urdf import robot_urdf
        from trainer.engine.sim import BASE_TO_WORLD  # where the simulation places the base frame

        self._session = session
        self._tel = session.telemetry
        self._rec = session.recorder
        self._file.stream_to(self.path)
        weakref.finalize(self, self._file.discard)  # a run that never finishes leaves no temporary file
        session.telemetry.subscribers.append(self._row_subscriber())
        t0 = session.t
        f = self._file
        f.message("/robot_description", t0, {"data": robot_urdf(session.cfg.arm)})
        q = _quats(BASE_TO_WORLD)
        f.message("/tf_static", t0, tf_messages(WORLD_FRAME, (BASE_FRAME,), np.array([[_ns(t0)]]),
                                                np.zeros((1, 1, 3)), q.reshape(1, 1, 4))[0].tobytes())
        _msgdef(POSES_TYPE)  # looked up now, not in the run's last moment (the paths are written at the end)
        f.message("/safety", t0, {"t_s": t0, "state": "running", "stop_kind": None, "reason": None})
        f.log(t0, LOG_INFO, f"run started (preset {session.cfg.control.preset})")
        if self._program_path is not None:
            P = np.asarray(self._program_path, dtype=float)
            f.poses("/program/path", t0, P[:, :3, 3], _quats(P))

    def _row_subscriber(self):
        """The telemetry subscriber, called with every row: at a recording instant it keeps the
        sample's index and time and the sensor's and marker's poses; every ``batch_rows`` rows it
        hands the rows that are final over to the file. A closure over what it needs: it runs
        every control period, so between batches it does as little as it can."""
        rec, s = self._rec, self._session
        batch_rows = self._batch_rows
        batch_due = self._encoded + _LAG_ROWS + batch_rows - self._tel.total_rows  # rows until a batch
        # a sample moves the recorder's next recording time on (the session watches it the same way)
        next_t = None if rec is None else rec.next_t
        keep_k, keep_t, keep_S, keep_C = (self._pose_k.append, self._pose_t.append, self._pose_S.extend,
                                         self._pose_C.append)
        ref, marker = s.reference, s.true_marker  # playback has no marker
        sensor_rows = s.true_sensor_rows
        clock = time.perf_counter

        def keep_poses(row):
            keep_k(len(rec) - 1)
            keep_t(row[0])
            S = sensor_rows()
            keep_S(S[0])
            keep_S(S[1])
            keep_S(S[2])
            C = getattr(ref, "C", None) if marker else None
            keep_C(_NO_MARKER if C is None else C.tobytes())  # its 16 float64, C order

        def on_row(row):
            nonlocal next_t, batch_due
            if rec is not None and rec.next_t != next_t:
                next_t = rec.next_t
                keep_poses(row)
            batch_due -= 1
            if batch_due <= 0:
                w0 = clock()
                self._flush(self._tel.total_rows - _LAG_ROWS)
                self.write_wall_s += clock() - w0
                batch_due = batch_rows

        return on_row

    def _flush(self, upto: int) -> None:
        tel = self._tel
        n = upto - self._encoded
        behind = tel.total_rows - self._encoded
        if n > 0:
            if behind > len(tel):  # cannot happen while the subscriber runs; a guard for direct use
                raise RuntimeError("telemetry rows left the ring before they were written to the MCAP")
            self._file.telemetry(tel.rows(self._encoded, upto))
            self._encoded = upto

    def _marker_rows(self) -> np.ndarray:
        """The kept marker poses as (m, 3, 4) rows [R | p]."""
        raw = b"".join(self._pose_C)
        if len(raw) != 128 * len(self._pose_C):
            raise RuntimeError("the reference's marker pose C was not a 4×4 float64 array")
        return np.frombuffer(raw, dtype=float).reshape(-1, 4, 4)[:, :3]

    def finish(self, result) -> None:
        """Write the rest (rows, tool poses, paths, the stop) and save the file atomically."""
        w0 = time.perf_counter()
        f = self._file
        if self._tel is not None:
            self._flush(self._tel.total_rows)
        t_end = self._session.t if self._session is not None else 0.0
        program = getattr(result, "program", None)
        if program is not None and len(program):
            tt, pos, quat = program_in_base(program)
            f.tf(tt, pos, quat, (np.array(self._pose_k, dtype=int), np.array(self._pose_t, dtype=float),
                                 np.array(self._pose_S, dtype=float).reshape(-1, 3, 4),
                                 self._marker_rows()))
            f.poses("/executed/path" if self._program_path is not None else "/program/path", t_end, pos, quat)
        self._pose_k, self._pose_t, self._pose_S, self._pose_C = [], [], [], []
        stop = getattr(result, "stop", None)
        if stop is not None:
            f.message("/safety", stop.time_s, {"t_s": stop.time_s, "state": "protective-stop",
                                               "stop_kind": stop.kind, "reason": stop.reason})
            f.log(stop.time_s, LOG_ERROR, f"PROTECTIVE STOP ({stop.kind}): {stop.reason}")
        report = getattr(result, "report", None)
        if report is not None:
            f.message("/report", t_end, report)
        f.log(t_end, LOG_INFO, f"run ended at {t_end:.3f} s")
        self.counts = f.save(self.path)
        self.write_wall_s += time.perf_counter() - w0


def read_channels(path) -> list[dict]:
    """The channels of an MCAP file (mcap's own reader): topic, schema, encoding, message count."""
    from mcap.reader import make_reader

    from trainer.errors import ExchangeFileError

    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except OSError:
        raise
    except Exception as exc:
        raise ExchangeFileError(f"{path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
    if summary is None:
        raise ExchangeFileError(f"{path}: MCAP file has no summary section (written incompletely?)")
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = []
    for cid, ch in sorted(summary.channels.items()):
        sch = summary.schemas.get(ch.schema_id)
        out.append({"topic": ch.topic, "schema": sch.name if sch else "", "encoding": ch.message_encoding,
                    "messages": int(counts.get(cid, 0))})
    return out


