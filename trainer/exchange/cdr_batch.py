"""Batches of ROS 2 messages in CDR, encoded by numpy (for the MCAP log's high-rate channels).

CDR (little-endian, XCDR1 as ROS 2 uses it): a 4-byte encapsulation header, then the fields in
order, each aligned to its own size counted from the end of the header; a string is a uint32
length (with its NUL) and the bytes; a sequence a uint32 count and the elements. When the frame
names are fixed, every message of a kind has the same layout, so a batch is one byte array whose
rows are filled column by column. ``rosbags`` decodes what this writes (tests/test_mcap_log.py).
"""
from __future__ import annotations

import struct

import numpy as np

HEADER = b"\x00\x01\x00\x00"  # CDR_LE
#: the frame_id of the robot's base frame in every exported message (ROS 2 bag, MCAP)
BASE_FRAME = "tr400_base"


def ns(t: float) -> int:
    """``t`` s as whole nanoseconds (the messages' stamps and log times)."""
    return int(round(float(t) * 1e9))


def _align(off: int, n: int) -> int:
    return (off + n - 1) // n * n


class _Layout:
    """Byte template and field offsets of one fixed-layout message (offsets count from the
    encapsulation header's end; the template includes it)."""

    def __init__(self):
        self.buf = bytearray()
        self.off = 0

    def u32(self, v: int) -> int:
        self.off = _align(self.off, 4)
        at = self.off
        self._put(at, struct.pack("<I", v))
        self.off += 4
        return at

    def string(self, s: str) -> None:
        b = s.encode() + b"\x00"
        self.u32(len(b))
        self._put(self.off, b)
        self.off += len(b)

    def f64(self, n: int) -> int:
        self.off = _align(self.off, 8)
        at = self.off
        self.off += 8 * n
        self._put(at, bytes(8 * n))
        return at

    def _put(self, at: int, b: bytes) -> None:
        end = at + len(b)
        if len(self.buf) < end:
            self.buf.extend(bytes(end - len(self.buf)))
        self.buf[at:end] = b

    def template(self) -> np.ndarray:
        return np.frombuffer(HEADER + bytes(self.buf), dtype=np.uint8)


def _fill_f64(rows: np.ndarray, at: int, values: np.ndarray) -> None:
    """Write float64 ``values`` (n, k) at byte offset ``at`` (after the header) of each row."""
    o = 4 + at
    values = np.ascontiguousarray(values, dtype="<f8")
    rows[:, o:o + values.shape[1] * 8] = values.view(np.uint8).reshape(len(values), -1)


def _fill_time(rows: np.ndarray, at: int, t_ns: np.ndarray) -> None:
    o = 4 + at
    sec = (t_ns // 1_000_000_000).astype("<i4")
    nsec = (t_ns % 1_000_000_000).astype("<u4")
    rows[:, o:o + 4] = sec.view(np.uint8).reshape(-1, 4)
    rows[:, o + 4:o + 8] = nsec.view(np.uint8).reshape(-1, 4)


def tf_messages(parent: str, children: tuple, stamps_ns: np.ndarray, xyz: np.ndarray,
                quat: np.ndarray) -> np.ndarray:
    """n ``tf2_msgs/msg/TFMessage`` with one transform per child frame each, as the rows of an
    (n, bytes) ``uint8`` array: stamps_ns (n, k) int ns, xyz (n, k, 3) m, quat (n, k, 4)
    (x, y, z, w), k = len(children)."""
    L = _Layout()
    L.u32(len(children))
    at_time, at_pose = [], []
    for child in children:
        at_time.append(L.u32(0))  # sec (int32: same size and alignment)
        L.u32(0)                  # nanosec
        L.string(parent)
        L.string(child)
        at_pose.append(L.f64(7))
    n = len(stamps_ns)
    rows = np.tile(L.template(), (n, 1))
    for j in range(len(children)):
        _fill_time(rows, at_time[j], np.asarray(stamps_ns)[:, j])
        _fill_f64(rows, at_pose[j], np.concatenate([xyz[:, j], quat[:, j]], axis=1))
    return rows


def pose_array(frame_id: str, stamp_ns: int, positions: np.ndarray, quats: np.ndarray) -> bytes:
    """One ``geometry_msgs/msg/PoseArray`` (header, poses) in CDR."""
    L = _Layout()
    at_time = L.u32(0)
    L.u32(0)
    L.string(frame_id)
    L.u32(len(positions))
    at = L.f64(0)  # the poses start 8-aligned
    head = L.template().copy()  # header, frame id, count, padding: 4 + at bytes
    _fill_time(head[None, :], at_time, np.array([stamp_ns]))
    body = np.concatenate([np.asarray(positions, dtype="<f8"), np.asarray(quats, dtype="<f8")], axis=1)
    return head.tobytes() + body.tobytes()
