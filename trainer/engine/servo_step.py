"""The 1 ms servo step between two PyBullet calls, as one call: the models' step functions composed.

Per physics step (:func:`servo_step`):

1. the pressure sensors, p + noise (:func:`robot_models.hydraulics.pressure_readings`);
2. the joint sensors read the lever angle θ3 + τ3/ks (7.40) (:func:`sensed_angles`);
3. the controller's inner loop (:func:`trainer.engine.control.inner_command`);
4. the five servos' linearised-implicit step (:func:`robot_models.hydraulics.bank_update`);
5. the spring balance and the virtual-work map to the URDF's joints
   (:func:`trainer.engine.sim.urdf_torques`).

Nothing here restates a model: each function named above is the one implementation, which the
objects (:class:`~robot_models.hydraulics.ServoBank`, :class:`~trainer.engine.control.ServoController`,
:class:`~trainer.engine.sim.ArmSim`) call too. The step works on those objects' own state
containers (``bank.state``, ``ctrl.state``) in place. Compiled or interpreted as they are
(:mod:`robot_models._jit`).
"""
from __future__ import annotations

from robot_models._jit import jit
from robot_models.hydraulics import K_IKS, S_PM, S_TAU, bank_update, pressure_readings

from trainer.engine.control import inner_command
from trainer.engine.sim import urdf_torques


@jit
def sensed_angles(theta, S, K):
    """What the joint-angle sensors read (rad): θ with the elastic servo's lever angle θ + τ/ks (7.40)."""
    out0, out1, out2, out3, out4 = theta
    if K[2][K_IKS] != 0.0:
        out2 = out2 + S[S_TAU + 2] * K[2][K_IKS]
    return out0, out1, out2, out3, out4


@jit
def servo_step(t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, read, S, K, NZ, noisy, CS, IP, dt, g2, g3):
    """One physics step of the servos at rigid θ = (t1…t5) rad, θ̇ = (w1…w5) rad/s.

    ``read``: take the pressure readings (False: this step's are in ``S`` already); ``S``, ``K``,
    ``NZ``, ``noisy``: the bank's state, constants rows, noise block, noise on; ``CS``, ``IP``:
    the controller's state and inner plan; ``dt``: s;
    ``g2``, ``g3``: the spring balance (:meth:`ArmSim.balance_constants`). Returns the five URDF
    joint torques (N m).
    """
    th = (t1, t2, t3, t4, t5)
    dth = (w1, w2, w3, w4, w5)
    if read:
        pressure_readings(S, NZ, noisy)
    u = inner_command(sensed_angles(th, S, K), dth, S, S_PM, CS, IP)
    bank_update(u, th, dth, dt, S, K)
    return urdf_torques(S[S_TAU], S[S_TAU + 1], S[S_TAU + 2], S[S_TAU + 3], S[S_TAU + 4], t2, t3, g2, g3)


__all__ = ["servo_step", "sensed_angles"]
