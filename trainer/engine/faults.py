"""Fault injection for the engine: ``--fault KIND@T[:key=value,...]`` on record and playback.

Each fault changes the simulated world from time T on, at one of the session's hook points,
and the session's supervision must detect what follows and make a protective stop (or the
fault is a stated, tested degradation). Kinds:

=============================  ==============================================================
``sensor-dropout@T``           the sensor's signals vanish (y becomes NaN): detected as an
                               invalid measurement at the next control period
``sensor-noise-burst@T``       measurement noise of ``std`` (m, default 2 mm) for ``for`` s
                               (default 0.3 s): a degradation; a stop if the noise makes a
                               measurement implausible (outside the sensor's range)
``marker-jump@T``              the marker jumps by ``size`` (m, default 25 mm) sideways:
                               detected as leaving the sensor range
``valve-stuck@T:servo=N``      servo N's valve spool sticks where it is: detected by the
                               spool-position supervision (spool vs command)
``pressure-sensor-bias@T:servo=N,bias=PA``  servo N's chamber-A pressure reads ``bias`` Pa
                               high: an implausible reading (outside [0, ps] ± 5 %) is
                               detected; a plausible one degrades the pressure feedback
``supply-loss@T``              the supply pressure falls to zero over ``for`` s (default 0.05):
                               detected by the supply-pressure supervision
=============================  ==============================================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trainer.errors import ConfigError
from trainer.engine.safety import StopEvent

KINDS = ("sensor-dropout", "sensor-noise-burst", "marker-jump", "valve-stuck", "pressure-sensor-bias", "supply-loss")


@dataclass
class Fault:
    """Base: does nothing at every hook."""

    kind: str
    t: float
    opts: dict = field(default_factory=dict)
    triggered: bool = False

    def active(self, t: float) -> bool:
        return t >= self.t

    # hooks, called by the session
    def before_control(self, session, t):
        pass

    def modify_measurement(self, session, t, y):
        return y

    def modify_marker(self, session, t, C):
        return C

    def modify_valves(self, session, t, u):
        return u

    def modify_pressures(self, session, t, p):
        return p

    def check(self, session, t):
        return None

    def describe(self) -> str:
        extra = ",".join(f"{k}={v}" for k, v in self.opts.items())
        return f"{self.kind}@{self.t:g}" + (f":{extra}" if extra else "")


class SensorDropout(Fault):
    def modify_measurement(self, session, t, y):
        if self.active(t):
            return np.full_like(np.asarray(y, dtype=float), np.nan)
        return y


class SensorNoiseBurst(Fault):
    def modify_measurement(self, session, t, y):
        dur = float(self.opts.get("for", 0.3))
        if self.t <= t < self.t + dur:
            std = float(self.opts.get("std", 2e-3))
            y = np.asarray(y, dtype=float) + session.rng.normal(0.0, std / 0.012, size=len(y))
        return y


class MarkerJump(Fault):
    def modify_marker(self, session, t, C):
        if self.active(t):
            C = C.copy()
            C[:3, 3] += C[:3, 0] * float(self.opts.get("size", 0.025))
        return C


class ValveStuck(Fault):
    def modify_valves(self, session, t, u):
        i = int(self.opts["servo"]) - 1
        if self.active(t):
            if not self.triggered:
                self.triggered = True
                self.stuck = float(session.valve_commands()[i])
            u = np.array(u, dtype=float)
            u[i] = self.stuck
        return u


class PressureSensorBias(Fault):
    def modify_pressures(self, session, t, p):
        if self.active(t):
            i = int(self.opts["servo"]) - 1
            p = np.array(p, dtype=float)
            p[i, 0] += float(self.opts.get("bias", 1e6))
        return p


class SupplyLoss(Fault):
    def before_control(self, session, t):
        if self.active(t):
            dur = max(float(self.opts.get("for", 0.05)), 1e-6)
            frac = max(0.0, 1.0 - (t - self.t) / dur)
            session.bank.set_supply_pressure(frac * session.supply_nominal)


_CLASSES = {"sensor-dropout": SensorDropout, "sensor-noise-burst": SensorNoiseBurst, "marker-jump": MarkerJump,
            "valve-stuck": ValveStuck, "pressure-sensor-bias": PressureSensorBias, "supply-loss": SupplyLoss}
_NEEDS_SERVO = ("valve-stuck", "pressure-sensor-bias")


def parse_fault(text: str) -> Fault:
    """``KIND@T[:key=value,...]`` → a Fault; ConfigError naming the problem otherwise."""
    head, _, tail = text.partition(":")
    kind, at, tstr = head.partition("@")
    kind = kind.strip()
    if kind not in _CLASSES:
        raise ConfigError(f"fault {text!r}: unknown fault {kind!r} (known: {', '.join(KINDS)})", parameter="fault")
    if not at:
        raise ConfigError(f"fault {text!r}: give the time, e.g. {kind}@2.5", parameter="fault")
    try:
        t = float(tstr)
    except ValueError:
        raise ConfigError(f"fault {text!r}: time {tstr!r} is not a number", parameter="fault") from None
    if not (math.isfinite(t) and t >= 0):
        raise ConfigError(f"fault {text!r}: time must be finite and >= 0", parameter="fault")
    opts: dict = {}
    for part in filter(None, (p.strip() for p in tail.split(","))):
        k, eq, v = part.partition("=")
        if not eq:
            raise ConfigError(f"fault {text!r}: option {part!r} must be key=value", parameter="fault")
        try:
            opts[k.strip()] = float(v)
        except ValueError:
            raise ConfigError(f"fault {text!r}: option {k}={v!r} is not a number", parameter="fault") from None
        if not math.isfinite(opts[k.strip()]):
            raise ConfigError(f"fault {text!r}: option {k.strip()} must be a finite number, got {v.strip()}",
                              parameter="fault")
    if kind in _NEEDS_SERVO:
        s = opts.get("servo")
        if s is None or s != int(s) or not 1 <= s <= 5:
            raise ConfigError(f"fault {text!r}: needs servo=N with N in 1..5", parameter="fault")
        opts["servo"] = int(s)
    return _CLASSES[kind](kind, t, opts)
