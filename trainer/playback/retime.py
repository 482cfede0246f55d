"""Retiming with toppra: the fastest timing of the prepared path under the hydraulic limits.

Path θ(s), s = recorded time (prepare.py); toppra finds the path speed ṡ(s) on the grid
s_0 … s_N that is largest everywhere subject to, at every gridpoint (and, with toppra's
interpolation discretisation, at the end of every step too):

- velocity: |θ'_j(s)|·ṡ ≤ θ̇max_j(θ(s))                      → x = ṡ² ≤ min_j (θ̇max_j/|θ'_j|)²
- torque:   |M(θ)·(θ'(s)·s̈ + θ''(s)·ṡ²)|_j ≤ τmax_j(θ(s))     (limits.py)
- timing:   ṡ ≤ ṡmax: ``optimal`` — no bound but ``SD_CAP`` (100× the recorded speed, binding
  only where the joints barely move, e.g. in a pause, which then lasts 1/100 of its recorded
  time); ``recorded`` — ṡmax = 1,
  the recorded timing wherever it is within the limits, slower only where a limit would be
  broken; ``scaled`` — ṡmax = 1/``time_factor``: the recorded timing × factor, likewise.
- rest to rest: ṡ(0) = ṡ(end) = 0.

toppra is handed the limits times (1 − ``margin``) so that the result, checked afterwards at
the gridpoints (both one-sided accelerations) and the midpoints between them, stays within the
full limits. The time parametrisation is the one toppra's ParametrizeConstAccel describes:
s̈ constant on each grid step, t_i from Δt = 2Δs/(ṡ_i + ṡ_{i+1}).

A failed or ``None`` toppra result is an expected outcome: :func:`retime` retries with a
denser grid, and then raises :class:`RetimeInfeasible` (a PlaybackError) saying where on the
path (path position, recorded time) and why.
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
from trainer.playback.prepare import PreparedPath, make_gridpoints

TIMINGS = ("optimal", "recorded", "scaled")
SD_CAP = 100.0        # -, largest path speed ṡ in ``optimal``: where θ' ≈ 0 (a pause, the rest at
                      # the ends) only this bounds ṡ; toppra's seidel solver fails on x = ṡ² ≳ 1e5
logging.getLogger("toppra").setLevel(logging.ERROR)


class RetimeInfeasible(PlaybackError):
    """toppra found no timing; ``s`` the path position (s of recorded time) where it failed."""

    def __init__(self, message: str, s: float | None = None):
        super().__init__(message)
        self.s = s


class _VelocityBound(LinearConstraint):
    """x = ṡ² ≤ min(min_j (θ̇max_j/|θ'_j|)², ṡmax²) at each gridpoint."""

    def __init__(self, limits: LimitModel, sd_max: float, shrink: float):
        super().__init__()
        self.limits, self.sd_max, self.shrink = limits, float(sd_max), float(shrink)
        self.dof = 5

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        q, qs = path(gridpoints), path(gridpoints, 1)
        vmax = self.limits.vmax(q) * self.shrink
        with np.errstate(divide="ignore"):
            ratio = np.where(np.abs(qs) > 1e-12, vmax / np.abs(qs), np.inf)
        xmax = np.minimum(np.min(ratio, axis=1) ** 2, self.sd_max**2)
        xbound = np.stack([np.zeros_like(xmax), xmax], axis=1)
        return None, None, None, None, None, None, xbound


class _TorqueBound(LinearConstraint):
    """−1 ≤ (M(θ)·(θ' u + θ'' x))_j / τmax_j ≤ 1, interpolation discretisation."""

    def __init__(self, limits: LimitModel, shrink: float):
        super().__init__()
        self.limits, self.shrink = limits, float(shrink)
        self.dof = 5
        self.identical = True
        self.discretization_type = DiscretizationType.Interpolation

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        q, qs, qss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
        M = self.limits.mass_matrix(q)
        tmax = self.limits.tau_max(q) * self.shrink
        a = np.einsum("nij,nj->ni", M, qs) / tmax
        b = np.einsum("nij,nj->ni", M, qss) / tmax
        c = np.zeros_like(a)
        F = np.vstack([np.eye(5), -np.eye(5)])
        g = np.ones(10)
        return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)


@dataclass
class JointTrajectory:
    """θ(t) for 0 ≤ t ≤ duration: the path at s(t), s̈ constant on each grid step.

    ``s_grid``, ``sd_grid`` (G,) the grid and toppra's path speeds, ``t_grid`` (G,) the times,
    ``u`` (G−1,) the path accelerations. ``velocity_ratio``/``acceleration_ratio``: largest
    |θ̇_j|/θ̇max_j and |(M θ̈)_j|/τmax_j found by the check; ``timings``: wall times (s) of the
    stages and of the raw toppra call (``toppra_s``); ``smoothing_deviation_rad``/``_m``.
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


def step_ratios(traj: JointTrajectory, limits: LimitModel) -> tuple[np.ndarray, np.ndarray]:
    """Per grid step: largest velocity and torque ratio (G−1,) each (1.0 = at the limit).

    Evaluated at both ends of every step (with that step's s̈) and at its midpoint (in s).
    """
    s, sd, u = traj.s_grid, traj.sd_grid, traj.u
    m = len(u)
    s_mid = 0.5 * (s[1:] + s[:-1])
    sd_mid = np.sqrt(np.maximum(sd[:-1] ** 2 + 2 * u * (s_mid - s[:-1]), 0.0))
    ss = np.concatenate([s[:-1], s[1:], s_mid])
    sds = np.concatenate([sd[:-1], sd[1:], sd_mid])
    us = np.concatenate([u, u, u])
    path = traj.path
    q, qs, qss = path(ss), path(ss, 1), path(ss, 2)
    dq = qs * sds[:, None]
    ddq = qss * (sds**2)[:, None] + qs * us[:, None]
    vr = np.max(np.abs(dq) / limits.vmax(q), axis=1).reshape(3, m).max(axis=0)
    tau = np.einsum("nij,nj->ni", limits.mass_matrix(q), ddq)
    ar = np.max(np.abs(tau) / limits.tau_max(q), axis=1).reshape(3, m).max(axis=0)
    return vr, ar


def check_limits(traj: JointTrajectory, limits: LimitModel) -> tuple[float, float]:
    """Largest velocity and torque ratios of ``traj`` against ``limits`` (see :func:`step_ratios`)."""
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


def _sd_max(timing: str, time_factor: float) -> float:
    if timing == "optimal":
        return SD_CAP
    if timing == "recorded":
        return 1.0
    if timing == "scaled":
        if not time_factor > 0:
            raise PlaybackError(f"scaled timing needs a positive time factor, got {time_factor}")
        return 1.0 / time_factor
    raise PlaybackError(f"unknown timing {timing!r} (one of {', '.join(TIMINGS)})")


def run_toppra(prepared: PreparedPath, limits: LimitModel, gridpoints: np.ndarray,
               sd_max: float, margin: float):
    """One toppra call: (sd_vec or None, problem data, raw wall time of toppra alone)."""
    shrink = 1.0 - margin
    cons = [_VelocityBound(limits, sd_max, shrink), _TorqueBound(limits, shrink)]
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


def retime(prepared: PreparedPath, limits: LimitModel, timing: str = "optimal",
           time_factor: float = 1.0, margin: float = 1e-2, max_attempts: int = 3,
           check_tol: float = 1e-6) -> JointTrajectory:
    """Time the prepared path (module docstring). Returns a checked :class:`JointTrajectory`.

    ``margin``: toppra gets the limits × (1 − margin); ``max_attempts``: grids tried, each
    with twice the steps of the one before. Raises :class:`RetimeInfeasible` if none works.
    """
    t_start = time.perf_counter()
    sd_max = _sd_max(timing, time_factor)
    grid = prepared.gridpoints
    raw_total = 0.0
    why = ""
    where = None
    for attempt in range(1, max_attempts + 1):
        sd_vec, data, raw = run_toppra(prepared, limits, grid, sd_max, margin)
        raw_total += raw
        if sd_vec is None:
            where = _where_failed(data, grid)
            why = f"toppra: {data.return_code}"
        else:
            t_check = time.perf_counter()
            traj = JointTrajectory.from_speeds(prepared.path, grid, sd_vec, timing=timing,
                                               smoothing_deviation_rad=prepared.deviation_rad,
                                               smoothing_deviation_m=prepared.deviation_m)
            vr_s, ar_s = step_ratios(traj, limits)
            vr, ar = float(vr_s.max()), float(ar_s.max())
            traj.velocity_ratio, traj.acceleration_ratio = vr, ar
            if max(vr, ar) <= 1.0 + check_tol:
                traj.timings = {"toppra_s": raw, "toppra_total_s": raw_total,
                                "check_s": time.perf_counter() - t_check,
                                "retime_s": time.perf_counter() - t_start,
                                "attempts": attempt, "gridpoints": int(len(grid))}
                return traj
            over = np.flatnonzero(np.maximum(vr_s, ar_s) > 1.0 + check_tol)
            why = (f"the timing found breaks a limit between gridpoints near s = "
                   f"{grid[over[0]]:.3f} s (velocity ratio {vr:.4f}, torque ratio {ar:.4f})")
            where = float(grid[over[0]])
            grid = refine_grid(grid, over)  # denser grid where the limit was broken
            continue
        # toppra failed: a denser grid everywhere and, for ``optimal``, a lower ṡ cap
        if timing == "optimal":
            sd_max = sd_max / 4
        grid = make_gridpoints(prepared.path, prepared.knots, prepared.grid_factor * 2 ** attempt,
                               prepared.grid_err / 4 ** attempt)
    loc = ""
    if where is not None:
        loc = f" at path position s = {where:.3f} s (recorded time {prepared.t0 + where:.3f} s)"
    raise RetimeInfeasible(f"no timing within the limits found{loc} after {max_attempts} grids: {why}", where)
