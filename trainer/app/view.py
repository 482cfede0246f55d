"""A read-only view of the running session for the window: what it draws, nothing it could change.

The window never reaches into the session's simulation, servo bank or reference; it asks
this view for link poses, the marker pose, the supply pressure, telemetry and the stop.
"""
from __future__ import annotations

import math


class RunView:
    """Read-only face of :class:`trainer.app.run_control.RunControl`'s current session."""

    def __init__(self, run):
        self._run = run

    @property
    def active(self) -> bool:
        """A session exists (running, paused or finished and not yet replaced)."""
        return self._run.session is not None

    @property
    def key(self):
        """Changes whenever there is something new to draw: (session id, telemetry rows, mode)."""
        s = self._run.session
        return (id(s), None if s is None else s.telemetry.total_rows, str(self._run.mode))

    @property
    def t(self) -> float:
        s = self._run.session
        return 0.0 if s is None else float(s.t)

    def link_poses(self, n: int) -> list:
        """Base-frame 4×4 poses of links 0 … n−1 as simulated now."""
        s = self._run.session
        return [s.sim.link_pose(i) for i in range(n)]

    def marker_pose(self):
        """The operator's marker pose (4×4, base frame) when the reference has one, else None."""
        ref = self._run.session.reference
        return getattr(ref, "C", None) if hasattr(ref, "marker_pose") else None

    @property
    def supply_pressure(self) -> float | None:
        """Pa, the servo bank's supply pressure (None when the bank has none)."""
        s = self._run.session
        return None if s is None else getattr(s.bank, "supply_pressure", None)

    def snapshot(self, seconds: float):
        return self._run.snapshot(seconds)

    @property
    def stop(self):
        s = self._run.session
        return None if s is None else s.stop

    @property
    def duration(self) -> float | None:
        d = self._run.duration
        return d if d is not None and math.isfinite(d) else None
