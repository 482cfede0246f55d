"""Joint path of a program: 5-DOF inverse kinematics per sample, continuous, within the limits.

For every desired tool-tip pose P_k (frames.py) the joint angles θ_k that put the tool point
on P_k's origin and the tool axis along P_k's z axis (roll free; 5 joints). Continuity from
sample to sample (the nearest branch) comes from warm starts:

1. a sequential plain-float Newton pass (ik.ScalarIK) over a subset of the samples (every
   ``stride``-th, and closer where the tool moves fast), each started from the previous
   solution — the first from ``start`` (the robot's present joint angles, default home);
2. every sample is started from the subset's solutions interpolated to it and polished by
   a batched Newton (ik.solve_batch, 1–3 iterations where the interpolation is good).

Then every sample is checked — converged (else: out of reach), within the joint limits
(TR400Params.theta_min/max), away from the singularities of (A1.5) and (A1.13) (the margins
of ``tr400.SINGULAR_*``), and no joint jumps more than ``max_step`` between neighbours (a
branch change). All problems are collected and raised together *before* anything moves, as
:class:`UnplayableSamplesError` (a PlaybackError, CLI exit 3) naming the samples.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_models import tr400

from trainer.errors import PlaybackError
from trainer.playback import ik


class UnplayableSamplesError(PlaybackError):
    """Samples that cannot be played back; ``samples`` lists their indices, ``problems`` the reasons
    as (reason, [indices]) pairs."""

    def __init__(self, message: str, samples: list[int], problems: list[tuple[str, list[int]]]):
        super().__init__(message)
        self.samples = samples
        self.problems = problems


def compress_ranges(indices) -> str:
    """'3, 7–9, 12' from [3, 7, 8, 9, 12]."""
    idx = sorted(set(int(i) for i in indices))
    parts = []
    i = 0
    while i < len(idx):
        j = i
        while j + 1 < len(idx) and idx[j + 1] == idx[j] + 1:
            j += 1
        parts.append(str(idx[i]) if i == j else f"{idx[i]}–{idx[j]}")
        i = j + 1
    return ", ".join(parts)


@dataclass
class JointPath:
    """θ (N, 5) rad for the N samples; ``residual`` (N,) of the IK (m / rad); ``ik_s`` wall time."""

    theta: np.ndarray
    residual: np.ndarray
    ik_s: float = 0.0


def _subset(pt: np.ndarray, zt: np.ndarray, stride: int, step_m: float) -> np.ndarray:
    n = len(pt)
    d = np.zeros(n)
    if n > 1:
        seg = np.linalg.norm(np.diff(pt, axis=0), axis=1) + 0.3 * np.linalg.norm(np.diff(zt, axis=0), axis=1)
        d[1:] = np.cumsum(seg)
    cell = np.floor(d / step_m)
    sel = np.zeros(n, dtype=bool)
    sel[::stride] = True
    sel[1:] |= cell[1:] != cell[:-1]
    sel[0] = sel[-1] = True
    return np.flatnonzero(sel)


def _solve_subset(sub: np.ndarray, pt: np.ndarray, zt: np.ndarray, sik: ik.ScalarIK,
                  guess0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """θ (len(sub), 5) and converged (len(sub),) bool at the samples ``sub`` of the tool points
    ``pt`` and axes ``zt``, in order, each warm-started from the last solutions (extrapolated
    linearly), the first from ``guess0``."""
    sub_theta = np.empty((len(sub), 5))
    sub_ok = np.zeros(len(sub), dtype=bool)
    prev = list(guess0)
    last = None  # (index, θ) of the solution before prev: linear extrapolation of the warm start
    kprev = None
    for j, k in enumerate(sub):
        g = prev
        if last is not None:
            f = (k - kprev) / (kprev - last[0])
            g = [a + f * (a - b) for a, b in zip(prev, last[1])]
        th, ok, _ = sik.solve(g, tuple(pt[k]), tuple(zt[k]), tol=1e-7, max_iter=12 if j else 40)
        if not ok and last is not None:  # extrapolation overshot: plain warm start
            th, ok, _ = sik.solve(prev, tuple(pt[k]), tuple(zt[k]), tol=1e-7, max_iter=12)
        sub_ok[j] = ok
        if ok:
            sub_theta[j] = th
            last = (kprev, prev) if kprev is not None else None
            prev, kprev = th, k
        else:
            last = None
    return sub_theta, sub_ok


def solve_joint_path(P: np.ndarray, W: np.ndarray, arm: tr400.TR400Params | None = None,
                     start=None, stride: int = 40, subset_step_m: float = 0.15, max_step: float = 0.1,
                     tol: float = 1e-10) -> JointPath:
    """θ_k for the tool-tip poses P (N, 4, 4) (base frame, m); W = M'·F' (4×4, frame 5 → tool).

    ``start``: joint angles (rad) the first sample is reached from (default home);
    ``max_step``: rad, the largest joint change between neighbouring samples that still counts
    as one continuous branch. Raises :class:`UnplayableSamplesError` listing every sample that is
    out of reach, beyond a joint limit, at a singularity or on a jump.
    """
    import time

    t0 = time.perf_counter()
    arm = arm or tr400.DEFAULT
    P = np.asarray(P, dtype=float)
    n = P.shape[0]
    if n == 0:
        raise PlaybackError("the program has no samples")
    pt = P[:, :3, 3]
    zt = P[:, :3, 2] / np.linalg.norm(P[:, :3, 2], axis=1)[:, None]
    guess0 = np.asarray(tr400.home_theta(arm) if start is None else start, dtype=float)

    # 1. sequential warm-started pass over a subset
    sub = _subset(pt, zt, stride, subset_step_m)
    sub_theta, sub_ok = _solve_subset(sub, pt, zt, ik.ScalarIK(W, arm), guess0)
    # 2. interpolate the subset's solutions to every sample, polish all at once
    if sub_ok.any():
        good = sub[sub_ok]
        guess = np.stack([np.interp(np.arange(n), good, sub_theta[sub_ok, i]) for i in range(5)], axis=1)
    else:
        guess = np.tile(guess0, (n, 1))
    theta, conv, res = ik.solve_batch(guess, pt, zt, W, arm, tol=tol, max_iter=15)
    ik_s = time.perf_counter() - t0

    problems = check_joint_path(theta, conv, arm, max_step)
    if problems:
        bad = sorted(set(i for _, idx in problems for i in idx))
        lines = [f"{len(bad)} of {n} samples cannot be played back (nothing has moved):"]
        lines += [f"  samples {compress_ranges(idx)}: {why}" for why, idx in problems]
        raise UnplayableSamplesError("\n".join(lines), bad, problems)
    return JointPath(theta=theta, residual=res, ik_s=ik_s)


def check_joint_path(theta: np.ndarray, converged: np.ndarray, arm: tr400.TR400Params,
                     max_step: float) -> list[tuple[str, list[int]]]:
    """Every problem of a joint path as (reason, sample indices); empty if it can be played."""
    problems: list[tuple[str, list[int]]] = []
    out = np.flatnonzero(~converged)
    if out.size:
        problems.append(("out of reach: no joint angles put the tool point and axis there "
                         "(inverse kinematics does not converge)", out.tolist()))
    ok = converged
    lo, hi = np.asarray(arm.theta_min), np.asarray(arm.theta_max)
    for j in range(5):
        below = np.flatnonzero(ok & (theta[:, j] < lo[j]))
        above = np.flatnonzero(ok & (theta[:, j] > hi[j]))
        if below.size:
            problems.append((f"beyond the lower limit of θ{j + 1} ({lo[j]:.3f} rad; needs down to "
                             f"{theta[below, j].min():.3f})", below.tolist()))
        if above.size:
            problems.append((f"beyond the upper limit of θ{j + 1} ({hi[j]:.3f} rad; needs up to "
                             f"{theta[above, j].max():.3f})", above.tolist()))
    reach = arm.a2 * np.sin(theta[:, 1]) + arm.a3 * np.cos(theta[:, 2])
    c23 = np.cos(theta[:, 1] - theta[:, 2])
    c5 = np.cos(theta[:, 4])
    for name, val, lim, why in (
        ("reach", reach, tr400.SINGULAR_REACH_M, "reach singularity: wrist on the base axis, |a2 sin θ2 + a3 cos θ3| < {:.3g} m (A1.5)"),
        ("elbow", c23, tr400.SINGULAR_ELBOW, "elbow singularity: links 2 and 3 aligned, |cos(θ2 − θ3)| < {:.3g} (A1.5)"),
        ("wrist", c5, tr400.SINGULAR_WRIST, "wrist singularity: axis 4 along the tool axis, |cos θ5| < {:.3g} (A1.13)"),
    ):
        idx = np.flatnonzero(ok & (np.abs(val) < lim))
        if idx.size:
            problems.append((why.format(lim), idx.tolist()))
    if len(theta) > 1:
        both = ok[1:] & ok[:-1]
        jump = np.max(np.abs(np.diff(theta, axis=0)), axis=1)
        idx = np.flatnonzero(both & (jump > max_step)) + 1
        if idx.size:
            problems.append((f"joint jump of more than {max_step:.3g} rad from the previous sample "
                             f"(a change of branch, up to {jump[idx - 1].max():.3g} rad)", idx.tolist()))
    return problems


def tool_error(theta: np.ndarray, P: np.ndarray, W: np.ndarray, arm: tr400.TR400Params) -> tuple[np.ndarray, np.ndarray]:
    """(position error (N,) m, axis angle error (N,) rad) of the tool tip at θ against P."""
    p, _, _, z, _ = ik.tool_frames(theta, W, arm)
    zt = P[:, :3, 2]
    dp = np.linalg.norm(p - P[:, :3, 3], axis=1)
    zt = zt / np.linalg.norm(zt, axis=1)[:, None]
    return dp, np.arctan2(np.linalg.norm(np.cross(z, zt), axis=1), np.einsum("ij,ij->i", z, zt))


__all__ = ["JointPath", "UnplayableSamplesError", "solve_joint_path", "check_joint_path",
           "compress_ranges", "tool_error"]
