"""The PyBullet model agrees with the analytic kinematics and the A2 inertia terms."""
import math

import numpy as np
import pytest

from robot_models import tr400
from trainer.engine.sim import ArmSim, q_to_theta, theta_to_q, theta_torque_to_q

P = tr400.DEFAULT


@pytest.fixture(scope="module")
def sim():
    s = ArmSim()
    yield s
    s.close()


def test_pybullet_frames_equal_analytic_kinematics(sim, rng):
    for theta in rng.uniform(P.theta_min, P.theta_max, size=(200, 5)):
        sim.set_theta(theta)
        for got, want in ((sim.wrist_pose(), tr400.wrist_pose(theta)), (sim.sensor_pose(), tr400.sensor_pose(theta))):
            assert np.max(np.abs(got[:3, 3] - want[:3, 3])) < 1e-6
            dR = got[:3, :3].T @ want[:3, :3]
            angle = math.acos(max(-1.0, min(1.0, (np.trace(dR) - 1) / 2)))
            assert angle < 1e-6


def test_joint_mapping_round_trips_and_conserves_power(rng):
    for _ in range(20):
        theta, tau, rate = rng.normal(size=(3, 5))
        assert np.allclose(q_to_theta(theta_to_q(theta)), theta)
        # virtual work: τ_θ·dθ = τ_q·dq
        assert float(tau @ rate) == pytest.approx(float(theta_torque_to_q(tau) @ theta_to_q(rate)))


@pytest.mark.parametrize("t2,t3", [(0.25, 0.15), (0.5, -0.2), (0.0, 0.0), (-0.2, 0.4)])
def test_mass_matrix_matches_rigid_part_of_7_16(sim, t2, t3):
    M = sim.mass_matrix(np.array([0.0, t2, t3, 0.0, 0.0]))
    J = {"J1": 21.7, "J2": 29.4, "J12": 15.9}  # printed after (A2.18)
    assert M[1, 1] == pytest.approx(J["J1"], rel=0.05)
    assert M[2, 2] == pytest.approx(J["J2"], rel=0.05)
    expected = J["J12"] * abs(math.sin(t2 - t3))
    assert abs(abs(M[1, 2]) - expected) <= 0.05 * J["J12"]


def _coast(spring_balance, seconds=1.0):
    s = ArmSim(spring_balance=spring_balance, with_marker=False)
    home = tr400.home_theta()
    for _ in range(int(seconds / s.dt)):
        s.apply_torques(np.zeros(5))
        s.step()
    theta, _ = s.read_state()
    s.close()
    return theta - home


def test_arm_falls_without_spring_balancing_and_stays_with_it():
    fall = _coast(False)
    held = _coast(True)
    assert abs(fall[1]) > 0.05 and abs(fall[2]) > 0.05
    assert np.max(np.abs(held)) < 1e-3


def test_marker_deviation_is_relative_pose(sim):
    theta = tr400.home_theta()
    sim.set_theta(theta)
    S = tr400.sensor_pose(theta)
    off = tr400.homogeneous(tr400.rot_x(0.02) @ tr400.rot_y(-0.01), [0.003, -0.002, 0.004])
    sim.set_marker_pose(S @ off)
    assert np.allclose(sim.marker_deviation(), off, atol=1e-6)
