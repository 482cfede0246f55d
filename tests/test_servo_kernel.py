"""The compiled servo step (trainer/servo_kernel.py) is a twin of the models' Python step:
the same run, with and without it, gives bit-identical telemetry, recordings and stops."""
from __future__ import annotations

import numpy as np
import pytest

from trainer.config import make_config
from trainer.record.operators import make_operator
from trainer.record.run import build_record_session
from robot_models.hydraulics import ServoBank
from trainer.engine.servo_kernel import FastServoLoop

pytest.importorskip("numba")


def _run(cfg, jit, seconds=0.6, before=None, probes=()):
    s = build_record_session(cfg, make_operator("zigzag"), jit=jit)
    s.probes = list(probes)
    try:
        if before is not None:
            before(s)
        res = s.run(seconds)
        return s, res
    finally:
        s.close()


def _assert_same_run(a, b):
    (sa, ra), (sb, rb) = a, b
    assert (sa._fast is None) and isinstance(sb._fast, FastServoLoop)
    assert sa.steps == sb.steps and sa.t == sb.t
    da, db = sa.telemetry.snapshot().data, sb.telemetry.snapshot().data
    assert da.shape == db.shape and len(da) > 20
    # bit-identical: the same floating-point operations in the same order
    assert np.array_equal(da, db), f"max telemetry difference {np.abs(da - db).max()}"
    assert np.array_equal(ra.program.position, rb.program.position)
    assert np.array_equal(ra.program.joints, rb.program.joints)
    assert (ra.stop is None) == (rb.stop is None)
    if ra.stop is not None:
        assert (ra.stop.time_s, ra.stop.kind) == (rb.stop.time_s, rb.stop.kind)
    # and the objects hold the same state afterwards
    assert sa.bank._p1 == sb.bank._p1 and sa.bank._x == sb.bank._x and sa.bank._tau == sb.bank._tau
    assert sa.ctrl._i == sb.ctrl._i and sa.ctrl._u == sb.ctrl._u and sa.ctrl._k == sb.ctrl._k
    assert sa.bank._noise_k == sb.bank._noise_k and sa.sim.time == sb.sim.time


@pytest.mark.parametrize("preset", ["fb-pi", "zn-pi", "2", "5"])
def test_compiled_servo_step_gives_the_models_run_bit_for_bit(preset):
    """fb (8.4) inner loop, scaled (8.2) and Table A4.1 (A4.1) with integrator and derivative."""
    cfg = make_config([f"control.preset={preset}"])
    _assert_same_run(_run(cfg, False), _run(cfg, True))


def test_valve_dynamics_rigid_link_and_no_noise_match_too():
    cfg = make_config(["hydraulics.valve_dynamics=true", "hydraulics.link3_elastic=false",
                       "hydraulics.pressure_noise_std=0"])
    _assert_same_run(_run(cfg, False), _run(cfg, True))


def test_a_lower_supply_pressure_reaches_the_compiled_step():
    def low_supply(s):
        s.bank.set_supply_pressure(0.8 * s.bank.supply_pressure)

    cfg = make_config()
    a, b = _run(cfg, False, before=low_supply), _run(cfg, True, before=low_supply)
    _assert_same_run(a, b)
    # and it matters: the same run at full supply differs
    c = _run(cfg, True)
    assert not np.array_equal(c[0].telemetry.snapshot().data, b[0].telemetry.snapshot().data)


def test_noise_blocks_are_drawn_as_the_bank_draws_them():
    """More physics steps than one noise block (ServoBank.NOISE_BLOCK), recording in between."""
    cfg = make_config()
    seconds = 1.3 * ServoBank.NOISE_BLOCK * cfg.sim.dt
    _assert_same_run(_run(cfg, False, seconds=seconds), _run(cfg, True, seconds=seconds))


def test_gains_changed_between_periods_take_effect_in_the_compiled_step():
    from trainer.app.model import apply_gains

    cfg = make_config()

    def run(jit):
        s = build_record_session(cfg, make_operator("zigzag"), jit=jit)
        try:
            s.run(0.2)
            apply_gains(s, {1: {"g_v": 2.0 * s.ctrl.gains[1].g_v}})
            return s, s.run(0.5)
        finally:
            s.close()

    _assert_same_run(run(False), run(True))


def test_probes_and_faults_run_the_models_python_step():
    seen = []
    cfg = make_config()
    s, _ = _run(cfg, True, seconds=0.05, probes=[lambda sess: seen.append(sess.steps)])
    assert seen == list(range(1, s.steps + 1))  # every physics step was seen
    from trainer.engine.faults import parse_fault

    f = build_record_session(cfg, make_operator("zigzag"), faults=[parse_fault("marker-jump@0.5")], jit=True)
    try:
        assert f._fast is None  # a run given faults keeps the models' own step
    finally:
        f.close()


def test_jit_off_means_no_compiled_step(monkeypatch):
    import trainer.engine.jit as jit

    monkeypatch.setattr(jit, "_enabled", False)
    s = build_record_session(make_config(), make_operator("zigzag"))
    try:
        assert s._fast is None and not s.reference.compiled
        s.run(0.02)
        assert s.steps == 20
    finally:
        s.close()


def test_the_kernel_source_run_as_python_gives_the_compiled_numbers():
    """The twin's source is plain Python: run as such (``TR400_JIT=0`` style) it agrees with its
    compiled self over random states, saturating commands included."""
    from trainer.engine import servo_kernel as sk

    s = build_record_session(make_config(), make_operator("zigzag"), jit=True)
    try:
        s.run(0.05)
        fast = s._fast
        fast.refill_noise(s.rng)
        fast.load()
        rng = np.random.default_rng(3)
        for _ in range(50):
            S0 = fast.S.copy()
            S0[sk.P1:sk.P1 + 10] = rng.uniform(0.0, 7e6, 10)
            S0[sk.UFF:sk.UFF + 5] = rng.uniform(-1.5, 1.5, 5)
            S0[sk.FRESH] = 1.0
            th = tuple(rng.uniform(-0.5, 0.5, 5))
            dth = tuple(rng.uniform(-1.0, 1.0, 5))
            Sa, Sb = S0.copy(), S0.copy()
            fa = sk.servo_step(*th, *dth, Sa, fast.C, fast.NZ)
            fb = sk.servo_step.py_func(*th, *dth, Sb, fast.C, fast.NZ)
            assert fa == fb and np.array_equal(Sa, Sb)
    finally:
        s.close()
