"""``process`` timing: the recorded speed wherever the gun is on, time-optimal wherever it is off.

The film a stroke leaves is inversely proportional to its speed (``robot_models.paint``), so a
painting program must keep its recorded speed while it sprays; approach, turns and pauses
(gun off) may run as fast as the limits allow. On toppra's grid over the path parameter
s = recorded time − t₀ (``trainer.playback.prepare``) this is an upper bound on the path speed
per gridpoint (:func:`path_speed_bound`):

    ṡmax(s_i) = 1          if the gun is on anywhere in [s_{i−1}, s_{i+1}]
    ṡmax(s_i) = ``cap``    otherwise (``retime.SD_CAP``, the optimal timing's own bound)

(the neighbouring steps count, so that no grid step that sprays even in part runs faster than
recorded). The limits still bind: where they force the gun-on motion below ṡ = 1,
:func:`slowed_stretches` reports each stretch with its time, factor and the film it costs
(a stretch at ṡ carries 1/ṡ of the film there). A program without a trigger plays as
``recorded`` (issue 13): :func:`path_speed_bound` is then 1 everywhere.
"""
from __future__ import annotations

import numpy as np


def spray_on_intervals(program) -> np.ndarray:
    """(k, 2) intervals [s0, s1] of path parameter (s of recorded time from the first sample)
    where the gun sprays: the trigger is held from each sample to the next."""
    t = np.asarray(program.t, dtype=float)
    s = t - t[0]
    if program.spray is None:
        return np.array([[0.0, s[-1]]])
    on = np.asarray(program.spray, dtype=float)[:-1] > 0
    if not on.any():
        return np.zeros((0, 2))
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return np.column_stack([s[starts], s[ends]])


def path_speed_bound(gridpoints, program, cap: float) -> np.ndarray:
    """ṡmax (G,) at ``gridpoints`` (G,) (s, increasing): 1 where the gun is on within the
    neighbouring grid steps, ``cap`` elsewhere (see the module docstring)."""
    g = np.asarray(gridpoints, dtype=float)
    if program.spray is None:
        return np.ones(len(g))
    iv = spray_on_intervals(program)
    lo = np.concatenate([[g[0]], g[:-1]])
    hi = np.concatenate([g[1:], [g[-1]]])
    # interval [a, b] overlaps [lo, hi] ⇔ a ≤ hi and b ≥ lo
    on = np.zeros(len(g), dtype=bool)
    for a, b in iv:
        on |= (a <= hi) & (b >= lo)
    return np.where(on, 1.0, float(cap))


def gun_on_at(s, program) -> np.ndarray:
    """Boolean: the gun sprays at path positions s (the trigger held from each sample)."""
    s = np.asarray(s, dtype=float)
    if program.spray is None:
        return np.ones(s.shape, dtype=bool)
    t = np.asarray(program.t, dtype=float) - float(program.t[0])
    i = np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 1)
    return np.asarray(program.spray, dtype=float)[i] > 0


def slowed_stretches(s_grid, sd_grid, program, tol: float = 0.01) -> list[dict]:
    """The gun-on stretches where the path speed is below the recorded one (ṡ < 1 − tol).

    ``s_grid``, ``sd_grid`` (G,): the timing's grid and path speeds (``JointTrajectory``).
    Each stretch: ``start_s`` / ``end_s`` its recorded times (s from the first sample),
    ``duration_s`` how long it now takes, ``factor`` the lowest ṡ there, ``film_gain`` the
    relative extra film over the stretch (mean of 1/ṡ − 1 over its recorded time).
    """
    s = np.asarray(s_grid, dtype=float)
    sd = np.asarray(sd_grid, dtype=float)
    slow = gun_on_at(s, program) & (sd < 1.0 - tol) & (sd > 0)
    out = []
    if not slow.any():
        return out
    edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
    for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
        seg = slice(a, b)
        ss, vv = s[seg], sd[seg]
        if len(ss) > 1:
            ds = np.diff(ss)
            dt = 2.0 * ds / (vv[1:] + vv[:-1])
            recorded, now = float(ss[-1] - ss[0]), float(dt.sum())
        else:
            recorded, now = 0.0, 0.0
        out.append({"start_s": float(ss[0]), "end_s": float(ss[-1]), "duration_s": now,
                    "factor": float(vv.min()),
                    "film_gain": (now / recorded - 1.0) if recorded > 0 else float(1.0 / vv.min() - 1.0)})
    return out
