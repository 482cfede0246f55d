"""The one place that decides whether the engine's per-step kernels are compiled (Numba).

The models in ``robot_models/`` are plain Python on floats and need only numpy/scipy. A few
engine kernels in ``trainer/`` (``servo_kernel``, the 1 ms servo step) have compiled twins,
written in the subset of Python that Numba compiles; each twin is held equal to the model it
mirrors by tests (``tests/test_servo_kernel.py``). Compiled kernels are used when

- Numba can be imported, and
- the environment variable ``TR400_JIT`` is not ``0`` (``TR400_JIT=0`` runs the pure-Python
  models everywhere: for debugging, or on a machine without a Numba wheel).

Compiled code is cached on disk (``cache=True``: next to the module, or Numba's user cache
when that is not writable), so only the first process on a machine pays the compile time.
"""
from __future__ import annotations

import os

_enabled: bool | None = None


def enabled() -> bool:
    """Whether compiled kernels are in use (Numba importable and ``TR400_JIT`` is not 0)."""
    global _enabled
    if _enabled is None:
        if os.environ.get("TR400_JIT", "1").strip() == "0":
            _enabled = False
        else:
            try:
                import numba  # noqa: F401
            except Exception:  # no wheel for this platform, or a broken install: run the models as Python
                _enabled = False
            else:
                _enabled = True
    return _enabled


def njit(fn):
    """``numba.njit(cache=True)`` on ``fn`` if compiled kernels are :func:`enabled`, else ``fn``
    itself (the same source then runs as Python)."""
    if not enabled():
        return fn
    import numba

    return numba.njit(cache=True, nogil=True)(fn)


_warm = False


def warm_up() -> None:
    """Compile (or load from the disk cache) every compiled kernel now: a 20 ms record run on the
    default configuration. Once per process; a no-op when compiled kernels are off.

    The engine calls this when it builds a session that will use the kernels, so that their
    loading (≈ 0.4 s per process from the cache, seconds when cold) is part of setting up, not of
    the run and its real-time factor."""
    global _warm
    if _warm or not enabled():
        return
    _warm = True  # (before the run below, whose own session asks again)
    from trainer.config import make_config
    from trainer.record.operators import make_operator
    from trainer.record.run import build_record_session

    s = build_record_session(make_config(), make_operator("zigzag"))
    try:
        s.run(0.02)
    finally:
        s.close()


def warm_up_in_background():
    """Start :func:`warm_up` in a separate, quiet process and return it (``subprocess.Popen``), or
    None when compiled kernels are off. On a machine whose disk cache is cold the first compile
    takes seconds; done at the application's start, in its own process, it neither holds the
    window's interpreter nor delays the first run (which then loads the cache, ~0.2 s)."""
    if not enabled():
        return None
    import subprocess
    import sys

    try:
        return subprocess.Popen([sys.executable, "-c", "from trainer.engine.jit import warm_up; warm_up()"],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    except OSError:  # no way to start a process: the first run compiles in-process instead
        return None
