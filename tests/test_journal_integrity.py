"""Journal integrity and the live lock: a gap in a journal is found and named, never recovered
silently; a journal still being written is never recovered (nor recorded over); a journal that
never got a sample is removed."""
import json
import os

import numpy as np
import pytest

from trainer.cli import main
from trainer.files import motion_file as mf
from trainer.files.journal import JournalWriter, journal_path, live_writer, recover_journal


def _journal(tmp_path, batches=6, per=10, name="p.motion.json"):
    """A closed journal of ``batches`` batches of ``per`` samples at 80 Hz; returns its path."""
    w = JournalWriter(tmp_path / name, {"mode": "hand-operated", "sample_rate_hz": 80.0}, background=False,
                      record_interval_s=1e9)
    k = 0
    for _ in range(batches):
        for _ in range(per):
            w.append(k / 80.0, [0.01 * k, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0])
            k += 1
        w.flush()
    w.close(final=False)
    return w.path


def _lines(path):
    return path.read_bytes().split(b"\n")[:-1]


def _write(path, lines):
    path.write_bytes(b"".join(line + b"\n" for line in lines))


def _recover(capsys, *argv):
    code = main(["recover", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("damage,words", [
    ("delete", "samples 20..29 missing between t = 0.237 s and t = 0.375 s"),
    ("swap", "samples 20..29 missing"),
    ("duplicate", "a duplicated or reordered batch"),
    ("corrupt", "samples 20..29 missing"),
])
def test_a_gap_is_named_and_only_the_contiguous_prefix_kept(tmp_path, capsys, damage, words):
    path = _journal(tmp_path)
    lines = _lines(path)  # header, batches 0..5 (samples 10 k .. 10 k + 9)
    if damage == "delete":
        del lines[3]
    elif damage == "swap":
        lines[3], lines[4] = lines[4], lines[3]
    elif damage == "duplicate":
        lines.insert(3, lines[2])
    else:
        lines[3] = lines[3].replace(b'"rows":[[', b'"rows":[[9', 1)  # checksum no longer matches
    _write(path, lines)
    journal_before = path.read_bytes()
    code, out, err = _recover(capsys, path)
    assert code == 5, (out, err)
    assert len(err.strip().splitlines()) == 1 and words in err and "--allow-gaps" in err, err
    p = mf.load_program(tmp_path / "p.motion.json")
    assert len(p) == 20
    assert p.meta["recovery"]["gaps"] and path.read_bytes() == journal_before  # the journal is kept

    code, out, err = _recover(capsys, path, "--allow-gaps", "--force")
    assert code == 0, err
    p = mf.load_program(tmp_path / "p.motion.json")
    expected = 50 if damage in ("delete", "corrupt") else 60
    assert len(p) == expected and np.all(np.diff(p.t) > 0)
    assert "gap:" in out or damage in ("swap", "duplicate")
    assert not path.exists()


def test_a_torn_last_line_is_no_gap(tmp_path, capsys):
    path = _journal(tmp_path)
    data = path.read_bytes()
    path.write_bytes(data[:-25])  # a crash in the middle of the last write
    code, out, err = _recover(capsys, path)
    assert code == 0 and err == "" and "torn" in out
    assert len(mf.load_program(tmp_path / "p.motion.json")) == 50


def test_batches_carry_sequence_numbers_and_sample_indices(tmp_path):
    path = _journal(tmp_path, batches=3, per=4)
    heads = [json.loads(line.rsplit(b" #", 1)[0]) for line in _lines(path)]
    assert heads[0]["pid"] == os.getpid() and heads[0]["host"]
    assert [(b["seq"], b["first"], b["last"]) for b in heads[1:]] == [(0, 0, 3), (1, 4, 7), (2, 8, 11)]


def test_a_live_journal_is_neither_recovered_nor_recorded_over(tmp_path, capsys):
    target = tmp_path / "live.motion.json"
    w = JournalWriter(target, {"sample_rate_hz": 80.0})
    w.append(0.0, [0, 0, 1], [0, 0, 0, 1])
    w.flush()
    try:
        assert live_writer(w.path)["pid"] == os.getpid()
        before = w.path.read_bytes()
        code, out, err = _recover(capsys, w.path)
        assert code == 2 and f"a recording is still writing it: pid {os.getpid()}" in err
        code = main(["record", "--operator", "hold", "--duration", "0.1", "--out", str(target)])
        err = capsys.readouterr().err
        assert code == 2 and f"still writing it: pid {os.getpid()}" in err and "recover" not in err.split(":")[-1]
        assert w.path.read_bytes() == before and not target.exists()
    finally:
        w.close(final=False)
    assert live_writer(w.path) is None  # the lock ends with the writer
    assert len(recover_journal(w.path)) == 1


def test_a_journal_without_samples_is_removed(tmp_path, capsys):
    w = JournalWriter(tmp_path / "e.motion.json", {})
    head = w.path.read_bytes()
    w.close(final=False)
    assert not w.path.exists()
    w.path.write_bytes(head)  # what a writer killed before its first sample leaves
    code, out, err = _recover(capsys, w.path)
    assert code == 2 and "holds no sample" in err and "removed it" in err
    assert not w.path.exists() and not (tmp_path / "e.motion.json").exists()


def test_a_failed_start_leaves_no_journal(tmp_path, capsys):
    out = tmp_path / "f.motion.json"
    code = main(["record", "--operator", "hold", "--duration", "0.1", "--out", str(out),
                 "--rate", "1e6"])  # refused when the session is built, after the journal was made
    assert code == 2
    assert not journal_path(out).exists() and not out.exists()
