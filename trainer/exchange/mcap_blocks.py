"""A chunked MCAP writer that takes messages in blocks: many messages of one channel, all of
one size, as the rows of a ``uint8`` array (``add_block``), for the run log's high-rate channels.

``mcap``'s own :class:`mcap.writer.Writer` builds each message record with a handful of Python
calls (a ``Message`` object, ``struct.pack`` per field, an index entry as a tuple); at a few
thousand messages per run that was most of the MCAP's cost. Here a block's message records are
one numpy structured array — opcode, length, channel, sequence, log and publish time, then the
data — and the chunk's message index one ``(log time, offset)`` array per channel. Everything
else (header, schemas, channels, chunks, chunk indexes, statistics, summary offsets, footer) is
written with ``mcap``'s own record classes, so the layout is the library's; the file reads back
with ``mcap``'s reader (tests/test_mcap_log.py, tests/test_mcap_blocks.py against ``Writer``).

Format: https://mcap.dev/spec — records are ``opcode u8, length u64, body``; a Message body is
``channel_id u16, sequence u32, log_time u64, publish_time u64, data``; a Message Index body is
``channel_id u16, records_length u32, (log_time u64, offset u64)…`` with offsets into the chunk's
uncompressed records. Times are integer ns.
"""
from __future__ import annotations

import struct
import zlib

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, ChunkIndex, DataEnd, Footer, Header, Schema, Statistics,
                          SummaryOffset)
from mcap.writer import MCAP0_MAGIC

#: the fixed part of a Message record (packed, little-endian): 1 + 8 + 2 + 4 + 8 + 8 = 31 bytes
_MESSAGE_HEAD = [("opcode", "u1"), ("length", "<u8"), ("channel_id", "<u2"), ("sequence", "<u4"),
                 ("log_time", "<u8"), ("publish_time", "<u8")]
_HEAD_BYTES = 31
_MESSAGE_BODY = _HEAD_BYTES - 9  # the record length counts the body: all but opcode and length


def _message_dtype(w: int) -> np.dtype:
    """A Message record with w bytes of data, as a packed structured dtype (fields unaligned)."""
    return np.dtype(_MESSAGE_HEAD + [("data", "u1", (w,))])


def _record(obj) -> bytes:
    rb = RecordBuilder()
    obj.write(rb)
    return rb.end()


def _compressor(compression: str):
    """(name written in the chunk, function) for ``"lz4"``, ``"zstd"`` or ``"none"``."""
    if compression == "lz4":
        import lz4.frame

        return "lz4", lz4.frame.compress
    if compression == "zstd":
        import zstandard

        return "zstd", zstandard.compress
    if compression == "none":
        return "", None
    raise ValueError(f"MCAP compression must be lz4, zstd or none, not {compression!r}")


class BlockMcapWriter:
    """An MCAP file built in memory: ``register_schema``/``register_channel`` as in ``mcap``'s
    writer, messages by ``add_block`` (many of one size) or ``add_message`` (one), ``finish()``
    returns the file's bytes. Chunks close once they hold ``chunk_size`` bytes of records.

    The open chunk's records are built in one buffer that is reused for the next chunk: fresh
    memory costs a page fault per 4 KiB, which on this machine costs more than building the
    records. ``stream_to(sink)`` hands every finished part of the file (closed chunks with their
    indexes) to ``sink`` (e.g. a file's ``write``) as it is made, instead of keeping it."""

    def __init__(self, compression: str = "lz4", chunk_size: int = 1 << 20, profile: str = "",
                 library: str = "tr400-trainer"):
        self._compression, self._compress = _compressor(compression)
        self.chunk_size = int(chunk_size)
        self._sink = None
        self._parts = [MCAP0_MAGIC, _record(Header(profile=profile, library=library))]
        self._pos = sum(map(len, self._parts))
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._seq: dict[int, int] = {}
        self._counts: dict[int, int] = {}
        self._t_min = self._t_max = None
        self._chunk_indexes: list[ChunkIndex] = []
        self._buf = np.empty(self.chunk_size + (64 << 10), dtype=np.uint8)  # the open chunk's records
        self._new_chunk()

    def stream_to(self, sink) -> None:
        """From now on pass each finished part of the file to ``sink(bytes_like)`` (which must
        have consumed it when it returns), the parts made so far first."""
        self._sink = sink
        for b in self._parts:
            sink(b)
        self._parts = []

    # --- what goes in -------------------------------------------------------------------------
    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1
        self._schemas[sid] = s = Schema(id=sid, name=name, encoding=encoding, data=data)
        self._put(_record(s))
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata=None) -> int:
        cid = len(self._channels) + 1
        self._channels[cid] = c = Channel(id=cid, topic=topic, message_encoding=message_encoding,
                                          schema_id=schema_id, metadata=dict(metadata or {}))
        self._seq[cid] = 0
        self._put(_record(c))
        return cid

    def add_message(self, channel_id: int, log_time: int, data: bytes) -> None:
        """One message (publish time = log time; sequence counts the channel's messages)."""
        self.add_block(channel_id, np.array([log_time], dtype=np.int64),
                       np.frombuffer(data, dtype=np.uint8)[None, :])

    def add_block(self, channel_id: int, log_times, data: np.ndarray) -> None:
        """Messages ``data[i]`` (a (n, w) ``uint8`` array: n messages of w bytes) at ``log_times``
        (n int ns), in this order, on ``channel_id``."""
        data = np.ascontiguousarray(data, dtype=np.uint8)
        n, w = data.shape

        def copy(out, lo, hi):
            out[...] = data[lo:hi]

        self.add_encoded(channel_id, log_times, n, w, copy)

    def add_encoded(self, channel_id: int, log_times, n: int, width: int, encode) -> None:
        """n messages of ``width`` bytes at ``log_times`` (n int ns) on ``channel_id``, which
        ``encode(out, lo, hi)`` writes straight into their records: ``out`` is the (hi − lo,
        width) ``uint8`` view of the data of messages lo … hi − 1 (rows not contiguous)."""
        t = np.asarray(log_times, dtype=np.int64)
        w = int(width)
        if len(t) != n:
            raise ValueError(f"{n} messages but {len(t)} log times")
        if n == 0:
            return
        if np.any(t < 0):
            raise ValueError("MCAP log times must be >= 0 ns")
        size = _HEAD_BYTES + w
        dtype = _message_dtype(w)
        seq0 = self._seq[channel_id]
        self._seq[channel_id] = seq0 + n
        self._counts[channel_id] = self._counts.get(channel_id, 0) + n
        lo, hi = int(t.min()), int(t.max())
        self._t_min = lo if self._t_min is None else min(self._t_min, lo)
        self._t_max = hi if self._t_max is None else max(self._t_max, hi)
        i = 0
        while i < n:  # fill the open chunk up to its size, close it, go on in a new one
            k = min(n - i, max(1, (self.chunk_size - self._chunk_bytes + size - 1) // size))
            at = self._chunk_bytes
            raw = self._reserve(k * size)
            rec = raw.view(dtype)  # the k records, back to back, in the chunk's buffer
            rec["opcode"] = Opcode.MESSAGE
            rec["length"] = _MESSAGE_BODY + w
            rec["channel_id"] = channel_id
            rec["sequence"] = np.arange(seq0 + i, seq0 + i + k, dtype=np.int64) & 0xFFFFFFFF  # u32, wrapping
            rec["log_time"] = rec["publish_time"] = t[i:i + k]
            encode(rec["data"], i, i + k)
            self._crc = zlib.crc32(raw, self._crc)
            self._index.setdefault(channel_id, []).append((t[i:i + k], at + size * np.arange(k, dtype=np.int64)))
            self._chunk_t.append((int(t[i:i + k].min()), int(t[i:i + k].max())))
            i += k
            if self._chunk_bytes >= self.chunk_size:
                self._close_chunk()

    # --- chunks -------------------------------------------------------------------------------
    def _new_chunk(self) -> None:
        self._chunk_bytes = 0
        self._index: dict[int, list] = {}
        self._chunk_t: list[tuple[int, int]] = []
        self._crc = 0  # CRC-32 of the chunk's records so far

    def _reserve(self, nbytes: int) -> np.ndarray:
        """The next ``nbytes`` of the open chunk's buffer (grown when a record does not fit)."""
        at, end = self._chunk_bytes, self._chunk_bytes + nbytes
        if end > len(self._buf):
            grown = np.empty(max(end, 2 * len(self._buf)), dtype=np.uint8)
            grown[:at] = self._buf[:at]
            self._buf = grown
        self._chunk_bytes = end
        return self._buf[at:end]

    def _put(self, b: bytes) -> None:
        raw = self._reserve(len(b))
        raw[:] = np.frombuffer(b, dtype=np.uint8)
        self._crc = zlib.crc32(raw, self._crc)

    def _out(self, b) -> None:
        """A finished part of the file: to the sink, else kept (``b`` must not change after)."""
        if self._sink is not None:
            self._sink(b)
        else:
            self._parts.append(b)
        self._pos += len(b)

    def _records_out(self) -> None:
        """The open chunk's records as they are (outside a chunk), and the buffer emptied."""
        self._out(self._chunk_data())
        self._new_chunk()

    def _chunk_data(self):
        """The open chunk's records: a view of the buffer when streaming (the sink has consumed
        it before the buffer is reused), else a copy."""
        view = self._buf[:self._chunk_bytes]
        return view if self._sink is not None else view.tobytes()

    def _close_chunk(self) -> None:
        if not self._index:  # schemas and channels only: they wait for the next chunk's messages
            return
        size = self._chunk_bytes
        packed = self._compress(self._buf[:size]) if self._compress else self._chunk_data()
        t0, t1 = min(a for a, _ in self._chunk_t), max(b for _, b in self._chunk_t)
        # the Chunk record as mcap.records.Chunk writes it, its data not copied into a builder
        name = self._compression.encode()
        head = struct.pack(f"<BQQQQII{len(name)}sQ", Opcode.CHUNK, 8 + 8 + 8 + 4 + 4 + len(name) + 8 + len(packed),
                           t0, t1, size, self._crc, len(name), name, len(packed))
        start = self._pos
        self._out(head)
        self._out(packed)
        offsets, index_start = {}, self._pos
        for cid, pieces in self._index.items():
            times = np.concatenate([p[0] for p in pieces]).astype("<u8")
            where = np.concatenate([p[1] for p in pieces]).astype("<u8")
            pairs = np.column_stack([times, where]).tobytes()
            offsets[cid] = self._pos
            self._out(struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 6 + len(pairs), cid, len(pairs)) + pairs)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=t0, message_end_time=t1, chunk_start_offset=start, chunk_length=len(head) + len(packed),
            message_index_offsets=offsets, message_index_length=self._pos - index_start,
            compression=self._compression, compressed_size=len(packed), uncompressed_size=size))
        self._new_chunk()
        if len(self._buf) > 2 * self.chunk_size:  # grown for one large record: back to its size
            self._buf = np.empty(self.chunk_size + (64 << 10), dtype=np.uint8)

    # --- the end ------------------------------------------------------------------------------
    def finish(self) -> bytes:
        """Close the last chunk, write the summary (schemas, channels, statistics, chunk indexes,
        summary offsets) and the footer; the whole file."""
        return b"".join(self.finish_parts())

    def finish_parts(self) -> list:
        """:meth:`finish`, the file as a list of bytes-like pieces in order, not joined into one
        copy (``atomic_write_bytes`` writes them one by one); when streaming, the rest of the
        file goes to the sink and the list is empty."""
        self._close_chunk()
        if self._chunk_bytes:  # channels that never got a message: in the data section, outside chunks
            self._records_out()
        self._out(_record(DataEnd(data_section_crc=0)))
        summary_start = self._pos
        stats = Statistics(
            message_count=sum(self._counts.values()), schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0, metadata_count=0,
            chunk_count=len(self._chunk_indexes), message_start_time=self._t_min or 0,
            message_end_time=self._t_max or 0, channel_message_counts=dict(self._counts))
        groups = [(Opcode.SCHEMA, list(self._schemas.values())), (Opcode.CHANNEL, list(self._channels.values())),
                  (Opcode.STATISTICS, [stats]), (Opcode.CHUNK_INDEX, self._chunk_indexes)]
        summary, offsets = [], []
        at = summary_start
        for opcode, recs in groups:
            body = b"".join(_record(r) for r in recs)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=at, group_length=len(body)))
            summary.append(body)
            at += len(body)
        summary_offset_start = at
        summary.extend(_record(o) for o in offsets)
        data = b"".join(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start),
                         zlib.crc32(data))
        self._out(data)
        self._out(_record(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
                                 summary_crc=crc)))
        self._out(MCAP0_MAGIC)
        out, self._parts = self._parts, []
        return out
