"""Load (or compile) the per-step models' compiled functions before the first run.

A 20 ms record run on the default configuration calls every compiled function with the types a
real run uses, so their loading (from Numba's disk cache, or compiling when it is cold) is part
of setting up, not of a run and its real-time factor. A no-op when compiled code is off
(:mod:`robot_models._jit`).
"""
from __future__ import annotations

from robot_models._jit import enabled

from trainer.config import make_config
from trainer.record.operators import make_operator
from trainer.record.run import build_record_session

_warm = False


def warm_up() -> None:
    """The 20 ms record run, once per process; a no-op when compiled code is off."""
    global _warm
    if _warm or not enabled():
        return
    _warm = True
    s = build_record_session(make_config(), make_operator("zigzag"))
    try:
        s.run(0.02)
    finally:
        s.close()
