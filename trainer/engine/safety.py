"""Safety supervision (Section 11): conditions that cause a protective stop.

"Exhaustive system surveillance with automatic notification and shut-down": each check
returns a reason (text) or None. The session calls them every control period; on the first
reason it makes a protective stop — valves closed, robot held, reason and time reported —
and keeps what was recorded up to then.

Checks: the marker leaving the sensor's range (raised by the sensor model as
``SensorRangeError``, turned into a reason by the session), a chamber pressure at its limit
for too long, a joint outside its limits, a kinematic singularity (``SingularityError``),
and a non-finite state.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class SafetyParams:
    """Thresholds of the supervision (assumptions: the dissertation gives none)."""

    pressure_limit_time: float = 1.0     # s, a chamber pressure at 0 or ps this long stops the robot (assumption)
    pressure_margin: float = 0.002       # -, "at the limit" means within this fraction of ps (assumption)
    joint_limit_margin: float = 0.0      # rad, stop this far inside the joint limits (assumption)
    max_joint_speed: float = 6.0         # rad/s, faster than the hydraulics allow: a fault (assumption)
    hold_time: float = 0.2               # s, simulated after a stop to show the robot held (assumption)
    valve_mismatch: float = 0.2          # -, spool position vs command beyond this is a valve fault (assumption)
    valve_mismatch_time: float = 0.02    # s, ... for this long (assumption)
    pressure_plausible_margin: float = 0.05  # -, a pressure reading outside [−m·ps, (1+m)·ps] is a sensor fault (assumption)


@dataclass
class StopEvent:
    time_s: float
    reason: str
    kind: str  # "sensor-range", "pressure", "joint-limit", "singularity", "non-finite", "fault", "operator"


class Supervisor:
    """Keeps the little state the checks need (how long a pressure has sat at its limit)."""

    def __init__(self, params: SafetyParams, theta_min, theta_max, supply_pressure: float):
        self.p = params
        self.lo = [float(v) + params.joint_limit_margin for v in theta_min]
        self.hi = [float(v) - params.joint_limit_margin for v in theta_max]
        self.ps = float(supply_pressure)
        self._at_limit_since: float | None = None
        self._valve_since: float | None = None

    def check_devices(self, t: float, u_cmd, u_spool, p_meas) -> StopEvent | None:
        """Valves and pressure sensors: the spool (its position feedback) must follow the command,
        and a pressure reading must be physically possible (between tank and supply, with margin)."""
        worst, j = 0.0, -1
        if u_spool is not u_cmd:  # (the same list when no fault acts on the valves: nothing to compare)
            for i in range(5):
                d = abs(float(u_cmd[i]) - float(u_spool[i]))
                if d > worst:
                    worst, j = d, i
        if worst > self.p.valve_mismatch:
            if self._valve_since is None:
                self._valve_since = t
            elif t - self._valve_since >= self.p.valve_mismatch_time:
                return StopEvent(t, f"servo {j + 1} valve does not follow its command (spool {float(u_spool[j]):+.2f}, "
                                    f"command {float(u_cmd[j]):+.2f} for {t - self._valve_since:.3f} s)", "valve")
        else:
            self._valve_since = None
        if p_meas is not None:
            m = self.p.pressure_plausible_margin * self.ps
            lo, hi = -m, self.ps + m
            for i in range(3):
                for k in range(2):
                    v = float(p_meas[i][k])
                    if not (lo <= v <= hi):
                        return StopEvent(t, f"servo {i + 1} chamber {'AB'[k]} pressure sensor reads {v / 1e5:.1f} bar, "
                                            f"outside 0..{self.ps / 1e5:.0f} bar: sensor fault", "pressure-sensor")
        return None

    def check(self, t: float, theta, dtheta, pressures) -> StopEvent | None:
        """Return a StopEvent if a condition holds at time t, else None.

        theta, dtheta: (5,) rad, rad/s; pressures: (5, 2) Pa or None.
        """
        lo, hi, vmax = self.lo, self.hi, self.p.max_joint_speed
        for i in range(5):
            th, w = theta[i], dtheta[i]
            if lo[i] <= th <= hi[i] and -vmax <= w <= vmax:
                continue  # the usual case (NaN fails these comparisons and is reported below)
            th, w = float(th), float(w)
            if not (math.isfinite(th) and math.isfinite(w)):
                return StopEvent(t, f"non-finite state: joint {i + 1} angle/rate is {th}/{w}", "non-finite")
            if th < self.lo[i] or th > self.hi[i]:
                lim = self.lo[i] if th < self.lo[i] else self.hi[i]
                return StopEvent(t, f"joint {i + 1} at {math.degrees(th):.1f} deg passed its limit "
                                    f"{math.degrees(lim):.1f} deg", "joint-limit")
            if abs(w) > self.p.max_joint_speed:
                return StopEvent(t, f"joint {i + 1} rate {w:.2f} rad/s exceeds {self.p.max_joint_speed} rad/s",
                                 "non-finite")
        if pressures is not None:
            # plain floats: 10 numbers every control period, where numpy calls cost more than the checks
            if type(pressures) is list and type(pressures[0]) is list and type(pressures[0][0]) is float:
                P = pressures  # already plain floats (ServoBank.pressure_list)
            else:
                P = pressures.tolist() if isinstance(pressures, np.ndarray) else [[float(v) for v in r] for r in pressures]
            isfinite = math.isfinite
            for pa, pb in P:
                if not (isfinite(pa) and isfinite(pb)):
                    return StopEvent(t, "non-finite chamber pressure", "non-finite")
            m = self.p.pressure_margin * self.ps
            hi = self.ps - m
            at_limit = any(v >= hi or v <= m for r in P[:3] for v in r)
            if at_limit:
                if self._at_limit_since is None:
                    self._at_limit_since = t
                elif t - self._at_limit_since >= self.p.pressure_limit_time:
                    # the first servo/chamber furthest from ps/2 (as numpy's argmax picks it)
                    half = self.ps / 2
                    i, j = max(((i, j) for i in range(3) for j in range(2)),
                               key=lambda ij: (abs(P[ij[0]][ij[1]] - half), -2 * ij[0] - ij[1]))
                    return StopEvent(t, f"servo {i + 1} chamber {'AB'[j]} pressure at its limit "
                                        f"({P[i][j] / 1e5:.1f} bar) for {t - self._at_limit_since:.2f} s", "pressure")
            else:
                self._at_limit_since = None
        return None
