"""The headless engine: simulation, control, record, playback, files and CLI. Never imports Qt."""
import os as _os

# The engine's matrices are tiny (3×3 to 6×6; the fits at start-up are a few hundred rows):
# BLAS threads never speed them up, but OpenBLAS's idle workers spin for a while after each
# call and take a second core from a parallel run (measured: one record run used ~1.3 cores,
# and 2 jobs of a sweep gave 1.07× the throughput of 1 job; with one BLAS thread, 1.97×).
# Only a default: an explicit setting wins, and it works if numpy is not imported yet.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
