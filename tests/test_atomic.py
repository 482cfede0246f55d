"""Atomic writes: the target is replaced whole, a killed write's leftover is cleaned up, and no
file that this program did not make is ever removed."""
import os
import subprocess
import sys
import time

import pytest

from trainer.files.atomic import atomic_write_text


def _age(path, seconds):
    t = time.time() - seconds
    os.utime(path, (t, t))


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid  # gone (pids are not reused this quickly)


def test_only_our_own_leftovers_of_dead_writers_are_removed(tmp_path):
    target = tmp_path / "run[1].motion.json"
    dead = _dead_pid()
    ours_dead = tmp_path / f".run[1].motion.json.tr400-{dead}-0a1b2c3d.tmp"
    ours_alive = tmp_path / f".run[1].motion.json.tr400-{os.getppid()}-0a1b2c3d.tmp"   # a live writer
    users = [tmp_path / ".run[1].motion.json.abc123.tmp",                 # the old pattern: a user's file
             tmp_path / f".run[1].motion.json.tr400-{dead}-notours.tmp",  # near miss
             tmp_path / f".run[1].motion.json.tr400-{dead}-0a1b2c3d.tmp.bak",
             tmp_path / f".other.motion.json.tr400-{dead}-0a1b2c3d.tmp"]  # another file's
    for p in (ours_dead, ours_alive, *users):
        p.write_text("partial")
        _age(p, 3600)
    atomic_write_text(target, "whole")
    assert target.read_text() == "whole"
    assert not ours_dead.exists()
    assert ours_alive.exists() and all(p.exists() for p in users)


def test_a_write_killed_before_its_rename_leaves_the_old_file(tmp_path):
    target = tmp_path / "p.motion.json"
    target.write_text("old")
    # a child that stops for good between writing its temporary file and the rename
    code = ("import os, sys\n"
            "from trainer.files import atomic\n"
            "os.replace = lambda *a: os.kill(os.getpid(), 9)\n"
            f"atomic.atomic_write_text({str(target)!r}, 'new')\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=os.path.dirname(os.path.dirname(__file__)))
    assert res.returncode == -9
    assert target.read_text() == "old"
    leftovers = list(tmp_path.glob(".p.motion.json.tr400-*.tmp"))
    assert len(leftovers) == 1 and leftovers[0].read_text() == "new"
    atomic_write_text(target, "newer")  # the killed writer's pid is gone: its leftover goes
    assert target.read_text() == "newer" and not leftovers[0].exists()


def test_a_refused_verification_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "p.txt"
    target.write_text("old")

    def verify(tmp):
        assert tmp.read_text() == "new"
        raise ValueError("no")

    with pytest.raises(ValueError):
        atomic_write_text(target, "new", verify=verify)
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["p.txt"]


def test_pieces_are_written_in_order_as_one_file(tmp_path):
    import numpy as np

    from trainer.files.atomic import atomic_write_bytes

    target = tmp_path / "p.bin"
    atomic_write_bytes(target, [b"ab", np.frombuffer(b"cde", np.uint8), memoryview(b"xfgx")[1:3]])
    assert target.read_bytes() == b"abcdefg" and os.listdir(tmp_path) == ["p.bin"]
    atomic_write_bytes(target, np.frombuffer(b"one array", np.uint8))  # a bytes-like alone is not split
    assert target.read_bytes() == b"one array"
