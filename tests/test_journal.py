"""Crash safety: the recording journal survives SIGKILL, `recover` rebuilds the program, and an
atomic save killed at any moment leaves the complete old or the complete new file.

The killed processes are forked from one helper process (started once per test, with the
engine imported), so each kill costs a fork, not a Python start-up: the kill tests stay
bounded (about 10 s each) and run in CI.
"""
import json
import math
import os
import queue
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from trainer.files import motion_file as mf
from trainer.cli import main as cli_main
from trainer.errors import MotionFileError
from trainer.files.journal import JournalWriter, journal_path, recover_journal
from trainer.files.program import MotionProgram

ROOT = Path(__file__).resolve().parents[1]

# The helper: reads one JSON job per line, forks a child that runs it until killed, reports
# "pid N" and, when the child has died, "exit N STATUS".
HELPER = r'''
import json, math, os, sys, time
import numpy as np
from trainer.files.journal import JournalWriter
from trainer.files.motion_file import save_program
from trainer.files.program import MotionProgram

def sample(k):
    a = 0.01 * k
    return (k / 80.0, [math.sin(k), math.cos(k), k * 1e-3], [0.0, 0.0, math.sin(a / 2), math.cos(a / 2)],
            [k * 1e-4, 0.1, 0.2, 0.3, -0.1])

def program(n, generation):
    k = np.arange(n, dtype=float)
    a = 0.01 * k + generation
    q = np.column_stack([np.zeros(n), np.zeros(n), np.sin(a / 2), np.cos(a / 2)])
    pos = np.column_stack([np.sin(k + generation), np.cos(k), k * 1e-3])
    return MotionProgram(t=k / 80.0, position=pos, quaternion=q, joints=np.tile(k[:, None] * 1e-4, (1, 5)) + generation,
                         meta={"generation": generation})

def journal_job(a):
    w = JournalWriter(a["target"], {"mode": "hand-operated", "sample_rate_hz": 80.0, "operator": "kill-test"})
    fd = os.open(a["progress"], os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    t0, k = time.perf_counter(), 0
    while True:
        for _ in range(4):
            w.append(*sample(k))
            k += 1
        os.write(fd, f"{k - 1} {time.time()!r}\n".encode())  # samples 0..k-1 appended by this time
        lag = k / a["rate"] - (time.perf_counter() - t0)
        if lag > 0:
            time.sleep(lag)

def save_job(a):
    progs = CACHE[("programs", a["n"])]
    i = a["start"]
    os.write(os.open(a["progress"], os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644), b"started\n")
    while True:
        save_program(progs[i % 2], a["target"])
        i += 1

def write_job(a):
    from trainer.files.atomic import atomic_write_text
    texts = CACHE[("texts", a["n"])]
    i = a["start"]
    os.write(os.open(a["progress"], os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644), b"started\n")
    while True:
        atomic_write_text(a["target"], texts[i % 2])
        i += 1

CACHE = {}  # built in the helper, before forking: children inherit it

def prepare(job):
    from trainer.files.motion_file import dumps_program
    if "n" in job and ("programs", job["n"]) not in CACHE:
        CACHE[("programs", job["n"])] = progs = [program(job["n"], 0), program(job["n"], 1)]
        CACHE[("texts", job["n"])] = [dumps_program(p) for p in progs]

print("ready", flush=True)
for line in sys.stdin:
    job = json.loads(line)
    prepare(job)
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            {"journal": journal_job, "save": save_job, "write": write_job}[job["job"]](job)
            code = 0
        except BaseException:
            import traceback; traceback.print_exc()
        finally:
            os._exit(code)
    print(f"pid {pid}", flush=True)
    _, status = os.waitpid(pid, 0)
    print(f"exit {pid} {status}", flush=True)
'''


class Helper:
    def __init__(self):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        self.proc = subprocess.Popen([sys.executable, "-c", HELPER], cwd=ROOT, env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        self.lines = queue.Queue()
        self.live = set()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        assert self.expect(timeout=30) == "ready"

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line.strip())

    def expect(self, timeout=20):
        return self.lines.get(timeout=timeout)

    def start(self, **job) -> int:
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()
        word, pid = self.expect().split()
        assert word == "pid"
        self.live.add(int(pid))
        return int(pid)

    def kill(self, pid) -> int:
        os.kill(pid, signal.SIGKILL)
        word, p, status = self.expect().split()
        assert word == "exit" and int(p) == pid
        self.live.discard(pid)
        return int(status)

    def close(self):
        for pid in self.live:  # a test that failed before its kill: end the child it started
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.proc.stdin.close()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.reader.join(timeout=10)
        self.proc.stdout.close()


@pytest.fixture
def helper():
    h = Helper()
    yield h
    h.close()


def wait_for(path, timeout=20):
    deadline = time.monotonic() + timeout
    while not (path.exists() and path.stat().st_size > 0):
        assert time.monotonic() < deadline, f"{path} not written"
        time.sleep(0.01)


def killed_by_sigkill(status):
    return os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL


def expected_samples(n):
    k = np.arange(n)
    a = 0.01 * k
    return (k / 80.0, np.column_stack([np.sin(k), np.cos(k), k * 1e-3]),
            np.column_stack([np.zeros(n), np.zeros(n), np.sin(a / 2), np.cos(a / 2)]))


# ----------------------------------------------------------------------------- journal kill test

@pytest.mark.parametrize("rate", [3200.0, 8000.0])
def test_journal_survives_sigkill_and_recover_rebuilds_it(tmp_path, helper, rate):
    """5 kills at seeded random moments, recording at ``rate`` samples/s of wall time (80 Hz at
    40x and 100x real time): the recording loses at most 0.5 s of *recorded* time, and what is
    recovered is exact. The recorded time at the kill is at most that of sample k + 4 when k is
    the last progress stamp (the writer stamps after every 4 appends)."""
    rng = random.Random(20240905)
    worst_rec = 0.0
    for run in range(5):
        target = tmp_path / f"rec{run}.motion.json"
        progress = tmp_path / f"rec{run}.progress"
        pid = helper.start(job="journal", target=str(target), progress=str(progress), rate=rate)
        wait_for(progress)
        time.sleep(rng.uniform(0.2, 1.0))
        assert killed_by_sigkill(helper.kill(pid))
        stamps = [tuple(float(v) for v in line.split()) for line in progress.read_text().splitlines()
                  if line.count(" ") == 1 and line.endswith(tuple("0123456789"))]
        t_at_kill = (stamps[-1][0] + 4) / 80.0  # no later sample was appended
        program = recover_journal(journal_path(target))
        n = len(program)
        t, pos, q = expected_samples(n)
        assert np.array_equal(program.t, t) and np.array_equal(program.position, pos)
        assert np.array_equal(program.quaternion, q)
        assert program.joints.shape == (n, 5) and program.mode == "hand-operated" and program.sample_rate_hz == 80.0
        assert program.meta["operator"] == "kill-test"
        lost = t_at_kill - program.t[-1]
        assert lost <= 0.5, f"run {run}: {lost:.3f} s of recording lost at {rate / 80:.0f}x real time"
        worst_rec = max(worst_rec, lost)
        mf.validate_program(program)
    print(f"journal kill test at {rate / 80:.0f}x real time: worst loss {worst_rec:.3f} s of recorded time")


def test_recover_command(tmp_path, capsys):
    target = tmp_path / "prog.motion.json"
    w = JournalWriter(target, {"mode": "assisted", "sample_rate_hz": 80.0, "operator": "zigzag"})
    t, pos, q = expected_samples(500)
    for k in range(500):
        w.append(t[k], pos[k], q[k])
    w.close(final=False)
    jpath = journal_path(target)
    with open(jpath, "ab") as fh:  # a torn last line, as a crash mid-write leaves it
        fh.write(b"[[6.25,0.1,0.2")

    def run(*args):  # in-process through the CLI (one subprocess run below checks the real exit)
        code = cli_main(["recover", *map(str, args)])
        out, err = capsys.readouterr()
        return code, out, err

    code, out, err = run(jpath, "--keep-journal")
    assert code == 0, err
    assert "recovered 500 samples" in out and "torn" in out
    p = mf.load_program(target)
    assert len(p) == 500 and p.mode == "assisted" and np.array_equal(p.position, pos)
    before = target.read_bytes()
    code, out, err = run(jpath)
    assert code == 2 and "exists" in err and "--force" in err
    assert target.read_bytes() == before
    code, out, err = run(jpath, "--out", tmp_path / "other.motion.json")
    assert code == 0 and not jpath.exists()  # deleted once the file was saved and verified
    assert len(mf.load_program(tmp_path / "other.motion.json")) == 500
    code, out, err = run(tmp_path / "missing.journal")
    assert code == 2 and "No such file" in err
    bad = tmp_path / "bad.journal"
    bad.write_bytes(b"\x00garbage\n")
    res = subprocess.run([sys.executable, "main.py", "recover", str(bad), "--out", str(tmp_path / "x.motion.json")],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "not a journal" in res.stderr, res.stderr
    assert not (tmp_path / "x.motion.json").exists()


# ----------------------------------------------------------------------------- journal unit tests

def test_commit_saves_then_deletes_the_journal(tmp_path):
    target = tmp_path / "a.motion.json"
    w = JournalWriter(target, {"mode": "hand-operated"})
    t, pos, q = expected_samples(10)
    for k in range(10):
        w.append(t[k], pos[k], q[k], np.zeros(5))
    assert journal_path(target).exists()
    program = MotionProgram(t=t, position=pos, quaternion=q, joints=np.zeros((10, 5)))
    w.commit(program)
    assert not journal_path(target).exists()
    assert np.array_equal(mf.load_program(target).position, pos)
    w.close(final=False)  # closing again does nothing


def test_existing_journal_is_never_overwritten(tmp_path):
    target = tmp_path / "a.motion.json"
    w = JournalWriter(target, {})
    w.append(0.0, [0, 0, 0], [0, 0, 0, 1])
    w.close(final=False)
    before = journal_path(target).read_bytes()
    with pytest.raises(MotionFileError, match="recover it with 'python main.py recover"):
        JournalWriter(target, {})
    assert journal_path(target).read_bytes() == before


def test_close_final_keeps_journal_when_target_not_saved(tmp_path):
    target = tmp_path / "never_saved.motion.json"
    w = JournalWriter(target, {})
    w.append(0.0, [0, 0, 0], [0, 0, 0, 1])
    with pytest.raises(MotionFileError, match="keeping the journal"):
        w.close(final=True)
    assert len(recover_journal(journal_path(target))) == 1


def test_flush_deadline_without_appends(tmp_path):
    """The background flusher writes buffered samples even when the engine stops appending."""
    w = JournalWriter(tmp_path / "a.motion.json", {}, flush_interval_s=0.2)
    w.append(0.0, [0, 0, 0], [0, 0, 0, 1])
    time.sleep(0.6)
    assert len(recover_journal(w.path)) == 1  # read while the writer is still open
    w.close(final=False)


@pytest.mark.parametrize("first,args,words", [
    (False, (0.0, [0, 0], [0, 0, 0, 1]), "sample 0: expected 3 position, 4 quaternion"),
    (True, (1.0, [0, 0], [0, 0, 0, 1]), "sample 1: 7 values, earlier samples had 8"),
    (True, (-1.0, [0, 0, 0], [0, 0, 0, 1]), "sample 1: time -1.0 not after 0.0"),
])
def test_bad_samples_are_refused_at_once(tmp_path, first, args, words):
    w = JournalWriter(tmp_path / "a.motion.json", {})
    if first:
        w.append(0.0, [0, 0, 0], [0, 0, 0, 1])
    with pytest.raises(MotionFileError, match=words):
        w.append(*args)
    w.close(final=False)


def test_invalid_values_stop_the_journal_and_recovery_keeps_the_valid_prefix(tmp_path):
    w = JournalWriter(tmp_path / "a.motion.json", {}, background=False)
    w.append(0.0, [0, 0, 0], [0, 0, 0, 1])
    w.append(0.1, [math.nan, 0, 0], [0, 0, 0, 1])
    with pytest.raises(MotionFileError, match="sample 1: non-finite"):
        w.flush()
    with pytest.raises(MotionFileError, match="sample 1: non-finite"):
        w.append(0.2, [0, 0, 0], [0, 0, 0, 1])
    assert len(recover_journal(w.path)) == 1


def test_recovery_stops_at_a_damaged_line_and_says_so(tmp_path):
    w = JournalWriter(tmp_path / "a.motion.json", {}, background=False)
    for k in range(3):  # three batches
        w.append(float(k), [k, 0, 0], [0, 0, 0, 1])
        w.flush()
    w.close(final=False)
    lines = w.path.read_bytes().split(b"\n")
    lines[2] = lines[2].replace(b"1.0", b"1.5", 1)  # checksum no longer matches
    w.path.write_bytes(b"\n".join(lines))
    p = recover_journal(w.path)
    assert len(p) == 1
    assert p.meta["recovery"]["first_bad_line"] == 3 and p.meta["recovery"]["lines_dropped"] == 2


@pytest.mark.parametrize("data,words", [
    (b"", "header line is damaged"),
    (b'{"format": "x"} #00000000\n', "header line is damaged"),
    (b"\xff\xfe garbage", "header line is damaged"),
])
def test_bad_journals_raise_motion_file_error(tmp_path, data, words):
    path = tmp_path / "x.journal"
    path.write_bytes(data)
    with pytest.raises(MotionFileError, match=words):
        recover_journal(path)


def test_journal_with_header_only(tmp_path):
    w = JournalWriter(tmp_path / "a.motion.json", {})
    head = w.path.read_bytes()
    w.close(final=False)
    assert not w.path.exists()  # a journal that never got a sample is removed by its writer
    w.path.write_bytes(head)  # as a writer killed before its first sample leaves it
    with pytest.raises(MotionFileError, match="holds no sample"):
        recover_journal(tmp_path / "a.motion.json.journal")
    JournalWriter(tmp_path / "a.motion.json", {}).close(final=False)  # it does not block a new recording


def test_five_thousand_appends_are_all_recovered(tmp_path):
    """A journal of many samples (its cost in a run: ``python -m benchmarks.loop``, line (d))."""
    w = JournalWriter(tmp_path / "a.motion.json", {})
    t, pos, q = expected_samples(5000)
    joints = np.zeros(5)
    for k in range(5000):
        w.append(t[k], pos[k], q[k], joints)
    w.flush()
    w.close(final=False)
    assert len(recover_journal(w.path)) == 5000


# ----------------------------------------------------------------------------- atomic-save kill test

def _program(n, generation):
    k = np.arange(n, dtype=float)
    a = 0.01 * k + generation
    q = np.column_stack([np.zeros(n), np.zeros(n), np.sin(a / 2), np.cos(a / 2)])
    pos = np.column_stack([np.sin(k + generation), np.cos(k), k * 1e-3])
    return MotionProgram(t=k / 80.0, position=pos, quaternion=q, joints=np.tile(k[:, None] * 1e-4, (1, 5)) + generation,
                         meta={"generation": generation})


def test_atomic_save_killed_at_random_moments(tmp_path, helper):
    """20 kills while a 12 000-sample program (about 3 MB) is saved over and over: the file is
    always the complete old or the complete new program, byte for byte, and loads cleanly.
    Ten kills hit ``save_program`` (format, write, verify); ten hit its write step alone in a
    loop (temporary file, fsync, rename), so that kills land inside writes."""
    n = 12000
    texts = [mf.dumps_program(_program(n, g)).encode() for g in (0, 1)]
    target = tmp_path / "prog.motion.json"
    mf.save_program(_program(n, 0), target)
    rng = random.Random(7)
    inside = {"save": 0, "write": 0}
    for run in range(20):
        job = "save" if run % 2 == 0 else "write"
        current = texts.index(target.read_bytes())
        progress = tmp_path / f"save{run}.progress"
        pid = helper.start(job=job, target=str(target), progress=str(progress), n=n, start=1 - current)
        wait_for(progress)
        time.sleep(rng.uniform(0.0, 0.5))
        assert killed_by_sigkill(helper.kill(pid))
        data = target.read_bytes()
        assert data in texts, f"run {run} ({job}): the file is neither the old nor the new program"
        if run % 5 == 0:  # (the two texts load: bytes equal to one of them is enough)
            p = mf.load_program(target)
            assert p.meta["generation"] == texts.index(data) and len(p) == n
        leftovers = list(tmp_path.glob(".prog.motion.json.*.tmp"))
        inside[job] += bool(leftovers)
        for f in leftovers:  # a kill inside the write leaves the temporary file, never a torn target
            f.unlink()
    print(f"atomic save kill test: kills inside a write: {inside['save']} of 10 (save_program), "
          f"{inside['write']} of 10 (write loop)")
    assert inside["write"] >= 1  # the test did hit the dangerous moment


# ----------------------------------------------------------------------------- the trigger

def test_a_recording_with_a_trigger_recovers_with_its_spray_and_process(tmp_path, capsys):
    from trainer.config import make_config
    from trainer.record.operators import Zigzag
    from trainer.record.run import record_run

    cfg = make_config()
    target = tmp_path / "zz.motion.json"
    # the header `record --out` writes (trainer/cli/record.py), the recording left behind as a crash leaves it
    journal = JournalWriter(target, {"mode": "hand-operated", "sample_rate_hz": cfg.sim.record_rate_hz,
                                     "operator": "zigzag", "process": cfg.paint.process()})
    res = record_run(cfg, Zigzag(), duration=4.0, journal=journal)
    journal.close(final=False)
    rec = res.program
    assert 0 < rec.spray.sum() < len(rec)  # off while it speeds up, on along the stroke
    assert cli_main(["recover", str(journal_path(target))]) == 0, capsys.readouterr().err
    back = mf.load_program(target)
    assert json.loads(target.read_text())["version"] == 2
    np.testing.assert_array_equal(back.spray, rec.spray)
    assert back.process == cfg.paint.process() == rec.process
    np.testing.assert_array_equal(back.position, rec.position)


def test_a_spray_value_outside_0_1_ends_the_journal_at_that_sample(tmp_path):
    w = JournalWriter(tmp_path / "a.motion.json", {}, background=False)
    t, pos, q = expected_samples(3)
    w.append(t[0], pos[0], q[0], spray=1.0)
    w.append(t[1], pos[1], q[1], spray=1.5)
    with pytest.raises(MotionFileError, match="sample 1: spray 1.5 is not a flow fraction"):
        w.flush()
    p = recover_journal(w.path)
    assert len(p) == 1 and p.spray.tolist() == [1.0] and p.process is None
