"""Path preparation before toppra: holds where the program stands still, smoothing within a
tolerance at the tool, the grid. Preparation never invents motion.

Input: the joint path θ_k (N, 5) rad at the recorded times t_k. The path parameter is the
recorded time, ``s = t − t_0`` (s), so that the recorded timing is simply ṡ = 1.

1. **Holds.** A stationary interval — a run of samples whose tool points stay within
   ``tol_m``/2 and whose tool axes stay within ``tol_axis_rad``/2 of the run's first sample
   for at least ``hold_min_s`` (exact repeats are the extreme case; a recording's sensor noise
   stays well inside) — becomes a *hold*: θ(s)
   is constant there (the mean of the run's samples), so the trajectory stops on the spot for
   as long as the timing keeps s inside it (the recorded time under ``recorded``/``scaled``).
   A stationary program is one hold.
2. **Moving pieces** between holds: near-duplicates (closer than ``dup_tol`` rad to the
   previous kept sample) out; a least-squares cubic B-spline θ(s) through the kept samples,
   knots on sample times every ``knot_spacing_s`` to start with, refined (a knot in the middle
   of each knot interval whose largest residual exceeds ``tol_rad``) until every sample is
   within ``tol_rad`` or an interval's RMS residual is below the samples' noise (σ from second
   differences, median absolute deviation). Where a piece meets a hold its end coefficients
   are the hold's angles twice over: the piece arrives at (leaves) the hold with θ' = 0, so
   position and velocity are continuous and the hold is exact.
3. **Tolerance at the tool, at every sample.** Every input sample (the removed duplicates and
   the hold samples included) is compared with the prepared path near it (the path's tool
   point and axis at the neighbouring sample times and half-way between them: the geometric
   distance, timing aside). A piece that breaks ``tol_m`` or ``tol_axis_rad`` is smoothed less
   (``tol_rad``/10), then interpolated through its kept samples (no smoothing); if the
   tolerance still does not hold, :class:`PlaybackError` (exit 3) names the samples. The
   preparation never smooths more than it was asked to.
4. **Gridpoints** per moving piece: each knot interval in at least ``grid_factor`` steps,
   more where toppra's interpolation-error estimate ``0.5·|θ''|·Δs²`` exceeds ``grid_err``
   (toppra.interpolator.propose_gridpoints, vectorised), ``END_REFINE`` times denser in the
   first and last two knot intervals, where the motion leaves or comes to rest; a hold gets
   ``HOLD_STEPS`` steps.
5. **toppra path**: :class:`PiecewisePath`, the pieces behind toppra's geometric-path interface.

Tiny programs: fewer than four moving samples are interpolated (a cubic with θ' = 0 at a hold,
natural ends otherwise); two samples give a smooth move between them (plan.py first inserts
points on the straight tool line between them).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline
from scipy.linalg import solveh_banded
from toppra.interpolator import AbstractGeometricPath

from robot_models import tr400

from trainer.errors import PlaybackError
from trainer.playback import ik


END_REFINE = 8   # -, grid refinement of the first and last two knot intervals (rest ends)
HOLD_STEPS = 4   # -, grid steps across a hold (θ does not move there: nothing to resolve)
HOLD_EDGE_S = 2e-3  # s, the first and last grid step of a hold, where ṡ leaves or reaches its cap


class _Hold:
    """A constant θ (5,) as a spline-like callable: derivatives zero."""

    def __init__(self, theta):
        self.theta = np.asarray(theta, dtype=float)

    def __call__(self, s, nu=0):
        s = np.asarray(s, dtype=float)
        out = np.broadcast_to(self.theta if nu == 0 else np.zeros(5), s.shape + (5,))
        return np.array(out)

    def derivative(self, n=1):
        return _Hold(np.zeros(5))


class PiecewisePath(AbstractGeometricPath):
    """θ(s) (5 joints) from pieces on consecutive s intervals: B-splines and holds.

    ``bounds`` (P+1,) s: piece p covers [bounds[p], bounds[p+1]]; ``pieces``: a scipy BSpline
    or a hold per interval; ``path(s, order)`` for order 0, 1, 2 (rad, rad/s, rad/s² per s).
    """

    def __init__(self, bounds, pieces):
        super().__init__()
        self.bounds = np.asarray(bounds, dtype=float)
        self.pieces = list(pieces)
        self._d = [(p, p.derivative(1), p.derivative(2)) if isinstance(p, BSpline) else
                   (p, _Hold(np.zeros(5)), _Hold(np.zeros(5))) for p in self.pieces]
        self._interval = np.array([self.bounds[0], self.bounds[-1]])
        moving = np.array([isinstance(p, BSpline) for p in self.pieces])
        self._hold_after_move = np.concatenate([[False], ~moving[1:] & moving[:-1]])

    def __call__(self, path_positions, order: int = 0):
        if order not in (0, 1, 2):
            raise ValueError(f"invalid order {order}")
        s = np.asarray(path_positions, dtype=float)
        if len(self.pieces) == 1:
            return np.asarray(self._d[0][order](s))
        flat = np.atleast_1d(s).ravel()
        idx = np.clip(np.searchsorted(self.bounds, flat, side="right") - 1, 0, len(self.pieces) - 1)
        # on the boundary between a moving piece and the hold after it the moving piece counts:
        # its θ'' as it comes to rest is what the limits must see there
        if self._hold_after_move.any():
            on = (idx > 0) & (flat == self.bounds[np.minimum(idx, len(self.bounds) - 1)])
            idx = np.where(on & self._hold_after_move[idx], idx - 1, idx)
        out = np.empty((len(flat), 5))
        for p in np.unique(idx):
            m = idx == p
            out[m] = self._d[p][order](flat[m])
        return out.reshape(s.shape + (5,))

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
    input; ``t0``: recorded time of s = 0; ``knots`` (k,): the pieces' breakpoints (waypoints);
    ``gridpoints`` (G,): toppra's grid; ``path``: the :class:`PiecewisePath`; ``holds``: list
    of (s_start, s_end) of the holds; ``hold_points`` (h, 3) m: the tool point of each hold;
    ``deviation_rad``: largest joint deviation at the samples' own s; ``deviation_m`` /
    ``deviation_axis_rad``: largest geometric deviation at the tool over every input sample;
    ``tol_*``: the tolerances asked for; ``smoothing``: "smoothed", "less smoothing" or
    "interpolated" (the least smoothing any piece needed); ``prepare_s``: wall time;
    ``program``: the MotionProgram the path came from (set by plan.py; a timing's speed cap may
    read its columns at the recorded times ``t0 + s``).
    """

    s: np.ndarray
    theta: np.ndarray
    kept: np.ndarray
    t0: float
    knots: np.ndarray
    gridpoints: np.ndarray
    path: PiecewisePath
    deviation_rad: float
    deviation_m: float
    tol_rad: float
    grid_factor: int
    grid_err: float
    prepare_s: float = 0.0
    holds: list = field(default_factory=list)
    hold_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    deviation_axis_rad: float = 0.0
    tol_m: float = 5e-4
    tol_axis_rad: float = 2e-3
    smoothing: str = "smoothed"
    piece_knots: list = field(default_factory=list)
    program: object = None  # the MotionProgram (plan.py sets it), for speed caps that read its columns

    def sample_index(self, s: float, t_samples: np.ndarray) -> int:
        """Index of the input sample nearest to path position ``s``."""
        return int(np.argmin(np.abs(t_samples - (self.t0 + s))))

    @property
    def moving(self) -> bool:
        """False for a program that is one hold."""
        return any(isinstance(p, BSpline) for p in self.path.pieces)

    def regrid(self, grid_factor: int, grid_err: float) -> np.ndarray:
        """The grid with other refinement figures (see :func:`make_gridpoints`)."""
        return path_gridpoints(self.path, self.piece_knots, grid_factor, grid_err)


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


def find_holds(t: np.ndarray, p: np.ndarray, z: np.ndarray, tol_m: float, tol_axis_rad: float,
               hold_min_s: float) -> list[tuple[int, int]]:
    """Stationary runs (i, j) of sample indices, i < j (module docstring, 1).

    A run from anchor i reaches as far as every tool point stays within ``tol_m``/2 and every
    tool axis within ``tol_axis_rad``/2 of sample i's; it is a hold if it lasts ``hold_min_s``.
    Only anchors whose sample ``hold_min_s`` later is still that close are followed up (a
    vectorised pre-selection: a moving program costs one pass).
    """
    n = len(t)
    if n < 2:
        return []
    hp, ha = 0.5 * tol_m, 0.5 * tol_axis_rad
    cos_ha = np.cos(ha)
    m = np.searchsorted(t, t + hold_min_s - 1e-12, side="left")
    ok = m < n
    mm = np.minimum(m, n - 1)
    cand = ok & (np.linalg.norm(p[mm] - p, axis=1) <= hp) & (np.einsum("ij,ij->i", z[mm], z) >= cos_ha)
    holds = []
    i = 0
    idx = np.flatnonzero(cand)
    k = 0
    while k < len(idx):
        i = int(idx[k])
        # how far the run from anchor i reaches, in growing chunks
        j = i
        step = 64
        while j < n - 1:
            hi = min(n, j + 1 + step)
            near = (np.linalg.norm(p[j + 1:hi] - p[i], axis=1) <= hp) & (z[j + 1:hi] @ z[i] >= cos_ha)
            bad = np.flatnonzero(~near)
            if bad.size:
                j = j + int(bad[0])
                break
            j = hi - 1
            step *= 2
        if j > i and t[j] - t[i] >= hold_min_s - 1e-12:
            holds.append((i, j))
            k = int(np.searchsorted(idx, j + 1))
        else:
            k += 1
    return holds


def _lsq(s, theta, interior, start=None, end=None):
    """Least-squares cubic B-spline with the given interior knots: banded normal equations.

    ``start``/``end`` (5,) or None: fix the first (last) two coefficients to these angles —
    the spline then begins (ends) there with θ' = 0.
    """
    k = 3
    knots = np.concatenate([[s[0]] * (k + 1), interior, [s[-1]] * (k + 1)])
    A = BSpline.design_matrix(s, knots, k).tocsc()
    nc = A.shape[1]
    lo = 2 if start is not None else 0
    hi = nc - 2 if end is not None else nc
    if hi - lo < 1:
        raise ValueError("no free coefficients")
    rhs = np.array(theta, dtype=float)
    c = np.zeros((nc, theta.shape[1]))
    if start is not None:
        c[:2] = start
    if end is not None:
        c[-2:] = end
    fixed = np.r_[0:lo, hi:nc]
    if fixed.size:
        rhs = rhs - A[:, fixed] @ c[fixed]
    Af = A[:, lo:hi]
    G = (Af.T @ Af).tocsr()
    m = G.shape[0]
    ab = np.zeros((k + 1, m))
    for d in range(min(k, m - 1) + 1):
        ab[k - d, d:] = G.diagonal(d)
    ab[k] += 1e-12 * float(np.max(ab[k]))  # tiny ridge: keeps the solve defined, changes nothing
    c[lo:hi] = solveh_banded(ab, Af.T @ rhs)
    return BSpline(knots, c, k)


def _interp(s, theta, start=None, end=None):
    """Interpolating cubic through the samples; θ' = 0 at a fixed end, natural otherwise."""
    if start is not None:
        theta = np.vstack([start, theta[1:]])
    if end is not None:
        theta = np.vstack([theta[:-1], end])
    bc_l = [(1, np.zeros(5))] if start is not None else [(2, np.zeros(5))]
    bc_r = [(1, np.zeros(5))] if end is not None else [(2, np.zeros(5))]
    return make_interp_spline(s, theta, k=3, bc_type=(bc_l, bc_r))


def noise_level(theta: np.ndarray) -> float:
    """Noise σ (rad, largest joint) of samples: robust, from second differences (variance 6σ²)."""
    if len(theta) < 5:
        return 0.0
    d2 = theta[2:] - 2 * theta[1:-1] + theta[:-2]
    return float(np.max(1.4826 * np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0) / np.sqrt(6.0)))


def smooth(s: np.ndarray, theta: np.ndarray, tol_rad: float, knot_spacing_s: float,
           max_rounds: int = 10, start=None, end=None) -> BSpline:
    """Least-squares cubic B-spline within ``tol_rad`` of every sample where it can be.

    ``start``/``end``: hold angles the spline leaves from / arrives at with θ' = 0 (or None).
    """
    n = len(s)
    if n < 6:
        return _interp(s, theta, start, end)
    # knots on sample times, about knot_spacing_s apart, ≥ 3 samples per interval
    cell = np.floor((s - s[0]) / knot_spacing_s)
    knot_idx = np.flatnonzero(np.diff(cell) > 0) + 1
    knot_idx = knot_idx[(knot_idx >= 2) & (knot_idx <= n - 3)]
    if len(knot_idx):
        knot_idx = knot_idx[np.concatenate([[True], np.diff(knot_idx) >= 2])]
    rms_floor = max(tol_rad / 3, 1.5 * noise_level(theta)) ** 2
    spl = None
    for _ in range(max_rounds):
        try:
            spl = _lsq(s, theta, s[knot_idx], start, end)
        except (np.linalg.LinAlgError, ValueError):
            spl = None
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
        spl = _interp(s, theta, start, end)
    return spl


def make_gridpoints(path, knots: np.ndarray, grid_factor: int, grid_err: float) -> np.ndarray:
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


def path_gridpoints(path: PiecewisePath, piece_knots: list, grid_factor: int, grid_err: float) -> np.ndarray:
    """The grid of every piece (:func:`make_gridpoints` for splines, HOLD_STEPS for holds)."""
    parts = []
    for p, kn in enumerate(piece_knots):
        piece = path.pieces[p]
        if isinstance(piece, BSpline):
            parts.append(make_gridpoints(piece, kn, grid_factor, grid_err))
        else:
            # short steps at both ends: the path speed changes there (s̈ is constant on a step)
            a, b = kn[0], kn[-1]
            e = min(HOLD_EDGE_S, 0.25 * (b - a))
            parts.append(np.concatenate([[a, a + e], np.linspace(a + e, b - e, HOLD_STEPS + 1), [b]]))
    return np.unique(np.concatenate(parts))


def tool_deviation(path: PiecewisePath, s_all: np.ndarray, p_rec: np.ndarray, z_rec: np.ndarray,
                   W: np.ndarray, arm: tr400.TR400Params, reach: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Geometric deviation of every sample (N,) m and (N,) rad from the path near it.

    The path's tool point at the sample times and half-way between them; each sample against
    the segments of that polyline within ``reach`` samples either side (point-to-segment
    distance), its axis against the axis at the nearest of those points.
    """
    n = len(s_all)
    if n == 1:
        q = ik.tool_frames(path(s_all), W, arm)
        return np.linalg.norm(q[0] - p_rec, axis=1), np.zeros(1)
    sm = np.empty(2 * n - 1)
    sm[0::2] = s_all
    sm[1::2] = 0.5 * (s_all[1:] + s_all[:-1])
    q, _, _, qz, _ = ik.tool_frames(path(sm), W, arm)
    best = np.full(n, np.inf)
    best_ax = np.zeros(n)
    k = np.arange(n)
    for off in range(-2 * reach, 2 * reach):
        a = np.clip(2 * k + off, 0, 2 * n - 2)
        b = np.clip(a + 1, 0, 2 * n - 2)
        A, B = q[a], q[b]
        AB = B - A
        L2 = np.einsum("ij,ij->i", AB, AB)
        u = np.clip(np.einsum("ij,ij->i", p_rec - A, AB) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        d = np.linalg.norm(A + u[:, None] * AB - p_rec, axis=1)
        zz = np.where((u < 0.5)[:, None], qz[a], qz[b])
        c = np.clip(np.einsum("ij,ij->i", zz, z_rec), -1.0, 1.0)
        better = d < best
        best = np.where(better, d, best)
        best_ax = np.where(better, np.arccos(c), best_ax)
    return best, best_ax


#: the smoothing levels a moving piece is tried at, in order, until the tolerance at the tool is met
_LEVELS = ("smoothed", "less smoothing", "interpolated")


def _hold_runs(t: np.ndarray, p_rec: np.ndarray, z_rec: np.ndarray, tol_m: float, tol_axis_rad: float,
               hold_min_s: float) -> list[tuple[int, int]]:
    """The stationary runs (i, j) that become holds (:func:`find_holds`); a program that never
    leaves its first sample's tolerance is one hold."""
    runs = find_holds(t, p_rec, z_rec, tol_m, tol_axis_rad, hold_min_s)
    if not runs and np.max(np.linalg.norm(p_rec - p_rec[0], axis=1)) <= 0.5 * tol_m and np.max(
            np.arccos(np.clip(z_rec @ z_rec[0], -1, 1))) <= 0.5 * tol_axis_rad:
        runs = [(0, len(t) - 1)]
    return runs


def _spans(runs: list[tuple[int, int]], n: int) -> list[tuple[str, int, int]]:
    """The pieces (kind, i, j) of ``n`` samples: holds on their ``runs``, moving pieces between
    (sharing the end samples)."""
    spans = []
    cur = 0
    for i, j in runs:
        if i > cur:
            spans.append(("move", cur, i))
        spans.append(("hold", i, j))
        cur = j
    if cur < n - 1:
        spans.append(("move", cur, n - 1))
    return spans


def _build_piece(span: tuple[str, int, int], level: int, s_all: np.ndarray, theta: np.ndarray,
                 hold_theta: dict, hold_end: dict, dup_tol: float, tol_rad: float, knot_spacing_s: float):
    """One piece at smoothing ``level`` (index of _LEVELS): (path piece, its knots, kept sample indices).

    A hold stands at ``hold_theta[i]``; a moving piece starts at rest where a hold ends at its
    first sample (``hold_end``) and ends at rest where one starts at its last (``hold_theta``).
    """
    kind, i, j = span
    if kind == "hold":
        return _Hold(hold_theta[i]), np.array([s_all[i], s_all[j]]), np.array([i, j])
    start = hold_end.get(i)   # the hold that ends at sample i, if any
    end = hold_theta.get(j)   # the hold that starts at sample j, if any
    seg = np.arange(i, j + 1)
    kept = seg[remove_near_duplicates(theta[seg], dup_tol)]
    ss, th = s_all[kept], theta[kept]
    if level == 2 or len(kept) < 6:
        spl = _interp(ss, th, start, end)
    else:
        spl = smooth(ss, th, tol_rad if level == 0 else tol_rad / 10, knot_spacing_s, start=start, end=end)
    return spl, np.unique(spl.t), kept


def _fit_within_tolerance(spans: list, build, s_all: np.ndarray, p_rec: np.ndarray, z_rec: np.ndarray,
                          W: np.ndarray, arm: tr400.TR400Params, tol_m: float, tol_axis_rad: float):
    """Every piece built (``build(k, level)``) at the most smoothing whose path keeps every sample
    within the tolerance at the tool: the moving pieces holding a sample beyond it are rebuilt a
    level less smoothed until none is, or none can be. Returns (built, levels, path, deviation m,
    axis deviation rad, beyond the tolerance (N,) bool)."""
    level = [0] * len(spans)
    built = [build(k, 0) for k in range(len(spans))]
    for _ in range(len(_LEVELS)):
        path = PiecewisePath([s_all[spans[0][1]]] + [s_all[j] for _, _, j in spans], [b[0] for b in built])
        dev, dev_ax = tool_deviation(path, s_all, p_rec, z_rec, W, arm)
        bad = (dev > tol_m) | (dev_ax > tol_axis_rad)
        if not bad.any():
            break
        redo = [k for k, (kind, i, j) in enumerate(spans) if kind == "move" and bad[i:j + 1].any()
                and level[k] < 2]
        if not redo:
            break
        for k in redo:
            level[k] += 1
            built[k] = build(k, level[k])
    return built, level, path, dev, dev_ax, bad


def _unfollowable(bad: np.ndarray, dev: np.ndarray, dev_ax: np.ndarray, tol_m: float,
                  tol_axis_rad: float) -> PlaybackError:
    """The error for samples (``bad``) beyond the tolerance at the tool even interpolated."""
    from trainer.playback.joint_path import compress_ranges

    idx = np.flatnonzero(bad)
    return PlaybackError(
        f"samples {compress_ranges(idx)} cannot be followed within the tolerance at the tool "
        f"({tol_m * 1e3:.2g} mm, {tol_axis_rad * 1e3:.2g} mrad) even without smoothing: up to "
        f"{dev.max() * 1e3:.3g} mm, {dev_ax.max() * 1e3:.3g} mrad (nothing has moved)")


def prepare_path(t: np.ndarray, theta: np.ndarray, W: np.ndarray, arm: tr400.TR400Params,
                 tol_rad: float = 1e-4, dup_tol: float = 1e-5, knot_spacing_s: float = 0.25,
                 grid_factor: int = 3, grid_err: float = 1e-4, tol_m: float = 5e-4,
                 tol_axis_rad: float = 2e-3, hold_min_s: float = 0.1) -> PreparedPath:
    """Prepare the joint path θ (N,5) at recorded times t (N,) for toppra (module docstring).

    ``W``: wrist → tool tip; ``tol_rad``: joint smoothing tolerance; ``tol_m``/``tol_axis_rad``:
    the tolerance at the tool every sample must meet; ``hold_min_s``: the shortest stationary
    run that becomes a hold. Raises :class:`PlaybackError` if the tolerance cannot be met.
    """
    t_start = time.perf_counter()
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if grid_factor < 2:
        raise ValueError("grid_factor must be at least 2 (toppra: twice the waypoints)")
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        raise PlaybackError("the program needs at least two samples with increasing times")
    t0 = float(t[0])
    s_all = t - t0
    p_rec, _, _, z_rec, _ = ik.tool_frames(theta, W, arm)
    spans = _spans(_hold_runs(t, p_rec, z_rec, tol_m, tol_axis_rad, hold_min_s), len(t))
    hold_theta = {i: theta[i:j + 1].mean(axis=0) for kind, i, j in spans if kind == "hold"}
    hold_end = {j: hold_theta[i] for kind, i, j in spans if kind == "hold"}

    def build(k, level):
        return _build_piece(spans[k], level, s_all, theta, hold_theta, hold_end, dup_tol, tol_rad, knot_spacing_s)

    built, level, path, dev, dev_ax, bad = _fit_within_tolerance(spans, build, s_all, p_rec, z_rec, W, arm,
                                                                 tol_m, tol_axis_rad)
    if bad.any():
        raise _unfollowable(bad, dev, dev_ax, tol_m, tol_axis_rad)
    kept = np.unique(np.concatenate([b[2] for b in built]))
    piece_knots = [b[1] for b in built]
    knots = np.unique(np.concatenate(piece_knots))
    dev_rad = float(np.max(np.abs(path(s_all) - theta)))
    holds = [(float(s_all[i]), float(s_all[j])) for kind, i, j in spans if kind == "hold"]
    hold_pts = (ik.tool_frames(np.array([hold_theta[i] for kind, i, j in spans if kind == "hold"]), W, arm)[0]
                if holds else np.zeros((0, 3)))
    grid = path_gridpoints(path, piece_knots, grid_factor, grid_err)
    moving_levels = [level[k] for k, sp in enumerate(spans) if sp[0] == "move"]
    return PreparedPath(s=s_all[kept], theta=theta[kept], kept=kept, t0=t0, knots=knots, gridpoints=grid,
                        path=path, deviation_rad=dev_rad, deviation_m=float(dev.max()), tol_rad=tol_rad,
                        grid_factor=grid_factor, grid_err=grid_err,
                        prepare_s=time.perf_counter() - t_start, holds=holds, hold_points=hold_pts,
                        deviation_axis_rad=float(dev_ax.max()), tol_m=tol_m, tol_axis_rad=tol_axis_rad,
                        smoothing=_LEVELS[max(moving_levels, default=0)], piece_knots=piece_knots)
