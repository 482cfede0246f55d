"""The supervision's checks (Section 11) give the same verdicts for lists and arrays."""
from __future__ import annotations

import math

import numpy as np
import pytest

from robot_models.tr400 import TR400Params
from trainer.engine.safety import SafetyParams, Supervisor


def _sup():
    arm = TR400Params()
    return Supervisor(SafetyParams(), arm.theta_min, arm.theta_max, 7e6), arm


def _ok_pressures():
    return [[3.5e6, 3.5e6] for _ in range(5)]


@pytest.mark.parametrize("as_array", [False, True])
def test_a_state_inside_the_limits_passes(as_array):
    sup, arm = _sup()
    th = [0.5 * (lo + hi) for lo, hi in zip(arm.theta_min, arm.theta_max)]
    conv = np.array if as_array else list
    assert sup.check(0.0, conv(th), conv([0.1] * 5), conv(_ok_pressures())) is None


@pytest.mark.parametrize("joint", range(5))
@pytest.mark.parametrize("as_array", [False, True])
def test_each_condition_stops_on_the_joint_that_breaks_it(joint, as_array):
    sup, arm = _sup()
    conv = np.array if as_array else list
    mid = [0.5 * (lo + hi) for lo, hi in zip(arm.theta_min, arm.theta_max)]
    cases = []
    th = list(mid)
    th[joint] = float(arm.theta_max[joint]) + 0.01
    cases.append((th, [0.0] * 5, "joint-limit", f"joint {joint + 1} at"))
    th = list(mid)
    th[joint] = math.nan
    cases.append((th, [0.0] * 5, "non-finite", f"non-finite state: joint {joint + 1} angle/rate is nan"))
    w = [0.0] * 5
    w[joint] = -math.inf
    cases.append((list(mid), w, "non-finite", f"non-finite state: joint {joint + 1} angle/rate is"))
    w = [0.0] * 5
    w[joint] = 1.5 * SafetyParams().max_joint_speed
    cases.append((list(mid), w, "non-finite", f"joint {joint + 1} rate"))
    for th, w, kind, text in cases:
        ev = sup.check(1.0, conv(th), conv(w), conv(_ok_pressures()))
        assert ev is not None and ev.kind == kind and ev.reason.startswith(text), (th, w, ev)


def test_a_pressure_at_its_limit_stops_only_after_the_limit_time():
    sup, arm = _sup()
    th = [0.5 * (lo + hi) for lo, hi in zip(arm.theta_min, arm.theta_max)]
    P = _ok_pressures()
    P[1] = [7e6, 0.0]
    T = SafetyParams().pressure_limit_time
    assert sup.check(0.0, th, [0.0] * 5, P) is None
    assert sup.check(0.5 * T, th, [0.0] * 5, P) is None
    ev = sup.check(1.01 * T, th, [0.0] * 5, P)
    assert ev is not None and ev.kind == "pressure" and ev.reason.startswith("servo 2 chamber A")
    P[2] = [math.nan, 1.0]
    assert sup.check(2 * T, th, [0.0] * 5, P).kind == "non-finite"


def test_a_valve_that_does_not_follow_and_an_impossible_reading_are_device_faults():
    sup, _ = _sup()
    u = [0.5] * 5
    assert sup.check_devices(0.0, u, u, _ok_pressures()) is None
    spool = [0.5, 0.5, 0.0, 0.5, 0.5]
    dt = SafetyParams().valve_mismatch_time
    assert sup.check_devices(0.0, u, spool, None) is None
    ev = sup.check_devices(1.01 * dt, u, spool, None)
    assert ev is not None and ev.kind == "valve" and ev.reason.startswith("servo 3 valve")
    P = _ok_pressures()
    P[0][1] = -1e6
    ev = sup.check_devices(0.0, u, list(u), P)
    assert ev is not None and ev.kind == "pressure-sensor" and "servo 1 chamber B" in ev.reason


@pytest.mark.parametrize("case", ["ok", "nan", "at-limit", "implausible"])
def test_the_check_on_a_bank_state_gives_the_verdicts_of_the_checks_on_lists(case):
    from robot_models import _jit
    from robot_models.hydraulics import N_S, S_P1, S_P2, S_PM

    P = _ok_pressures()
    R = [list(r) for r in P]
    if case == "nan":
        P[4][1] = math.nan
    elif case == "at-limit":
        P[1][0] = 7e6
    elif case == "implausible":
        R[2][1] = 9e6
    S = [0.0] * N_S
    for j in range(5):
        S[S_P1 + j], S[S_P2 + j] = P[j]
        S[S_PM + 2 * j], S[S_PM + 2 * j + 1] = R[j]
    S = _jit.vector(S)
    _, arm = _sup()
    th = [0.5 * (lo + hi) for lo, hi in zip(arm.theta_min, arm.theta_max)]
    by_state, by_lists = _sup()[0], _sup()[0]
    u = [0.0] * 5
    for t in (0.0, 0.5, 1.2):  # the pressure at its limit stops after pressure_limit_time (1 s)
        a = by_state.check_state(t, th, [0.0] * 5, S, u, u)
        b = by_lists.check(t, th, [0.0] * 5, P) or by_lists.check_devices(t, u, u, R)
        assert (a is None) == (b is None) and (a is None or (a.reason, a.kind) == (b.reason, b.kind))
    assert (a is None) == (case == "ok")
