"""What the playback panel shows of a :class:`trainer.playback.PlaybackPlan`, computed without Qt.

- :func:`plan_profiles`: the joint velocity profiles with the program's own timing (finite
  differences of the IK joint path over the recorded sample times) and retimed
  (``plan.trajectory.sample``), each ``(t (n,) s, dθ/dt (n, 5) rad/s)``;
- :func:`plan_tool_path`: where the sensor/dummy frame is programmed to go, (n, 3) m in the
  robot base frame — the ghost line of the 3D view, comparable with the executed tool path of
  the telemetry (``tool_x/y/z`` = position of T·M);
- :func:`plan_summary`: one line of the plan's figures (with the move to the start, ``approach_s``).
"""
from __future__ import annotations

import numpy as np

from robot_models import tr400


def original_profile(plan):
    """(t, dθ/dt) with the recorded timing: np.gradient of θ_k over the program's t_k."""
    jp = plan.joint_path.theta
    prep = plan.prepared
    t = np.asarray(prep.s, dtype=float)  # s: the kept samples' recorded time from t0 (s)
    th = np.asarray(prep.theta, dtype=float)
    if len(t) < 3:
        t = np.arange(len(jp), dtype=float) / max(1.0, len(jp))
        th = jp
    dq = np.gradient(th, t, axis=0)
    return t - t[0], dq


def retimed_profile(plan, n: int = 600):
    traj = plan.trajectory
    t = np.linspace(0.0, traj.duration, n)
    _, dq, _ = traj.sample(t)
    return t, np.asarray(dq)


def plan_profiles(plan):
    """(original, retimed) joint velocity profiles, each (t (n,) s, dθ/dt (n, 5) rad/s)."""
    return original_profile(plan), retimed_profile(plan)


def plan_tool_path(plan, max_points: int = 1500, arm=None) -> np.ndarray:
    """Sensor-frame positions (n, 3) m of the planned joint path (the IK solution per sample)."""
    th = np.asarray(plan.joint_path.theta)
    k = max(1, len(th) // max_points)
    arm = arm or getattr(plan.limits, "arm", None)
    return np.array([tr400.sensor_pose(q, arm)[:3, 3] for q in th[::k]])


def plan_summary(plan) -> str:
    f = plan.figures
    holds = len(f.get("holds", []))
    return (f"{f.get('samples', '?')} samples; recorded {plan.recorded_duration_s:.2f} s → "
            f"{f.get('timing', '')} {plan.duration:.2f} s after a {f.get('approach_s', 0.0):.2f} s move to the start"
            f"{f'; {holds} hold(s)' if holds else ''}; peak joint velocity "
            f"{100 * f.get('max_joint_velocity_ratio', float('nan')):.0f} % and torque "
            f"{100 * f.get('max_joint_acceleration_ratio', float('nan')):.0f} % of the limits; "
            f"smoothing ≤ {1e3 * f.get('smoothing_deviation_m', float('nan')):.2f} mm")
