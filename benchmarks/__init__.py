"""Benchmarks of issue 8 (see each module). Importing ``trainer`` first sets one BLAS thread
(trainer/__init__.py), before any benchmark imports numpy."""
import trainer  # noqa: F401
