"""Atomic writes: the target is replaced whole, and a killed write's leftovers are cleaned up."""
import os
import subprocess
import sys
import time

from trainer.files import atomic
from trainer.files.atomic import atomic_write_text


def _age(path, seconds):
    t = time.time() - seconds
    os.utime(path, (t, t))


def test_abandoned_temporary_files_are_removed_by_the_next_write(tmp_path):
    target = tmp_path / "run[1].motion.json"
    stale = tmp_path / ".run[1].motion.json.abc123.tmp"
    fresh = tmp_path / ".run[1].motion.json.def456.tmp"   # a write that may still be going on
    other = tmp_path / ".other.motion.json.zzz999.tmp"     # another file's: not ours to touch
    for p in (stale, fresh, other):
        p.write_text("partial")
    _age(stale, atomic.STALE_TMP_AGE_S + 60)
    _age(other, atomic.STALE_TMP_AGE_S + 60)
    atomic_write_text(target, "whole")
    assert target.read_text() == "whole"
    assert not stale.exists()
    assert fresh.exists() and other.exists()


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
    leftovers = list(tmp_path.glob(".p.motion.json.*.tmp"))
    assert len(leftovers) == 1 and leftovers[0].read_text() == "new"
    _age(leftovers[0], atomic.STALE_TMP_AGE_S + 1)
    atomic_write_text(target, "newer")
    assert target.read_text() == "newer" and not leftovers[0].exists()
