"""Parameter sweeps: one run per point of a grid or a random sample, results in one table.

Axes are ``--set`` paths of the configuration (``control.preset``, ``hydraulics.beta``, ...)
or one of the run's own keys, :data:`RUN_KEYS`: ``operator.speed`` (speed factor of the
operator motion, 1 = 0.3 m/s for the strokes), ``operator.name``, ``duration`` (s),
``record.rate_hz``, ``step.servo``, ``step.size_mm``.

- grid: ``--grid control.preset=1,fb-pi --grid operator.speed=0.5,1,2`` → the Cartesian
  product, the first axis varying slowest;
- sample: ``--sample N --seed S`` with ``--range PATH=LO:HI`` (uniform; ``LO:HI:log`` for
  log-uniform) and ``--grid`` axes drawn uniformly from their values.

Every point is a scenario spec (:mod:`trainer.studies.regress.scenario`) run by
:func:`trainer.studies.regress.runner.execute` through a backend, so a sweep's runs are exactly the
runs ``regress`` makes. The table holds the point's axes, its status and the metrics; the
machine-dependent timings (:data:`trainer.studies.regress.runner.TIMING_KEYS`) are kept apart, so the
same sweep gives the same table on any backend.
"""
from __future__ import annotations

import copy
import csv
import io
import itertools
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from trainer.errors import ConfigError
from trainer.studies.regress.runner import TIMING_KEYS, execute

RUN_KEYS = ("operator.speed", "operator.name", "duration", "record.rate_hz", "step.servo", "step.size_mm")
DEFAULT_METRICS = {
    "record": ["operator_speed_mps", "max_radial_deviation_m", "rms_radial_deviation_m", "max_axial_deviation_m",
               "recording_position_error_max_m", "tracking_lost", "stop_kind", "stop_time_s", "sim_time_s",
               "samples", "max_pressure_pa"],
    "step": ["rise_time_s", "overshoot", "settling_time_s", "final_value", "peak_pressure_pa", "oscillation_rad_s",
             "stop_reason"],
    "playback": ["tool_path_error_rms_m", "tool_path_error_max_m", "tool_axis_error_max_rad", "duration_s",
                 "stop_kind", "stop_time_s"],
}
DEFAULT_Y = {"record": "max_radial_deviation_m", "step": "rise_time_s", "playback": "tool_path_error_rms_m"}


@dataclass
class Axis:
    """One swept parameter: ``values`` (strings, as given) for a grid axis, or ``lo``/``hi``/``log``."""

    path: str
    values: list[str] | None = None
    lo: float | None = None
    hi: float | None = None
    log: bool = False


def parse_grid(text: str) -> Axis:
    """``PATH=V1,V2,...`` → an Axis."""
    path, eq, vals = text.partition("=")
    values = [v.strip() for v in vals.split(",") if v.strip()]
    if not eq or not path.strip() or not values:
        raise ConfigError(f"grid {text!r}: expected PATH=V1,V2,... e.g. control.preset=1,fb-pi", parameter="grid")
    return Axis(path.strip(), values=values)


def parse_range(text: str) -> Axis:
    """``PATH=LO:HI`` or ``PATH=LO:HI:log`` → an Axis."""
    path, eq, rng = text.partition("=")
    parts = rng.split(":")
    if not eq or not path.strip() or len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "log"):
        raise ConfigError(f"range {text!r}: expected PATH=LO:HI or PATH=LO:HI:log, e.g. hydraulics.beta=5e8:1.4e9",
                          parameter="range")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"range {text!r}: LO and HI must be numbers", parameter="range") from None
    log = len(parts) == 3
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or (log and lo <= 0):
        raise ConfigError(f"range {text!r}: needs finite LO < HI (and LO > 0 for :log)", parameter="range")
    return Axis(path.strip(), lo=lo, hi=hi, log=log)


def _fmt_value(v) -> str:
    return repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)


def points(axes: list[Axis], sample: int | None = None, seed: int = 0) -> list[dict]:
    """The sweep's points as ``{path: value string}``: the grid, or ``sample`` random draws."""
    if not axes:
        raise ConfigError("a sweep needs at least one --grid or --range axis")
    names = [a.path for a in axes]
    if len(set(names)) != len(names):
        raise ConfigError(f"an axis is given twice: {', '.join(names)}")
    if sample is None:
        ranged = [a.path for a in axes if a.values is None]
        if ranged:
            raise ConfigError(f"range {ranged[0]} needs a sample count (a grid takes a list of values)",
                              parameter="range")
        return [dict(zip(names, combo)) for combo in itertools.product(*[a.values for a in axes])]
    if sample < 1:
        raise ConfigError(f"sample must be at least 1, got {sample}", parameter="sample")
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(sample):
        pt = {}
        for a in axes:
            if a.values is not None:
                pt[a.path] = a.values[int(rng.integers(len(a.values)))]
            elif a.log:
                pt[a.path] = _fmt_value(math.exp(rng.uniform(math.log(a.lo), math.log(a.hi))))
            else:
                pt[a.path] = _fmt_value(rng.uniform(a.lo, a.hi))
        out.append(pt)
    return out


def apply_point(base: dict, point: dict, index: int) -> dict:
    """The scenario spec of one point: ``base`` with the run keys set and the rest as ``set``."""
    spec = copy.deepcopy(base)
    spec["name"] = f"{base.get('name', 'sweep')}-{index:04d}"
    sets = list(spec.get("set", []))
    for path, value in point.items():
        if path in RUN_KEYS:
            _set_run_key(spec, path, value)
        else:
            sets.append(f"{path}={value}")
    spec["set"] = sets
    return spec


def _num(path: str, value: str) -> float:
    try:
        v = float(value)
    except ValueError:
        raise ConfigError(f"{path}={value}: not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise ConfigError(f"{path}={value}: must be a positive number")
    return v


def _set_run_key(spec: dict, path: str, value: str) -> None:
    mode = spec["mode"]
    if path.startswith("operator.") or path == "record.rate_hz":
        if mode != "record":
            raise ConfigError(f"{path}: only a record sweep has an operator, this one is {mode}")
        key = {"operator.speed": "speed", "operator.name": "operator", "record.rate_hz": "rate_hz"}[path]
        spec["record"][key] = value if key == "operator" else _num(path, value)
    elif path.startswith("step."):
        if mode != "step":
            raise ConfigError(f"{path}: only a step sweep has a step, this one is {mode}")
        spec["step"][path.split(".", 1)[1]] = int(_num(path, value)) if path == "step.servo" else _num(path, value)
    else:
        spec["duration"] = _num(path, value)


def check_specs(specs: list[dict], overrides=()) -> None:
    """Fail early (ConfigError naming the point) on a bad ``--set`` path or value of any point."""
    from trainer.studies.regress.runner import build_config

    for s in specs:
        try:
            build_config(s, overrides)
        except ConfigError as exc:
            raise ConfigError(f"sweep point {s['name']}: {exc}", parameter=getattr(exc, "parameter", None)) from None


@dataclass
class SweepResult:
    axes: list[str]
    metrics: list[str]
    points: list[dict]
    answers: list[dict]
    wall_s: float
    backend: dict
    base: dict = field(default_factory=dict)

    def rows(self) -> list[dict]:
        """One row per point: index, axes, status, metrics, error (no timings)."""
        out = []
        for i, (pt, ans) in enumerate(zip(self.points, self.answers)):
            rep = ans.get("report", {})
            row = {"point": i, **pt, "status": "ok" if ans.get("status") == "ok" else "failed"}
            for m in self.metrics:
                row[m] = rep.get(m)
            row["error"] = None if ans.get("status") == "ok" else (ans.get("error") or "").strip().splitlines()[0]
            out.append(row)
        return out

    @property
    def failed(self) -> int:
        return sum(a.get("status") != "ok" for a in self.answers)

    def to_csv(self) -> str:
        rows = self.rows()
        cols = ["point", *self.axes, "status", *self.metrics, "error"]
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r[c] is None else (repr(r[c]) if isinstance(r[c], float) else r[c]) for c in cols])
        return buf.getvalue()

    def to_json(self) -> dict:
        return {"format": "tr400-sweep", "version": 1, "axes": self.axes, "metrics": self.metrics,
                "base": self.base, "backend": self.backend, "wall_s": self.wall_s,
                "runs": len(self.points), "failed": self.failed,
                "runs_per_s": len(self.points) / self.wall_s if self.wall_s > 0 else None,
                "rows": self.rows(),
                "timing": [{"point": i, "wall_s": a.get("wall_s"), "attempts": a.get("attempts"), "pid": a.get("pid"),
                            **{k: a.get("report", {}).get(k) for k in sorted(TIMING_KEYS) if k in a.get("report", {})}}
                           for i, a in enumerate(self.answers)]}


def run_sweep(base: dict, axes: list[Axis], backend, sample: int | None = None, seed: int = 0,
              overrides=(), run_seed: int | None = None, metrics: list[str] | None = None,
              on_done=None) -> SweepResult:
    """Run every point of the sweep on ``backend`` (entered) and collect the table."""
    from trainer.studies.regress.backends import run_all

    if base.get("mode") == "playback" and "scenario" in base.get("playback", {}).get("program", {}):
        raise ConfigError("a playback sweep needs a program file or a synthetic program, not another scenario")
    pts = points(axes, sample, seed)
    specs = [apply_point(base, p, i) for i, p in enumerate(pts)]
    check_specs(specs, overrides)
    metrics = list(metrics or DEFAULT_METRICS[base["mode"]])
    payloads = [{"spec": s, "overrides": list(overrides), "seed": run_seed, "program_text": None,
                 "want_program": False} for s in specs]
    t0 = time.perf_counter()
    answers = run_all(execute, payloads, backend, on_done=on_done)
    return SweepResult([a.path for a in axes], metrics, pts, answers, time.perf_counter() - t0,
                       backend.describe(), base)


# ---- plot ----

def _as_float(v):
    if isinstance(v, bool) or v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _default_x(result: SweepResult, rows: list[dict]) -> str:
    """The operator's path speed if the operator speed is swept, else the first numeric axis."""
    if "operator.speed" in result.axes and any(r.get("operator_speed_mps") is not None for r in rows):
        return "operator_speed_mps"
    x = next((a for a in result.axes if all(_as_float(r.get(a)) is not None for r in rows)), None)
    if x is None:
        raise ConfigError("no numeric axis to plot against; give --plot-x")
    return x


def _draw_groups(ax, groups: dict, others: list[str], x: str, y: str, scale: float) -> set[float]:
    """A line of ``y`` × ``scale`` over ``x`` per group (its key: the values of the ``others`` axes),
    crosses where tracking was lost or the run stopped; returns every x drawn."""
    xs_all: set[float] = set()
    for key, rs in groups.items():  # in the order the axes' values were given
        pts = sorted(((_as_float(r.get(x)), _as_float(r.get(y)), r) for r in rs), key=lambda p: (p[0] is None, p[0]))
        pts = [p for p in pts if p[0] is not None and p[1] is not None]
        if not pts:
            continue
        label = ", ".join(f"{a.split('.')[-1]} {v}" for a, v in zip(others, key)) or y
        xs = [p[0] for p in pts]
        xs_all.update(xs)
        ys = [p[1] * scale for p in pts]
        line, = ax.plot(xs, ys, "-o", ms=4, lw=1.3, label=label)
        lost = [(p[0], p[1] * scale) for p in pts if p[2].get("tracking_lost") or p[2].get("stop_kind")]
        if lost:
            ax.plot(*zip(*lost), "x", ms=10, mew=2, color=line.get_color())
    return xs_all


def _log_ticks_at(ax, ticks: list[float]) -> None:
    """A logarithmic x axis labelled at ``ticks`` only."""
    from matplotlib.ticker import FixedLocator, NullLocator

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([f"{t:.3g}" for t in ticks])


def plot_sweep(result: SweepResult, path: str, x: str | None = None, y: str | None = None,
               title: str | None = None) -> tuple[str, str]:
    """Summary plot: ``y`` over ``x``, one line per combination of the other axes. Runs that lost
    tracking (or stopped) are drawn as crosses; failed runs are left out. Returns (x, y) used.

    Defaults: x = the operator's path speed (m/s) if the operator speed is swept, else the first
    numeric axis; y = the mode's headline metric (record: max radial deviation).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in result.rows() if r["status"] == "ok"]
    mode = result.base.get("mode", "record")
    y = y or DEFAULT_Y[mode]
    if x is None:
        x = _default_x(result, rows)
    others = [a for a in result.axes if a != x and not (x == "operator_speed_mps" and a == "operator.speed")]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(a) for a in others), []).append(r)
    fig, ax = plt.subplots(figsize=(8.5, 5.5))
    ymm = y.endswith("_m")
    scale = 1e3 if ymm else 1.0
    xs_all = _draw_groups(ax, groups, others, x, y, scale)
    if x == "operator_speed_mps" and xs_all and min(xs_all) > 0:
        _log_ticks_at(ax, sorted(xs_all))
    if mode == "record" and y == "max_radial_deviation_m":
        ax.set_yscale("log")
        ax.axhline(12.0, color="k", lw=0.8, ls="--")
        ax.text(0.01, 12.0, "sensor range a1 - a2 = 12 mm (4.3)", transform=ax.get_yaxis_transform(),
                va="bottom", fontsize=8)
    pretty = {"operator_speed_mps": "operator (tool) speed [m/s]"}
    ax.set_xlabel(pretty.get(x, x))
    ylab = y[:-2].replace("_", " ") + " [mm]" if ymm else y
    ax.set_ylabel(ylab)
    n_lost = sum(bool(r.get("tracking_lost") or r.get("stop_kind")) for r in rows)
    ax.set_title(title or f"Sweep: {ylab} over {pretty.get(x, x)}\n"
                          f"{len(rows)} runs; x: protective stop ({n_lost})", fontsize=11)
    ax.grid(True, which="both", alpha=0.35)
    if len(groups) > 1 or others:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return x, y


def load_json(path) -> dict:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)
