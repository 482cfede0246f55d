"""What a command-line user expects: progress bars on a terminal's stderr only, --quiet, --report -."""
import os
import pty
import subprocess
import sys
from pathlib import Path

import pytest

from trainer.cli import main

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ["sweep", "--grid", "operator.speed=1", "--duration", "0.05", "--jobs", "1"]


def _bar_chars(text: str) -> bool:
    """A tqdm bar of the sweep's one point (drawn at 0/1 at least; it is cleared when done)."""
    import re

    return re.search(r"sweep:\s+\d+%\|.*\| [01]/1 \[", text) is not None


@pytest.mark.slow
def test_sweep_shows_a_progress_bar_on_a_terminal():
    import fcntl
    import struct
    import termios

    master, slave = pty.openpty()
    # a terminal of 24 x 100 characters (a fresh pty has 0 columns, where tqdm draws nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    env = dict(os.environ, PYTHONPATH=str(ROOT), TR400_NO_PROGRESS="")
    proc = subprocess.Popen([sys.executable, str(ROOT / "main.py"), *SWEEP], stdout=subprocess.PIPE,
                            stderr=slave, env=env, cwd=ROOT)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed its end
            break
        if not data:
            break
        chunks.append(data)
    out, _ = proc.communicate(timeout=120)
    os.close(master)
    assert proc.returncode == 0
    err = b"".join(chunks).decode(errors="replace")
    assert _bar_chars(err), err
    assert not _bar_chars(out.decode())  # the bar is on stderr, not with the table


def test_sweep_shows_no_bar_when_stderr_is_not_a_terminal(capsys):
    assert main(SWEEP) == 0
    err = capsys.readouterr().err
    assert not _bar_chars(err) and "\r" not in err


def test_quiet_turns_the_bar_off_even_on_a_terminal():
    from trainer.cli._progress import enabled

    class Tty:
        def isatty(self):
            return True

    class Args:
        quiet = True

    assert enabled(None, Tty()) is (os.environ.get("TR400_NO_PROGRESS", "") in ("", "0"))
    assert enabled(Args(), Tty()) is False


def test_report_dash_puts_the_json_alone_on_stdout(capsys):
    import json

    assert main(["record", "--operator", "hold", "--duration", "0.1", "--report", "-"]) == 0
    cap = capsys.readouterr()
    rep = json.loads(cap.out)
    assert rep["ok"] is True and rep["samples"] > 0
    assert "recorded" in cap.err  # the command's own lines went to stderr
