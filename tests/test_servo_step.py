"""The servo step is written once (robot_models.hydraulics, trainer.engine.control, trainer.engine.sim,
composed by trainer.engine.servo_step): its compiled and interpreted forms give the same numbers,
and the engine's one-call path gives the run the models' calls one by one give."""
from __future__ import annotations

import os

import numba  # a declared dependency: a broken install fails here, it does not skip
import numpy as np
import pytest

from robot_models import _jit
from robot_models import hydraulics as hy
from robot_models._jit import ENABLED
from trainer.config import make_config
from trainer.engine import control as ct
from trainer.engine import servo_step as ss
from trainer.engine.sim import urdf_torques
from trainer.record.operators import make_operator
from trainer.record.run import build_record_session

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

pytestmark = pytest.mark.skipif(not ENABLED, reason="TR400_JIT=0: nothing compiled to compare with")


def _session(cfg=None, **kw):
    return build_record_session(cfg or make_config(), make_operator("zigzag"), **kw)


def _random_state(rng, s):
    """The session's bank and controller state with random pressures, commands and a fresh sample."""
    S, CS = s.bank.state.copy(), s.ctrl.state.copy()
    S[hy.S_P1:hy.S_P1 + 10] = rng.uniform(0.0, 7e6, 10)
    S[hy.S_X:hy.S_X + 5] = rng.uniform(-1.0, 1.0, 5)
    CS[ct.C_UFF:ct.C_UFF + 5] = rng.uniform(-1.5, 1.5, 5)
    CS[ct.C_FRESH] = 1.0
    return S, CS


@pytest.mark.parametrize("cfg_sets", [[], ["control.preset=5"], ["hydraulics.valve_dynamics=true"]])
def test_compiled_and_interpreted_servo_step_agree_bit_for_bit(cfg_sets):
    """Random states, saturating commands included: the compiled step and its own source run as
    Python (``py_func``) leave the same state and return the same torques."""
    s = _session(make_config(cfg_sets))
    try:
        s.run(0.05)
        rng = np.random.default_rng(3)
        K, dt = s.bank.step_constants(s.dt), s.dt
        NZ, _ = s.bank.noise_rows(s.rng)
        g2, g3 = s.sim.balance_constants()
        for _ in range(50):
            S0, CS0 = _random_state(rng, s)
            th, dth = tuple(rng.uniform(-0.5, 0.5, 5)), tuple(rng.uniform(-1.0, 1.0, 5))
            out = []
            for fn in (ss.servo_step, ss.servo_step.py_func):
                S, CS = S0.copy(), CS0.copy()
                tau = fn(*th, *dth, True, S, K, NZ, True, CS, s.ctrl.inner_plan, dt, g2, g3)
                out.append((tau, S, CS))
            (ta, Sa, CSa), (tb, Sb, CSb) = out
            assert ta == tb and np.array_equal(Sa, Sb) and np.array_equal(CSa, CSb)
            assert not np.array_equal(Sa, S0)  # the step did something
    finally:
        s.close()


def test_each_model_function_agrees_with_its_source_run_as_python():
    bank = hy.ServoBank()
    rng = np.random.default_rng(5)
    K = bank.step_constants(1e-3)
    for _ in range(200):
        j = int(rng.integers(5))
        args = (float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-1, 1)), float(rng.uniform(-2, 2)), 1e-3,
                float(rng.uniform(0, 7e6)), float(rng.uniform(0, 7e6)), float(rng.uniform(-1, 1)), 0.0,
                float(rng.uniform(-500, 500)), K[j])
        assert hy.servo_update(*args) == hy.servo_update.py_func(*args)
        th = float(rng.uniform(-3, 3))
        assert hy.chamber_geometry(th, K[j]) == hy.chamber_geometry.py_func(th, K[j])
        t = tuple(rng.uniform(-100, 100, 5)) + (th, -th, 300.0, 40.0)
        assert urdf_torques(*t) == urdf_torques.py_func(*t)


def test_positional_loop_compiled_and_interpreted_agree():
    c = ct.ServoController.from_preset("4")
    rng = np.random.default_rng(7)
    for _ in range(50):
        e, uff = rng.uniform(-0.2, 0.2, 5), rng.uniform(-0.5, 0.5, 5)
        a, b = c.state.copy(), c.state.copy()
        a[ct.C_U:ct.C_U + 5] = b[ct.C_U:ct.C_U + 5] = rng.uniform(-1.2, 1.2, 5)
        ct.positional_update(e, uff, a, c.positional_plan, c.T, True)
        ct.positional_update.py_func(e, uff, b, c.positional_plan, c.T, True)
        assert np.array_equal(a, b)


def test_the_one_call_step_gives_the_run_of_the_models_called_one_by_one():
    """A probe makes the session call the models one by one (with the fault hooks between them);
    the run is the same, to the bit, as the one-call path's."""
    runs = []
    for probes in ((), (lambda sess: None,)):
        s = _session()
        s.probes = list(probes)
        try:
            r = s.run(0.7)  # more than one pressure-noise block (ServoBank.NOISE_BLOCK steps)
            runs.append((r.telemetry.snapshot().data, r.program.position, s.bank.state.copy(), s.ctrl.state.copy()))
        finally:
            s.close()
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def test_a_lower_supply_pressure_reaches_the_step():
    def run(scale):
        s = _session()
        s.bank.set_supply_pressure(scale * s.bank.supply_pressure)
        try:
            return s.run(0.4).telemetry.snapshot().data
        finally:
            s.close()

    assert not np.array_equal(run(1.0), run(0.8))


def test_gains_changed_between_periods_take_effect_at_the_next_period():
    from trainer.app.model import apply_gains

    def run(factor):
        s = _session()
        try:
            s.run(0.2)
            before = s.telemetry.snapshot().data.copy()
            apply_gains(s, {1: {"g_v": factor * s.ctrl.gains[1].g_v}})
            return before, s.run(0.5).telemetry.snapshot().data
        finally:
            s.close()

    (a0, a1), (b0, b1) = run(1.0), run(2.0)
    assert np.array_equal(a0, b0) and not np.array_equal(a1, b1)


def test_probes_see_every_physics_step():
    seen = []
    s = _session()
    s.probes = [lambda sess: seen.append(sess.steps)]
    try:
        s.run(0.05)
        assert seen == list(range(1, s.steps + 1))
    finally:
        s.close()


def test_the_models_import_and_step_without_numba(tmp_path):
    """robot_models needs numpy/scipy only: with numba unimportable the same functions run as Python."""
    code = ("import sys; sys.modules['numba'] = None\n"
            "from robot_models import _jit, hydraulics\n"
            "import robot_models.sensor, robot_models.tr400\n"
            "assert not _jit.ENABLED\n"
            "b = hydraulics.ServoBank(); t = b.step_list([0.3] * 5, [0.1] * 5, [0.0] * 5, 1e-3)\n"
            "assert type(b.state) is list\n"
            "assert hydraulics.servo_update.__module__ == 'robot_models.hydraulics' and not hasattr(hydraulics.servo_update, 'py_func')\n"
            "print(repr(t[1]))\n")
    out = _jit.run_child(["-c", code], cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    b = hy.ServoBank()
    assert repr(b.step_list([0.3] * 5, [0.1] * 5, [0.0] * 5, 1e-3)[1]) == out.stdout.strip()


@pytest.mark.parametrize("slow", [False, True], ids=["whole run", "stopped by the supervision"])
def test_a_record_period_in_one_call_is_the_period_call_by_call(slow, monkeypatch):
    """A record period goes through one compiled call (record_chain.record_period: the sensor
    chain and engine/period.py's control_tail), or, where the reference gives no such kernel, its
    rest after the chain does (control_tail); the numbers, what a telemetry subscriber sees, the
    samples, the figures and a protective stop of the supervision (here: the joints may not move
    faster than 0.2 rad/s) are those of the period taken call by call."""
    from trainer.engine.safety import SafetyParams, Supervisor
    from trainer.engine.session import Session
    from trainer.record.tracking import SensorTracking

    runs, seen = [], []
    for path in ("one call", "rest in one call", "call by call"):
        if path != "one call":
            monkeypatch.setattr(SensorTracking, "sensing_kernel", lambda self, ctx, t: None)
        if path == "call by call":
            monkeypatch.setattr(Session, "_control_tail", lambda self, e, u_ff: False)
        s = _session(make_config(["sim.seed=5"]))
        if slow:
            arm = s.cfg.arm
            s.supervisor = Supervisor(SafetyParams(max_joint_speed=0.2), arm.theta_min, arm.theta_max,
                                      s.bank.supply_pressure)
        seen.append([])
        s.telemetry.subscribers.append(lambda row, s=s, out=seen[-1]: out.append(
            (*s.true_sensor_rows(), s.reference.C.tolist(), row.tolist(), s.reference.last_p, s.reference.last_y)))
        try:
            res = s.run(1.5)
        finally:
            s.close()
        assert (s._sensed_call is not None) == (path == "one call")  # the one-call period was (not) taken
        assert (s._tail_fixed is not None) == (path != "call by call")
        runs.append((res, s.reference.last_d))
    (a, da), *others = runs
    clock = ("wall_time_s", "real_time_factor")
    for k, (b, db) in enumerate(others, 1):
        assert len(seen[0]) > (50 if slow else 250) and seen[0] == seen[k]
        assert np.array_equal(a.telemetry.snapshot().data, b.telemetry.snapshot().data)
        assert np.array_equal(a.program.position, b.program.position) and da == db
        assert ({k: v for k, v in a.report.items() if k not in clock}
                == {k: v for k, v in b.report.items() if k not in clock})
        assert (a.stop is not None) == slow
        if slow:
            assert a.stop.kind == b.stop.kind == "non-finite" and a.stop.reason == b.stop.reason
