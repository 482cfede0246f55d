"""The nearest point of a fixed set to each of a batch of query points: an exact search in a grid.

Playback measures every executed tool point against the desired path (its nearest point of the
densified path, :class:`trainer.playback.run.TrajectoryTracking`). The points are binned once into
a uniform grid of cubic cells; a query searches the cells in rings of growing Chebyshev radius
around its own cell and stops once no unsearched cell can hold a nearer point than the nearest
found: the answer is the exact nearest point (as a k-d tree's), with ties to the lowest index.
The search touches a few cells near the path instead of a tree's nodes, which matters in the
loop, where PyBullet's step leaves the caches cold between two batches.
"""
from __future__ import annotations

import math

import numpy as np

from robot_models import _jit
from robot_models._jit import jit

#: cells along the grid's longest side (the rest in proportion)
CELLS_ALONG = 40


@jit
def _gap(x, c, r, n, lo, h):
    """How far an unsearched cell can be along one axis: from ``x`` to the faces of the searched
    block of cells c − r … c + r that lie inside the grid's n cells (inf: none does)."""
    g = math.inf
    if c - r > 0:
        g = x - (lo + (c - r) * h)
    if c + r < n - 1:
        g = min(g, lo + (c + r + 1) * h - x)
    return g


@jit
def nearest_points(P, lo, h, dims, order, starts, X, D, I):
    """For each row of ``X`` (n, 3; m) the nearest row of ``P`` (N, 3): its distance into ``D``
    (m) and its index into ``I``. ``lo`` (3), ``h``: the grid's corner and cell size (m),
    ``dims`` (3): its cells per axis; ``order``: P's indices sorted by cell, ``starts`` (cells
    + 1): where each cell's run of ``order`` begins (:class:`PointGrid`)."""
    n0, n1, n2 = dims[0], dims[1], dims[2]
    for q in range(len(X)):
        xq = X[q]
        x0, x1, x2 = xq[0], xq[1], xq[2]
        c0 = min(max(int(math.floor((x0 - lo[0]) / h)), 0), n0 - 1)
        c1 = min(max(int(math.floor((x1 - lo[1]) / h)), 0), n1 - 1)
        c2 = min(max(int(math.floor((x2 - lo[2]) / h)), 0), n2 - 1)
        best, bi, r = math.inf, -1, 0
        while True:
            for a in range(max(c0 - r, 0), min(c0 + r, n0 - 1) + 1):
                for b in range(max(c1 - r, 0), min(c1 + r, n1 - 1) + 1):
                    for c in range(max(c2 - r, 0), min(c2 + r, n2 - 1) + 1):
                        if abs(a - c0) != r and abs(b - c1) != r and abs(c - c2) != r:
                            continue  # (inside ring r: searched in an earlier ring)
                        cell = (a * n1 + b) * n2 + c
                        for m in range(starts[cell], starts[cell + 1]):
                            j = order[m]
                            pj = P[j]
                            d0, d1, d2 = x0 - pj[0], x1 - pj[1], x2 - pj[2]
                            s = d0 * d0 + d1 * d1 + d2 * d2
                            if s < best or (s == best and j < bi):
                                best, bi = s, j
            # the nearest an unsearched cell can be
            g = min(_gap(x0, c0, r, n0, lo[0], h), _gap(x1, c1, r, n1, lo[1], h), _gap(x2, c2, r, n2, lo[2], h))
            if g == math.inf or best < g * g:
                break
            r += 1
        D[q] = math.sqrt(best)
        I[q] = bi


class PointGrid:
    """A fixed point set (N, 3; m) binned for :func:`nearest_points`."""

    def __init__(self, points: np.ndarray, cells_along: int = CELLS_ALONG):
        P = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
        if not len(P):
            raise ValueError("a grid needs at least one point")
        lo = P.min(axis=0)
        extent = P.max(axis=0) - lo
        h = max(float(extent.max()) / cells_along, 1e-6)
        dims = np.maximum(np.floor(extent / h).astype(np.int64) + 1, 1)
        cell = np.minimum(((P - lo) / h).astype(np.int64), dims - 1)
        lin = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
        order = np.argsort(lin, kind="stable").astype(np.int64)
        starts = np.searchsorted(lin[order], np.arange(int(dims.prod()) + 1)).astype(np.int64)
        grid = (P, lo, h, dims, order, starts)
        # compiled: the arrays; interpreted: lists, which plain Python indexes faster
        self._grid = grid if _jit.ENABLED else tuple(a.tolist() if isinstance(a, np.ndarray) else a for a in grid)

    def query(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distances (n,) m, indices (n,)) of the nearest point to each row of ``X`` (n, 3)."""
        X = np.ascontiguousarray(X, dtype=float).reshape(-1, 3)
        n = len(X)
        if _jit.ENABLED:
            D, I = np.empty(n), np.empty(n, dtype=np.int64)
            nearest_points(*self._grid, X, D, I)
            return D, I
        D, I = [0.0] * n, [0] * n
        nearest_points(*self._grid, X.tolist(), D, I)
        return np.array(D), np.array(I, dtype=np.int64)


__all__ = ["PointGrid", "nearest_points", "CELLS_ALONG"]
