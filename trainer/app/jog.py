"""Jogging the idle robot: home, or each joint within its limits, so a playback starts there.

The jogged angles become where the robot *is* between runs (:attr:`RunControl.robot_theta`,
rad): the next playback's approach (``trainer.playback.approach``) starts from them, as it
starts from where the last run left the robot. A jog is refused while a run goes. Limits are
the arm's (``TR400Params.theta_min``/``theta_max``, rad); a value beyond them is clamped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from trainer.app.run_control import ACTIVE, RunControl
from trainer.errors import ConfigError

#: What each joint moves, for the jog panel (``robot_models.tr400``: θ1 about y, …).
JOINT_NAMES = ("θ1 turret (about the vertical)", "θ2 lower arm (from the vertical)", "θ3 upper arm",
               "θ4 wrist", "θ5 wrist")


@dataclass(frozen=True)
class JointRange:
    """One joint's limits (rad) and what it moves."""

    index: int
    name: str
    lo_rad: float
    hi_rad: float

    def clamp(self, value_rad: float) -> float:
        return min(max(float(value_rad), self.lo_rad), self.hi_rad)


class Jog:
    """The idle robot's joint angles (rad), set by jogging; ``active`` while a jog is what the
    window shows (from the jog until the next run starts)."""

    def __init__(self, run: RunControl):
        self.run = run
        self._shown_session = False  # the session (or None) that was current at the last jog

    @property
    def arm(self):
        return self.run.cfg.arm

    def ranges(self) -> list[JointRange]:
        a = self.arm
        return [JointRange(j, JOINT_NAMES[j], float(a.theta_min[j]), float(a.theta_max[j])) for j in range(5)]

    def home(self) -> list[float]:
        return [float(v) for v in self.arm.home]

    @property
    def theta(self) -> list[float]:
        """Where the robot is now between runs (rad): jogged, left by the last run, or home."""
        t = self.run.robot_theta
        return list(t) if t is not None else self.home()

    @property
    def active(self) -> bool:
        """The robot stands where it was jogged to (no run since the last jog)."""
        return self._shown_session is not False and self.run.session is self._shown_session \
            and self.run.state not in ACTIVE

    def _check_idle(self) -> None:
        if self.run.state in ACTIVE:
            raise ConfigError("jog: the robot is moved by the run now; stop it first (Esc)")

    def set_theta(self, theta) -> list[float]:
        """Jog to ``theta`` (5 angles, rad; each clamped to its limits); the angles set."""
        self._check_idle()
        theta = list(theta)
        if len(theta) != 5 or not all(math.isfinite(float(v)) for v in theta):
            raise ConfigError(f"jog: need 5 finite joint angles, got {theta!r}")
        out = [r.clamp(v) for r, v in zip(self.ranges(), theta)]
        self.run.robot_theta = out
        self._shown_session = self.run.session
        return out

    def set_joint(self, j: int, value_rad: float) -> float:
        """Jog joint ``j`` (0…4) to ``value_rad`` (clamped to its limits); the angle set."""
        if not 0 <= int(j) < 5:
            raise ConfigError(f"jog: joint {j + 1} does not exist (θ1…θ5)")
        theta = self.theta
        theta[int(j)] = float(value_rad)
        return self.set_theta(theta)[int(j)]

    def go_home(self) -> list[float]:
        """Jog to the home configuration."""
        return self.set_theta(self.home())
