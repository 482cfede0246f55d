"""Operator motions: shapes, speeds, smooth starts, reachability."""
import math

import numpy as np
import pytest

from robot_models import tr400
from trainer.record import operators as op
from trainer.errors import ConfigError


def _speeds(motion, dt=0.01):
    ts = np.arange(0.0, motion.duration, dt)
    P = np.array([motion.position(t) for t in ts])
    return ts, P, np.linalg.norm(np.diff(P, axis=0), axis=1) / dt


def test_zigzag_covers_the_panel_at_its_speed():
    z = op.Zigzag()
    ts, P, v = _speeds(z)
    R = op._panel_rotation()
    local = (P - op.PANEL_CENTRE) @ R
    assert local[:, 0].max() - local[:, 0].min() == pytest.approx(1.0, abs=0.01)  # 1.0 m wide
    assert local[:, 1].max() - local[:, 1].min() == pytest.approx(0.6, abs=0.01)  # 0.6 m high
    assert np.allclose(local[:, 2], 0.0)                                           # in the plane
    assert np.median(v) == pytest.approx(0.3, rel=0.02)
    assert v.max() < 0.3 * 1.02
    # gun axis normal to the panel throughout
    assert np.allclose(z.pose(3.0)[:3, 2], op.PANEL_NORMAL)


def test_motions_start_from_rest_and_accelerate_smoothly():
    for name in ("zigzag", "circle", "figure8", "line"):
        m = op.make_operator(name)
        _, _, v = _speeds(m, dt=0.005)
        assert v[0] < 0.01
        acc = np.abs(np.diff(v)) / 0.005
        assert acc.max() < 5.0, name  # finite, hand-like acceleration (m/s^2)


def test_speed_factor_scales_time():
    a = op.make_operator("circle")
    b = op.make_operator("circle", speed=2.0)
    assert b.duration == pytest.approx(a.duration / 2)
    assert np.allclose(b.position(1.0), a.position(2.0))
    with pytest.raises(ConfigError):
        op.make_operator("circle", speed=0.0)


@pytest.mark.parametrize("name", sorted(op.BUILTINS))
def test_every_builtin_is_reachable_within_joint_limits(name):
    m = op.make_operator(name)
    theta = tr400.home_theta()
    for t in np.linspace(0, m.duration, 120):
        H = m.pose(t)
        theta = tr400.inverse_kinematics(H[:3, 3], H[:3, 2], theta)
        assert tr400.within_limits(theta)


def test_step_moves_the_marker_by_its_size_at_its_time():
    s = op.Step(size_m=0.01, axis=(0, 1, 0), t_step=0.2)
    assert np.allclose(s.position(0.3) - s.position(0.1), [0, 0.01, 0])
