"""Retiming with toppra: the path speed ṡ(s) under the hydraulic limits and a timing's speed cap.

Path θ(s), s = recorded time (prepare.py); toppra finds the path speed ṡ(s) on the grid
s_0 … s_N that is largest everywhere subject to, at every gridpoint (and, with toppra's
interpolation discretisation, at the end of every step too):

- velocity: |θ'_j(s)|·ṡ ≤ θ̇max_j(θ(s))                   → x = ṡ² ≤ min_j (θ̇max_j/|θ'_j|)²
- torque and tracking: |(a_j(s)·s̈ + b_j(s)·ṡ²)| ≤ 1, the rows of
  :meth:`trainer.playback.limits.LimitModel.acceleration_rows` (torque M(θ)·θ̈ over τmax, and
  θ̈ over what the servo can track)
- speed cap: ṡ ≤ ṡmax(s), an upper bound per gridpoint given by the timing (:data:`SPEED_CAPS`):
  ``recorded`` — ṡmax = 1: the recorded timing wherever it is within the limits, slower only
  where a limit would be broken (the default); ``scaled`` — ṡmax = 1/``time_factor``;
  ``optimal`` — ṡmax = ``SD_CAP`` (binding only where the joints barely move: a hold then lasts
  1/SD_CAP of its recorded time). A new timing is a new entry of :data:`SPEED_CAPS`: a function
  (gridpoints, prepared path, time_factor) → ṡmax per gridpoint; the gridpoints are recorded
  time − ``prepared.t0`` and ``prepared.program`` is the MotionProgram (``process``: 1
  where its gun is on, SD_CAP where it is off, ``trainer.playback.process_timing``). ``TIMINGS`` and the CLI's choices follow.
- rest to rest: ṡ(0) = ṡ(end) = 0; the path acceleration |s̈| ≤ ``U_MAX`` (only binding in a
  hold, where θ does not move and no limit bounds s̈).
- coming to a stop: in the last ``STOP_ZONE_S`` of path before a hold every |θ̈_j| ≤
  ``STOP_ACCEL`` (rows added to the acceleration constraint), so that the servos, which trail a
  deceleration, put the tool on the stop point when the hold begins (not a limit of the robot:
  the reported ratios do not include it).

**Verification and the retry sequence.** toppra is handed the limits × ``shrink`` (first
1 − ``margin``). The result is checked on a grid ``DENSE`` times finer than toppra's (both ends
of every step, with that step's s̈, and DENSE − 1 points inside it), the figures reported are
these dense ratios. Then, at most ``max_attempts`` toppra calls in all:

1. a dense ratio r > 1: the steps where it happens (and two neighbours each side) are split in
   4, and ``shrink`` is divided by r (tightened), so the next timing is slower exactly where
   the limit broke and a little slower everywhere;
2. toppra finds nothing (``None`` or NaN, an expected outcome of its LP solver on stiff
   problems): a grid twice as dense, and for ``optimal`` the speed cap ÷ 4 (the seidel solver
   fails on ṡ² ≳ 1e4 where only the cap binds);
3. after the last attempt: :class:`RetimeInfeasible` (a PlaybackError, exit 3) saying where on
   the path (path position, recorded time) and why.

The time parametrisation is toppra's ParametrizeConstAccel: s̈ constant on each grid step,
Δt = 2Δs/(ṡ_i + ṡ_{i+1}).
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import toppra.algorithm as talgo
from toppra.constraint import DiscretizationType, LinearConstraint
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

from trainer.errors import PlaybackError
from trainer.playback.limits import LimitModel
from trainer.playback.prepare import PreparedPath

SD_CAP = 100.0        # -, largest path speed ṡ in ``optimal``: where θ' ≈ 0 (a hold, the rest at
                      # the ends) only this bounds ṡ; toppra's seidel solver fails on x = ṡ² ≳ 1e5
U_MAX = 1e6           # 1/s, largest path acceleration |s̈|: bounds toppra's LP in holds (θ' = 0)
DENSE = 10            # -, the limit check's points per toppra grid step
STOP_ZONE_S = 0.15    # s of path (recorded time) before a hold in which the robot comes to rest ...
STOP_ACCEL = 2.0      # rad/s², ... with every |θ̈_j| at most this (assumption: the servos trail a
                      # deceleration by about θ̈/ω² with ω ≈ 120 s⁻¹; 2 rad/s² at ≈ 1.5 m reach
                      # leaves the tool ≈ 0.2 mm off the stop point when the hold begins)
logging.getLogger("toppra").setLevel(logging.ERROR)


def _cap_recorded(grid, prepared, time_factor):
    return np.ones(len(grid))


def _cap_scaled(grid, prepared, time_factor):
    if not time_factor > 0:
        raise PlaybackError(f"scaled timing needs a positive time factor, got {time_factor}")
    return np.full(len(grid), 1.0 / time_factor)


def _cap_optimal(grid, prepared, time_factor):
    return np.full(len(grid), SD_CAP)


def _cap_process(grid, prepared, time_factor):
    from trainer.playback.process_timing import path_speed_bound, spray_on_intervals

    return path_speed_bound(grid, spray_on_intervals(prepared.program), SD_CAP)


#: timing name → speed cap: (gridpoints (G,), PreparedPath, time_factor) → ṡmax (G,)
SPEED_CAPS = {"recorded": _cap_recorded, "optimal": _cap_optimal, "scaled": _cap_scaled,
              "process": _cap_process}
TIMINGS = tuple(SPEED_CAPS)
DEFAULT_TIMING = "recorded"


class RetimeInfeasible(PlaybackError):
    """toppra found no timing; ``s`` the path position (s of recorded time) where it failed."""

    def __init__(self, message: str, s: float | None = None):
        super().__init__(message)
        self.s = s


class _VelocityBound(LinearConstraint):
    """x = ṡ² ≤ min(min_j (θ̇max_j/|θ'_j|)², ṡmax(s)²) at each gridpoint; |u| ≤ U_MAX."""

    def __init__(self, limits: LimitModel, cap, shrink: float, speed_factor: float = 1.0):
        super().__init__()
        self.limits, self.cap, self.shrink = limits, cap, float(shrink)
        self.speed_factor = float(speed_factor)
        self.dof = 5

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        q, qs = path(gridpoints), path(gridpoints, 1)
        vmax = self.limits.vmax(q) * self.shrink
        with np.errstate(divide="ignore"):
            ratio = np.where(np.abs(qs) > 1e-12, vmax / np.abs(qs), np.inf)
        cap = np.asarray(self.cap(gridpoints), dtype=float) * self.speed_factor
        xmax = np.minimum(np.min(ratio, axis=1) ** 2, cap**2)
        xbound = np.stack([np.zeros_like(xmax), xmax], axis=1)
        ubound = np.tile([-U_MAX, U_MAX], (len(gridpoints), 1))
        return None, None, None, None, None, ubound, xbound


class _AccelerationBound(LinearConstraint):
    """−1 ≤ a_r·u + b_r·x ≤ 1 for the rows of LimitModel.acceleration_rows, interpolation
    discretisation (toppra also enforces them at the end of each step with that step's u)."""

    def __init__(self, limits: LimitModel, shrink: float, holds=()):
        super().__init__()
        self.limits, self.shrink = limits, float(shrink)
        self.holds = holds
        self.dof = 5
        self.identical = True
        self.discretization_type = DiscretizationType.Interpolation

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        q, qs, qss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
        a, b = self.limits.acceleration_rows(q, qs, qss)
        a, b = a / self.shrink, b / self.shrink
        zone = stop_zone(gridpoints, self.holds)[:, None]  # |θ̈_j| ≤ STOP_ACCEL there, 0 ≤ 1 elsewhere
        a = np.concatenate([a, np.where(zone, qs / STOP_ACCEL, 0.0)], axis=1)
        b = np.concatenate([b, np.where(zone, qss / STOP_ACCEL, 0.0)], axis=1)
        m = a.shape[1]
        c = np.zeros_like(a)
        F = np.vstack([np.eye(m), -np.eye(m)])
        g = np.ones(2 * m)
        return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)


@dataclass
class JointTrajectory:
    """θ(t) for 0 ≤ t ≤ duration: the path at s(t), s̈ constant on each grid step.

    ``s_grid``, ``sd_grid`` (G,) the grid and toppra's path speeds, ``t_grid`` (G,) the times,
    ``u`` (G−1,) the path accelerations. ``velocity_ratio``/``acceleration_ratio``: largest
    |θ̇_j|/θ̇max_j and largest acceleration row (torque/τmax, θ̈/tracking limit) found by the
    dense check; ``timings``: wall times (s) of the stages and of the raw toppra call
    (``toppra_s``), attempts; ``slowed``: the stretches where the speed cap was not reached
    (see :func:`slowed_stretches`); ``smoothing_deviation_rad``/``_m``.
    """

    path: object
    s_grid: np.ndarray
    sd_grid: np.ndarray
    t_grid: np.ndarray
    u: np.ndarray
    velocity_ratio: float = float("nan")
    acceleration_ratio: float = float("nan")
    timings: dict = field(default_factory=dict)
    smoothing_deviation_rad: float = 0.0
    smoothing_deviation_m: float = 0.0
    timing: str = "optimal"
    slowed: list = field(default_factory=list)

    @classmethod
    def from_speeds(cls, path, s_grid, sd_grid, **kw) -> "JointTrajectory":
        s = np.asarray(s_grid, dtype=float)
        sd = np.maximum(np.asarray(sd_grid, dtype=float), 0.0)
        ds = np.diff(s)
        dt = 2.0 * ds / np.maximum(sd[1:] + sd[:-1], 1e-12)
        t = np.concatenate([[0.0], np.cumsum(dt)])
        u = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
        return cls(path=path, s_grid=s, sd_grid=sd, t_grid=t, u=u, **kw)

    @property
    def duration(self) -> float:
        return float(self.t_grid[-1])

    def path_state(self, t):
        """(s, ṡ, s̈) at times t (scalar or array, s); held at the ends outside [0, duration]."""
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t_grid, tt, side="right") - 1, 0, len(self.u) - 1)
        dt = tt - self.t_grid[i]
        u = self.u[i]
        sd = np.maximum(self.sd_grid[i] + u * dt, 0.0)
        s = np.minimum(self.s_grid[i] + self.sd_grid[i] * dt + 0.5 * u * dt * dt, self.s_grid[-1])
        outside = (np.asarray(t) < 0) | (np.asarray(t) > self.duration)
        sd = np.where(outside, 0.0, sd)
        u = np.where(outside, 0.0, u)
        return s, sd, u

    def sample(self, t):
        """(θ, θ̇, θ̈) at t: (5,) each for a scalar t, (n,5) for an array; rad, rad/s, rad/s²."""
        s, sd, u = self.path_state(t)
        q, qs, qss = self.path(s), self.path(s, 1), self.path(s, 2)
        sd_, u_ = np.asarray(sd)[..., None], np.asarray(u)[..., None]
        return q, qs * sd_, qss * sd_**2 + qs * u_

    def time_scaled(self, factor: float) -> "JointTrajectory":
        """The same path with every time divided by ``factor`` (factor > 1: faster)."""
        return JointTrajectory.from_speeds(self.path, self.s_grid, self.sd_grid * factor,
                                           timing=self.timing)


def hold_trajectory(path, duration: float, timing: str = "recorded") -> JointTrajectory:
    """A trajectory that stands still at ``path(0)`` for ``duration`` s (a stationary program)."""
    s1 = float(path.path_interval[1])
    s0 = float(path.path_interval[0])
    sd = (s1 - s0) / max(duration, 1e-9)
    traj = JointTrajectory.from_speeds(path, [s0, s1], [sd, sd], timing=timing)
    traj.velocity_ratio = traj.acceleration_ratio = 0.0
    traj.timings = {"toppra_s": 0.0, "toppra_total_s": 0.0, "check_s": 0.0, "retime_s": 0.0,
                    "attempts": 0, "gridpoints": 2, "shrink": 1.0}
    return traj


def step_ratios(traj: JointTrajectory, limits: LimitModel, dense: int = DENSE) -> tuple[np.ndarray, np.ndarray]:
    """Per grid step: largest velocity and acceleration-row ratio (G−1,) each (1.0 = at the limit).

    Evaluated at ``dense`` + 1 points of every step (its two ends with that step's s̈, and
    evenly in s between): a grid ``dense`` times finer than toppra's.
    """
    s, sd, u = traj.s_grid, traj.sd_grid, traj.u
    m = len(u)
    f = np.arange(dense + 1) / dense
    ss = s[:-1, None] + np.diff(s)[:, None] * f[None, :]
    sds = np.sqrt(np.maximum(sd[:-1, None] ** 2 + 2 * u[:, None] * (ss - s[:-1, None]), 0.0))
    us = np.repeat(u[:, None], dense + 1, axis=1)
    ss, sds, us = ss.ravel(), sds.ravel(), us.ravel()
    path = traj.path
    q, qs, qss = path(ss), path(ss, 1), path(ss, 2)
    vr = np.max(np.abs(qs * sds[:, None]) / limits.vmax(q), axis=1).reshape(m, dense + 1).max(axis=1)
    a, b = limits.acceleration_rows(q, qs, qss)
    ar = np.max(np.abs(a * us[:, None] + b * (sds**2)[:, None]), axis=1).reshape(m, dense + 1).max(axis=1)
    return vr, ar


def check_limits(traj: JointTrajectory, limits: LimitModel) -> tuple[float, float]:
    """Largest velocity and acceleration ratios of ``traj`` against ``limits`` (dense, :func:`step_ratios`)."""
    vr, ar = step_ratios(traj, limits)
    return float(vr.max()), float(ar.max())


def refine_grid(grid: np.ndarray, steps: np.ndarray, factor: int = 4, spread: int = 2) -> np.ndarray:
    """Split the grid steps ``steps`` (and ``spread`` neighbours each side) in ``factor`` parts."""
    m = len(grid) - 1
    mark = np.zeros(m, dtype=bool)
    for d in range(-spread, spread + 1):
        idx = np.clip(steps + d, 0, m - 1)
        mark[idx] = True
    i = np.flatnonzero(mark)
    frac = np.arange(1, factor) / factor
    extra = (grid[i][:, None] + (grid[i + 1] - grid[i])[:, None] * frac).ravel()
    return np.union1d(grid, extra)


def slowed_stretches(traj: JointTrajectory, cap: np.ndarray, t0: float = 0.0, below: float = 0.98,
                     min_lost_s: float = 5e-3, holds=()) -> list[dict]:
    """Stretches of the path where ṡ stays below ``below``·cap: a limit (or the rest at the ends)
    slowed the timing. Each: ``start_s``/``end_s`` (recorded time, s), ``played_start_s`` (time
    in the playback, s), ``factor`` (smallest ṡ/cap), ``lost_s`` (time added), ``why``
    ("rest": starting from or coming to rest at an end of the path; "stop": coming to rest
    before a hold (``holds``, (start, end) in s), STOP_ACCEL; "limit": a joint limit);
    those adding less than ``min_lost_s`` are left out."""
    sd, s, t = traj.sd_grid, traj.s_grid, traj.t_grid
    slow = sd < below * cap
    out = []
    if not slow.any():
        return out
    edges = np.flatnonzero(np.diff(np.concatenate([[0], slow.astype(int), [0]])))
    for a, b in zip(edges[0::2], edges[1::2]):
        i0, i1 = max(a - 1, 0), min(b, len(s) - 1)
        played = float(t[i1] - t[i0])
        ds = np.diff(s[i0:i1 + 1])
        capped = 2.0 * ds / np.maximum(cap[i0:i1][:] + cap[i0 + 1:i1 + 1], 1e-12)
        lost = played - float(np.sum(capped))
        if lost < min_lost_s:
            continue
        out.append({"start_s": float(t0 + s[i0]), "end_s": float(t0 + s[i1]), "played_start_s": float(t[i0]),
                    "factor": float(np.min(sd[a:b] / cap[a:b])), "lost_s": lost,
                    "why": ("rest" if a == 0 or b == len(s) else
                            "stop" if any(h0 - STOP_ZONE_S - 1e-9 <= s[i1] <= h1 for h0, h1 in holds) else "limit")})
    return out


def stop_zone(s: np.ndarray, holds) -> np.ndarray:
    """(len(s),) bool: path positions ``s`` within STOP_ZONE_S before a hold (``holds``:
    (start, end) pairs in s), where the robot comes to rest."""
    out = np.zeros(len(s), dtype=bool)
    for a, _ in holds:
        out |= (s >= a - STOP_ZONE_S) & (s <= a)
    return out


def run_toppra(prepared: PreparedPath, limits: LimitModel, gridpoints: np.ndarray,
               sd_max, margin: float, shrink: float | None = None):
    """One toppra call: (sd_vec or None, problem data, raw wall time of toppra alone).

    ``sd_max``: a number or a function gridpoints → ṡmax per gridpoint; toppra gets the limits ×
    ``shrink`` (default 1 − ``margin``).
    """
    shrink = 1.0 - margin if shrink is None else shrink
    cap = sd_max if callable(sd_max) else (lambda g, v=float(sd_max): np.full(len(g), v))
    holds = [h for h in getattr(prepared, "holds", []) if h[0] > prepared.path.path_interval[0]]
    cons = [_VelocityBound(limits, cap, shrink), _AccelerationBound(limits, shrink, holds)]
    t0 = time.perf_counter()
    inst = talgo.TOPPRA(cons, prepared.path, gridpoints=gridpoints, solver_wrapper="seidel")
    _, sd_vec, _ = inst.compute_parameterization(0.0, 0.0)
    raw = time.perf_counter() - t0
    if sd_vec is None or not np.all(np.isfinite(sd_vec)):
        data = inst.problem_data
        if getattr(data, "K", None) is None:  # toppra keeps no K when it fails: where did it?
            data.K = inst.compute_controllable_sets(0.0, 0.0)
        return None, data, raw
    return sd_vec, inst.problem_data, raw


def _where_failed(data, gridpoints: np.ndarray) -> float:
    K = getattr(data, "K", None)
    if K is not None:
        bad = np.flatnonzero(np.isnan(K).any(axis=1))
        if bad.size:
            return float(gridpoints[bad.max()])
    return float(gridpoints[0])


def retime(prepared: PreparedPath, limits: LimitModel, timing: str = DEFAULT_TIMING,
           time_factor: float = 1.0, margin: float = 1e-2, max_attempts: int = 5,
           check_tol: float = 0.0) -> JointTrajectory:
    """Time the prepared path (module docstring). Returns a densely checked :class:`JointTrajectory`.

    ``margin``: toppra first gets the limits × (1 − margin); ``max_attempts``: toppra calls in
    all (the retry sequence of the module docstring). Raises :class:`RetimeInfeasible`.
    """
    t_start = time.perf_counter()
    if timing not in SPEED_CAPS:
        raise PlaybackError(f"unknown timing {timing!r} (one of {', '.join(TIMINGS)})")
    base_cap = SPEED_CAPS[timing]
    factor = [1.0]   # the reduction of SD_CAP (optimal, process's gun-off stretches) after a toppra failure

    def cap(g):
        return np.minimum(base_cap(g, prepared, time_factor), SD_CAP * factor[0])

    if not prepared.moving:
        return _standing(prepared, float(cap(np.zeros(1))[0]), timing, t_start)
    grid = prepared.gridpoints
    shrink = 1.0 - margin
    raw_total = 0.0
    why = ""
    where = None
    refined = 0
    for attempt in range(1, max_attempts + 1):
        sd_vec, data, raw = run_toppra(prepared, limits, grid, cap, margin, shrink=shrink)
        raw_total += raw
        if sd_vec is None:
            where = _where_failed(data, grid)
            why = f"toppra: {data.return_code}"
            # a denser grid everywhere and, for ``optimal``, a lower ṡ cap
            if timing in ("optimal", "process"):
                factor[0] /= 4
            refined += 1
            grid = prepared.regrid(prepared.grid_factor * 2 ** refined, prepared.grid_err / 4 ** refined)
            continue
        t_check = time.perf_counter()
        traj, vr_s, ar_s = _checked(prepared, grid, sd_vec, limits, timing)
        vr, ar = traj.velocity_ratio, traj.acceleration_ratio
        worst = max(vr, ar)
        if worst <= 1.0 + check_tol:
            traj.timings = {"toppra_s": raw, "toppra_total_s": raw_total,
                            "check_s": time.perf_counter() - t_check,
                            "retime_s": time.perf_counter() - t_start,
                            "attempts": attempt, "gridpoints": int(len(grid)), "shrink": shrink,
                            "speed_cap_factor": factor[0]}
            traj.slowed = _slowed(traj, prepared, cap(grid), timing)
            return traj
        over = np.flatnonzero(np.maximum(vr_s, ar_s) > 1.0 + check_tol)
        why = (f"the timing found breaks a limit between gridpoints near s = "
               f"{grid[over[0]]:.3f} s (velocity ratio {vr:.4f}, acceleration ratio {ar:.4f})")
        where = float(grid[over[0]])
        grid = refine_grid(grid, over)  # denser where the limit was broken
        shrink = shrink / worst * (1.0 - 1e-3)  # and tightened by what it broke by
    raise _infeasible(prepared, where, why, max_attempts)


def _standing(prepared: PreparedPath, sd: float, timing: str, t_start: float) -> JointTrajectory:
    """The timing of a path that does not move (one hold): its length at path speed ``sd``."""
    traj = hold_trajectory(prepared.path, prepared.path.path_interval[1] / sd, timing)
    traj.timings["retime_s"] = time.perf_counter() - t_start
    return traj


def _checked(prepared: PreparedPath, grid: np.ndarray, sd_vec: np.ndarray, limits: LimitModel,
             timing: str) -> tuple[JointTrajectory, np.ndarray, np.ndarray]:
    """The trajectory of toppra's speeds ``sd_vec`` on ``grid``, its largest velocity and
    acceleration ratios set; with the ratios of every grid step (:func:`step_ratios`)."""
    traj = JointTrajectory.from_speeds(prepared.path, grid, sd_vec, timing=timing,
                                       smoothing_deviation_rad=prepared.deviation_rad,
                                       smoothing_deviation_m=prepared.deviation_m)
    vr_s, ar_s = step_ratios(traj, limits)
    traj.velocity_ratio, traj.acceleration_ratio = float(vr_s.max()), float(ar_s.max())
    return traj, vr_s, ar_s


def _slowed(traj: JointTrajectory, prepared: PreparedPath, cap: np.ndarray, timing: str) -> list[dict]:
    """The stretches a limit slowed (:func:`slowed_stretches`) against the ṡ cap ``cap`` on the grid."""
    if timing == "process":  # only the gun-on stretches, at the recorded speed, can be slowed
        cap = np.where(cap <= 1.0, cap, 0.0)
    return slowed_stretches(traj, cap, prepared.t0, holds=getattr(prepared, "holds", ()))


def _infeasible(prepared: PreparedPath, where: float | None, why: str, attempts: int) -> RetimeInfeasible:
    """The error after ``attempts`` toppra calls, the last of which failed at path position ``where`` (s)."""
    loc = ""
    if where is not None:
        loc = f" at path position s = {where:.3f} s (recorded time {prepared.t0 + where:.3f} s)"
    return RetimeInfeasible(f"no timing within the limits found{loc} after {attempts} toppra "
                            f"attempts: {why}", where)
