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
from robot_models.sensor.params import SensorParams
from robot_models.tr400 import TR400Params

from trainer.errors import ConfigError
from trainer.params import AnalysisParams, ControlParams


@dataclass
class SimParams:
    """Simulation rates and switches (DESIGN.md 4.5)."""

    dt: float = 1e-3                 # s, physics time step (1 kHz)
    control_period: float = 5e-3     # s, positional/coordinating loop period (A4.1)
    record_rate_hz: float = 80.0     # Hz, recording rate (Trallfa TR-2000, Section 1.3)
    gravity: bool = True             # gravity on
    spring_balance: bool = True      # TR400 spring balancing of joints 2, 3 (Section 1.3)
    seed: int = 0                    # seed of every random source of a run


@dataclass
class Config:
    """Root of the parameter tree that ``--set`` walks."""

    arm: TR400Params = field(default_factory=TR400Params)
    sim: SimParams = field(default_factory=SimParams)
    hydraulics: HydraulicsParams = field(default_factory=HydraulicsParams)  # servos (A3), robot_models.hydraulics
    control: ControlParams = field(default_factory=ControlParams)  # servo controllers (A4.1), trainer.engine.control
    sensor: SensorParams = field(default_factory=SensorParams)  # deviation sensor (A5, 9, 10), robot_models.sensor
    analysis: AnalysisParams = field(default_factory=AnalysisParams)  # control-analysis figures, trainer.studies.analysis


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
        raise ConfigError(f"--set {path}={text}: bad value ({exc})") from None
    raise ConfigError(f"--set {path}: cannot set a value of type {type(old).__name__}")


def apply_override(cfg, assignment: str):
    """Apply one ``path=value`` to the dataclass tree ``cfg`` in place; returns ``cfg``."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected path=value, e.g. hydraulics.beta=5e8")
    path, text = assignment.split("=", 1)
    path = path.strip()
    parts = path.split(".")
    obj = cfg
    for i, name in enumerate(parts):
        if not dataclasses.is_dataclass(obj):
            raise ConfigError(f"--set {path}: {'.'.join(parts[:i])} is a value, not a section")
        names = [f.name for f in dataclasses.fields(obj)]
        if name not in names:
            where = ".".join(parts[:i]) or "the configuration"
            raise ConfigError(f"--set {path}: no parameter {name!r} in {where} (known: {', '.join(names)})")
        if i == len(parts) - 1:
            old = getattr(obj, name)
            if dataclasses.is_dataclass(old):
                raise ConfigError(f"--set {path}: is a section, name one of its fields")
            new = _parse_value(path, old, text)
            setattr(obj, name, new)
            validate = getattr(obj, "validate", None)
            if callable(validate):
                try:
                    validate()
                except ValueError as exc:
                    setattr(obj, name, old)
                    raise ConfigError(f"--set {path}={text}: {exc}") from None
        else:
            obj = getattr(obj, name)
    return cfg


def make_config(overrides=()) -> Config:
    """A fresh default :class:`Config` with the given ``path=value`` overrides applied."""
    cfg = Config()
    for a in overrides or ():
        apply_override(cfg, a)
    return cfg


def clone(cfg: Config) -> Config:
    return copy.deepcopy(cfg)
