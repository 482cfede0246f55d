"""The coats a program lays down on the panel, and their figures (DESIGN.md 7; issue 19).

Three coats, all on the grid of the panel's own frame (:mod:`trainer.paint.panel`):

- the painter's: the true tool path during recording (the operator's pose and trigger at the
  sample times, :func:`operator_coat`);
- the program's: the recorded samples (:func:`program_coat`);
- the robot's: the executed tool during playback, with the panel moved by the frame B with the
  work piece (:func:`program_coat` of the executed program with ``work_frame=B``).

The gun is the program's tool-marker frame C: the nozzle at its origin, the spray along its z
axis (the marker's rod, ``trainer.record.operators``; in assisted mode C = T·E, the tool).
Samples are in the program's ``base_frame`` (base coordinates = base_frame·C); the panel
sits at ``work_frame``·P in the base frame (default: the program's own base_frame, where the
work piece was when it was taught).

**Painted area** (:func:`painted_area`): the cells where the *reference* coat is at least
:data:`PAINTED_SHARE` (50 %) of the reference's median over the cells it reaches (film > 0).
The figures of a coat are taken over the reference's painted area: mean, std, min, max,
uniformity 1 − std/mean; coverage: the share of the panel's area where the coat is at least
50 % of the reference's median (for the reference itself, the painted area over the panel
area); overspray: the share of the paint that would land on a plane (flow × efficiency ×
spray-on time) which misses the panel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_models.paint import PaintParams, PanelGrid, coat, interval_length
from trainer.paint.panel import panel_grid, panel_pose

#: share of the reference's median film that makes a cell "painted"
PAINTED_SHARE = 0.5


@dataclass
class Coat:
    """A film map: ``film`` (nv, nu) m of wet film on ``grid`` (row = v up, column = u lateral);
    ``spray_on_s`` the flow-weighted spray-on time (s); ``params`` the gun."""

    film: np.ndarray
    grid: PanelGrid
    spray_on_s: float
    params: PaintParams
    spray_assumed: bool = False  # no trigger in the program: the gun counted as on throughout

    @property
    def volume_m3(self) -> float:
        """Volume on the panel (m³)."""
        return float(self.film.sum() * self.grid.cell_area)

    @property
    def sprayed_volume_m3(self) -> float:
        """What lands on a plane that catches the whole spray: flow × efficiency × spray-on time."""
        return self.params.flow * self.params.efficiency * self.spray_on_s

    def extent_m(self) -> tuple[float, float, float, float]:
        """(u0, u1, v0, v1) of the map in the panel frame, m (for drawing)."""
        nv, nu = self.grid.shape
        return 0.0, nu * self.grid.cell, 0.0, nv * self.grid.cell


def gun_in_panel(poses_base: np.ndarray, work_frame: np.ndarray | None = None):
    """Nozzle (N, 3) m and axis (N, 3) in the panel frame for gun poses (N, 4, 4) in the base frame."""
    W = np.eye(4) if work_frame is None else np.asarray(work_frame, dtype=float)
    Q = np.linalg.inv(W @ panel_pose())
    nozzle = poses_base[:, :3, 3] @ Q[:3, :3].T + Q[:3, 3]
    axis = poses_base[:, :3, 2] @ Q[:3, :3].T
    return nozzle, axis


def coat_of_poses(t, poses_base, spray, params: PaintParams, work_frame=None, spray_assumed=False) -> Coat:
    """The coat of gun poses (N, 4, 4, base frame) at times t (N,) s with trigger spray (N,)."""
    t = np.asarray(t, dtype=float)
    spray = np.clip(np.asarray(spray, dtype=float), 0.0, 1.0)
    grid = panel_grid(params.cell)
    nozzle, axis = gun_in_panel(np.asarray(poses_base, dtype=float), work_frame)
    film = coat(grid, t, nozzle, axis, spray, params)
    on_s = float(np.sum(spray[:-1] * np.diff(t))) if len(t) > 1 else 0.0
    return Coat(film, grid, on_s, params, spray_assumed)


def program_spray(program) -> tuple[np.ndarray, bool]:
    """The program's trigger (N,), and whether it was assumed (no trigger: on throughout)."""
    if program.spray is None:
        return np.ones(len(program.t)), True
    return np.asarray(program.spray, dtype=float), False


def program_params(program, params: PaintParams | None) -> PaintParams:
    """The gun to paint with: ``params`` if given, else the program's ``process``, else defaults."""
    if params is not None:
        return params
    return PaintParams.from_process(program.process)


def program_coat(program, params: PaintParams | None = None, work_frame=None) -> Coat:
    """The coat the program's samples describe; ``work_frame``: where the panel is (base frame,
    default the program's own base_frame)."""
    base = np.asarray(program.base_frame, dtype=float)
    poses = np.einsum("ij,njk->nik", base, program.poses())
    spray, assumed = program_spray(program)
    return coat_of_poses(program.t, poses, spray, program_params(program, params),
                         base if work_frame is None else work_frame, assumed)


def operator_coat(operator, t, params: PaintParams, spray=None) -> Coat:
    """The painter's coat: the operator's true marker pose and trigger at the times t (s);
    ``spray`` (N,): the trigger already read at those times (a recording's), else asked here."""
    t = np.asarray(t, dtype=float)
    poses = operator.poses(t) if hasattr(operator, "poses") else np.array([operator.pose(float(x)) for x in t])
    if spray is None:
        spray = np.array([operator.spray(float(x)) for x in t])
    return coat_of_poses(t, poses, spray, params)


def painted_threshold(reference: Coat) -> float | None:
    """m: 50 % of the reference coat's median over the cells it reaches (None if it reaches none)."""
    reached = reference.film[reference.film > 0]
    return PAINTED_SHARE * float(np.median(reached)) if len(reached) else None


def painted_area(reference: Coat, threshold: float | None = None) -> np.ndarray:
    """Boolean (nv, nu): the cells where the reference coat is ≥ 50 % of its median over the
    cells it reaches (``threshold``: that value, if already known)."""
    threshold = painted_threshold(reference) if threshold is None else threshold
    if threshold is None:
        return np.zeros(reference.film.shape, dtype=bool)
    return reference.film >= threshold


def film_figures(c: Coat, reference: Coat | None = None, threshold: float | None = None) -> dict:
    """The report figures of coat ``c`` over the painted area of ``reference`` (default ``c``);
    ``threshold``: the reference's :func:`painted_threshold`, if already known."""
    ref = c if reference is None else reference
    if threshold is None:  # one median of the reference (the painted area's and coverage's)
        threshold = painted_threshold(ref)
    area = painted_area(ref, threshold)
    out = {"spray_on_s": c.spray_on_s, "spray_flow_m3_s": c.params.flow,
           "transfer_efficiency": c.params.efficiency, "deposited_volume_m3": c.volume_m3,
           "film_mean_m": None, "film_std_m": None, "film_min_m": None, "film_max_m": None,
           "film_uniformity": None, "film_coverage": 0.0,
           "overspray_fraction": None, "painted_area_m2": float(area.sum() * c.grid.cell_area),
           "spray_assumed": c.spray_assumed}
    if c.sprayed_volume_m3 > 0:
        out["overspray_fraction"] = max(0.0, 1.0 - c.volume_m3 / c.sprayed_volume_m3)
    if not area.any():
        return out
    f = c.film[area]
    mean = float(f.mean())
    out.update({"film_mean_m": mean, "film_std_m": float(f.std()), "film_min_m": float(f.min()),
                "film_max_m": float(f.max()),
                "film_uniformity": 1.0 - float(f.std()) / mean if mean > 0 else None,
                "film_coverage": float((c.film >= threshold).mean())})
    return out


def film_difference(c: Coat, reference: Coat, threshold: float | None = None) -> dict:
    """Cell-by-cell difference of coat ``c`` to ``reference`` over the reference's painted area,
    RMS and max |difference| relative to the reference's mean there (``threshold``: the
    reference's :func:`painted_threshold`, if already known)."""
    area = painted_area(reference, threshold)
    if not area.any() or c.film.shape != reference.film.shape:
        return {"film_program_mean_m": None, "film_diff_rms_rel": None, "film_diff_max_rel": None}
    ref_mean = float(reference.film[area].mean())
    d = c.film[area] - reference.film[area]
    return {"film_program_mean_m": ref_mean, "film_diff_rms_rel": math.sqrt(float(np.mean(d * d))) / ref_mean,
            "film_diff_max_rel": float(np.abs(d).max()) / ref_mean}


class LiveCoat:
    """The coat growing sample by sample, for a live view (the GUI) during recording or playback.

    ``add(t, pose, spray)`` with the gun pose (4×4, base frame) and trigger of each new sample
    deposits the intervals up to it (their trigger held, as :func:`coat`); ``coat`` is the
    :class:`Coat` so far (the same film as :func:`coat_of_poses` of all samples). Short intervals
    are deposited together, as :func:`coat` does: ``film`` lags by the stretch of at most one
    sub-step still open, which ``coat`` includes. ``work_frame``: where the panel is (base frame;
    default where it was taught).
    """

    def __init__(self, params: PaintParams | None = None, work_frame=None):
        self.params = params or PaintParams()
        self.work_frame = work_frame
        self.grid = panel_grid(self.params.cell)
        self.film = np.zeros(self.grid.shape)
        self.spray_on_s = 0.0
        self._last = None     # (t, nozzle (3,), unit axis (3,), spray) of the previous sample
        self._open: list = []  # the samples of the group of short intervals not yet deposited
        self._open_m = 0.0     # m, their path

    def add(self, t: float, pose, spray: float = 1.0) -> None:
        nozzle, axis = gun_in_panel(np.asarray(pose, dtype=float)[None], self.work_frame)
        now = (float(t), nozzle[0], axis[0] / np.linalg.norm(axis[0]), min(max(float(spray), 0.0), 1.0))
        last = self._last
        if last is not None and now[0] > last[0] and last[3] > 0:
            self.spray_on_s += last[3] * (now[0] - last[0])
            ell = float(interval_length(last[1][None], now[1][None], last[2][None], now[2][None], self.params)[0])
            sub = self.params.substep
            if self._open and ell <= sub and self._open[-1] is last and self._open[0][3] == last[3] \
                    and self._open_m + ell <= sub:
                self._open.append(now)
                self._open_m += ell
            else:
                self._flush(self.film)
                if ell > sub:
                    self._deposit([last, now], self.film)
                else:
                    self._open, self._open_m = [last, now], ell
        else:
            self._flush(self.film)
        self._last = now

    def extend(self, t, poses, spray=None) -> None:
        """:meth:`add` for many samples at once (times (m,), poses (m, 4, 4), trigger (m,) or
        None: on), in one :func:`coat` call: the same film, at a fraction of the cost per sample."""
        t = np.asarray(t, dtype=float)
        if not len(t):
            return
        s = np.ones(len(t)) if spray is None else np.clip(np.asarray(spray, dtype=float), 0.0, 1.0)
        nozzle, axis = gun_in_panel(np.asarray(poses, dtype=float), self.work_frame)
        axis = axis / np.linalg.norm(axis, axis=1)[:, None]
        self._flush(self.film)
        if self._last is not None:
            t0, n0, a0, s0 = self._last
            keep = t > t0
            t, nozzle, axis, s = (np.concatenate([[t0], t[keep]]), np.vstack([n0, nozzle[keep]]),
                                  np.vstack([a0, axis[keep]]), np.concatenate([[s0], s[keep]]))
        if len(t) > 1:
            coat(self.grid, t, nozzle, axis, s, self.params, out=self.film)
            self.spray_on_s += float(np.sum(s[:-1] * np.diff(t)))
        self._last = (float(t[-1]), nozzle[-1], axis[-1], float(s[-1]))

    def _deposit(self, samples, film) -> None:
        t, n, a, s = zip(*samples)
        coat(self.grid, t, np.array(n), np.array(a), [*s[:-1], 0.0], self.params, out=film)

    def _flush(self, film) -> None:
        if self._open:
            self._deposit(self._open, film)
            self._open, self._open_m = [], 0.0

    @property
    def coat(self) -> Coat:
        film = self.film
        if self._open:
            film = film.copy()
            self._deposit(self._open, film)
        return Coat(film, self.grid, self.spray_on_s, self.params)
