"""One control period as one call: the models' functions composed.

A reference that gives joint targets (:meth:`trainer.engine.loop.ReferenceSource.joint_targets`)
has nothing of its own to compute between the sensors and the servos, so the session runs its
whole period in :func:`tracking_period` — the same functions, in the same order, as the period
taken call by call (``Session.control_step``'s general path):

1. the joint sensors read the lever angle θ3 + τ3/ks (7.40) (:func:`sensed_angles`);
2. the errors e = θ_ref − θ and the valve feed-forward (:func:`valve_feedforward`);
3. where the tool is: the sensor frame at θ with link 3's tip turned by −τ3/ks (A2.14), (A1.20)
   (:func:`robot_models.tr400.pose_elements`), times the tool offset W (:func:`tool_pose`);
4. the supervision's conditions (joint range and rate, chamber pressures, pressure readings,
   :func:`trainer.engine.safety.state_flags`);
5. the positional loop (:func:`positional_update`) and the telemetry row;
6. optionally the period's one physics step of the servos (:func:`servo_step`).

A reference that computes its errors itself (record: the sensor chain) has the rest of its
period — steps 4 to 6 on its errors — in :func:`control_tail`; a sensing reference composes its
compiled chain with it into one call (:func:`trainer.record.record_chain.record_period`).

Nothing is changed unless every check passes and e is finite: otherwise the call returns a
non-zero status and the session takes the period the general way, which finds the same
condition and stops the robot with its message. Nothing here restates a model.
"""
from __future__ import annotations

import math

from robot_models import tr400
from robot_models._jit import jit
from robot_models.hydraulics import ELASTIC_SERVO, K_IKS, S_P1, S_TAU

from trainer.engine.control import C_OUT, positional_update, valve_feedforward
from trainer.engine.safety import state_flags
from trainer.engine.servo_step import sensed_angles, servo_step
from trainer.engine.telemetry import INDEX

# telemetry columns the period writes (the rest of the scratch row keeps the last period's values:
# a joint-space reference has no sensor reading, so the deviation columns stay as they were)
_T, _E, _TH, _DTH, _P = INDEX["t"], INDEX["e1"], INDEX["theta1"], INDEX["dtheta1"], INDEX["pa1"]
_U, _MARKER, _TOOL = INDEX["u1"], INDEX["marker_x"], INDEX["tool_x"]
assert INDEX["pb1"] == _P + 5  # the ten pressures in the bank state's order: p1 ×5, p2 ×5

#: the layout of the supervision constants ``SP`` of :func:`tracking_period`: joint angle limits
#: lo (5) and hi (5) (rad), the largest joint rate (rad/s), the pressure margin and the supply
#: (Pa), the plausible reading's bounds (Pa) (:class:`trainer.engine.safety.Supervisor`)
SP_LO, SP_HI, SP_VMAX, SP_MARGIN, SP_PS, SP_PLO, SP_PHI = 0, 5, 10, 11, 12, 13, 14
N_SP = 15


@jit
def tool_pose(a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, W, C):
    """The tool pose C (4×4, base frame, into ``C``) = [rows; 0 0 0 1]·W for the sensor frame's
    rows [R | p] (12 floats, m) and the tool offset ``W`` (its top three rows)."""
    rows = ((a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23))
    for i in range(3):
        r0, r1, r2, p = rows[i]
        for j in range(3):
            C[i, j] = r0 * W[0][j] + r1 * W[1][j] + r2 * W[2][j]
        C[i, 3] = r0 * W[0][3] + r1 * W[1][3] + r2 * W[2][3] + p
    C[3, 0] = 0.0
    C[3, 1] = 0.0
    C[3, 2] = 0.0
    C[3, 3] = 1.0


@jit(inline="always")
def state_passes(th, dth, S, SP):
    """Whether the supervision's conditions all pass on the rigid state θ ``th`` (rad), θ̇ ``dth``
    (rad/s) and the bank's state ``S`` (joint range and rate, chamber pressures, pressure
    readings: :class:`trainer.engine.safety.Supervisor`, constants ``SP`` in the layout ``SP_*``)."""
    vmax = SP[SP_VMAX]
    for j in range(5):
        if not (SP[SP_LO + j] <= th[j] <= SP[SP_HI + j] and -vmax <= dth[j] <= vmax):
            return False
    nonfinite, at_limit, bad = state_flags(S, SP[SP_MARGIN], SP[SP_PS], SP[SP_PLO], SP[SP_PHI])
    return not (nonfinite or at_limit or bad >= 0)


@jit(inline="always")
def period_row(t, th, dth, E, CS, S, row):
    """The period's telemetry columns t, e, θ, θ̇, the ten chamber pressures and u (the commands
    the spools follow, in the controller's state ``CS``) into ``row``; returns the lowest and
    highest chamber pressure (Pa)."""
    row[_T] = t
    lo = hi = S[S_P1]
    for j in range(5):
        row[_E + j] = E[j]
        row[_TH + j] = th[j]
        row[_DTH + j] = dth[j]
        row[_U + j] = CS[C_OUT + j]
    for j in range(10):
        p = S[S_P1 + j]
        row[_P + j] = p
        lo = min(lo, p)
        hi = max(hi, p)
    return lo, hi


@jit
def control_tail(t, t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, e1, e2, e3, e4, e5, S, K, SP, CS, PP, T,
                 anti_windup, E, UFF, row, step, NZ, noisy, IP, dt, g2, g3):
    """The rest of a control period whose joint errors e = (e1…e5) rad (and valve feed-forward
    ``UFF``) a reference gave (record: the sensor chain): the supervision's conditions
    (:func:`state_passes`), the positional loop (:func:`positional_update`), the telemetry
    columns of :func:`period_row` and, with ``step``, the period's first physics step of the
    servos (:func:`servo_step`). Arguments as :func:`tracking_period`'s; ``E`` (5) receives e.
    Returns (status, lowest and highest chamber pressure (Pa), the five URDF joint torques (N m,
    0 without ``step``)); status 1: a check or e needs the general path (nothing was changed)."""
    th = (t1, t2, t3, t4, t5)
    dth = (w1, w2, w3, w4, w5)
    if not state_passes(th, dth, S, SP):
        return 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    E[0], E[1], E[2], E[3], E[4] = e1, e2, e3, e4, e5
    for j in range(5):
        if not math.isfinite(E[j]):
            return 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    positional_update(E, UFF, CS, PP, T, anti_windup)
    lo, hi = period_row(t, th, dth, E, CS, S, row)
    if not step:
        return 0, lo, hi, 0.0, 0.0, 0.0, 0.0, 0.0
    f1, f2, f3, f4, f5 = servo_step(t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, True, S, K, NZ, noisy, CS, IP,
                                    dt, g2, g3)
    return 0, lo, hi, f1, f2, f3, f4, f5


@jit
def tracking_period(t, t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, TH, DTH, TAU, i, S, K, SP,
                    FP, CS, PP, T, anti_windup, a2, a3, D, B, W, C, R, E, UFF, row,
                    step, NZ, noisy, IP, dt, g2, g3):
    """The control period at ``t`` s of the rigid state θ = (t1…t5) rad, θ̇ = (w1…w5) rad/s
    following row ``i`` of θ_ref ``TH``, θ̇_ref ``DTH`` (rad/s), τ_ref ``TAU`` (N m) (B × 5 each).

    ``S``, ``K``: the bank's state and constants; ``SP``: the supervision's constants (layout
    ``SP_*``); ``FP``, ``CS``, ``PP``: the controller's feed-forward plan, state and positional
    plan, ``T`` its period (s); ``a2``, ``a3``, ``D``, ``B``: the arm (m); ``W``: the tool offset
    in the sensor frame (top three rows); out: ``C`` (4×4) the tool pose, ``R`` (12) the sensor
    frame's rows [R | p] (m) before the step, ``E`` (5) the errors (rad), ``UFF`` (5) the
    feed-forward, ``row`` the telemetry row. ``step``: also take the
    period's physics step of the servos (:func:`servo_step` with ``NZ``, ``noisy``, ``IP``,
    ``dt``, ``g2``, ``g3``). Returns (status, lowest and highest chamber pressure (Pa), the five
    URDF joint torques (N m, 0 without ``step``)); status 0: done; 1: a check or e needs the
    general path (nothing was changed).
    """
    th = (t1, t2, t3, t4, t5)
    dth = (w1, w2, w3, w4, w5)
    if not state_passes(th, dth, S, SP):
        return 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    m = sensed_angles(th, S, K)
    for j in range(5):
        E[j] = TH[i, j] - m[j]
        if not math.isfinite(E[j]):
            return 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    valve_feedforward(m, DTH[i], TAU[i], FP, UFF)
    defl = S[S_TAU + ELASTIC_SERVO] * K[ELASTIC_SERVO][K_IKS]  # link 3's τ3/ks (7.29)
    r = tr400.pose_elements(t1, t2, t3, t4 + -defl, t5, a2, a3, D, B)
    tool_pose(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], W, C)
    for j in range(12):
        R[j] = r[j]
    positional_update(E, UFF, CS, PP, T, anti_windup)
    lo, hi = period_row(t, th, dth, E, CS, S, row)
    for j in range(3):
        row[_MARKER + j] = C[j, 3]
        row[_TOOL + j] = r[4 * j + 3]
    if not step:
        return 0, lo, hi, 0.0, 0.0, 0.0, 0.0, 0.0
    f1, f2, f3, f4, f5 = servo_step(t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, True, S, K, NZ, noisy, CS, IP,
                                    dt, g2, g3)
    return 0, lo, hi, f1, f2, f3, f4, f5


__all__ = ["tool_pose", "state_passes", "period_row", "control_tail", "tracking_period", "N_SP"]
