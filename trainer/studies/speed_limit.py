"""Highest operator speed at which tracking holds, by bisection (Sections 5.2, 8.3).

Tracking "holds" for a run when no protective stop happened: the marker stayed inside the
sensor's range (4.3) and no other supervision tripped. The speed of a built-in motion is
its path speed (0.3 m/s × factor); the search brackets the factor geometrically first,
then bisects to ``rel_tol``.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

from trainer.config import Config
from trainer.record.operators import BUILTINS, TimeScaled, make_operator
from trainer.record.run import record_run


@dataclass
class SweepPoint:
    speed_mps: float
    held: bool
    max_radial_deviation_m: float | None
    stop_reason: str | None


def tracking_holds(cfg: Config, operator_name: str, factor: float, duration: float | None) -> SweepPoint:
    op = make_operator(operator_name, factor)
    base_speed = getattr(op.inner if isinstance(op, TimeScaled) else op, "speed", 1.0)
    res = record_run(copy.deepcopy(cfg), op, duration=min(duration or op.duration, op.duration))
    r = res.report
    return SweepPoint(base_speed * factor, r["stop_reason"] is None, r["max_radial_deviation_m"], r["stop_reason"])


def highest_speed(cfg: Config, operator_name: str = "line", duration: float | None = None, start: float = 1.0,
                  rel_tol: float = 0.05, max_runs: int = 24) -> tuple[float, list[SweepPoint]]:
    """Speed factor bracket + bisection. Returns (highest speed held in m/s, the points tried)."""
    if operator_name not in BUILTINS or operator_name in ("step", "hold"):
        raise ValueError("sweep-speed needs a moving built-in motion: zigzag, circle, figure8 or line")
    points: list[SweepPoint] = []

    def probe(f):
        pt = tracking_holds(cfg, operator_name, f, duration)
        points.append(pt)
        return pt.held

    lo, hi = None, None
    f = start
    while len(points) < max_runs:
        if probe(f):
            lo = f
            if hi is not None:
                break
            f *= 2.0
        else:
            hi = f
            if lo is not None:
                break
            f /= 2.0
        if f < 1e-3 or f > 1e3:
            break
    if lo is None:
        return 0.0, points
    if hi is None:
        return points[-1].speed_mps, points
    while hi / lo - 1.0 > rel_tol and len(points) < max_runs:
        mid = (lo * hi) ** 0.5
        if probe(mid):
            lo = mid
        else:
            hi = mid
    base = points[0].speed_mps / start
    return base * lo, points
