"""The compiled/interpreted switch (robot_models/_jit.py): TR400_JIT=0 runs the same functions as
Python, with the same results; and the engine's results do not move (telemetry fingerprints)."""
from __future__ import annotations

import os
import subprocess
import sys

import numba  # noqa: F401  (declared dependency: a broken install fails, it does not skip)
import pytest

from robot_models import _jit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: sha256 (first 16 hex digits) of the telemetry and recorded samples of a 1.5 s zigzag record
#: run, and of the telemetry and executed samples of its playback in a new frame, on the default
#: configuration. Both computed by main's engine (its per-step twins, before the models were
#: written once; the playback one after main's playback rework), and equal here: a change to
#: the models' numbers shows up here first. A deliberate change to the numbers updates them.
RECORD_FINGERPRINT = "d2b246e765622332"
PLAYBACK_FINGERPRINT = "af8e903757170512"

PROBE = """
import hashlib
import numpy as np
from robot_models import _jit
from trainer.config import make_config
from trainer.playback import frame_from_flag, plan_playback
from trainer.playback.run import playback_run
from trainer.record.operators import make_operator
from trainer.record.run import build_record_session

def digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()[:16]

cfg = make_config()
s = build_record_session(cfg, make_operator("zigzag"))
try:
    r = s.run(1.5)
finally:
    s.close()
# timing pinned: the default for a program with a trigger became `process` (issue 19), a change of
# timing, not of the engine's numbers
plan = plan_playback(r.program, frame=frame_from_flag("0.05,0,-0.05,0,5,0"), timing="recorded", arm=cfg.arm,
                     hydraulics=cfg.hydraulics)
p = playback_run(cfg, plan)
print(_jit.ENABLED, digest(r.telemetry.snapshot().data, r.program.position, r.program.joints),
      digest(p.telemetry.snapshot().data, p.program.position))
"""


def _probe(env_jit: str | None) -> list[str]:
    out = _jit.run_child(["-c", PROBE], jit=env_jit, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


@pytest.mark.parametrize("env_jit, compiled", [(None, "True"), ("0", "False")])
def test_record_and_playback_runs_keep_their_fingerprints_compiled_or_not(env_jit, compiled):
    assert _probe(env_jit) == [compiled, RECORD_FINGERPRINT, PLAYBACK_FINGERPRINT]


def test_jit_hands_back_the_function_itself_when_off():
    code = ("from robot_models import _jit\n"
            "def f(x):\n    return 2.0 * x\n"
            "assert not _jit.enabled() and _jit.jit(f) is f and _jit.vector([1, 2]) == [1.0, 2.0]\n"
            "from trainer.record import warmup\n"
            "warmup.warm_up()\n")
    out = _jit.run_child(["-c", code], jit="0", cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr


def test_a_bound_call_is_the_compiled_function_for_its_argument_types_and_the_function_when_off():
    """robot_models._jit.direct: compiled, the entry point for the example arguments' types — the
    dispatcher's own answers, and a call with other types is refused, not misread; off, the
    function itself."""
    code = ("import numpy as np\n"
            "from robot_models import _jit\n"
            "from trainer.engine.safety import implausible_reading as f\n"
            "R = _jit.vector([1.0, 2.0, 3.0, 9.0, 1.0, 2.0, 0.0])\n"
            "g = _jit.direct(f, R, 0, 0.0, 5.0)\n"
            "if _jit.enabled():\n"
            "    assert g is not f and [g(R, o, 0.0, 5.0) for o in (0, 1)] == [f(R, o, 0.0, 5.0) for o in (0, 1)] == [3, 2]\n"
            "    try:\n        g('x', 0, 0.0, 5.0)\n    except TypeError:\n        pass\n"
            "    else:\n        raise AssertionError('a string taken for an array')\n"
            "else:\n"
            "    assert g is f\n"
            "print('ok')\n")
    for env in (None, "0"):
        out = _jit.run_child(["-c", code], jit=env, cwd=ROOT, timeout=120)
        assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr


def test_the_switch_does_not_import_the_record_run():
    """trainer.engine.jit is the engine's on/off switch: importing it loads no record-run wiring."""
    code = ("import sys; import trainer.engine.jit\n"
            "bad = [m for m in sys.modules if m.startswith(('trainer.record', 'trainer.playback', 'trainer.cli'))]\n"
            "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_a_cells_loop_runs_once_over_the_block_in_python_and_cell_by_cell_compiled():
    """robot_models._jit.cells: one source, a block of array expressions in Python and a loop
    over each cell when compiled; the same sums either way."""
    import numpy as np

    from robot_models import _jit

    def weighted(a):
        rows = _jit.column(np.arange(a.shape[0]) + 1.0)
        out = np.zeros(a.shape)
        for i in _jit.cells(1, a.shape[0]):
            for j in _jit.cells(2, a.shape[1] - 1):
                out[i, j] += rows[i] * a[i, j]
        return out

    a = np.arange(30.0).reshape(5, 6)
    expected = np.zeros((5, 6))
    expected[1:, 2:5] = (np.arange(1, 5) + 1.0)[:, None] * a[1:, 2:5]
    assert list(_jit.cells(1, 4)) == [slice(1, 4)]
    np.testing.assert_array_equal(weighted(a), expected)
    if _jit.enabled():
        import numba

        np.testing.assert_array_equal(numba.njit(weighted)(a), expected)
