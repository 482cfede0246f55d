"""Spray deposition: the wet film a spray gun lays on a flat panel, integrated along its motion.

Footprint model — the beta distribution of Balkan & Arikan (1999, "Modeling of paint flow rate
flux for circular paint sprays by using experimental paint thickness distribution", Mechanics
Research Communications 26(5)): on a plane normal to the gun axis at axial distance h, the
film rate is rotationally symmetric with a finite radius R(h),

    f_n(r, h) = Q·η·β / (π R(h)²) · (1 − r²/R(h)²)^(β−1),   r < R(h)                  (P1)

whose integral over the plane is Q·η (flow × transfer efficiency). The spray is a cone from
the nozzle: R(h) = R₀·h/h₀ (the footprint radius grows with the standoff along the gun axis).
On a panel tilted against the axis the same flux per solid angle lands on a larger area; the
point-source projection of Conner et al. (2005, "Paint deposition modeling for trajectory
planning on automotive surfaces", IEEE T-ASE 2(4)) gives, for a panel point p at axial
distance h = (p − o)·a from the nozzle o (axis a), in the cone direction of angle α from the
axis, with γ the angle between that ray and the panel normal,

    f(p) = f_n(h·tan α, h) · cos γ / cos α                                              (P2)

(cos γ / cos α = o_w / h with o_w the nozzle's distance from the panel plane). (P2) keeps the
volume: over a plane the whole cone hits, the film rate integrates to Q·η for any tilt and
standoff — the mass balance the tests check on the grid.

The film is integrated along the motion (:func:`coat`): between samples the nozzle moves
linearly and the axis turns linearly (renormalised); each interval is cut into sub-steps no
longer than ``PaintParams.substep`` along the path, each deposited at its midpoint with the
interval's trigger value (held from the sample, as a gun's trigger is read with each sample).
Everything is in the *panel's own frame*: u, v in the panel plane (m, origin at a corner),
w the outward normal of the painted face (towards the gun). The film is wet film thickness
in m (volume per area). The deposition over the cells (:func:`deposit_boxes`) is written once,
under the project's one compile switch (:mod:`robot_models._jit`): compiled by Numba when it is
on, the same source run by numpy when it is off.

Units: SI; flow in m³/s; the trigger (spray) a flow fraction 0…1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_models._jit import cells, column, jit


#: the gun parameters a motion file's ``process`` object carries: its key (SI) and the
#: :class:`PaintParams` field it holds
PROCESS_FIELDS = (("flow_m3_s", "flow"), ("transfer_efficiency", "efficiency"),
                  ("footprint_radius_m", "footprint_radius"), ("standoff_m", "standoff"), ("beta", "beta"))


@dataclass
class PaintParams:
    """Gun and film-grid parameters. The dissertation gives none: every value is an assumption
    (a reasonable air-spray gun; DESIGN.md section 7)."""

    flow: float = 200e-6 / 60.0       # m³/s, paint flow at full trigger. Assumption: 200 ml/min
    efficiency: float = 0.5           # -, transfer efficiency η (share of the flow that lands). Assumption
    footprint_radius: float = 0.075   # m, footprint radius R₀ at the standoff h₀ (P1). Assumption: 15 cm wide
    standoff: float = 0.25            # m, standoff h₀ at which the radius is R₀ (P1). Assumption
    beta: float = 2.0                 # -, beta-distribution exponent β of (P1), ≥ 1. Assumption
    cell: float = 0.002               # m, film grid cell (square)
    substep: float = 0.008            # m, longest path between deposition points (coat). Assumption: ripple < 0.5 %

    def validate(self) -> None:
        for name in ("flow", "footprint_radius", "standoff", "cell", "substep"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive, got {v}")
        if not 0 < self.efficiency <= 1:
            raise ValueError(f"efficiency must be in (0, 1], got {self.efficiency}")
        if not (math.isfinite(self.beta) and self.beta >= 1):
            raise ValueError(f"beta must be at least 1, got {self.beta}")

    @property
    def tan_half_angle(self) -> float:
        """tan of the spray cone's half angle, R₀/h₀ (P1)."""
        return self.footprint_radius / self.standoff

    def process(self) -> dict:
        """The gun parameters as the ``process`` object of a motion file (SI keys)."""
        return {"gun": "beta-footprint", **{key: getattr(self, name) for key, name in PROCESS_FIELDS}}

    @classmethod
    def from_process(cls, process: dict | None) -> "PaintParams":
        """The defaults with the gun parameters a motion file's ``process`` object gives."""
        p = cls()
        for key, name in PROCESS_FIELDS:
            if process and key in process:
                setattr(p, name, float(process[key]))
        return p


@dataclass(frozen=True)
class PanelGrid:
    """A grid of square cells over a ``width`` × ``height`` m panel in its own frame.

    Cell (i, j) covers v ∈ [i·cell, (i+1)·cell), u ∈ [j·cell, (j+1)·cell); the film arrays are
    (nv, nu), row i = v (up), column j = u (lateral).
    """

    width: float
    height: float
    cell: float

    @property
    def shape(self) -> tuple[int, int]:
        return int(math.ceil(self.height / self.cell - 1e-9)), int(math.ceil(self.width / self.cell - 1e-9))

    @property
    def cell_area(self) -> float:
        return self.cell * self.cell

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres (u (nu,), v (nv,)) in m."""
        nv, nu = self.shape
        return (np.arange(nu) + 0.5) * self.cell, (np.arange(nv) + 0.5) * self.cell


def film_rate(grid: PanelGrid, nozzle, axis, params: PaintParams) -> np.ndarray:
    """Film rate (m/s) on every cell of ``grid`` for one gun pose at full flow, (P1) with (P2).

    ``nozzle`` (3,) m and ``axis`` (3,) unit, in the panel frame: the footprint of one pose (the
    tests check the model's shape with it); the integration along a motion is :func:`coat`.
    """
    out = np.zeros(grid.shape)
    _deposit(out, grid, np.asarray(nozzle, float)[None], np.asarray(axis, float)[None], np.ones(1), params)
    return out


def interval_length(p0, p1, a0, a1, params: PaintParams) -> np.ndarray:
    """Path length (m) of sample intervals, (K,) from nozzles p0, p1 (K, 3) and unit axes a0, a1
    (K, 3): the larger of the nozzle's step and the arc the footprint centre swings as the axis
    turns (at the standoff)."""
    step = np.linalg.norm(p1 - p0, axis=1)
    turn = np.linalg.norm(a1 - a0, axis=1) * params.standoff
    return np.maximum(step, turn)


@jit
def _groups(idx, length, s, substep: float) -> np.ndarray:
    """Group number of each sprayed interval ``idx`` (K,) with path ``length`` (K,), or −1 for one
    longer than ``substep`` (it is cut into sub-steps). Consecutive short intervals with the same
    trigger are grouped, from the first on, while their lengths sum to at most ``substep``."""
    gid = np.full(len(idx), -1, dtype=np.int64)
    g, acc, prev = -1, math.inf, -2
    for m in range(len(idx)):
        k, ell = idx[m], length[m]
        if ell > substep:
            acc = math.inf
            continue
        if k == prev + 1 and s[k] == s[prev] and acc + ell <= substep:
            acc += ell
        else:
            g, acc = g + 1, ell
        gid[m], prev = g, k
    return gid


def coat(grid: PanelGrid, t, nozzle, axis, spray, params: PaintParams, out: np.ndarray | None = None) -> np.ndarray:
    """Wet film (m) on ``grid`` from a gun moving through samples (panel frame).

    t (N,) s increasing; nozzle (N, 3) m; axis (N, 3) (normalised here); spray (N,) flow
    fraction 0…1, held over the interval that starts at its sample. Adds into ``out`` if given.
    The volume on the panel is ``film.sum() * grid.cell_area``.

    Deposition points no further apart than ``params.substep`` along the path (midpoint rule in
    time): an interval longer than that is cut into equal sub-steps, each deposited at its
    midpoint; consecutive shorter ones with the same trigger are taken together while their path
    stays within it, deposited once at the middle of their time span (the pose interpolated in
    the interval it falls in) with their whole time. The volume is exact either way.
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(nozzle, dtype=float)
    a = np.asarray(axis, dtype=float)
    s = np.asarray(spray, dtype=float)
    film = np.zeros(grid.shape) if out is None else out
    if len(t) < 2:
        return film
    dt = np.diff(t)
    on = (s[:-1] > 0) & (dt > 0)
    idx = np.flatnonzero(on)
    if not len(idx):
        return film
    a = a / np.linalg.norm(a, axis=1)[:, None]
    length = interval_length(p[idx], p[idx + 1], a[idx], a[idx + 1], params)
    gid = _groups(idx, length, s, params.substep)
    # long intervals: n equal sub-steps each
    long_ = idx[gid < 0]
    n = np.ceil(length[gid < 0] / params.substep).astype(np.int64)
    k = np.repeat(long_, n)
    frac = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n) + 0.5) / np.repeat(n, n)
    w = (s[k] * dt[k]) / np.repeat(n, n)
    # groups of short intervals: one point at the middle of their time span
    short = gid >= 0
    first = np.flatnonzero(short & np.r_[True, gid[1:] != gid[:-1]])  # each group's first and last interval
    if len(first):
        ends = np.flatnonzero(short & np.r_[gid[1:] != gid[:-1], True])
        k0, k1 = idx[first], idx[ends]
        t_mid = 0.5 * (t[k0] + t[k1 + 1])
        kg = np.clip(np.searchsorted(t, t_mid, side="right") - 1, k0, k1)
        k = np.r_[k, kg]
        frac = np.r_[frac, (t_mid - t[kg]) / dt[kg]]
        w = np.r_[w, s[k0] * (t[k1 + 1] - t[k0])]
    P = p[k] + (p[k + 1] - p[k]) * frac[:, None]
    A = a[k] + (a[k + 1] - a[k]) * frac[:, None]
    A /= np.linalg.norm(A, axis=1)[:, None]
    _deposit(film, grid, P, A, w, params)
    return film


def _footprint_boxes(grid: PanelGrid, P, A, params: PaintParams):
    """Cell index box (i0, i1, j0, j1) of each pose's footprint on the panel (clipped to it).

    The cone's rim rays are intersected with the plane w = 0; a rim ray that misses it (the cone
    grazes the panel) leaves the box open towards the whole panel on that side.
    """
    nv, nu = grid.shape
    tan_a = params.tan_half_angle
    # two unit vectors normal to each axis
    ref = np.where(np.abs(A[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    e1 = np.cross(A, ref)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(A, e1)
    phi = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
    rays = A[:, None, :] + tan_a * (np.cos(phi)[None, :, None] * e1[:, None, :] + np.sin(phi)[None, :, None] * e2[:, None, :])
    down = -rays[..., 2]  # ray component towards the panel (−w)
    hit = down > 1e-9
    lam = np.where(hit, P[:, None, 2] / np.where(hit, down, 1.0), 0.0)
    pu = P[:, None, 0] + lam * rays[..., 0]
    pv = P[:, None, 1] + lam * rays[..., 1]
    big = 1e9
    umin = np.where(hit, pu, np.where(rays[..., 0] < 0, -big, big)).min(axis=1)
    umax = np.where(hit, pu, np.where(rays[..., 0] > 0, big, -big)).max(axis=1)
    vmin = np.where(hit, pv, np.where(rays[..., 1] < 0, -big, big)).min(axis=1)
    vmax = np.where(hit, pv, np.where(rays[..., 1] > 0, big, -big)).max(axis=1)
    # a polygon of 16 rim points lies inside the conic: widen by the chord sagitta (1 − cos(π/16))
    pad_u = 0.02 * (umax - umin) + grid.cell
    pad_v = 0.02 * (vmax - vmin) + grid.cell
    c = grid.cell
    j0 = np.clip(np.floor((umin - pad_u) / c), 0, nu).astype(np.int64)
    j1 = np.clip(np.ceil((umax + pad_u) / c), 0, nu).astype(np.int64)
    i0 = np.clip(np.floor((vmin - pad_v) / c), 0, nv).astype(np.int64)
    i1 = np.clip(np.ceil((vmax + pad_v) / c), 0, nv).astype(np.int64)
    front = (P[:, 2] > 0) & hit.any(axis=1)  # the nozzle in front of the painted face, aiming at its plane
    return i0, np.where(front, i1, i0), j0, np.where(front, j1, j0)


def _deposit(film, grid: PanelGrid, P, A, weight, params: PaintParams) -> None:
    """film += Σ_k weight_k · f(P_k, A_k) (P1, P2), weight in s (time × trigger fraction)."""
    i0, i1, j0, j1 = _footprint_boxes(grid, P, A, params)
    keep = (i1 > i0) & (j1 > j0) & (weight > 0)
    if not keep.any():
        return
    deposit_boxes(film, float(grid.cell), *(np.ascontiguousarray(x[keep]) for x in (P, A, weight, i0, i1, j0, j1)),
                  params.tan_half_angle ** 2, params.flow * params.efficiency * params.beta / math.pi,
                  float(params.beta))


@jit(error_model="numpy")  # no zero division can occur (h ≥ 1 nm, tan2 > 0): let LLVM vectorise
def deposit_boxes(film, cell, P, A, weight, i0, i1, j0, j1, tan2, gain, beta) -> None:
    """film (nv, nu) += Σ_k weight_k · f(P_k, A_k) over each pose's cell box [i0, i1) × [j0, j1).

    (P1) with R = h·tan α_max written in the cone angle: f_n = Q·η·β/(π tan²α_max h²)·x^(β−1),
    x = 1 − tan²α / tan²α_max; times o_w/h (P2). ``gain`` = Q·η·β/π (m³/s), ``tan2`` = tan²α_max.

    One pose at a time, loops over its box's rows and cells (:func:`robot_models._jit.cells`):
    Numba compiles them cell by cell, numpy runs each pose's box as one block of array
    expressions; both evaluate the same expressions in the same order. h, the axial distance of
    a cell, is floored at 1 nm so that a cell beside or behind the nozzle gives x < 0 (no film)
    without a division by zero: x > 0 needs the cell within ≈ h of the nozzle, where o_w ≤ h
    makes the film 0.
    """
    c1 = 1.0 + 1.0 / tan2
    uc = (np.arange(film.shape[1]) + 0.5) * cell  # cell centres, u (m)
    vc = column((np.arange(film.shape[0]) + 0.5) * cell)  # and v
    for k in range(P.shape[0]):
        ow = P[k, 2]
        pu = P[k, 0]
        pv = P[k, 1]
        a0 = A[k, 0]
        a1 = A[k, 1]
        a2ow = A[k, 2] * ow
        g = gain / tan2 * weight[k] * ow
        for i in cells(i0[k], i1[k]):
            dv = vc[i] - pv
            b = a1 * dv - a2ow
            q = dv * dv + ow * ow
            for j in cells(j0[k], j1[k]):
                du = uc[j] - pu
                h = np.maximum(a0 * du + b, 1e-9)  # (p − o)·a
                x = np.maximum(c1 - (du * du + q) / (h * h * tan2), 0.0)  # 1 − tan²α/tan²α_max
                if beta != 2.0:
                    x = (x > 0.0) * x ** (beta - 1.0)
                film[i, j] += x * (g / (h * h * h))  # (P1)·o_w/h (P2)
