"""What the playback panel shows of a playback plan, computed without Qt.

- :func:`plan_profiles`: the original and the retimed joint velocity profiles, each
  ``(t (n,) s, dθ (n, 5) rad/s)``;
- :func:`plan_tool_path`: the programmed tool path (n, 3) m in the robot base frame, drawn as
  the ghost line in 3D;
- :func:`plan_summary`: one line of figures (durations, samples).
"""
from __future__ import annotations

import numpy as np


def _sample_rates(traj, n: int = 400):
    T = float(traj.duration)
    t = np.linspace(0.0, T, n)
    s = traj.sample(t)
    dq = s[1] if isinstance(s, tuple) else getattr(s, "dtheta", None)
    return t, np.asarray(dq)


def plan_profiles(plan):
    """(original, retimed) velocity profiles of ``plan``; either may be None."""
    orig = getattr(plan, "original_profile", None)
    ret = getattr(plan, "retimed_profile", None)
    return orig, ret


def plan_tool_path(plan):
    path = getattr(plan, "tool_path", None)
    return None if path is None else np.asarray(path)


def plan_summary(plan) -> str:
    return str(getattr(plan, "summary", ""))
