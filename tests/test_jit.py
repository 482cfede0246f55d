"""The switch for compiled kernels (trainer/jit.py): TR400_JIT=0 runs the models as Python."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

PROBE = ("from trainer.engine import jit; from trainer.config import make_config; "
         "from trainer.record.operators import make_operator; from trainer.record.run import build_record_session; "
         "s = build_record_session(make_config(), make_operator('zigzag')); r = s.run(0.05); "
         "print(jit.enabled(), s._fast is not None, s.reference.compiled, r.report['max_radial_deviation_m'])")


def _probe(env_jit: str | None) -> list[str]:
    env = dict(os.environ)
    env.pop("TR400_JIT", None)
    if env_jit is not None:
        env["TR400_JIT"] = env_jit
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_tr400_jit_0_runs_the_python_models_with_the_same_result():
    pytest.importorskip("numba")
    on, off = _probe(None), _probe("0")
    assert on[:3] == ["True", "True", "True"]
    assert off[:3] == ["False", "False", "False"]
    assert on[3] == off[3]  # the same run, to the last digit printed


def test_njit_hands_back_the_function_itself_when_off(monkeypatch):
    from trainer.engine import jit

    monkeypatch.setattr(jit, "_enabled", False)

    def f(x):
        return 2.0 * x

    assert jit.njit(f) is f
    assert jit.warm_up_in_background() is None
    jit.warm_up()  # a no-op


def test_the_background_warm_up_compiles_in_its_own_process():
    pytest.importorskip("numba")
    from trainer.engine import jit

    if not jit.enabled():
        pytest.skip("compiled kernels are off here")
    p = jit.warm_up_in_background()
    assert p is not None and p.pid != os.getpid()
    assert p.wait(timeout=300) == 0
