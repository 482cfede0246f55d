"""Hydraulic servo models (A3): linearisation from the model, integration, limits, stiffness."""
import math

import numpy as np
import pytest

from robot_models.hydraulics import (CylinderParams, CylinderServo, HydraulicsParams, ServoBank,
                                     VaneServo, tip_rotation)


def test_linearization_reproduces_a33():
    lin = CylinderServo().linearize(0.0)
    # values after (A3.15): 4kλβ/(AL) = 121 s⁻¹, 4βAa²/L = 0.35e6, 4βa/L = 2.05e9, 4βakv/L = 683e3
    assert lin.kt == pytest.approx(121, rel=0.01)
    assert lin.kh == pytest.approx(0.35e6, rel=0.01)
    assert lin.kq == pytest.approx(2.05e9, rel=0.01)
    assert lin.ku == pytest.approx(683e3, rel=0.01)
    assert lin["kt"] == lin.kt


def test_linearization_follows_the_parameters_and_theta0():
    base = CylinderServo().linearize(0.0)
    half = CylinderServo(CylinderParams(beta=5e8)).linearize(0.0)
    assert half.kt == pytest.approx(base.kt / 2, rel=1e-6)
    assert half.kh == pytest.approx(base.kh / 2, rel=1e-6)
    # θ0 dependence of (A3.15): kh ∝ cos²θ0 / (1 − 4(a/L)² sin²θ0)
    th = 0.5
    p = CylinderParams()
    r = 4 * (p.a / p.L) ** 2 * math.sin(th) ** 2
    assert CylinderServo().linearize(th).kh == pytest.approx(base.kh * math.cos(th) ** 2 / (1 - r), rel=1e-4)


def test_vane_linearization_has_the_same_structure():
    s = VaneServo()
    lin = s.linearize(0.0)
    p = s.params
    assert lin.kh == pytest.approx(4 * p.beta * p.D**2 / p.V_total, rel=1e-6)
    assert lin.ku == pytest.approx(4 * p.beta * p.D * p.kv / p.V_total, rel=1e-6)


def test_top_level_overrides_reach_every_servo():
    hp = HydraulicsParams(beta=5e8, ps=1e7)
    for j in range(5):
        sp = hp.servo_params(j)
        assert sp.beta == 5e8 and sp.ps == 1e7


def test_violent_motion_meets_the_cavitation_and_relief_clamps(rng):
    """Saturating commands against fast random motion drive chambers to tank and to supply:
    the clamps of [0, ps] engage (pressures sit exactly on them) and hold."""
    hp = HydraulicsParams(valve_dynamics=True)
    bank = ServoBank(hp)
    bank.reset(np.zeros(5))
    at_tank = at_supply = 0
    for _ in range(3000):
        u = rng.uniform(-1.5, 1.5, 5)
        th = rng.uniform(-0.3, 0.3, 5)
        dth = rng.uniform(-5, 5, 5)
        tau = bank.step(u, th, dth, 1e-3)
        P = bank.pressures
        assert np.all(P >= 0.0) and np.all(P <= hp.ps)
        assert np.all(np.isfinite(tau))
        at_tank += int(np.sum(P == 0.0))
        at_supply += int(np.sum(P == hp.ps))
    assert at_tank > 0 and at_supply > 0


def test_the_implicit_step_alone_keeps_gentle_motion_off_the_clamps(rng):
    """With moderate commands and rates no chamber ever reaches tank or supply: the
    linearised-implicit step does not overshoot (a clamp hit would put a value exactly on 0 or ps)."""
    hp = HydraulicsParams(valve_dynamics=True)
    bank = ServoBank(hp)
    bank.reset(np.zeros(5))
    for _ in range(3000):
        bank.step(rng.uniform(-0.3, 0.3, 5), rng.uniform(-0.3, 0.3, 5), rng.uniform(-0.5, 0.5, 5), 1e-3)
        P = bank.pressures
        assert P.min() > 0.0 and P.max() < hp.ps


def test_a_stalled_open_servo_builds_nearly_the_full_supply_difference():
    """u = 1, no motion: p1 rises towards ps and p2 falls towards tank until the leakage kλ·Δp
    equals the valve's flow (A3.3), (A3.16), (A3.17)."""
    hp = HydraulicsParams()
    bank = ServoBank(hp)
    bank.reset(np.zeros(5))
    for _ in range(2000):
        bank.step([1.0] * 5, [0.0] * 5, [0.0] * 5, 1e-3)
    P = bank.pressures
    assert np.all(P[:, 0] > 0.95 * hp.ps) and np.all(P[:, 1] < 0.05 * hp.ps)
    assert np.all(P[:, 0] < hp.ps) and np.all(P[:, 1] > 0.0)  # held off the clamps by the leakage


def _explicit_reference(servo, p1, p2, x, th, dth, T, n):
    h = T / n
    for _ in range(n):
        r1, r2 = servo.pressure_rates(p1, p2, x, th, dth)
        p1 = min(max(p1 + h * r1, 0.0), servo.ps)
        p2 = min(max(p2 + h * r2, 0.0), servo.ps)
    return p1, p2


def test_one_step_implicit_update_is_accurate_and_stable():
    """1 ms linearised-implicit steps track an explicit reference with 2000 sub-steps per ms."""
    hp = HydraulicsParams(link3_elastic=False)
    bank = ServoBank(hp)
    bank.reset(np.zeros(5))
    servo = bank.servos[1]
    p1 = p2 = 0.5 * hp.ps
    u = np.array([0.0, 0.4, 0.0, 0.0, 0.0])
    dth = np.array([0.0, 0.3, 0.0, 0.0, 0.0])
    for _ in range(20):
        bank.step(u, np.zeros(5), dth, 1e-3)
        p1, p2 = _explicit_reference(servo, p1, p2, 0.4, 0.0, 0.3, 1e-3, 2000)
    P = bank.pressures[1]
    assert P[0] - P[1] == pytest.approx(p1 - p2, rel=0.03)
    # stalled load, valve open: p1 → ps, p2 → 0, where the orifice law is stiff (∂q/∂p → ∞)
    bank.reset(np.zeros(5))
    p1 = p2 = 0.5 * hp.ps
    u = np.array([0.0, 1.0, 0.0, 0.0, 0.0])
    for _ in range(30):
        bank.step(u, np.zeros(5), np.zeros(5), 1e-3)
        p1, p2 = _explicit_reference(servo, p1, p2, 1.0, 0.0, 0.0, 1e-3, 2000)
    P = bank.pressures[1]
    assert P[0] == pytest.approx(p1, rel=0.01) and P[1] == pytest.approx(p2, abs=0.01 * hp.ps)


def test_closed_valve_without_leakage_is_a_spring_of_stiffness_kh():
    hp = HydraulicsParams(k_leak_scale=0.0, link3_elastic=False)
    bank = ServoBank(hp)
    bank.reset(np.zeros(5))
    kh = CylinderServo(hp.servo_params(1)).linearize(0.0).kh
    dt, n, total = 1e-3, 50, 2e-3  # turn joint 2 slowly by 2 mrad with the valve closed
    for k in range(n):
        th = np.array([0.0, total * (k + 1) / n, 0.0, 0.0, 0.0])
        tau = bank.step(np.zeros(5), th, np.array([0.0, total / (n * dt), 0.0, 0.0, 0.0]), dt)
    assert tau[1] == pytest.approx(-kh * total, rel=0.03)
    # and back: no energy lost, the torque returns to zero
    for k in range(n):
        th = np.array([0.0, total * (1 - (k + 1) / n), 0.0, 0.0, 0.0])
        tau = bank.step(np.zeros(5), th, np.array([0.0, -total / (n * dt), 0.0, 0.0, 0.0]), dt)
    assert abs(tau[1]) < 0.01 * kh * total


def test_elastic_link3_softens_servo_3_like_7_33():
    hp = HydraulicsParams(k_leak_scale=0.0)
    bank = ServoBank(hp, ks=500e3)
    bank.reset(np.zeros(5))
    kh = CylinderServo(hp.servo_params(2)).linearize(0.0).kh
    ksh = 500e3 * kh / (500e3 + kh)  # (7.33)
    dt, n, total = 1e-3, 50, 2e-3
    for k in range(n):
        th = np.array([0.0, 0.0, total * (k + 1) / n, 0.0, 0.0])
        tau = bank.step(np.zeros(5), th, np.array([0.0, 0.0, total / (n * dt), 0.0, 0.0]), dt)
    assert tau[2] == pytest.approx(-ksh * total, rel=0.03)
    assert bank.link3_deflection() == pytest.approx(tau[2] / 500e3)
    assert bank.actuator_angles(th)[2] == pytest.approx(total + tau[2] / 500e3)
    assert tip_rotation(tau[2], 500e3) == pytest.approx(-tau[2] / 500e3)


def test_saturated_valve_gives_the_flow_limited_speed():
    """u = 1 on joint 3 of the PyBullet arm: θ̇ → kv/(A·a) ≈ 2 rad/s (8.1) with u = 1."""
    from trainer.engine.sim import ArmSim

    hp = HydraulicsParams()
    bank = ServoBank(hp)
    sim = ArmSim(dt=1e-3)
    try:
        theta, dtheta = sim.read_state()
        bank.reset(theta)
        u = np.array([0.0, 0.0, 1.0, 0.0, 0.0])
        for _ in range(150):
            tau = bank.step(u, theta, dtheta, 1e-3)
            sim.apply_torques(tau, theta)
            sim.step()
            theta, dtheta = sim.read_state()
            assert np.all(bank.pressures >= 0) and np.all(bank.pressures <= hp.ps)
    finally:
        sim.close()
    v_max = CylinderServo(hp.servo_params(2)).max_speed(0.0)
    assert v_max == pytest.approx(1.96, rel=0.02)
    assert dtheta[2] == pytest.approx(v_max, rel=0.1)


def test_reset_holds_a_torque_and_noise_is_seeded():
    bank = ServoBank()
    bank.reset(np.zeros(5), tau_hold=[0.0, 300.0, -200.0, 0.0, 0.0])
    assert bank.torques[1] == pytest.approx(300.0)
    assert bank.torques[2] == pytest.approx(-200.0)
    a = bank.measured_pressures(np.random.default_rng(3))
    b = bank.measured_pressures(np.random.default_rng(3))
    assert np.array_equal(a, b) and a.shape == (5, 2)
    rng = np.random.default_rng(3)
    noise = np.array([bank.measured_pressures(rng) - bank.pressures for _ in range(2000)])
    assert np.std(noise) == pytest.approx(bank.params.pressure_noise_std, rel=0.05)


def test_valve_dynamics_lag_the_command():
    bank = ServoBank(HydraulicsParams(valve_dynamics=True))
    bank.reset(np.zeros(5))
    bank.step(np.ones(5), np.zeros(5), np.zeros(5), 1e-3)
    assert 0.0 < bank.spools[1] < 0.8  # ωv = 1000 rad/s: after 1 ms the spool is on its way
    for _ in range(20):
        bank.step(np.ones(5), np.zeros(5), np.zeros(5), 1e-3)
    assert bank.spools[1] == pytest.approx(1.0, abs=0.02)


def test_supply_pressure_change():
    bank = ServoBank()
    bank.set_supply_pressure(2e6)
    assert bank.supply_pressure == 2e6
    for _ in range(500):
        bank.step(np.ones(5), np.zeros(5), np.zeros(5), 1e-3)
    assert np.all(bank.pressures[:, 0] <= 2e6 + 1.0)
