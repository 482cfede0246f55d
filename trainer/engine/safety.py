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

from robot_models import _jit
from robot_models._jit import jit
from robot_models.hydraulics import S_P1, S_P2, S_PM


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


@jit
def chamber_flags(P, o1, o2, margin, ps):
    """(a chamber pressure is non-finite, one of servos 1–3's is at its limit): ``P[o1 + j]``,
    ``P[o2 + j]`` are servo j's p1, p2 (Pa); "at the limit": within ``margin`` Pa of 0 or of the
    supply ``ps`` (Pa)."""
    for j in range(5):
        if not (math.isfinite(P[o1 + j]) and math.isfinite(P[o2 + j])):
            return True, False
    hi = ps - margin
    for j in range(3):
        pa, pb = P[o1 + j], P[o2 + j]
        if pa >= hi or pa <= margin or pb >= hi or pb <= margin:
            return False, True
    return False, False


@jit
def implausible_reading(R, o, lo, hi):
    """The first of servos 1–3's pressure readings ``R[o + 2i + k]`` (servo i, chamber k; Pa)
    outside [lo, hi], as 2i + k, or −1."""
    for i in range(6):
        v = R[o + i]
        if not (lo <= v <= hi):
            return i
    return -1


@jit
def state_flags(S, margin, ps, lo, hi):
    """:func:`chamber_flags` on a :class:`~robot_models.hydraulics.ServoBank` state ``S`` and
    :func:`implausible_reading` on its reading slots, in one call: (non-finite, at limit, bad)."""
    nonfinite, at_limit = chamber_flags(S, S_P1, S_P2, margin, ps)
    return nonfinite, at_limit, implausible_reading(S, S_PM, lo, hi)


class Supervisor:
    """Keeps the little state the checks need (how long a pressure has sat at its limit)."""

    def __init__(self, params: SafetyParams, theta_min, theta_max, supply_pressure: float):
        self.p = params
        self.lo = [float(v) + params.joint_limit_margin for v in theta_min]
        self.hi = [float(v) - params.joint_limit_margin for v in theta_max]
        self.ps = float(supply_pressure)
        self._margin = params.pressure_margin * self.ps  # Pa, "at the limit"
        m = params.pressure_plausible_margin * self.ps
        self._plausible = (-m, self.ps + m)  # Pa, a reading outside is a sensor fault
        self._at_limit_since: float | None = None
        self._valve_since: float | None = None

    def constants(self) -> list:
        """The checks' constants in the layout ``SP_*`` of :func:`trainer.engine.period.tracking_period`:
        joint limits lo (5), hi (5) (rad), the largest rate (rad/s), the pressure margin and the
        supply (Pa), the plausible reading's bounds (Pa)."""
        return [*self.lo, *self.hi, self.p.max_joint_speed, self._margin, self.ps, *self._plausible]

    @property
    def idle(self) -> bool:
        """No condition is being timed (no pressure at its limit, no valve off its command): a
        period whose checks all pass leaves the supervisor as it is."""
        return self._at_limit_since is None and self._valve_since is None

    def check_state(self, t: float, theta, dtheta, S, u_cmd, u_spool) -> StopEvent | None:
        """:meth:`check` and :meth:`check_devices` on a :class:`~robot_models.hydraulics.ServoBank`'s
        state ``S`` (its chamber pressures and, as the pressure readings, its reading slots):
        what the session asks every control period, without building the pressure lists."""
        ev = self._check_joints(t, theta, dtheta)
        if ev is not None:
            return ev
        lo, hi = self._plausible
        nonfinite, at_limit, bad = state_flags(S, self._margin, self.ps, lo, hi)
        ev = self._pressure_event(t, nonfinite, at_limit, _state_pairs, S)
        if ev is None:
            ev = self._valve_event(t, u_cmd, u_spool)
        if ev is None and bad >= 0:
            ev = self._reading_event(t, bad, _jit.floats, S, S_PM, S_PM + 6)
        return ev

    def check_devices(self, t: float, u_cmd, u_spool, p_meas) -> StopEvent | None:
        """Valves and pressure sensors: the spool (its position feedback) must follow the command,
        and a pressure reading must be physically possible (between tank and supply, with margin).
        ``p_meas``: (5, 2) Pa readings [p1, p2] per servo, or None."""
        ev = self._valve_event(t, u_cmd, u_spool)
        if ev is None and p_meas is not None:
            R = [float(p_meas[i][k]) for i in range(3) for k in range(2)]
            lo, hi = self._plausible
            ev = self._reading_event(t, implausible_reading(_jit.vector(R), 0, lo, hi), list, R)
        return ev

    def _valve_event(self, t: float, u_cmd, u_spool) -> StopEvent | None:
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
        return None

    def _reading_event(self, t: float, bad: int, readings, *args) -> StopEvent | None:
        """The event for :func:`implausible_reading`'s answer ``bad`` (``readings(*args)``: the six
        values, asked only for the message)."""
        if bad < 0:
            return None
        i, k = divmod(bad, 2)
        v = readings(*args)[bad]
        return StopEvent(t, f"servo {i + 1} chamber {'AB'[k]} pressure sensor reads {v / 1e5:.1f} bar, "
                            f"outside 0..{self.ps / 1e5:.0f} bar: sensor fault", "pressure-sensor")

    def check(self, t: float, theta, dtheta, pressures) -> StopEvent | None:
        """Return a StopEvent if a condition holds at time t, else None.

        theta, dtheta: (5,) rad, rad/s; pressures: (5, 2) Pa or None.
        """
        ev = self._check_joints(t, theta, dtheta)
        if ev is not None or pressures is None:
            return ev
        P = [[float(v) for v in r] for r in (pressures.tolist() if isinstance(pressures, np.ndarray) else pressures)]
        flat = _jit.vector([r[0] for r in P] + [r[1] for r in P])
        nonfinite, at_limit = chamber_flags(flat, 0, 5, self._margin, self.ps)
        return self._pressure_event(t, nonfinite, at_limit, list, P)

    def _check_joints(self, t: float, theta, dtheta) -> StopEvent | None:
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
        return None

    def _pressure_event(self, t: float, nonfinite: bool, at_limit: bool, pairs, source) -> StopEvent | None:
        """The event for :func:`chamber_flags`'s answer (``pairs(source)``: the pressures as 5
        [p1, p2], asked only for the message)."""
        if nonfinite:
            return StopEvent(t, "non-finite chamber pressure", "non-finite")
        if not at_limit:
            self._at_limit_since = None
        elif self._at_limit_since is None:
            self._at_limit_since = t
        elif t - self._at_limit_since >= self.p.pressure_limit_time:
            P = pairs(source)
            # the first servo/chamber furthest from ps/2 (as numpy's argmax picks it)
            half = self.ps / 2
            i, j = max(((i, j) for i in range(3) for j in range(2)),
                       key=lambda ij: (abs(P[ij[0]][ij[1]] - half), -2 * ij[0] - ij[1]))
            return StopEvent(t, f"servo {i + 1} chamber {'AB'[j]} pressure at its limit "
                                f"({P[i][j] / 1e5:.1f} bar) for {t - self._at_limit_since:.2f} s", "pressure")
        return None


def _state_pairs(S) -> list:
    """A bank state's chamber pressures as 5 pairs [p1, p2] (Pa)."""
    flat = _jit.floats(S, S_P1, S_P1 + 10)
    return [[flat[j], flat[5 + j]] for j in range(5)]
