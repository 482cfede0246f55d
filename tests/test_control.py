"""Servo controllers (A4.1), presets, derived figures (A4.3)-(A4.7), linear analysis (Sections 7, 8)."""
import math

import numpy as np
import pytest

from robot_models import servo_linear
from robot_models.hydraulics import HydraulicsParams
from robot_models.tr400 import TR400Params
from trainer.config import make_config
from trainer.engine.control import PRESET_NAMES, ControlParams, ServoController
from trainer.errors import ConfigError


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_every_preset_builds_and_commands_within_limits(name, rng):
    c = ServoController.from_preset(name, HydraulicsParams(), TR400Params())
    c.reset(np.zeros(5))
    for k in range(50):
        if k % 5 == 0:
            c.set_error(rng.normal(0, 0.05, 5))
        u = c.command(np.zeros(5), rng.normal(0, 0.1, 5), rng.uniform(0, 7e6, (5, 2)))
        assert u.shape == (5,) and np.all(np.abs(u) <= 1.0)
    d = c.describe()
    assert d["preset"] == name and len(d["servos"]) == 5


def test_table_a41_derived_figures_section_8_3():
    hp, arm = HydraulicsParams(), TR400Params()
    s1 = ServoController.from_preset("1", hp, arm).describe()["servos"][2]
    s2 = ServoController.from_preset("2", hp, arm).describe()["servos"][2]
    s5 = ServoController.from_preset("5", hp, arm).describe()["servos"][2]
    s6 = ServoController.from_preset("6", hp, arm).describe()["servos"][2]
    assert s1["kp"] == pytest.approx(3.3, rel=0.02)          # (A4.3)
    assert s2["Ti"] == pytest.approx(0.250, rel=0.02)        # (A4.4)
    assert s5["kp"] == pytest.approx(41, rel=0.02)
    assert s5["g_tau"] == pytest.approx(16.5e-3, rel=0.02)   # (A4.5), (A4.7)
    assert s5["g_v"] == pytest.approx(0.72, rel=1e-6)        # (A4.6)
    assert s6["Ti"] == pytest.approx(0.030, rel=0.02)
    assert s1["v_P"] == pytest.approx(0.033, rel=0.03)
    assert s2["a_PI"] == pytest.approx(0.13, rel=0.05)
    assert s6["a_PI"] == pytest.approx(13.7, rel=0.03)


def test_derived_figures_move_with_the_model():
    # kp = cp / (T·cd + kh/ku): kh/ku = A·a/kv does not depend on β, but on kv
    hp = HydraulicsParams()
    hp.cylinder.kv *= 2
    s1 = ServoController.from_preset("1", hp, TR400Params()).describe()["servos"][2]
    assert s1["kp"] == pytest.approx(2 * 3.3, rel=0.02)


def test_model_presets_are_ziegler_nichols_on_the_model():
    hp, arm = HydraulicsParams(), TR400Params()
    crit = servo_linear.critical_values(hp, arm, feedback=False)
    crit_fb = servo_linear.critical_values(hp, arm, feedback=True)
    zp = ServoController.from_preset("zn-p", hp, arm).describe()["servos"]
    zpi = ServoController.from_preset("zn-pi", hp, arm).describe()["servos"]
    fpi = ServoController.from_preset("fb-pi", hp, arm).describe()["servos"]
    for i, j in enumerate((1, 2)):
        assert zp[j]["kp"] == pytest.approx(0.5 * crit["omega_x"][i])            # (5.9)
        assert zpi[j]["kp"] == pytest.approx(0.45 * crit["omega_x"][i])          # (5.19)
        assert zpi[j]["Ti"] == pytest.approx(5 / crit["omega_phi"][i])
        assert fpi[j]["kp"] == pytest.approx(0.45 * crit_fb["omega_x"][i])
    gt, gv = servo_linear.feedback_gains(hp)
    assert gt == pytest.approx([352e-6, 634e-6], rel=0.02)   # (8.5)
    assert gv == pytest.approx([5.1, 10.2], rel=0.02)


def test_critical_gain_puts_poles_on_the_imaginary_axis():
    for fb in (False, True):
        m = servo_linear.TwoLinkServoModel(feedback=fb)
        wx, wphi = m.critical(1)
        poles = m.poles([0.5 * m.critical(0)[0], wx])
        assert np.max(poles.real) == pytest.approx(0.0, abs=1e-6 * wx)
        assert np.min(np.abs(poles - 1j * wphi)) < 1e-6 * wphi
        assert np.all(m.poles([0.5 * m.critical(0)[0], 0.5 * wx]).real < 0)


def test_halving_beta_scales_omega_phi_by_one_over_root_two():
    base = servo_linear.critical_values(HydraulicsParams(), TR400Params())
    half = servo_linear.critical_values(HydraulicsParams(beta=5e8), TR400Params())
    assert half["omega_phi"][0] == pytest.approx(base["omega_phi"][0] / math.sqrt(2), rel=0.01)
    assert half["omega_x"][0] == pytest.approx(base["omega_x"][0] / 2, rel=0.01)  # ωx = kt for servo 2


def test_anti_windup_stops_the_integrator_while_saturated():
    c = ServoController.from_preset("zn-pi", HydraulicsParams(), TR400Params())
    c.reset()
    for _ in range(200):
        c.set_error([0.0, 0.0, 0.5, 0.0, 0.0])
        for _ in range(5):
            u = c.command(np.zeros(5), np.zeros(5), np.full((5, 2), 3.5e6))
    assert u[2] == 1.0
    assert c.integrators()[2] == 0.0
    off = ServoController.from_preset("zn-pi", HydraulicsParams(), TR400Params(),
                                      params=ControlParams(anti_windup=False))
    for _ in range(10):
        off.set_error([0.0, 0.0, 0.5, 0.0, 0.0])
        off.command(np.zeros(5), np.zeros(5), np.full((5, 2), 3.5e6))
    assert off.integrators()[2] > 0.0


def test_table_presets_run_at_the_sample_time_and_fb_every_step():
    hp = HydraulicsParams()
    t = ServoController.from_preset("3", hp, TR400Params())
    t.set_error([0.0, 0.0, 0.01, 0.0, 0.0])
    P = np.full((5, 2), 3.5e6)
    u0 = t.command(np.zeros(5), np.zeros(5), P)[2]
    P2 = P.copy()
    P2[2, 0] += 1e5
    assert t.command(np.zeros(5), np.zeros(5), P2)[2] == u0   # held until the next sample
    f = ServoController.from_preset("fb-p", hp, TR400Params())
    f.set_error([0.0, 0.0, 1e-5, 0.0, 0.0])
    a = f.command(np.zeros(5), np.zeros(5), P)[2]
    b = f.command(np.zeros(5), np.zeros(5), P2)[2]
    assert b < a   # pressure (torque) feedback acts at the physics rate, negative


def test_config_overrides_and_errors():
    cfg = make_config(["hydraulics.beta=5e8", "control.preset=1"])
    assert cfg.hydraulics.beta == 5e8 and cfg.control.preset == "1"
    with pytest.raises(ConfigError):
        make_config(["control.preset=9"])
    with pytest.raises(ConfigError):
        make_config(["hydraulics.beta=-1"])
    with pytest.raises(ConfigError):
        ServoController.from_preset("nope")
    with pytest.raises(ConfigError):
        ServoController.from_preset("fb-pi", physics_dt=1e-3, control_period=4.5e-3)


def test_preset_gains_are_designed_for_the_parameters_given_even_when_cached():
    """The design is cached by parameters: a changed parameter gives new gains, the same ones the same."""
    from trainer.engine.control import preset_gains
    from robot_models.hydraulics import HydraulicsParams
    from robot_models.tr400 import TR400Params

    a = preset_gains("fb-pi", HydraulicsParams(), TR400Params())
    b = preset_gains("fb-pi", HydraulicsParams(), TR400Params())
    c = preset_gains("fb-pi", HydraulicsParams(beta=5e8), TR400Params())
    assert a == b and a is not b
    assert c != a and c[1].kp != a[1].kp
