"""Move to start: from the robot's present joint angles to the program's first pose.

A straight line in joint space θ(s) = θa + s·(θb − θa), s ∈ [0, 1] (a cubic B-spline with
collinear coefficients, so toppra sees θ'' = 0), timed time-optimally rest to rest under the
program's limits × ``APPROACH_SCALE`` (velocities; torques × its square), then held for
``SETTLE_S`` so that the servos have settled on the first pose when the program begins (the
program's first figures are measured from there). Nothing to do — None — when the robot is
already there (every joint within ``SAME_POSE_RAD``).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline

from trainer.playback.limits import LimitModel
from trainer.playback.prepare import PiecewisePath, PreparedPath, path_gridpoints
from trainer.playback.retime import JointTrajectory, retime

SAME_POSE_RAD = 1e-4   # rad, largest joint difference that counts as "already there"
APPROACH_STEPS = 60    # -, toppra grid steps of the approach
APPROACH_SCALE = 0.5   # -, share of the limits the approach uses (assumption: a free move, no hurry)
SETTLE_S = 0.2         # s, dwell on the first pose after the approach (assumption: a few servo time constants)


def plan_approach(theta_from, theta_to, limits: LimitModel) -> JointTrajectory | None:
    """The timed joint move θ_from → θ_to (5,) rad each, or None if they are the same pose."""
    a = np.asarray(theta_from, dtype=float)
    b = np.asarray(theta_to, dtype=float)
    if np.max(np.abs(b - a)) <= SAME_POSE_RAD:
        return None
    knots = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0])
    coef = a + np.outer(np.arange(4) / 3.0, b - a)
    spl = BSpline(knots, coef, 3)
    path = PiecewisePath([0.0, 1.0], [spl])
    kn = [np.linspace(0.0, 1.0, APPROACH_STEPS // 8 + 1)]
    grid = path_gridpoints(path, kn, 2, 1e-4)
    prep = PreparedPath(s=np.array([0.0, 1.0]), theta=np.stack([a, b]), kept=np.array([0, 1]), t0=0.0,
                        knots=kn[0], gridpoints=grid, path=path, deviation_rad=0.0, deviation_m=0.0,
                        tol_rad=0.0, grid_factor=2, grid_err=1e-4, piece_knots=kn)
    traj = retime(prep, limits.scaled(limits.scale * APPROACH_SCALE), "optimal")
    traj.settle_s = SETTLE_S
    return traj
