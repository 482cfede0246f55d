"""Compiled twin of ``robot_models.paint.deposit_boxes`` (Numba via :mod:`trainer.engine.jit`).

The same arithmetic per cell, as loops: (P1) with the incidence factor o_w/h (P2). Held equal
to the numpy model by ``tests/test_paint.py``; :func:`deposit` is None when compiled kernels
are off (``TR400_JIT=0`` or no Numba), and the numpy version runs.
"""
from __future__ import annotations

from trainer.engine import jit


def _deposit_boxes(film, cell, P, A, weight, i0, i1, j0, j1, tan2, gain, beta):
    c1 = 1.0 + 1.0 / tan2
    it2 = 1.0 / tan2
    for k in range(P.shape[0]):
        px, py, pz = P[k, 0], P[k, 1], P[k, 2]
        ax, ay, az = A[k, 0], A[k, 1], A[k, 2]
        g = gain / tan2 * weight[k] * pz
        for i in range(i0[k], i1[k]):
            dv = (i + 0.5) * cell - py
            hv = ay * dv - az * pz
            rv = dv * dv + pz * pz
            inside = False
            for j in range(j0[k], j1[k]):
                du = (j + 0.5) * cell - px
                h = ax * du + hv
                if h <= 0.0:
                    if inside:
                        break
                    continue
                ih = 1.0 / h
                ih2 = ih * ih
                x = c1 - (du * du + rv) * ih2 * it2
                if x <= 0.0:
                    if inside:  # the footprint is convex: a row leaves it once
                        break
                    continue
                inside = True
                if beta == 1.0:
                    s = 1.0
                elif beta == 2.0:
                    s = x
                else:
                    s = x ** (beta - 1.0)
                film[i, j] += s * g * ih2 * ih


deposit = jit.njit(_deposit_boxes) if jit.enabled() else None
