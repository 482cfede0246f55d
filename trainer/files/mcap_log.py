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
* poses, paths and messages — Foxglove's well-known JSON schemas: ``/tf`` (``FrameTransforms``:
  one per program sample: the tool — the recorded or executed pose C — and the sensor and, in
  record, the marker as they were at that sample), ``/tf_static`` (``world`` z-up →
  ``tr400_base`` y-up, as the simulation places it), ``/program/path`` and ``/executed/path``
  (``PosesInFrame``), ``/log`` (``Log``: start, the stop reason, end) and ``/safety`` (state at
  start and at a protective stop), ``/report`` (the run's figures, as ``--report`` writes
  them); ``/robot_description`` carries the URDF (``{"data": …}``).
  JSON rather than protobuf: no generated code or protobuf runtime, readable with a few lines of
  Python, and these messages are few.

Times are simulated time, ns from the run's start. The writer subscribes to the session's
telemetry (:attr:`Telemetry.subscribers`); in the loop it only counts rows and, at recording
instants, keeps the sensor and marker pose rows. Rows are encoded in batches read back from the
telemetry ring a little behind the loop, because playback measures ``path_err`` for a row after
the row is committed (``Telemetry.set_column``). The file is built in memory and saved atomically.
"""
from __future__ import annotations

import io
import json

import numpy as np

from trainer.engine.telemetry import COLUMNS, cols

try:  # orjson is a dependency; the standard library does the same, slower
    import orjson

    def _dumps(obj) -> bytes:
        return orjson.dumps(obj)
except ImportError:  # pragma: no cover
    def _dumps(obj) -> bytes:
        return json.dumps(obj, separators=(",", ":")).encode()

BASE_FRAME = "tr400_base"
WORLD_FRAME = "world"

#: rows kept back from encoding: playback writes a row's path error a few recording periods late
_LAG_ROWS = 200
#: rows encoded per batch
_BATCH_ROWS = 256

#: the /telemetry message's fields, in order: the telemetry columns (``t`` as ``t_s``), then pl1–pl5
TELEMETRY_FIELDS = ["t_s"] + list(COLUMNS[1:]) + [f"pl{i + 1}" for i in range(5)]
TELEMETRY_TYPE = "tr400_msgs/msg/Telemetry"
#: the ros2msg definition (units: see trainer.engine.telemetry.COLUMNS; pl = pa − pb in Pa)
TELEMETRY_MSGDEF = "".join(f"float64 {f}\n" for f in TELEMETRY_FIELDS)
#: CDR encapsulation header: little-endian plain CDR
_CDR_HEADER = b"\x00\x01\x00\x00"
_PA, _PB = cols("pa", 5), cols("pb", 5)

_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
_VEC3 = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}
_TRANSFORM = {"title": "foxglove.FrameTransform", "type": "object",
              "properties": {"timestamp": _TIME, "parent_frame_id": {"type": "string"},
                             "child_frame_id": {"type": "string"}, "translation": _VEC3, "rotation": _QUAT}}

#: Foxglove's well-known schemas (https://docs.foxglove.dev/docs/visualization/message-schemas), JSON form
JSON_SCHEMAS = {
    "foxglove.FrameTransform": _TRANSFORM,
    "foxglove.FrameTransforms": {
        "title": "foxglove.FrameTransforms", "type": "object",
        "properties": {"transforms": {"type": "array", "items": _TRANSFORM}}},
    "foxglove.PosesInFrame": {
        "title": "foxglove.PosesInFrame", "type": "object",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                       "poses": {"type": "array", "items": _POSE}}},
    "foxglove.Log": {
        "title": "foxglove.Log", "type": "object",
        "properties": {"timestamp": _TIME, "level": {"type": "integer", "description": "1 debug … 4 error, 5 fatal"},
                       "message": {"type": "string"}, "name": {"type": "string"},
                       "file": {"type": "string"}, "line": {"type": "integer"}}},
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
#: topic → schema name (JSON channels)
JSON_TOPICS = {"/tf": "foxglove.FrameTransforms",
               "/tf_static": "foxglove.FrameTransform", "/program/path": "foxglove.PosesInFrame",
               "/executed/path": "foxglove.PosesInFrame", "/log": "foxglove.Log", "/safety": "tr400.Safety",
               "/robot_description": "tr400.RobotDescription", "/report": "tr400.Report"}

LOG_INFO, LOG_ERROR = 2, 4

#: the simulation's placement of the base frame in its z-up world (trainer.engine.sim.BASE_TO_WORLD)
_BASE_TO_WORLD = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def _stamp(t: float) -> dict:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _quats(R: np.ndarray) -> list:
    """Unit quaternions (x, y, z, w) of rotations (..., 3, ≥3)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(R, dtype=float)[..., :3, :3]).as_quat().tolist()


def _transform(stamp, parent, child, p, q) -> dict:
    return {"timestamp": stamp, "parent_frame_id": parent, "child_frame_id": child,
            "translation": {"x": p[0], "y": p[1], "z": p[2]}, "rotation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}}


def _pose_msgs(positions, quats) -> list[dict]:
    return [{"position": {"x": p[0], "y": p[1], "z": p[2]}, "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}}
            for p, q in zip(np.asarray(positions).tolist(), np.asarray(quats).tolist())]


def telemetry_cdr(rows: np.ndarray) -> list[bytes]:
    """The /telemetry messages of telemetry rows (n, N_COLUMNS): CDR of TELEMETRY_FIELDS."""
    rows = np.asarray(rows, dtype=float)
    block = np.empty((len(rows), len(TELEMETRY_FIELDS)), dtype="<f8")
    n_col = rows.shape[1]
    block[:, :n_col] = rows
    block[:, n_col:] = rows[:, _PA] - rows[:, _PB]
    raw = block.tobytes()
    w = block.shape[1] * 8
    return [_CDR_HEADER + raw[i:i + w] for i in range(0, len(raw), w)]


def program_in_base(program) -> tuple[np.ndarray, np.ndarray, list]:
    """A program's samples in the TR400 base frame: t (s), positions (m), quaternions (x, y, z, w)."""
    H = np.einsum("ij,njk->nik", np.asarray(program.base_frame, dtype=float), program.poses())
    return np.asarray(program.t, dtype=float), H[:, :3, 3], _quats(H)


class McapRunLog:
    """Writes one run to ``path``. ``attach(session)`` before the run, ``finish(result)`` after.

    ``program_path``: (N, 4, 4) poses of the program's path in the base frame (playback: the
    desired tool path); for a record run the recorded program is written as the path instead.
    Channels are registered when first used, so a file lists only what the run has.
    """

    def __init__(self, path, program_path: np.ndarray | None = None, name: str = "tr400", compression: str = "lz4"):
        from mcap.writer import CompressionType, Writer

        self.path = str(path)
        self.name = name
        self._buf = io.BytesIO()
        self._w = Writer(self._buf, compression=CompressionType[compression.upper()])
        self._w.start(profile="", library="tr400-trainer")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self._program_path = program_path
        self._session = None
        self._tel = None
        self._rec = None
        self._encoded = 0     # telemetry rows written to the file
        self._n_rec = 0       # recorder samples seen
        self._poses = []      # (sample index, t, sensor rows, marker rows or None) at recording instants

    # ---- channels ----
    def _channel_id(self, topic) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            if topic == "/telemetry":
                name, enc, data, msg_enc = TELEMETRY_TYPE, "ros2msg", TELEMETRY_MSGDEF.encode(), "cdr"
            else:
                name, enc, msg_enc = JSON_TOPICS[topic], "jsonschema", "json"
                data = json.dumps(JSON_SCHEMAS[name]).encode()
            if name not in self._schemas:
                self._schemas[name] = self._w.register_schema(name=name, encoding=enc, data=data)
            cid = self._channels[topic] = self._w.register_channel(topic=topic, message_encoding=msg_enc,
                                                                   schema_id=self._schemas[name])
            self.counts[topic] = 0
        return cid

    def _put(self, topic, t, msg) -> None:
        cid = self._channel_id(topic)
        ns = _ns(t)
        self._w.add_message(channel_id=cid, log_time=ns, publish_time=ns, sequence=self.counts[topic],
                            data=msg if isinstance(msg, bytes) else _dumps(msg))
        self.counts[topic] += 1

    def _log(self, t, level, message) -> None:
        self._put("/log", t, {"timestamp": _stamp(t), "level": level, "message": message, "name": self.name,
                              "file": "", "line": 0})

    # ---- the run ----
    def attach(self, session) -> None:
        """Subscribe to ``session``'s telemetry; write what is known at the start."""
        from robot_models.urdf import robot_urdf

        self._session = session
        self._tel = session.telemetry
        self._rec = session.recorder
        session.telemetry.subscribers.append(self._on_row)
        t0 = session.t
        self._put("/robot_description", t0, {"data": robot_urdf(session.cfg.arm)})
        q = _quats(_BASE_TO_WORLD)
        self._put("/tf_static", t0, _transform(_stamp(t0), WORLD_FRAME, BASE_FRAME, [0.0, 0.0, 0.0], q))
        self._put("/safety", t0, {"t_s": t0, "state": "running", "stop_kind": None, "reason": None})
        self._log(t0, LOG_INFO, f"run started (preset {session.cfg.control.preset})")
        if self._program_path is not None:
            P = np.asarray(self._program_path, dtype=float)
            self._put("/program/path", t0, {"timestamp": _stamp(t0), "frame_id": BASE_FRAME,
                                            "poses": _pose_msgs(P[:, :3, 3], _quats(P))})

    def _on_row(self, row) -> None:
        """Telemetry subscriber: at a recording instant keep the sensor/marker pose rows; encode
        the rows that are final in batches."""
        rec = self._rec
        if rec is not None and len(rec) != self._n_rec:
            self._n_rec = len(rec)
            s = self._session
            C = getattr(s.reference, "C", None) if s.true_marker else None  # playback: no marker
            self._poses.append((self._n_rec - 1, row[0], s.true_sensor_rows(), None if C is None else C[:3].tolist()))
        if self._tel.total_rows - self._encoded >= _LAG_ROWS + _BATCH_ROWS:
            self._flush(self._tel.total_rows - _LAG_ROWS)

    def _flush(self, upto: int) -> None:
        tel = self._tel
        n = upto - self._encoded
        behind = tel.total_rows - self._encoded
        if n > 0:
            if behind > len(tel):  # cannot happen while the subscriber runs; a guard for direct use
                raise RuntimeError("telemetry rows left the ring before they were written to the MCAP")
            rows = tel.snapshot(last=behind).data[:n]
            cid = self._channel_id("/telemetry")
            k = self.counts["/telemetry"]
            add = self._w.add_message
            for i, (t, data) in enumerate(zip(rows[:, 0].tolist(), telemetry_cdr(rows))):
                ns = int(round(t * 1e9))
                add(channel_id=cid, log_time=ns, publish_time=ns, sequence=k + i, data=data)
            self.counts["/telemetry"] = k + n
            self._encoded = upto

    def _write_tf(self, tt, pos, quat) -> None:
        """``/tf``: one ``FrameTransforms`` per program sample — the tool (the sample's pose C),
        and the sensor and marker as they were when the sample was taken (stamped then)."""
        caught = {k: (t, S, C) for k, t, S, C in self._poses}
        S_all = [c[1] for c in caught.values()]
        qs = iter(_quats(np.array(S_all)) if S_all else [])
        C_all = [c[2] for c in caught.values() if c[2] is not None]
        qc = iter(_quats(np.array(C_all)) if C_all else [])
        put = self._put
        for k, (t, p, q) in enumerate(zip(tt, pos, quat)):
            tfs = [_transform(_stamp(t), BASE_FRAME, "tool", p, q)]
            c = caught.get(k)
            if c is not None:
                tc, S, C = c
                st = _stamp(tc)
                tfs.append(_transform(st, BASE_FRAME, "sensor", (S[0][3], S[1][3], S[2][3]), next(qs)))
                if C is not None:
                    tfs.append(_transform(st, BASE_FRAME, "marker", (C[0][3], C[1][3], C[2][3]), next(qc)))
            put("/tf", t, {"transforms": tfs})
        self._poses.clear()

    def finish(self, result) -> None:
        """Write the rest (rows, tool poses, paths, the stop) and save the file atomically."""
        from trainer.files.atomic import atomic_write_bytes

        if self._tel is not None:
            self._flush(self._tel.total_rows)
        t_end = self._session.t if self._session is not None else 0.0
        program = getattr(result, "program", None)
        if program is not None and len(program):
            tt, pos, quat = program_in_base(program)
            self._write_tf(tt.tolist(), pos.tolist(), quat)
            topic = "/executed/path" if self._program_path is not None else "/program/path"
            self._put(topic, t_end, {"timestamp": _stamp(t_end), "frame_id": BASE_FRAME, "poses": _pose_msgs(pos, quat)})
        stop = getattr(result, "stop", None)
        if stop is not None:
            self._put("/safety", stop.time_s, {"t_s": stop.time_s, "state": "protective-stop",
                                               "stop_kind": stop.kind, "reason": stop.reason})
            self._log(stop.time_s, LOG_ERROR, f"PROTECTIVE STOP ({stop.kind}): {stop.reason}")
        report = getattr(result, "report", None)
        if report is not None:
            self._put("/report", t_end, json.dumps(report, default=float).encode())
        self._log(t_end, LOG_INFO, f"run ended at {t_end:.3f} s")
        self._w.finish()
        atomic_write_bytes(self.path, self._buf.getvalue())
        self._buf = None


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


