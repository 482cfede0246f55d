"""``process`` timing: the recorded speed wherever the gun is on, time-optimal wherever it is off.

The film a stroke leaves is inversely proportional to its speed (``robot_models.paint``), so a
painting program must keep its recorded speed while it sprays; approach, turns and pauses
(gun off) may run as fast as the limits allow. On toppra's grid over the path parameter
s = recorded time − t₀ (``trainer.playback.prepare``) this is an upper bound on the path speed
per gridpoint (:func:`path_speed_bound`, the ``process`` entry of ``retime.SPEED_CAPS``):

    ṡmax(s_i) = 1          if the gun is on anywhere in [s_{i−1}, s_{i+1}]
    ṡmax(s_i) = ``cap``    otherwise (``retime.SD_CAP``, the optimal timing's own bound)

(the neighbouring steps count, so that no grid step that sprays even in part runs faster than
recorded). The limits still bind: where they force the gun-on motion below ṡ = 1 the stretch is
reported (``retime.slowed_stretches``: time, factor, time lost) with the film it costs,
:func:`film_gain` (a stretch at ṡ < 1 carries 1/ṡ of the film there). A program without a
trigger plays as ``recorded`` (issue 13): the bound is then 1 everywhere.
"""
from __future__ import annotations

import numpy as np


def spray_on_intervals(program) -> np.ndarray | None:
    """(k, 2) intervals [s0, s1] of path parameter (s of recorded time from the first sample)
    where the gun sprays, the trigger held from each sample to the next; None without a trigger."""
    if program.spray is None:
        return None
    t = np.asarray(program.t, dtype=float)
    s = t - t[0]
    on = np.asarray(program.spray, dtype=float)[:-1] > 0
    if not on.any():
        return np.zeros((0, 2))
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return np.column_stack([s[starts], s[ends]])


def path_speed_bound(gridpoints, intervals, cap: float) -> np.ndarray:
    """ṡmax (G,) at ``gridpoints`` (G,) (s, increasing): 1 where the gun is on (``intervals``,
    (k, 2) from :func:`spray_on_intervals`) within the neighbouring grid steps, ``cap``
    elsewhere; 1 everywhere when ``intervals`` is None (no trigger: the recorded timing)."""
    g = np.asarray(gridpoints, dtype=float)
    if intervals is None:
        return np.ones(len(g))
    lo = np.concatenate([g[:1], g[:-1]])
    hi = np.concatenate([g[1:], g[-1:]])
    on = np.zeros(len(g), dtype=bool)
    for a, b in np.asarray(intervals, dtype=float).reshape(-1, 2):
        on |= (a <= hi) & (b >= lo)  # [a, b] overlaps [lo, hi]
    return np.where(on, 1.0, float(cap))


def film_gain(stretch: dict) -> float:
    """The extra film (relative) over a slowed gun-on stretch of ``retime.slowed_stretches``:
    the time it now takes over its recorded time, minus 1."""
    recorded = float(stretch["end_s"]) - float(stretch["start_s"])
    return float(stretch["lost_s"]) / recorded if recorded > 0 else 0.0
