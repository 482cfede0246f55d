"""The run configuration: one tree of parameter dataclasses, and ``--set`` overrides into it.

Every headless command accepts ``--set path=value`` (repeatable), e.g.
``--set hydraulics.beta=5e8`` or ``--set sensor.leakage=0.3``. The path is dotted into
the dataclasses of :class:`Config`; the value is parsed by the type of the field it
replaces. A wrong path or an unparsable value raises :class:`ConfigError` naming it.

Sections are added here as the models that own them appear; each section's defaults are
the dissertation's constants (see the dataclass of each model).
"""
from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field

from robot_models.hydraulics import HydraulicsParams
from robot_models.paint import PaintParams
from robot_models.sensor.params import SensorParams
from robot_models.tr400 import TR400Params

from trainer.errors import ConfigError
from trainer.params import AnalysisParams, ControlParams

#: s: the longest run any command simulates or plays (a week); longer is a typo, not a study
MAX_DURATION_S = 7 * 24 * 3600.0


@dataclass
class SimParams:
    """Simulation rates and switches (DESIGN.md 4.5)."""

    dt: float = 1e-3                 # s, physics time step (1 kHz)
    control_period: float = 5e-3     # s, positional/coordinating loop period (A4.1)
    record_rate_hz: float = 80.0     # Hz, recording rate (Trallfa TR-2000, Section 1.3)
    gravity: bool = True             # gravity on
    spring_balance: bool = True      # TR400 spring balancing of joints 2, 3 (Section 1.3)
    seed: int = 0                    # seed of every random source of a run

    def validate(self) -> None:
        """Ranges of :data:`SIM_RANGES`; the control period a whole number of physics steps."""
        for name, (lo, hi, unit) in SIM_RANGES.items():
            v = getattr(self, name)
            if not lo <= v <= hi:
                raise ValueError(f"sim.{name} = {_plain(v)}{unit} is outside [{_plain(lo)}, {_plain(hi)}]{unit}")
        steps = self.control_period / self.dt
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise ValueError(f"sim.control_period = {_plain(self.control_period)} s is not a whole number of "
                             f"physics steps of sim.dt = {_plain(self.dt)} s")
        if self.record_rate_hz > 1.0 / self.dt:
            raise ValueError(f"sim.record_rate_hz = {_plain(self.record_rate_hz)} Hz is above the physics rate "
                             f"1/sim.dt = {_plain(1.0 / self.dt)} Hz")


#: sane ranges of the simulation settings (lo, hi, unit) — assumptions: below 10 µs a step the
#: engine would run for hours per simulated second; above 10 ms the hydraulics (stiff, ~1 kHz
#: valve and oil dynamics) are not resolved
SIM_RANGES = {
    "dt": (1e-5, 1e-2, " s"),
    "control_period": (1e-5, 0.1, " s"),
    "record_rate_hz": (0.1, 1e5, " Hz"),
    "seed": (0, 2 ** 63 - 1, ""),
}

#: a physical constant more than this factor from its default (the dissertation's value or the
#: stated assumption) is refused by :func:`check_ranges` as a typo rather than a study (assumption)
RANGE_FACTOR = 1e3


def _plain(v) -> str:
    """A number as plain text in messages (``0.05``, ``1e+308``), never ``np.float64(0.05)``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        try:
            v = v.item()
        except AttributeError:
            return str(v)
    if isinstance(v, int):
        return str(v)
    return f"{v:.6g}"


@dataclass
class Config:
    """Root of the parameter tree that ``--set`` walks."""

    arm: TR400Params = field(default_factory=TR400Params)
    sim: SimParams = field(default_factory=SimParams)
    hydraulics: HydraulicsParams = field(default_factory=HydraulicsParams)  # servos (A3), robot_models.hydraulics
    control: ControlParams = field(default_factory=ControlParams)  # servo controllers (A4.1), trainer.engine.control
    sensor: SensorParams = field(default_factory=SensorParams)  # deviation sensor (A5, 9, 10), robot_models.sensor
    analysis: AnalysisParams = field(default_factory=AnalysisParams)  # control-analysis figures, trainer.studies.analysis
    paint: PaintParams = field(default_factory=PaintParams)  # spray gun and film grid (assumptions), robot_models.paint


def _parse_value(path: str, old, text: str):
    """Parse ``text`` as the type of ``old`` (the current value at ``path``)."""
    try:
        if isinstance(old, bool):
            low = text.strip().lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError("expected true/false")
        if isinstance(old, int):
            return int(text)
        if isinstance(old, float) or old is None:
            val = float(text)
            if not math.isfinite(val):
                raise ValueError("not a finite number")
            return val
        if isinstance(old, str):
            return text
        if isinstance(old, (tuple, list)):
            parts = [p for p in text.replace(";", ",").split(",") if p.strip()]
            if len(parts) != len(old):
                raise ValueError(f"expected {len(old)} comma-separated values")
            vals = [_parse_value(path, o, p) for o, p in zip(old, parts)]
            return type(old)(vals)
    except ValueError as exc:
        raise ConfigError(f"set {path}={text}: bad value ({exc})", parameter="set") from None
    raise ConfigError(f"set {path}: cannot set a value of type {type(old).__name__}", parameter="set")


def _range_error(path: str, value, default):
    """The range message for ``path`` = ``value`` against its ``default``, or None if in range.

    Numbers whose default is not zero must keep its sign and stay within :data:`RANGE_FACTOR`
    of it (zero is left to the section's own ``validate``); numbers whose default is zero, and
    the elements of tuples, within ``RANGE_FACTOR`` × max(1, |default|) of zero.
    """
    if isinstance(value, bool) or isinstance(default, bool):
        return None
    if isinstance(value, (tuple, list)):
        scale = RANGE_FACTOR * max([1.0, *(abs(float(d)) for d in default if isinstance(d, (int, float)))])
        for i, v in enumerate(value):
            if isinstance(v, (int, float)) and not isinstance(v, bool) and not abs(v) <= scale:
                return f"element {i + 1} = {_plain(v)} is outside [{_plain(-scale)}, {_plain(scale)}]"
        return None
    if not isinstance(value, (int, float)) or not isinstance(default, (int, float)):
        return None
    if path.startswith("sim."):
        return None  # sim has its own ranges (SimParams.validate)
    if default == 0:
        scale = RANGE_FACTOR
        return None if abs(value) <= scale else f"{_plain(value)} is outside [{_plain(-scale)}, {_plain(scale)}]"
    if value == 0:
        return None
    lo, hi = sorted((default / RANGE_FACTOR, default * RANGE_FACTOR))
    if not lo <= value <= hi:
        return (f"{_plain(value)} is outside [{_plain(lo)}, {_plain(hi)}] (within a factor {_plain(RANGE_FACTOR)} "
                f"of the default {_plain(default)}, or 0 where the model allows it)")
    return None


def apply_override(cfg, assignment: str):
    """Apply one ``path=value`` to the dataclass tree ``cfg`` in place; returns ``cfg``."""
    if "=" not in assignment:
        raise ConfigError(f"set {assignment!r}: expected path=value, e.g. hydraulics.beta=5e8", parameter="set")
    path, text = assignment.split("=", 1)
    path = path.strip()
    parts = path.split(".")
    obj = cfg
    for i, name in enumerate(parts):
        if not dataclasses.is_dataclass(obj):
            raise ConfigError(f"set {path}: {'.'.join(parts[:i])} is a value, not a section", parameter="set")
        names = [f.name for f in dataclasses.fields(obj)]
        if name not in names:
            where = ".".join(parts[:i]) or "the configuration"
            raise ConfigError(f"set {path}: no parameter {name!r} in {where} (known: {', '.join(names)})",
                              parameter="set")
        if i == len(parts) - 1:
            old = getattr(obj, name)
            if dataclasses.is_dataclass(old):
                raise ConfigError(f"set {path}: is a section, name one of its fields", parameter="set")
            new = _parse_value(path, old, text)
            setattr(obj, name, new)
            validate = getattr(obj, "validate", None)
            try:
                if callable(validate):
                    validate()  # the section's own rules first (signs), then the ranges
                problem = _range_error(path, new, getattr(_defaults_of(type(obj)), name))
                if problem is not None:
                    raise ValueError(problem)
                _cross_check(obj)
            except ValueError as exc:
                setattr(obj, name, old)
                raise ConfigError(f"set {path}={text}: {exc}", parameter="set") from None
        else:
            obj = getattr(obj, name)
    return cfg


def _cross_check(section) -> None:
    """Checks across fields a section's own ``validate`` does not make (ValueError)."""
    if isinstance(section, TR400Params):
        for i, (h, lo, hi) in enumerate(zip(section.home, section.theta_min, section.theta_max)):
            if not lo <= h <= hi:
                raise ValueError(f"arm.home joint {i + 1} = {_plain(h)} rad is outside the joint limits "
                                 f"[{_plain(lo)}, {_plain(hi)}] rad (arm.theta_min, arm.theta_max)")


_DEFAULTS: dict = {}


def _defaults_of(cls):
    """A default instance of the dataclass ``cls`` (cached): the reference of the ranges."""
    if cls not in _DEFAULTS:
        _DEFAULTS[cls] = cls()
    return _DEFAULTS[cls]


def make_config(overrides=()) -> Config:
    """A fresh default :class:`Config` with the given ``path=value`` overrides applied."""
    cfg = Config()
    for a in overrides or ():
        apply_override(cfg, a)
    return cfg


def clone(cfg: Config) -> Config:
    return copy.deepcopy(cfg)
