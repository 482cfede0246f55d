"""Control analysis (trainer.studies.analysis): the dissertation's linear models from the project's own models."""
import importlib
import math

import numpy as np
import pytest

from robot_models import servo_linear
from trainer.config import make_config
from trainer.engine.control import PRESET_NAMES, ServoController

import control  # noqa: E402  (declared dependency: fails, does not skip, on a broken install)

from trainer.studies.analysis import coordination as co  # noqa: E402
from trainer.studies.analysis.params import AnalysisParams  # noqa: E402
from trainer.studies.analysis.servo import (ServoPair, critical, is_stable, loop_gains, siso_error_transfer,  # noqa: E402
                                    siso_poles, tracking_limits)

Q_CONFIGS = ((0.0, 0.0), (0.6, 0.0))  # rad, Figs. 8.1-8.4


# ---------------------------------------------------------------- Section 6.3
@pytest.mark.parametrize("which, v_seed, w_seed", [("S0", 0.15, 4.5), ("S1", 1.60, 1.5)])
def test_section_6_3_limits_from_the_state_space_model(which, v_seed, w_seed):
    # Sec. 6.3: S0: v0 = 15 cm/s, w0 = 4.5 rad/s; S1: v1 = 160 cm/s, w1 = 1.5 rad/s
    p = AnalysisParams()
    lim = co.steady_limits(co.example_matrices(p)[which], p)
    assert lim["v"] == pytest.approx(v_seed, rel=0.05)
    assert lim["w"] == pytest.approx(w_seed, rel=0.05)
    assert lim["stable"]


def test_section_6_3_slopes_and_the_frequency_response_agree():
    p = AnalysisParams()
    S = co.example_matrices(p)
    seeds = {("S0", 0, 0): 1 / 15, ("S0", 1, 1): 1 / 15, ("S1", 0, 0): 1 / 160, ("S1", 1, 1): 1 / 5}
    for (name, i, j), seed in seeds.items():
        n = co.low_frequency_slopes(S[name], p)
        assert abs(n[i, j]) == pytest.approx(seed, rel=0.05)
        N = co.error_system(S[name], p)
        w = 1e-4
        assert abs(N(1j * w)[i, j]) / w == pytest.approx(abs(n[i, j]), rel=1e-3)   # N(s) ≈ s N'(0)
        assert np.max(np.abs(N(0j))) < 1e-12                                         # N(0) = 0


def test_section_6_3_sensitivity_of_s1_is_real():
    # (6.36) with c1 = 1.6 gives S1[1,0] = 60.6, not the printed 60: the slope moves a lot
    p = AnalysisParams()
    S = co.s_from_c(1 / 3, 1.6, p)
    assert S[1, 0] == pytest.approx(60.6, rel=1e-3)
    assert 1 / co.low_frequency_slopes(S, p)[0, 0] == pytest.approx(188, rel=0.02)
    c0, c1 = co.c_from_s(co.example_matrices(p)["S1"], p)
    assert (c0, c1) == (pytest.approx(1 / 3), pytest.approx(1.584))


@pytest.mark.parametrize("c0", [0.2, 0.5, 0.9, 1.1, 1.5])
def test_corollary_stable_iff_c0_below_one(c0):
    # Sec. 6.2/6.3: with S of (6.36) the system is stable iff 0 < c0 < 1; eigenvalues of (6.33) agree
    p = AnalysisParams()
    S = co.s_from_c(c0, 1.6, p)
    assert co.steady_limits(S, p)["stable"] == (c0 < 1)
    crit = co.critical_points(S)
    assert np.all((crit.real < co.stability_limit(p)) == (c0 < 1))


def test_section_6_3_rows_in_reproduce():
    from trainer.studies.analysis import reproduce_rows
    from trainer.studies.reproduce import ROWS, reproduce

    importlib.reload(reproduce_rows)               # registering twice adds nothing
    names = [r.name for r in ROWS]
    assert len(names) == len(set(names))
    want = {"S0.v", "S0.w", "S1.v", "S1.w", "S0.N11", "S1.N11", "S1.N22"}
    rows = {r["name"]: r for r in reproduce(make_config(), rows=reproduce_rows.ROWS_6_3)}
    assert set(rows) == want
    for r in rows.values():
        assert abs(r["rel_diff"]) <= 0.05, r
    moved = {r["name"]: r for r in reproduce(make_config(["analysis.S1=10,0,50,10"]), rows=reproduce_rows.ROWS_6_3)}
    assert moved["S1.v"]["model"] < 0.5 * rows["S1.v"]["model"]   # (1 − a4 m/a3)/s0 grows as m drops


# ---------------------------------------------------------------- servos 2, 3 (Figs. 7.3, 8.1-8.4)
@pytest.mark.parametrize("feedback", [False, True])
def test_critical_values_match_servo_linear(feedback):
    g = loop_gains("fb-p" if feedback else "zn-p")
    sp = ServoPair(g)
    ref = servo_linear.critical_values(feedback=feedback)
    for i, s in enumerate((2, 3)):
        c = critical(sp.h(s))
        assert c.omega_x == pytest.approx(ref["omega_x"][i], rel=1e-6)
        assert c.omega_phi == pytest.approx(ref["omega_phi"][i], rel=1e-6)
        assert c.alpha == pytest.approx(c.omega_x / c.omega_phi)


def test_critical_gain_puts_poles_on_the_axis_at_omega_phi():
    # (5.7): kp = ωx is the stability limit; the oscillation is at ωφ
    h = ServoPair(loop_gains("zn-p")).h(3)
    c = critical(h)
    p = np.asarray(control.poles(control.feedback(h * c.omega_x, 1)))
    k = np.argmin(np.abs(p - 1j * c.omega_phi))
    assert abs(p[k] - 1j * c.omega_phi) < 1e-3 * c.omega_phi
    assert not is_stable(p)
    assert is_stable(siso_poles(control.feedback(h * 0.5 * c.omega_x, 1)))   # the other servo's q1 cancelled


def test_velocity_servo_with_feedback_is_servo_linears_matrices():
    # the fb preset's inner loop wrapped from the raw plant equals TwoLinkServoModel(feedback=True)
    A, B = servo_linear.TwoLinkServoModel(phi=0.6, feedback=True).velocity_servo()
    ref = control.ss(A, B, np.eye(6)[:2], 0)
    H = ServoPair(loop_gains("fb-pi"), q=(0.6, 0.0)).velocity_servo()
    for w in (1.0, 100.0, 400.0, 3000.0):
        assert np.allclose(H(1j * w), ref(1j * w), rtol=1e-9, atol=1e-15)


def test_table_presets_give_the_section_8_3_figures():
    # kp = cp/(T cd + kh/ku) (A4.3), Ti = T cp/ci (A4.4): the same numbers describe() reports
    for name in "123456":
        g = loop_gains(name)
        d = ServoController.from_preset(name).describe()["servos"][2]
        assert g.kp[1] == pytest.approx(d["kp"], rel=1e-9)
        assert (d["Ti"] is None) == (not g.is_pi)
        if d["Ti"]:
            assert g.Ti[1] == pytest.approx(d["Ti"], rel=1e-9)
        assert g.g_tau[1] == pytest.approx(d["g_tau"], rel=1e-9)
    assert loop_gains("5").kp[1] == pytest.approx(41, rel=0.02)      # Sec. 8.3
    assert loop_gains("6").Ti[1] == pytest.approx(0.030, rel=0.02)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_pole_maps_of_the_presets_on_the_printed_model(name):
    # DESIGN.md 4.4: presets 4 and 6 unstable on the printed model, the rest stable;
    # 3 and 5 on a lightly damped 8-10 rad/s mode; the model-consistent presets well damped
    for q in Q_CONFIGS:
        p = ServoPair(loop_gains(name), q=q).poles()
        if name in ("4", "6"):
            assert np.max(p.real) > 0, (name, q, p[:3])
        else:
            assert is_stable(p), (name, q, p[:3])
        if name in ("3", "5"):
            slow = p[(np.abs(p.imag) > 6) & (np.abs(p.imag) < 13)]
            assert slow.size and np.min(-slow.real / np.abs(slow)) < 0.2
        if name.startswith(("fb", "zn")):
            assert np.min(-p.real / np.abs(p)) > 0.1


def test_fb_pi_all_left_half_plane_and_faster_than_zn_pi():
    for q in Q_CONFIGS:
        fb = ServoPair(loop_gains("fb-pi"), q=q)
        zn = ServoPair(loop_gains("zn-pi"), q=q)
        assert np.all(fb.poles().real < 0)
        assert np.max(fb.poles().real) < np.max(zn.poles().real)
        z = fb.zeros()
        assert set(z) == {"h11", "h22"}
        assert all(np.all(v.real < 0) for v in z.values())


def test_coupling_shows_at_phi_but_not_at_zero():
    # at φ = 0 the servos decouple: h11 sees 3 poles of servo 2 (P); at φ = 0.6 all six
    ch0 = ServoPair(loop_gains("zn-p"), q=(0.0, 0.0)).channels()
    ch6 = ServoPair(loop_gains("zn-p"), q=(0.6, 0.0)).channels()
    assert len(ch0["h11"]["poles"]) == 3 and len(ch0["h11"]["zeros"]) == 0
    assert len(ch6["h11"]["poles"]) == 6 and len(ch6["h11"]["zeros"]) == 3


def test_error_transfer_slopes_and_performance_measures():
    # (5.16)-(5.21): P gives +20 dB/dec and v_P = 0.5 E ωx; PI +40 dB/dec and a_PI = 0.09 E α ωφ²
    E = 0.01
    h = ServoPair(loop_gains("zn-p")).h(2)
    c = critical(h)
    P = tracking_limits(siso_error_transfer(h, *c.p_gains()), E)
    PI = tracking_limits(siso_error_transfer(h, *c.pi_gains()), E)
    assert P["low_slope_db_per_dec"] == pytest.approx(20, abs=0.1)
    assert PI["low_slope_db_per_dec"] == pytest.approx(40, abs=0.1)
    assert P["v_P"] == pytest.approx(0.5 * E * c.omega_x, rel=1e-3)          # input scaling: g(0) = 1
    assert PI["a_PI"] == pytest.approx(0.09 * E * c.alpha * c.omega_phi**2, rel=1e-3)
    assert P["v_P"] == pytest.approx(0.60, rel=0.05)                          # (8.3)


def test_the_model_moves_with_the_oil():
    soft = make_config(["hydraulics.beta=5e8"])
    h_soft = ServoPair(loop_gains("zn-p", soft.hydraulics, soft.arm), soft.hydraulics, soft.arm).h(2)
    h = ServoPair(loop_gains("zn-p")).h(2)
    assert critical(h_soft).omega_phi == pytest.approx(critical(h).omega_phi / math.sqrt(2), rel=0.05)


def test_bad_analysis_settings_are_config_errors():
    from trainer.errors import ConfigError

    for bad in ("analysis.servo=4", "analysis.S1=1,2,3", "analysis.w_max=0.01", "analysis.omega0=-1"):
        with pytest.raises(ConfigError):
            make_config([bad])
