"""The one place that decides whether the per-step models run compiled (Numba) or as Python.

Each per-step equation of ``robot_models/`` (the servo step of :mod:`robot_models.hydraulics`,
the record chain of :mod:`robot_models.sensor`, the spray deposition of :mod:`robot_models.paint`)
is written once, as a pure function over floats, tuples and flat float containers (the
deposition: numpy arrays, looped over with :func:`cells`), and decorated with :func:`jit`. The function is compiled
(``numba.njit(cache=True)``) when

- Numba can be imported, and
- the environment variable ``TR400_JIT`` is not ``0`` (``TR400_JIT=0`` runs the same source
  as Python: for debugging, or on a machine without a Numba wheel);

otherwise :func:`jit` hands the function back as it is (the pattern of poliastro's
``core/_jit.py``). The decision is taken once, when this module is imported.

A kernel over a grid of cells (the deposition) is written once as loops over its cells with
:func:`cells`: compiled, the loops run cell by cell (what Numba vectorises); interpreted, each
loop runs once with its whole run of cells as a slice, so that the same body runs as numpy
array expressions over the block (:func:`column` orients a per-row array for that).

State and parameter containers handed to those functions are numpy arrays when compiled and
lists when interpreted (:func:`vector`, :func:`table`): plain Python indexes lists several
times faster than arrays, and Numba takes arrays only. Compiled code is cached on disk
(``cache=True``), so only the first process on a machine pays the compile time.
"""
from __future__ import annotations

import os

import numpy as np


def _decide() -> bool:
    if os.environ.get("TR400_JIT", "1").strip() == "0":
        return False
    try:
        import numba  # noqa: F401
    except Exception:  # no wheel for this platform, or a broken install: run the models as Python
        return False
    return True


#: Whether the per-step models are compiled (fixed for the process).
ENABLED = _decide()


def enabled() -> bool:
    """Whether the per-step models run compiled (Numba importable and ``TR400_JIT`` is not 0)."""
    return ENABLED


def jit(fn=None, *, error_model: str = "python", inline: str = "never"):
    """``numba.njit(cache=True)`` on ``fn`` if :data:`ENABLED`, else ``fn`` itself (the same source
    then runs as Python). ``@jit(error_model="numpy")`` for a kernel whose divisors cannot be zero:
    Python's zero-division check in every division keeps LLVM from vectorising a loop.
    ``@jit(inline="always")`` for a small piece of the compiled periods, called only from compiled
    code: its source is typed into each caller, not compiled on its own (each compiled function
    costs a fixed part of a cold start's compile time)."""
    if fn is None:
        return lambda f: jit(f, error_model=error_model, inline=inline)
    if not ENABLED:
        return fn
    import numba

    return numba.njit(cache=True, nogil=True, error_model=error_model, inline=inline)(fn)


def cells(start, stop):
    """The cells ``start`` … ``stop`` − 1 along one axis of a grid, for ``for i in cells(a, b)``
    in a kernel written once: in Python one pass with ``i`` the slice of them all (the body then
    works on the whole block as array expressions); compiled (:func:`jit`), each index in turn,
    unsigned (no negative-index wrap-around in the loop, which keeps it vectorisable)."""
    return (slice(int(start), int(stop)),)


def column(values: np.ndarray) -> np.ndarray:
    """Per-row values (n,) of a grid for a :func:`cells` kernel: in Python a column (n, 1), so
    that ``values[i]`` broadcasts against a row's values; compiled, as they are (one row each)."""
    return np.asarray(values).reshape(-1, 1)


if ENABLED:
    from numba.extending import overload

    @overload(cells)
    def _cells_compiled(start, stop):
        def impl(start, stop):
            return range(np.uint64(start), np.uint64(stop))
        return impl

    @overload(column)
    def _column_compiled(values):
        return lambda values: values


def vector(values) -> "np.ndarray | list":
    """A flat float container for the jitted functions: float64 array if compiled, list of floats if not."""
    if ENABLED:
        return np.array(values, dtype=float)
    return [float(v) for v in values]


def operand(values) -> "np.ndarray | list":
    """``values`` (a flat float sequence) in the form of :func:`vector`, without a copy where it is
    in that form already (an input the jitted function only reads)."""
    if ENABLED:
        return np.asarray(values, dtype=float)
    return values if type(values) is list else [float(v) for v in values]


def table(rows) -> "np.ndarray | list":
    """A 2-D float container (rows of constants): float64 array if compiled, list of tuples if not."""
    if ENABLED:
        return np.array(rows, dtype=float)
    return [tuple(float(v) for v in r) for r in rows]


def block(arr: np.ndarray) -> "np.ndarray | list":
    """A 2-D numpy block (e.g. drawn noise) in the form the jitted functions index fastest."""
    return arr if ENABLED else arr.tolist()


def floats(container, start: int, stop: int) -> list:
    """``container[start:stop]`` as a list of Python floats (from either form)."""
    part = container[start:stop]
    return part.tolist() if isinstance(part, np.ndarray) else part


def direct(fn, *args):
    """``fn`` (a :func:`jit` function) bound to the argument types of ``args``: the compiled entry
    point for them (``Dispatcher.compile``), which a call reaches without the dispatcher's per-call
    resolution of twenty-odd argument types (about a quarter of a small kernel's call, taken every
    physics step). Later calls must pass arguments of the same types — floats or ints where
    ``args`` has them, float64 C-contiguous arrays of the same dimensions (what :func:`vector`,
    :func:`table` and :func:`block` make): the entry point converts them without checking. Not
    compiled: ``fn`` itself."""
    if not ENABLED:
        return fn
    from numba import typeof

    return fn.compile(tuple(typeof(a) for a in args))


def run_child(args: list[str], jit: str | None = None, cwd=None, timeout: float | None = None):
    """``python args…`` in a fresh process, which takes the switch afresh: ``TR400_JIT`` removed
    from this process's environment (``jit=None``: compiled where Numba is) or set to ``jit``
    (``"0"``: interpreted). Returns the ``subprocess.CompletedProcess``, stdout and stderr
    captured as text; ``timeout`` in s."""
    import subprocess
    import sys

    env = dict(os.environ)
    env.pop("TR400_JIT", None)
    if jit is not None:
        env["TR400_JIT"] = jit
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


__all__ = ["ENABLED", "enabled", "jit", "cells", "column", "vector", "operand", "table", "block", "floats",
           "direct", "run_child"]
