"""An operator moved by a person: the GUI sets a target, the marker follows it smoothly.

The desktop application's 2D pad (drag: lateral and height in the stroke plane), mouse wheel
(depth along the gun axis) and two sliders (tilts about the marker's x and y axes) set the
*target* pose. :meth:`InteractiveOperator.pose` moves the marker towards it with a limited
speed, acceleration and angular rate, so a jump of the mouse becomes a hand-like move and
does not break the sensor's range at once (Section 4.3: the radial range is 12 mm).

Coordinates of the target: ``u`` lateral and ``v`` up in the stroke plane, ``w`` along the
gun axis (towards the panel), metres from ``trainer.record.operators.PANEL_CENTRE``; ``tilt_x`` and
``tilt_y`` in rad about the marker frame's x and y axes. Targets are clamped to
:attr:`InteractiveLimits` (a box around the panel the arm can reach).

The gun trigger (``spray``: flow fraction 0…1, the GUI's pad gives 0 or 1) acts at once, as a
gun's trigger does; the recorder reads it with each sample (:meth:`InteractiveOperator.spray`).
The gun starts off: a painter pulls the trigger when the gun points at the work.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from trainer.record.operators import PANEL_CENTRE, OperatorMotion, _panel_rotation


@dataclass
class InteractiveLimits:
    """Limits of the interactive operator (assumptions: a calm hand and the panel's reach)."""

    u_m: float = 0.55          # m, |lateral| from the panel centre
    v_m: float = 0.40          # m, |height| from the panel centre
    w_min_m: float = -0.25     # m, back from the stroke plane
    w_max_m: float = 0.15      # m, towards the panel
    tilt_rad: float = 0.5      # rad, |tilt| about each of the marker's x, y axes
    speed_mps: float = 0.25    # m/s, top speed of the marker
    accel_mps2: float = 1.5    # m/s², top acceleration of the marker
    rate_radps: float = 0.6    # rad/s, top angular rate of the gun axis
    time_constant_s: float = 0.15  # s, approach to the target (first order, inside the limits)


class InteractiveOperator(OperatorMotion):
    """Operator whose marker follows a target pose set from outside (the GUI), rate limited.

    ``pose(t)`` must be called with non-decreasing t (the session does); a call at an earlier
    or equal t returns the current pose. Duration is infinite: the person stops the recording.
    """

    name = "interactive"
    duration = math.inf

    def __init__(self, limits: InteractiveLimits | None = None, centre=PANEL_CENTRE):
        self.lim = limits or InteractiveLimits()
        self.centre = np.asarray(centre, dtype=float)
        self.R0 = _panel_rotation()
        self._target = np.zeros(5)  # u, v, w, tilt_x, tilt_y
        self._pos = self.centre.copy()
        self._vel = np.zeros(3)
        self._R = self.R0.copy()
        self._t = 0.0
        self._spray = 0.0
        from scipy.spatial.transform import Rotation  # (here: the window's pad needs the limits, not scipy)

        self._Rotation = Rotation

    # ---- the GUI side ----
    def set_target(self, u=None, v=None, w=None, tilt_x=None, tilt_y=None, spray=None) -> None:
        """Set any of the target coordinates (m, rad) and the trigger (``spray`` 0…1); values
        are clamped to the limits."""
        if spray is not None and math.isfinite(float(spray)):
            self._spray = min(max(float(spray), 0.0), 1.0)
        L = self.lim
        vals = list(self._target)
        for i, (x, lim) in enumerate(((u, (-L.u_m, L.u_m)), (v, (-L.v_m, L.v_m)), (w, (L.w_min_m, L.w_max_m)),
                                      (tilt_x, (-L.tilt_rad, L.tilt_rad)), (tilt_y, (-L.tilt_rad, L.tilt_rad)))):
            if x is not None and math.isfinite(float(x)):
                vals[i] = min(max(float(x), lim[0]), lim[1])
        self._target = np.array(vals)

    @property
    def target(self) -> np.ndarray:
        """(u, v, w, tilt_x, tilt_y) in m and rad."""
        return self._target.copy()

    def target_pose(self) -> np.ndarray:
        """The 4×4 base-frame pose the marker is heading for."""
        u, v, w, a, b = self._target
        H = np.eye(4)
        H[:3, :3] = self.R0 @ self._Rotation.from_euler("xy", [a, b]).as_matrix()
        H[:3, 3] = self.centre + u * self.R0[:, 0] + v * self.R0[:, 1] + w * self.R0[:, 2]
        return H

    # ---- the engine side ----
    def spray(self, t: float) -> float:
        """The trigger as the GUI set it last (flow fraction 0…1), whatever ``t``."""
        return self._spray

    def pose(self, t: float) -> np.ndarray:
        dt = float(t) - self._t
        if dt > 0:
            self._advance(min(dt, 0.05))
            self._t = float(t)
        H = np.eye(4)
        H[:3, :3] = self._R
        H[:3, 3] = self._pos
        return H

    def _advance(self, dt: float) -> None:
        L = self.lim
        goal = self.target_pose()
        v_des = (goal[:3, 3] - self._pos) / L.time_constant_s
        n = np.linalg.norm(v_des)
        if n > L.speed_mps:
            v_des *= L.speed_mps / n
        dv = v_des - self._vel
        n = np.linalg.norm(dv)
        if n > L.accel_mps2 * dt:
            dv *= L.accel_mps2 * dt / n
        self._vel = self._vel + dv
        self._pos = self._pos + self._vel * dt
        rv = self._Rotation.from_matrix(goal[:3, :3] @ self._R.T).as_rotvec()
        w_des = rv / L.time_constant_s
        n = np.linalg.norm(w_des)
        if n > L.rate_radps:
            w_des *= L.rate_radps / n
        self._R = self._Rotation.from_rotvec(w_des * dt).as_matrix() @ self._R
