"""The loss bound in *recorded* time: ``record --out`` killed with SIGKILL at seeded random moments
while the engine simulates at 10x real time or more loses at most 0.5 s of the recording.

The simulated time at the kill is learnt from the journal's own timing: every batch carries the
process's CPU time at its write and its last sample's time, which give the simulated seconds per
CPU second; the recorder is stopped (SIGSTOP) at the random moment, its CPU time read from
/proc, then killed. CPU time, unlike wall time, does not run on while the process waits for a
core on a busy machine. A journal written late (a write bound kept in wall time, not recorded
time) leaves the estimate ahead of what was recovered, and the test fails.
"""
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from trainer.files.journal import journal_path, recover_journal

ROOT = Path(__file__).resolve().parents[1]
BOUND_S = 0.5
KILLS = 3


def _cpu_s(pid: int) -> float:
    """CPU time of every thread of process ``pid`` [s] (ns resolution, from schedstat)."""
    return sum(int(Path(f"/proc/{pid}/task/{tid}/schedstat").read_text().split()[0])
               for tid in os.listdir(f"/proc/{pid}/task")) * 1e-9


def _batches(path: Path):
    """(wall_unix_s, cpu_s, last sample t) of every intact batch line of the journal."""
    out = []
    for raw in path.read_bytes().split(b"\n")[1:]:
        try:
            obj = json.loads(raw.rsplit(b" #", 1)[0])
            out.append((obj["wall_unix_s"], obj["cpu_s"], obj["rows"][-1][0]))
        except (ValueError, KeyError, IndexError, TypeError):
            pass  # a torn last line
    return out


@pytest.mark.skipif(not os.path.exists("/proc/self/task"), reason="needs Linux /proc")
def test_sigkill_loses_at_most_half_a_second_of_recording_at_10x_real_time(tmp_path):
    rng = random.Random(16)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    worst, speeds = 0.0, []
    for run in range(KILLS):
        out = tmp_path / f"k{run}.motion.json"
        jpath = journal_path(out)
        proc = subprocess.Popen([sys.executable, "main.py", "record", "--operator", "hold", "--duration", "3000",
                                 "--out", str(out)], cwd=ROOT, env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + 60
            while len(_batches(jpath) if jpath.exists() else []) < 3:  # the engine is running
                assert proc.poll() is None, proc.stderr.read().decode()
                assert time.monotonic() < deadline, "the recording did not start"
                time.sleep(0.02)
            time.sleep(rng.uniform(0.3, 1.5))
            proc.send_signal(signal.SIGSTOP)
            time.sleep(0.05)  # (the stop lands)
            cpu_kill = _cpu_s(proc.pid)
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            proc.stderr.close()
        batches = _batches(jpath)
        (w0, c0, t0), (w1, c1, t1) = batches[1], batches[-1]
        rtf = (t1 - t0) / (w1 - w0)
        speeds.append(rtf)
        t_at_kill = t1 + (t1 - t0) / (c1 - c0) * (cpu_kill - c1)  # simulated time reached when stopped
        program = recover_journal(jpath)
        lost = t_at_kill - program.t[-1]
        worst = max(worst, lost)
        assert lost <= BOUND_S, f"run {run}: {lost:.3f} s of recording lost at {rtf:.1f}x real time"
    print(f"record SIGKILL test: {KILLS} kills at {min(speeds):.1f}-{max(speeds):.1f}x real time, "
          f"worst loss {worst:.3f} s of recorded time (bound {BOUND_S} s)")
    if max(speeds) < 10:  # the bound held, but not at the speed the claim is about
        pytest.skip(f"the machine is too busy: the engine ran at {max(speeds):.1f}x real time (the claim is "
                    "about >= 10x; tests/test_journal.py kills a synthetic 40x recording)")


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_saves_the_recording_and_a_burst_of_them_does_no_harm(tmp_path, sig, code):
    """The first signal ends the run and saves it (meta says so), the journal goes; a burst of
    further signals while it saves neither tears the file nor prints a traceback."""
    from trainer.files.motion_file import load_program

    out = tmp_path / "s.motion.json"
    jpath = journal_path(out)
    proc = subprocess.Popen([sys.executable, "main.py", "record", "--operator", "hold", "--duration", "3000",
                             "--out", str(out)], cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while len(_batches(jpath) if jpath.exists() else []) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.02)
        for _ in range(40):  # the first stops the run; the rest land in the save and the exit
            proc.send_signal(sig)
            time.sleep(0.005)
            if proc.poll() is not None:
                break
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, (proc.returncode, stdout, stderr)
    assert "Traceback" not in stderr, stderr
    assert f"interrupted by {signal.Signals(sig).name}" in stdout and f"saved to {out}" in stdout
    program = load_program(out)
    assert len(program) >= 2 and program.meta["interrupted"]["signal"] == signal.Signals(sig).name
    assert not jpath.exists()
