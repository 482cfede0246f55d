"""Path preparation before toppra: near-duplicates out, smoothing within a tolerance, the grid.

Input: the joint path θ_k (N, 5) rad at the recorded times t_k. The path parameter is the
recorded time, ``s = t − t_0`` (s), so that the recorded timing is simply ṡ = 1 and a pause in
the recording stays a stretch of s where the joints do not move.

1. **Near-duplicates.** A sample closer than ``dup_tol`` (rad, largest joint) in joint-space
   arc length to the previous kept one is dropped (an operator's pause, or sensor jitter while
   standing still). First and last samples are always kept.
2. **Smoothing.** A least-squares cubic B-spline θ(s) through the kept samples, with knots on
   sample times every ``knot_spacing_s`` to start with, refined (a knot added in the middle of
   each knot interval whose largest residual exceeds ``tol_rad``) until every sample is within
   ``tol_rad`` of the spline or the intervals cannot be split further. An interval whose RMS
   residual is below max(``tol_rad``/3, 1.5·σ) counts as fitted — what is left there is noise;
   σ is the samples' noise level, estimated from their second differences (median absolute
   deviation). The deviation this introduces is measured over *all* input samples (duplicates
   included): in rad (largest joint) and at the tool tip in m (forward kinematics of both); it
   includes the noise the smoothing removed. Noise shorter than the knot spacing is
   averaged out; the spline's breakpoints (knots) are the path's waypoints.
3. **Gridpoints.** Each knot interval is split in at least ``grid_factor`` equal steps
   (``grid_factor`` ≥ 2: at least twice as many gridpoints as waypoints, toppra's guidance), and
   more where toppra's own estimate ``0.5·|θ''|·Δs²`` of the interpolation error exceeds
   ``grid_err`` (toppra.interpolator.propose_gridpoints, vectorised), and ``END_REFINE`` times
   denser in the first and last two knot intervals, where the motion leaves and comes to rest.
4. **toppra path**: :class:`SplinePath`, the B-spline behind toppra's geometric-path interface.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline
from scipy.linalg import solveh_banded
from toppra.interpolator import AbstractGeometricPath

from robot_models import tr400

from trainer.errors import PlaybackError
from trainer.playback import ik


END_REFINE = 8   # -, grid refinement of the first and last two knot intervals (rest ends)


class SplinePath(AbstractGeometricPath):
    """A scipy BSpline s → θ (5 joints) as a toppra geometric path; ``path(s, order)``."""

    def __init__(self, spline: BSpline, s0: float, s1: float):
        super().__init__()
        self._d = (spline, spline.derivative(1), spline.derivative(2))
        self._interval = np.array([float(s0), float(s1)])

    def __call__(self, path_positions, order: int = 0):
        if order not in (0, 1, 2):
            raise ValueError(f"invalid order {order}")
        return self._d[order](path_positions)

    @property
    def dof(self) -> int:
        return 5

    @property
    def path_interval(self) -> np.ndarray:
        return self._interval

    @property
    def waypoints(self):
        return None


@dataclass
class PreparedPath:
    """The result of preparation.

    ``s`` (n,) s and ``theta`` (n,5) rad: the kept samples; ``kept`` (n,) their indices in the
    input; ``t0``: recorded time of s = 0; ``knots`` (k,): the spline's breakpoints (waypoints);
    ``gridpoints`` (G,): toppra's grid; ``path``: the :class:`SplinePath`;
    ``deviation_rad`` / ``deviation_m``: largest smoothing deviation over the input samples
    (joint, tool tip); ``tol_rad``: the tolerance asked for; ``prepare_s``: wall time.
    """

    s: np.ndarray
    theta: np.ndarray
    kept: np.ndarray
    t0: float
    knots: np.ndarray
    gridpoints: np.ndarray
    path: SplinePath
    deviation_rad: float
    deviation_m: float
    tol_rad: float
    grid_factor: int
    grid_err: float
    prepare_s: float = 0.0

    def sample_index(self, s: float, t_samples: np.ndarray) -> int:
        """Index of the input sample nearest to path position ``s``."""
        return int(np.argmin(np.abs(t_samples - (self.t0 + s))))


def remove_near_duplicates(theta: np.ndarray, dup_tol: float) -> np.ndarray:
    """Indices to keep: a new sample each time the joint-space arc length (∞-norm steps) grows
    by ``dup_tol`` (rad); first and last always."""
    n = len(theta)
    if n <= 2:
        return np.arange(n)
    step = np.max(np.abs(np.diff(theta, axis=0)), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(step)])
    cell = np.floor(arc / dup_tol)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    keep[1:] |= cell[1:] != cell[:-1]
    # the last sample must not be a near-duplicate of the one before it
    idx = np.flatnonzero(keep)
    if len(idx) > 2 and np.max(np.abs(theta[idx[-1]] - theta[idx[-2]])) < dup_tol:
        idx = np.delete(idx, -2)
    return idx


def _lsq(s, theta, interior):
    """Least-squares cubic B-spline with the given interior knots: banded normal equations."""
    k = 3
    knots = np.concatenate([[s[0]] * (k + 1), interior, [s[-1]] * (k + 1)])
    A = BSpline.design_matrix(s, knots, k)
    G = (A.T @ A).tocsr()
    nc = G.shape[0]
    ab = np.zeros((k + 1, nc))
    for d in range(k + 1):
        ab[k - d, d:] = G.diagonal(d)
    ab[k] += 1e-12 * float(np.max(ab[k]))  # tiny ridge: keeps the solve defined, changes nothing
    c = solveh_banded(ab, A.T @ theta)
    return BSpline(knots, c, k)


def smooth(s: np.ndarray, theta: np.ndarray, tol_rad: float, knot_spacing_s: float,
           max_rounds: int = 10) -> BSpline:
    """Least-squares cubic B-spline within ``tol_rad`` of every sample where it can be."""
    n = len(s)
    if n < 4:
        return make_interp_spline(s, theta, k=min(3, n - 1))
    # knots on sample times, about knot_spacing_s apart, ≥ 3 samples per interval
    cell = np.floor((s - s[0]) / knot_spacing_s)
    knot_idx = np.flatnonzero(np.diff(cell) > 0) + 1
    knot_idx = knot_idx[(knot_idx >= 2) & (knot_idx <= n - 3)]
    if len(knot_idx):
        knot_idx = knot_idx[np.concatenate([[True], np.diff(knot_idx) >= 2])]
    # noise level of the samples (rad, largest joint): robust, from second differences, whose
    # variance is 6σ² for white noise
    d2 = theta[2:] - 2 * theta[1:-1] + theta[:-2]
    noise = float(np.max(1.4826 * np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0) / np.sqrt(6.0)))
    rms_floor = max(tol_rad / 3, 1.5 * noise) ** 2
    spl = None
    for _ in range(max_rounds):
        try:
            spl = _lsq(s, theta, s[knot_idx])
        except (np.linalg.LinAlgError, ValueError):
            break
        err = np.max(np.abs(spl(s) - theta), axis=1)
        bounds = np.concatenate([[0], knot_idx, [n - 1]])
        # which knot interval each sample lies in
        which = np.clip(np.searchsorted(bounds, np.arange(n), side="right") - 1, 0, len(bounds) - 2)
        worst = np.zeros(len(bounds) - 1)
        np.maximum.at(worst, which, err)
        ms = np.bincount(which, weights=err * err, minlength=len(worst)) / np.maximum(
            np.bincount(which, minlength=len(worst)), 1)
        # split where the fit is off by more than the tolerance and not just by noise:
        # noise alone gives a small RMS with the occasional larger sample
        split = np.flatnonzero((worst > tol_rad) & (ms > rms_floor) & (np.diff(bounds) >= 4))
        if split.size == 0:
            return spl
        mids = (bounds[split] + bounds[split + 1]) // 2
        knot_idx = np.union1d(knot_idx, mids)
        knot_idx = knot_idx[(knot_idx >= 2) & (knot_idx <= n - 3)]
    if spl is None:  # least squares impossible: interpolate the samples (no smoothing)
        spl = make_interp_spline(s, theta, k=3)
    return spl


def make_gridpoints(path: SplinePath, knots: np.ndarray, grid_factor: int, grid_err: float) -> np.ndarray:
    """Grid: every knot interval in ≥ grid_factor steps, more where 0.5·|θ''|·Δs² > grid_err."""
    d = np.diff(knots)
    qdd = np.abs(path(knots, 2))
    curv = np.maximum(np.max(qdd[:-1], axis=1), np.max(qdd[1:], axis=1))
    need = np.ceil(d * np.sqrt(0.5 * curv / grid_err))
    m = np.maximum(grid_factor, need).astype(int)
    # the two knot intervals at each end, where the motion starts from and comes to rest and the
    # path speed changes fastest relative to itself: END_REFINE times denser
    m[:2] *= END_REFINE
    m[-2:] *= END_REFINE if len(m) > 2 else 1
    # gridpoints: knots[i] + j·d[i]/m[i], j = 0…m[i]−1, then the end
    starts = np.repeat(knots[:-1], m)
    frac = np.arange(m.sum()) - np.repeat(np.cumsum(m) - m, m)
    g = starts + frac * np.repeat(d / m, m)
    return np.concatenate([g, knots[-1:]])


def prepare_path(t: np.ndarray, theta: np.ndarray, W: np.ndarray, arm: tr400.TR400Params,
                 tol_rad: float = 1e-4, dup_tol: float = 1e-5, knot_spacing_s: float = 0.25,
                 grid_factor: int = 3, grid_err: float = 1e-4) -> PreparedPath:
    """Prepare the joint path θ (N,5) at recorded times t (N,) for toppra (module docstring).

    ``W``: wrist → tool tip (for the deviation at the tool); ``tol_rad``: smoothing tolerance.
    """
    t_start = time.perf_counter()
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if grid_factor < 2:
        raise ValueError("grid_factor must be at least 2 (toppra: twice the waypoints)")
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        raise PlaybackError("the program needs at least two samples with increasing times")
    kept = remove_near_duplicates(theta, dup_tol)
    if len(kept) < 2:
        raise PlaybackError("the program does not move: every sample is a near-duplicate of the first")
    t0 = float(t[0])
    s_all = t - t0
    s, th = s_all[kept], theta[kept]
    spl = smooth(s, th, tol_rad, knot_spacing_s)
    knots = np.unique(spl.t)
    path = SplinePath(spl, s[0], s[-1])
    fit = path(s_all)
    dev_rad = float(np.max(np.abs(fit - theta)))
    p_fit = ik.tool_frames(fit, W, arm)[0]
    p_rec = ik.tool_frames(theta, W, arm)[0]
    dev_m = float(np.max(np.linalg.norm(p_fit - p_rec, axis=1)))
    grid = make_gridpoints(path, knots, grid_factor, grid_err)
    return PreparedPath(s=s, theta=th, kept=kept, t0=t0, knots=knots, gridpoints=grid, path=path,
                        deviation_rad=dev_rad, deviation_m=dev_m, tol_rad=tol_rad,
                        grid_factor=grid_factor, grid_err=grid_err,
                        prepare_s=time.perf_counter() - t_start)

