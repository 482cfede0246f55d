"""Analytic kinematics of the TR400 (Appendix A1) and its inverse Jacobian."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot_models import tr400
from robot_models.errors import IKError, SingularityError

P = tr400.DEFAULT


def random_theta(rng, n):
    return rng.uniform(P.theta_min, P.theta_max, size=(n, 5))


def fd_jacobian(theta, h=1e-6):
    """Finite-difference Jacobian of sensor_pose: d_M per unit Δθ (sensor coordinates)."""
    S0inv = tr400.invert_pose(tr400.sensor_pose(theta))
    J = np.zeros((6, 5))
    for j in range(5):
        tp, tm = theta.copy(), theta.copy()
        tp[j] += h
        tm[j] -= h
        D = S0inv @ (tr400.sensor_pose(tp) - tr400.sensor_pose(tm)) / (2 * h)
        J[:, j] = tr400.delta_vector(D)
    return J


def test_home_pose_matches_a1_3_by_hand():
    # θ = 0: link 2 vertical, link 3 horizontal: wrist at [D, a2, a3] (A1.3), axes = base axes.
    T = tr400.wrist_pose(np.zeros(5))
    assert np.allclose(T[:3, 3], [P.D, P.a2, P.a3])
    assert np.allclose(T[:3, :3], np.eye(3))
    S = tr400.sensor_pose(np.zeros(5))
    assert np.allclose(S[:3, 3], [P.D, P.a2 - P.B, P.a3])  # p_M = [0, -B, 0] (A1.20)


def test_theta3_is_absolute_and_points_link3_down():
    # Changing θ2 with θ3 fixed translates link 3 without turning it (parallelogram).
    T0 = tr400.wrist_pose([0, 0.0, 0.2, 0, 0])
    T1 = tr400.wrist_pose([0, 0.3, 0.2, 0, 0])
    assert np.allclose(T0[:3, :3], T1[:3, :3])
    assert tr400.wrist_pose([0, 0, 0.2, 0, 0])[1, 3] < P.a2  # positive θ3 lowers the wrist


def test_joint_error_inverts_finite_difference_jacobian(rng):
    worst = 0.0
    for theta in random_theta(rng, 200):
        J = fd_jacobian(theta)
        dtheta = rng.normal(size=5) * 1e-3
        e = tr400.joint_error(theta, J @ dtheta)
        worst = max(worst, float(np.max(np.abs(e - dtheta)) / np.max(np.abs(dtheta))))
    assert worst < 1e-4


def test_analytic_jacobian_matches_finite_differences(rng):
    for theta in random_theta(rng, 50):
        assert np.allclose(tr400.sensor_jacobian(theta), fd_jacobian(theta), atol=1e-7)


def test_joint_error_of_a_pure_translation_matches_a1_5_without_offset():
    # With D = 0 the partition is exactly (A1.5): Δθ1 = v1 / (a2 s2 + a3 c3).
    p = tr400.TR400Params(D=0.0, B=0.0)
    theta = np.array([0.0, 0.3, 0.1, 0.0, 0.0])
    e = tr400.joint_error(theta, [0.01, 0, 0, 0, 0, 0], p)
    assert e[0] == pytest.approx(0.01 / (p.a2 * math.sin(0.3) + p.a3 * math.cos(0.1)))


@pytest.mark.parametrize("theta,which", [
    (None, "reach"),
    ([0.0, 0.3, 0.3 - math.pi / 2 + 1e-3, 0.0, 0.0], "elbow"),
    ([0.0, 0.3, 0.1, 0.0, math.pi / 2 - 1e-3], "wrist"),
])
def test_each_singularity_raises_and_names_itself(theta, which):
    if which == "reach":  # put the wrist on the base axis: a2 s2 + a3 c3 = 0
        t3 = 1.2
        theta = [0.0, -math.asin(P.a3 * math.cos(t3) / P.a2), t3, 0.0, 0.0]
    with pytest.raises(SingularityError) as info:
        tr400.joint_error(theta, np.ones(6) * 1e-3)
    assert info.value.which == which
    assert which in str(info.value)


def test_joint_error_never_returns_non_finite_near_singularities(rng):
    for _ in range(200):
        theta = rng.uniform(-3, 3, size=5)
        try:
            e = tr400.joint_error(theta, rng.normal(size=6) * 1e-3)
        except SingularityError:
            continue
        assert np.all(np.isfinite(e))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.1, 0.9), min_size=5, max_size=5))
def test_inverse_kinematics_recovers_position_and_axis(u):
    theta = np.array(P.theta_min) + np.array(u) * (np.array(P.theta_max) - np.array(P.theta_min))
    S = tr400.sensor_pose(theta)
    guess = theta + 0.05
    sol = tr400.inverse_kinematics(S[:3, 3], S[:3, 2], guess)
    S2 = tr400.sensor_pose(sol)
    assert np.allclose(S2[:3, 3], S[:3, 3], atol=1e-9)
    assert np.allclose(S2[:3, 2], S[:3, 2], atol=1e-9)


def test_inverse_kinematics_refuses_unreachable_targets():
    with pytest.raises(IKError):
        tr400.inverse_kinematics([0.0, 0.0, 5.0], [0, 0, 1], tr400.home_theta())


def test_inertia_terms_come_out_of_a2_constants():
    J = tr400.inertia_terms()
    # Values printed after (A2.18): J1 21.7, J2 29.4, J3 0.485, J12 15.9, J13 1.19 kg m^2.
    for name, seed in [("J1", 21.7), ("J2", 29.4), ("J3", 0.485), ("J12", 15.9), ("J13", 1.19)]:
        assert J[name] == pytest.approx(seed, rel=0.03), name
    heavier = tr400.inertia_terms(tr400.TR400Params(m3_tip=12.0))
    assert heavier["J2"] > J["J2"] + 0.9 * 2 * P.a3**2


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: sum(x * x for x in v) > 1e-3))
def test_quat_from_matrix_inverts_scipy(v):
    from scipy.spatial.transform import Rotation

    q = np.array(v) / np.linalg.norm(v)
    R = Rotation.from_quat(q).as_matrix()
    got = np.array(tr400.quat_from_matrix(R))
    assert np.allclose(got, q, atol=1e-9) or np.allclose(got, -q, atol=1e-9)
