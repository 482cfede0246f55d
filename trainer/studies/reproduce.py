"""The "paper vs model" table: each figure the dissertation derives, beside this project's value.

Rows are plain data (:class:`Row`) in :data:`ROWS`; a row's ``compute(ctx)`` takes a
:class:`Context` (the configuration and lazily computed model results) and returns the
model's value in SI units. To add rows (e.g. Section 6.3), append to :data:`ROWS` or call
:func:`register_rows`. ``source`` says where the seed's number comes from: ``"model"`` (the
dissertation computed it from its own model: this project must agree within 10 %) or
``"experiment"`` (derived from the experimental gains of Table A4.1).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

from robot_models import servo_linear, tr400
from robot_models.hydraulics import CylinderServo

from trainer.config import Config
from trainer.engine.control import ServoController


class Context:
    """The configuration plus model results, computed once on first use."""

    def __init__(self, cfg: Config):
        self.cfg = cfg

    @cached_property
    def lin(self):
        return CylinderServo(self.cfg.hydraulics.servo_params(2)).linearize(0.0)

    @cached_property
    def inertia(self) -> dict:
        return tr400.inertia_terms(self.cfg.arm)

    @cached_property
    def crit(self) -> dict:
        return servo_linear.critical_values(self.cfg.hydraulics, self.cfg.arm, feedback=False)

    @cached_property
    def crit_fb(self) -> dict:
        return servo_linear.critical_values(self.cfg.hydraulics, self.cfg.arm, feedback=True)

    def preset(self, name: str, servo: int = 3) -> dict:
        """describe() figures of Table A4.1 preset ``name`` for servo ``servo`` (1-based)."""
        cache = self.__dict__.setdefault("_presets", {})
        if name not in cache:
            cache[name] = ServoController.from_preset(name, self.cfg.hydraulics, self.cfg.arm,
                                                      params=self.cfg.control).describe()
        return cache[name]["servos"][servo - 1]


@dataclass(frozen=True)
class Row:
    name: str
    equation: str
    seed: float          # the dissertation's value, SI
    source: str          # "model" or "experiment"
    compute: Callable[[Context], float]
    tol: float = 0.10    # relative tolerance of "within"
    abs_tol: float = 0.0  # SI, absolute tolerance also accepted (a printed digit of a small value)
    note: str = ""       # why a row outside tolerance is (the seed's slip, an unprinted choice)


def _crit_rows(suffix: str, eq: str, eq_perf: str, seeds: dict, attr: str) -> list[Row]:
    rows = []
    for key in ("omega_x", "omega_phi"):
        for i, servo in enumerate((2, 3)):
            rows.append(Row(f"{key}[{servo}]{suffix}", eq, seeds[key][i], "model",
                            lambda c, key=key, i=i: float(getattr(c, attr)[key][i])))
    for key in ("v_P", "a_PI"):
        for i, servo in enumerate((2, 3)):
            rows.append(Row(f"{key}[{servo}]{suffix}", eq_perf, seeds[key][i], "model",
                            lambda c, key=key, i=i: float(getattr(c, attr)[key][i])))
    return rows


ROWS: list[Row] = [
    Row("kt", "(A3.15), A3.3", 121.0, "model", lambda c: c.lin.kt),
    Row("kh", "(A3.15), A3.3", 0.35e6, "model", lambda c: c.lin.kh),
    Row("kq", "(A3.15), A3.3", 2.05e9, "model", lambda c: c.lin.kq),
    Row("ku", "(7.30), A3.3", 683e3, "model", lambda c: c.lin.ku),
    Row("J1", "(7.15), A2.3", 21.7, "model", lambda c: c.inertia["J1"]),
    Row("J2", "(7.15), A2.3", 29.4, "model", lambda c: c.inertia["J2"]),
    Row("J3", "(7.15), A2.3", 0.485, "model", lambda c: c.inertia["J3"]),
    Row("J12", "(7.15), A2.3", 15.9, "model", lambda c: c.inertia["J12"]),
    Row("J13", "(7.15), A2.3", 1.19, "model", lambda c: c.inertia["J13"]),
    *_crit_rows("", "(8.1)-(8.2), Sec. 8.1", "(8.3)",
                {"omega_x": (121, 78), "omega_phi": (127, 87), "v_P": (0.60, 0.39), "a_PI": (13.8, 6.1)}, "crit"),
    *_crit_rows("_fb", "(8.4)-(8.5), Sec. 8.2", "(8.6)",
                {"omega_x": (400, 345), "omega_phi": (421, 384), "v_P": (2.0, 1.7), "a_PI": (152, 119)}, "crit_fb"),
    Row("preset1.kp", "(A4.3), Sec. 8.3", 3.3, "experiment", lambda c: c.preset("1")["kp"]),
    Row("preset2.Ti", "(A4.4), Sec. 8.3", 0.250, "experiment", lambda c: c.preset("2")["Ti"]),
    Row("preset5.kp", "(A4.3), Sec. 8.3", 41.0, "experiment", lambda c: c.preset("5")["kp"]),
    Row("preset5.g_tau", "(A4.5), (A4.7)", 16.5e-3, "experiment", lambda c: c.preset("5")["g_tau"]),
    Row("preset5.g_v", "(A4.6)", 0.72, "experiment", lambda c: c.preset("5")["g_v"]),
    Row("preset6.Ti", "(A4.4), Sec. 8.3", 0.030, "experiment", lambda c: c.preset("6")["Ti"]),
    Row("preset1.v_P", "(5.16), Sec. 8.3", 0.033, "experiment", lambda c: c.preset("1")["v_P"]),
    Row("preset2.a_PI", "(5.19), Sec. 8.3", 0.13, "experiment", lambda c: c.preset("2")["a_PI"]),
    Row("preset5.v_P", "(5.16), Sec. 8.3", 0.41, "experiment", lambda c: c.preset("5")["v_P"]),
    Row("preset6.a_PI", "(5.19), Sec. 8.3", 13.7, "experiment", lambda c: c.preset("6")["a_PI"]),
]


#: why a row of the table above sits outside its tolerance
NOTES = {
    "a_PI[3]": "the seed's servo-3 pairs (8.1) 78/87 and (8.2) 345/384 have ratios 4.42/4.41 where (8.5) "
               "fixes 4.83/4.58 for any β or ks: they cannot both come from one model; printed constants kept",
}


def register_rows(rows) -> None:
    """Append rows (e.g. another section's figures) to the table."""
    ROWS.extend(rows)


def reproduce(cfg: Config, rows=None) -> list[dict]:
    """The table: one dict per row with name, equation, seed, model, rel_diff, source."""
    ctx = Context(cfg)
    out = []
    for r in ROWS if rows is None else rows:
        model = float(r.compute(ctx))
        rel = (model - r.seed) / abs(r.seed) if r.seed else None
        within = (rel is not None and abs(rel) <= r.tol) or abs(model - r.seed) <= r.abs_tol
        out.append({"name": r.name, "equation": r.equation, "seed": r.seed, "model": model,
                    "rel_diff": rel, "source": r.source, "within": bool(within),
                    "note": r.note or NOTES.get(r.name, "")})
    return out
