"""The engine's view of the compiled/interpreted switch: :mod:`robot_models._jit`, the one place
that decides it (``TR400_JIT=0`` or no Numba: the per-step models run as Python).

The warm-up that loads the compiled functions ahead of a run lives above the engine, in
:mod:`trainer.record.warmup`: it builds a record session, which the engine must not import.
"""
from __future__ import annotations

from robot_models._jit import enabled, jit

__all__ = ["enabled", "jit"]
