"""The block MCAP writer makes files that mcap's own readers take, with the same messages, times,
sequences, statistics and indexes as mcap's own Writer given the same messages one by one."""
import io

import numpy as np
import pytest
from mcap.reader import NonSeekingReader, SeekingReader
from mcap.records import Chunk, Message, MessageIndex
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from mcap.writer import CompressionType, Writer

from trainer.exchange.mcap_blocks import BlockMcapWriter


def _messages(rng):
    """(topic, log ns, data) in the order written: blocks of two channels, a single message, a
    block big enough to span several small chunks."""
    a = rng.integers(0, 256, (40, 13), dtype=np.uint8)
    b = rng.integers(0, 256, (300, 57), dtype=np.uint8)
    ta = np.arange(40) * 1_000_000 + 7
    tb = np.arange(300) * 333_333
    return [("/a", ta, a), ("/b", np.array([5]), np.frombuffer(b"{\"k\": 1}", np.uint8)[None, :]), ("/b", tb, b)]


def _write_both(compression, chunk_size, stream=None):
    rng = np.random.default_rng(3)
    ours = BlockMcapWriter(compression=compression, chunk_size=chunk_size)
    if stream is not None:
        ours.stream_to(stream.write)
    theirs_buf = io.BytesIO()
    theirs = Writer(theirs_buf, chunk_size=chunk_size, compression=CompressionType[compression.upper()])
    theirs.start(profile="", library="tr400-trainer")
    ids = {}
    for w in (ours, theirs):
        s = w.register_schema(name="s", encoding="jsonschema", data=b"{}")
        ids[w] = {t: w.register_channel(topic=t, message_encoding="cdr", schema_id=s) for t in ("/a", "/b", "/unused")}
    seq = {}
    for topic, t, data in _messages(rng):
        ours.add_block(ids[ours][topic], t, data)
        for ns, row in zip(t, data):
            k = seq.get(topic, 0)
            theirs.add_message(channel_id=ids[theirs][topic], log_time=int(ns), publish_time=int(ns),
                               sequence=k, data=row.tobytes())
            seq[topic] = k + 1
    theirs.finish()
    data = ours.finish()
    return data if stream is None else stream.getvalue() + data, theirs_buf.getvalue()


def _record_at(data, offset):
    return next(iter(StreamReader(io.BytesIO(data[offset:]), skip_magic=True, emit_chunks=True).records))


def _check_indexes(data, summary):
    """Every chunk index points at its chunk; every message index entry (as Foxglove's indexed
    reader uses them) at a message of its channel with its log time, inside the chunk's window."""
    n = 0
    for ci in summary.chunk_indexes:
        chunk = _record_at(data, ci.chunk_start_offset)
        assert isinstance(chunk, Chunk) and ci.chunk_length == ci.message_index_offsets[min(ci.message_index_offsets)] - ci.chunk_start_offset
        stream, _ = get_chunk_data_stream(chunk, validate_crc=True)
        raw = stream.read(chunk.uncompressed_size)
        for cid, at in ci.message_index_offsets.items():
            index = _record_at(data, at)
            assert isinstance(index, MessageIndex) and index.channel_id == cid
            for t, off in index.records:
                msg = _record_at(raw, off)
                assert isinstance(msg, Message) and (msg.channel_id, msg.log_time) == (cid, t)
                assert ci.message_start_time <= t <= ci.message_end_time
                n += 1
    return n


def _read(data, reader):
    r = reader(io.BytesIO(data), validate_crcs=True)
    msgs = [(c.topic, m.log_time, m.publish_time, m.sequence, m.data) for _, c, m in r.iter_messages(log_time_order=False)]
    return msgs, r.get_summary() if reader is SeekingReader else None


@pytest.mark.parametrize("compression", ["none", "lz4", "zstd"])
def test_block_writer_file_reads_like_mcaps_own(compression):
    ours, theirs = _write_both(compression, chunk_size=4096)
    mo, so = _read(ours, SeekingReader)
    mt, st = _read(theirs, SeekingReader)
    assert len(mo) == 341 and sorted(mo) == sorted(mt)
    assert _read(ours, NonSeekingReader)[0] == mo  # streamed, in file order, CRCs checked
    assert so.statistics.message_count == 341 and so.statistics.chunk_count > 3
    assert {so.channels[k].topic: v for k, v in so.statistics.channel_message_counts.items()} == \
        {st.channels[k].topic: v for k, v in st.statistics.channel_message_counts.items()}
    assert (so.statistics.message_start_time, so.statistics.message_end_time) == \
        (st.statistics.message_start_time, st.statistics.message_end_time)
    assert sorted(c.topic for c in so.channels.values()) == ["/a", "/b", "/unused"]
    assert _check_indexes(ours, so) == 341
    # the chunk indexes let a reader seek by time: each chunk's window holds its messages
    r = SeekingReader(io.BytesIO(ours))
    window = [m.log_time for _, _, m in r.iter_messages(starting_at=2_000_000, ending_before=20_000_000)]
    assert window == sorted(t for _, t, *_ in mo if 2_000_000 <= t < 20_000_000)


def test_block_writer_refuses_mismatched_times():
    w = BlockMcapWriter(compression="none")
    cid = w.register_channel("/x", "cdr", w.register_schema("s", "jsonschema", b"{}"))
    with pytest.raises(ValueError, match="3 messages but 2 log times"):
        w.add_block(cid, [1, 2], np.zeros((3, 4), np.uint8))
    with pytest.raises(ValueError, match="compression"):
        BlockMcapWriter(compression="gzip")


@pytest.mark.parametrize("compression", ["none", "lz4"])
def test_a_file_streamed_as_it_is_made_is_the_one_built_in_memory(compression):
    streamed = io.BytesIO()
    in_memory, _ = _write_both(compression, chunk_size=4096)
    assert _write_both(compression, chunk_size=4096, stream=streamed)[0] == in_memory
    assert len(streamed.getvalue()) == len(in_memory) > 3 * 4096  # all of it went to the sink


def test_a_record_larger_than_a_chunk_gets_a_chunk_of_its_own():
    w = BlockMcapWriter(compression="none", chunk_size=1024)
    cid = w.register_channel("/x", "cdr", w.register_schema("s", "jsonschema", b"{}"))
    big = np.arange(200_000, dtype=np.uint32).view(np.uint8)[None, :]  # 800 kB, beyond the buffer's slack
    w.add_block(cid, [1, 1, 1], np.zeros((3, 10), np.uint8))
    w.add_block(cid, [2], big)
    w.add_block(cid, [3], np.ones((1, 10), np.uint8))
    msgs, summary = _read(w.finish(), SeekingReader)
    assert [m[4] for m in msgs] == [bytes(10)] * 3 + [big.tobytes(), bytes([1] * 10)]
