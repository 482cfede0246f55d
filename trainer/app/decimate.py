"""Peak decimation of plot data (Qt-free): keep each bin's minimum and maximum.

A plot a few hundred pixels wide cannot show more than two values per pixel column; drawing
the (min, max) of each bin shows every peak (nothing a fault would produce is hidden) at a
fixed cost, whatever the window length.
"""
from __future__ import annotations

import numpy as np


def peak_decimate(t: np.ndarray, y: np.ndarray, bins: int = 400):
    """(t', y') with at most 2·bins rows: per bin of consecutive rows, its min then its max.

    ``t``: (n,) s; ``y``: (n,) or (n, k) (each column decimated on its own, the time of a
    bin's two points is the bin's first and last time). Shorter input is returned unchanged.
    """
    t = np.asarray(t)
    y = np.asarray(y)
    n = len(t)
    if n <= 2 * bins:
        return t, y
    b = int(np.ceil(n / bins))
    m = n // b  # whole bins; the tail (n − m·b rows) is kept as is
    yy = y[: m * b].reshape((m, b) + y.shape[1:])
    lo, hi = yy.min(axis=1), yy.max(axis=1)
    ty = np.empty((2 * m,) + y.shape[1:], dtype=y.dtype)
    ty[0::2], ty[1::2] = lo, hi
    tt = np.empty(2 * m, dtype=t.dtype)
    tb = t[: m * b].reshape(m, b)
    tt[0::2], tt[1::2] = tb[:, 0], tb[:, -1]
    return np.concatenate([tt, t[m * b:]]), np.concatenate([ty, y[m * b:]])
