"""The one fixed-rate session loop that serves every mode (record, playback, step experiments).

Each control period (5 ms by default, ``n_sub`` physics steps of 1 ms — a non-integer
ratio is an error):

1. **reference**: the source of joint errors. In record mode (Fig. 2.3) the
   :class:`SensorTracking` source moves the tool marker to the operator's pose C(t), takes
   the true relative pose ᴹD of marker and housing from PyBullet, turns it into the internal
   deviation p, the measurements y (with noise), the cheap inverse p̂, the deviation vector
   ᴹd (3.2) and the joint errors e = J⁻¹·ᴹd (A1.24, A1.14), optionally through a
   coordination matrix S (6.17). In playback (Fig. 2.4) a trajectory source gives
   e = θ_ref − θ and a valve feed-forward.
2. **supervision** (Section 11): range, pressure, joint limits, singularity, non-finite.
3. **control**: the servo controller's positional part (A4.1) takes e; then, every physics
   step, its inner loops (pressure, velocity feedback) give valve commands u, the hydraulic
   servos turn u into torques, PyBullet steps.
4. **recording** at its own rate (80 Hz): C = T·M·ᴹD with the accurate inverse (2.11), or
   C = T·E (4.1) — sampled at the first physics step at or after each sample time.
5. **telemetry**: one ring-buffer row per control period.

A period with nothing being timed, injected or probed goes through one compiled call of the same
functions (steps 1–3 and 5 and the period's first physics step of the servos): a joint-space
reference's (playback: :meth:`ReferenceSource.joint_targets`) through
:func:`trainer.engine.period.tracking_period`, a sensing reference's (record:
:meth:`ReferenceSource.sensing_kernel`) through its chain composed with
:func:`trainer.engine.period.control_tail`, any other's rest after its errors through
``control_tail``. A period whose checks find anything goes the general way, call by call, which
stops the robot with its message. The cyclic garbage collector is paused while the loop runs
(:func:`collector_paused`).

The loop runs flat out (headless, :meth:`Session.run`) or paced to wall-clock time × a factor
under a time budget (:meth:`Session.tick`, for the GUI).
"""
from __future__ import annotations

import gc
import math
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from robot_models import _jit, tr400
from robot_models.errors import SensorRangeError, SingularityError
from robot_models.hydraulics import S_P1

from trainer.config import Config
from trainer.errors import ConfigError
from trainer.engine.control import C_OUT
from trainer.engine.safety import SafetyParams, StopEvent, Supervisor
from trainer.engine.loop import InvalidMeasurement, LoopContext, Probe, ReferenceSource, SampleRecorder
from trainer.engine.sim import JOINT_INDICES, ArmSim, pb
from trainer.engine.period import control_tail, tracking_period
from trainer.engine.servo_step import servo_step
from trainer.engine.telemetry import COLUMNS, Telemetry, col

_PATH_ERR, _RAD, _PD, _MARKER = col("path_err"), col("radial_dev"), col("p1"), col("marker_x")

# The telemetry row is written in COLUMNS order (Session._telemetry_row).
assert COLUMNS[1:13] == [f"p{i}" for i in range(1, 7)] + [f"d{i}" for i in range(1, 7)]
assert COLUMNS[13:] == (["e1", "e2", "e3", "e4", "e5"] + [f"theta{i}" for i in range(1, 6)]
                        + [f"dtheta{i}" for i in range(1, 6)] + [f"pa{i}" for i in range(1, 6)]
                        + [f"pb{i}" for i in range(1, 6)] + [f"u{i}" for i in range(1, 6)]
                        + ["marker_x", "marker_y", "marker_z", "tool_x", "tool_y", "tool_z", "path_err",
                           "radial_dev"])


class _Fixed(NamedTuple):
    """What the compiled periods take that is fixed for a session (:meth:`Session._fused_constants`)."""

    SP: object            # the supervision's constants (layout period.SP_*)
    T: float              # s, the positional loop's period
    anti_windup: bool
    a2: float             # m, the arm (A1.3)
    a3: float
    D: float
    B: float
    E: object             # scratch: the errors e (5, rad)
    UFF: object           # scratch: the valve feed-forward (5)
    R: object             # scratch: the sensor frame's rows (12)
    balance: tuple        # the spring balance (ArmSim.balance_constants)
    ZERO: object          # a zero feed-forward (5)


@contextmanager
def collector_paused():
    """The cyclic garbage collector off while the loop runs (:meth:`Session.run`, :meth:`Session.tick`),
    on again after, if it was. A period makes no reference cycles of its own — reference counting
    frees what it allocates — but its allocations trigger the collector's passes over the young
    objects, a few per cent of the loop's time; paused, the pass falls between runs and GUI ticks.
    A long run collects the young generation every :data:`COLLECT_EVERY` periods meanwhile."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


#: periods between the young-generation collections of a long :meth:`Session.run`
COLLECT_EVERY = 4096


@dataclass
class RunResult:
    """What a run did: its figures (report), the recorded program, the stop (if any)."""

    report: dict
    program: object | None
    stop: StopEvent | None
    telemetry: Telemetry = field(repr=False, default=None)


class Session:
    """One run of the engine: a simulation, servos, a controller, a reference source, a recorder.

    ``reference``: :class:`SensorTracking` (record) or a trajectory source (playback);
    ``recorder``: a :class:`trainer.record.recorder.Recorder` or None; ``start_theta``: where the robot
    starts (default: by IK so that the marker sits centred in the sensor at t = 0). ``probes``
    and ``faults`` hook in between the models' calls and get them one by one. Compiled or not is
    decided in one place, :mod:`robot_models._jit` (``TR400_JIT``).
    """

    def __init__(self, cfg: Config, reference: ReferenceSource, recorder: SampleRecorder | None = None,
                 start_theta=None, telemetry_capacity: int = 12000, safety: SafetyParams | None = None,
                 faults=(), true_marker=True, probes: tuple[Probe, ...] = ()):
        self.cfg = cfg
        dt, Tc = cfg.sim.dt, cfg.sim.control_period
        n_sub = Tc / dt
        if abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
            raise ConfigError(f"control period {Tc} s is not a whole number of physics steps of {dt} s")
        self.n_sub = int(round(n_sub))
        self.dt = dt
        self.rng = np.random.default_rng(cfg.sim.seed)
        self.reference = reference
        self.recorder = recorder
        self._faults, self._probes = (), ()
        self.faults = faults
        self._make_models(start_theta, safety)
        self.telemetry = Telemetry(telemetry_capacity)
        self.t = 0.0
        self.steps = 0
        self.stop: StopEvent | None = None
        self.wall_time = 0.0
        self.true_marker = true_marker
        self._th, self._dth = self.sim.read_state_lists()  # lists of floats (rad, rad/s)
        self._sensor_rows = None  # cache of true_sensor_rows() for this physics state
        self._rows_in = None      # ... or the compiled period's scratch holding them (12 floats)
        self._pb_calls = None     # the PyBullet handles and calls of the one-step period
        self.probes = probes
        self._u = [0.0] * 5
        # the controller's command; _u is what the spools do (faults may differ); None (both): the
        # controller's last commands, in its state (ServoController.last_command)
        self._u_cmd = self._u
        self._e = np.zeros(5)
        self._p_meas = None  # the pressure readings of the last step, unless they are in bank.state:
        self._readings_in_state = False  # ... (bank.readings(): the state's, not a fault's)
        self._stats = _Stats()
        #: what _physics takes from the bank, controller and sim each period, while they keep their
        #: state containers (the sim's spring balance and PyBullet handles are fixed for a session)
        self._fixed = None
        #: what the reference source sees of this loop (:class:`~trainer.engine.loop.LoopContext`)
        self.context = LoopContext(self)
        #: whether a period may go through :meth:`_tracking_period` (a joint-space reference, no
        #: hooks); the constants it takes, built at its first period
        self._joint_targets = reference.gives_joint_targets
        self._track_fixed = self._tail_fixed = None  # ... and those of :meth:`_control_tail`
        #: the compiled periods bound to their argument types (:func:`robot_models._jit.direct`)
        self._period_call = self._period_TH = self._tail_call = self._sensed_call = self._sensed_kernel = None

    # ---- set-up ----
    @property
    def faults(self) -> tuple:
        """The injected faults (:mod:`trainer.engine.faults`); set a new sequence to change them."""
        return self._faults

    @faults.setter
    def faults(self, faults) -> None:
        self._faults = tuple(faults)
        #: whether the period's physics steps go through the hooks of faults and probes
        #: (per-model calls) or through :func:`trainer.engine.servo_step.servo_step` (one call)
        self._hooked = bool(self._faults or self._probes)

    @property
    def probes(self) -> tuple:
        """Callables ``probe(session)`` run after every physics step (e.g. the step experiment's
        1 ms data); set a new sequence to change them."""
        return self._probes

    @probes.setter
    def probes(self, probes) -> None:
        self._probes = tuple(probes)
        self._hooked = bool(self._faults or self._probes)

    def _make_models(self, start_theta, safety: SafetyParams | None) -> None:
        """The simulation, servos, controller and supervision, the arm at ``start_theta`` (default
        :meth:`initial_theta`)."""
        from robot_models.hydraulics import ServoBank

        from trainer.engine.control import ServoController

        cfg = self.cfg
        self.sim = ArmSim(cfg.arm, dt=self.dt, gravity=cfg.sim.gravity, spring_balance=cfg.sim.spring_balance)
        if start_theta is None:
            start_theta = self.initial_theta()
        self.theta0 = np.asarray(start_theta, dtype=float)
        self.sim.set_theta(self.theta0)
        self.bank = ServoBank(cfg.hydraulics, ks=cfg.arm.ks)
        self.bank.reset(self.theta0)
        self.ctrl = ServoController.from_preset(cfg.control.preset, cfg.hydraulics, cfg.arm, physics_dt=self.dt,
                                                control_period=cfg.sim.control_period, params=cfg.control)
        self.ctrl.reset(self.theta0)
        self.supply_nominal = self.bank.supply_pressure
        self.supervisor = Supervisor(safety or SafetyParams(), cfg.arm.theta_min, cfg.arm.theta_max,
                                     self.bank.supply_pressure)

    def initial_theta(self) -> np.ndarray:
        """θ with the sensor frame on the reference's first marker pose (IK, roll free)."""
        pose0 = self.reference.start_pose()
        if pose0 is None:
            return tr400.home_theta(self.cfg.arm)
        return tr400.inverse_kinematics(pose0[:3, 3], pose0[:3, 2], tr400.home_theta(self.cfg.arm), self.cfg.arm)

    # ---- the state (kept as lists of floats, the form the loop passes on) ----
    @property
    def _theta(self) -> np.ndarray:
        """θ (5,) rad, now, as read from PyBullet."""
        return np.array(self._th)

    @property
    def _dtheta(self) -> np.ndarray:
        """dθ/dt (5,) rad/s, now."""
        return np.array(self._dth)

    # ---- what is true and what is measured ----
    def true_sensor_pose(self) -> np.ndarray:
        """Where the sensor housing truly is: the PyBullet link angles θ and link 3's tip rotation.

        Link 3 bends quasi-statically under the servo-3 torque (7.29): its tip keeps the chord's
        position (A2.11) and turns by −τ3/ks about system 3's x axis (A2.14) — the same axis as
        joint 4, so the pose is the analytic FK with θ4 + δ. (PyBullet's links are rigid; the FK
        equals PyBullet's link frames to 1e-7, tests/test_sim.py.)
        """
        r0, r1, r2 = self.true_sensor_rows()
        return np.array([r0, r1, r2, [0.0, 0.0, 0.0, 1.0]])

    def true_sensor_rows(self) -> tuple[list, list, list]:
        """:meth:`true_sensor_pose` as three rows [R | p] of floats, computed once per physics
        state (the record chain, the telemetry and playback all ask for it each period)."""
        rows = self._sensor_rows
        if rows is None and self._rows_in is not None:  # left by the period's compiled call
            r = _jit.floats(self._rows_in, 0, 12)
            rows = self._sensor_rows = (r[0:4], r[4:8], r[8:12])
        if rows is None:
            th = list(self._th)
            th[3] += -self.bank.link3_deflection()
            rows = self._sensor_rows = tr400.pose_rows(th, self.cfg.arm, sensor=True)
        return rows

    def known_sensor_rows(self) -> tuple | None:
        """:meth:`true_sensor_rows` if already computed for this physics state, else None."""
        return self._sensor_rows if self._rows_in is None else self.true_sensor_rows()

    def share_sensor_frame(self, R) -> None:
        """:meth:`share_sensor_rows` as one flat container of the 12 floats [R | p] row by row (a
        reference's own array): turned into rows only if asked before the state changes."""
        self._sensor_rows, self._rows_in = None, R

    def share_sensor_rows(self, rows: tuple) -> None:
        """Rows of :meth:`true_sensor_pose` for this physics state, computed by a reference (the
        record chain's kernel computes them anyway): kept for the telemetry and the sample."""
        self._sensor_rows = rows

    def joint_state(self) -> tuple[list, list]:
        """(θ, θ̇) now as two lists of 5 floats (rad, rad/s), as read from PyBullet; read only."""
        return self._th, self._dth

    def valve_commands(self) -> list:
        """The valve commands the spools follow now (5 floats in [−1, 1])."""
        return self.ctrl.last_command() if self._u is None else list(self._u)

    def measured_theta(self) -> np.ndarray:
        """What the joint-angle sensors read: the actuator (lever) angles, θ3 + τ3/ks (7.40)."""
        return self.bank.actuator_angles(self._th)

    def recording_theta(self, measured: np.ndarray | None = None) -> np.ndarray:
        """Angles for T in C = T·M·ᴹD, corrected for link 3's bending from the measured pressures.

        q3 = τ3/ks with τ3 = D·(p1 − p2) from the pressure sensors (7.29); the chord angle is
        θ3 − q3 and the tip turns by −q3 (A2.14), folded into θ4 as in :meth:`true_sensor_pose`.
        ``measured``: :meth:`measured_theta` if already taken, or its angles as a list (not
        changed; the answer is of its kind).
        """
        th = self.measured_theta() if measured is None else measured.copy()
        inv_ks = self.bank.inv_ks[2]
        if inv_ks:
            p = self._p_meas
            if p is not None:
                p1, p2 = float(p[2][0]), float(p[2][1])
            elif self._readings_in_state:
                p1, p2 = self.bank.reading(2)
            else:
                p1, p2 = self.bank.pressure_list()[2]
            D3 = self.bank.servos[2].geometry(float(th[2]))[2]
            q3 = D3 * (p1 - p2) * inv_ks
            th[2] -= q3
            th[3] -= q3
        return th

    # ---- the loop ----
    def control_step(self) -> bool:
        """Advance one control period. Returns False once stopped."""
        if self.stop is not None:
            return False
        # a period with nothing being timed, injected or probed may go through one compiled call
        fused = (self._u is None and not self._hooked and self.supervisor.idle
                 and not self.bank.supply_pressure < 0.5 * self.supply_nominal)
        if fused and self._joint_targets:
            targets = self.reference.joint_targets(self.context, self.t)
            if targets is not None and self._tracking_period(targets):
                return True
        t, theta, dtheta = self.t, self._th, self._dth
        for f in self.faults:
            f.before_control(self, t)
        try:
            e, u_ff = self._errors(t, fused and self._readings_in_state and self._p_meas is None)
        except SensorRangeError as exc:
            return self._protective_stop(StopEvent(t, f"marker left the sensor range: {exc}", "sensor-range"))
        except SingularityError as exc:
            return self._protective_stop(StopEvent(t, str(exc), "singularity"))
        except InvalidMeasurement as exc:
            return self._protective_stop(StopEvent(t, str(exc), "sensor"))
        if e is None:  # the period went through one compiled call
            return True
        if not all(map(math.isfinite, e)):
            return self._protective_stop(StopEvent(t, "non-finite joint error", "non-finite"))
        if self._p_meas is None and self._readings_in_state:  # the bank's state holds the readings
            ev = self.supervisor.check_state(t, theta, dtheta, self.bank.state, self._u_cmd, self._u)
        else:
            ev = self.supervisor.check(t, theta, dtheta, self.bank.pressure_list())
            if ev is None:
                ev = self.supervisor.check_devices(t, self._u_cmd, self._u, self._p_meas)
        if ev is None and self.bank.supply_pressure < 0.5 * self.supply_nominal:
            ev = StopEvent(t, f"supply pressure lost ({self.bank.supply_pressure / 1e5:.1f} bar of "
                              f"{self.supply_nominal / 1e5:.0f} bar)", "supply")
        if ev is None:
            for f in self.faults:
                ev = f.check(self, t)
                if ev is not None:
                    break
        if ev is not None:
            return self._protective_stop(ev)
        self._e = e
        self.ctrl.set_error(e, u_ff)
        self._telemetry_row()
        if self._hooked:
            self._physics_hooked(self.n_sub)
        else:
            self._physics()
        return True

    def _errors(self, t: float, fused: bool) -> tuple:
        """The reference's (e, u_ff) at ``t`` (:meth:`ReferenceSource.error`), or (None, None) when the
        period went through one compiled call (``fused``: it may): the reference's sensing chain
        and the rest (:meth:`_sensed_period`), or the rest after its errors (:meth:`_control_tail`).
        Raises what the reference raises."""
        ref = self.reference
        if fused:
            kernel = ref.sensing_kernel(self.context, t)
            if kernel is not None:
                e = self._sensed_period(*kernel)
                return (None, None) if e is None else (e, None)
        e, u_ff = ref.error(self.context, t, self.measured_theta())
        if fused and self._control_tail(e, u_ff):
            return None, None
        return e, u_ff

    def _sensed_period(self, kernel, cargs) -> list | None:
        """The period of a sensing reference in one call (``kernel``, ``cargs``:
        :meth:`ReferenceSource.sensing_kernel`'s answer): None when done, else
        the errors e (5 floats, rad) for the general path, which a check needs; raises what the
        reference raises for a failed chain."""
        head, tail, step = self._tail_arguments(None)
        args = (cargs, *head, *tail)
        if kernel is not self._sensed_kernel:  # bound to the argument types (robot_models._jit.direct)
            self._sensed_call, self._sensed_kernel = _jit.direct(kernel, *args), kernel
        st, status, lo, hi, f1, f2, f3, f4, f5, q0, q1, q2, q3, q4 = self._sensed_call(*args)
        self.reference.sensed(self.context, st)
        E = self._tail_fixed.E
        if status:
            return _jit.floats(E, 0, 5)
        self._e = E
        rad = max(math.hypot(q0, q1), math.hypot(q2, q3))  # (Python's hypot: the general path's numbers)
        self._stats.deviation(rad, abs(q4))
        self.telemetry.row[_RAD] = rad
        self._period_done(lo, hi, (f1, f2, f3, f4, f5) if step else None)
        return None

    def _tracking_period(self, targets) -> bool:
        """The period of a joint-space reference in one call, :func:`~trainer.engine.period.tracking_period`
        (``targets``: :meth:`ReferenceSource.joint_targets`'s answer), with the period's physics step
        in it when the period is one step and no sample falls in it. False, with nothing done, when
        a check or the errors need the general path of :meth:`control_step`."""
        TH, DTH, TAU, i, W, C = targets
        bank, ctrl, dt = self.bank, self.ctrl, self.dt
        fx = self._track_fixed
        if fx is None:
            fx = self._track_fixed = self._fused_constants()
        SP, T, anti_windup, a2, a3, D, B, E, UFF, R, (g2, g3) = fx[:11]
        FP, PP = ctrl.feedforward_plan, ctrl.positional_plan  # rebuilt when a gain is set
        step = self._first_step_free()
        NZ = bank.noise_rows(self.rng)[0] if step else bank.noise_block()[0]
        t1, t2, t3, t4, t5 = self._th
        w1, w2, w3, w4, w5 = self._dth
        tel = self.telemetry
        args = (self.t, t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, TH, DTH, TAU, i, bank.state, bank.step_constants(dt),
                SP, FP, ctrl.state, PP, T, anti_windup, a2, a3, D, B, W, C, R, E, UFF, tel.row,
                step, NZ, bank.noisy, ctrl.inner_plan, dt, g2, g3)
        if TH is not self._period_TH:  # a new block of targets: the call bound to its arrays' types
            self._period_call, self._period_TH = _jit.direct(tracking_period, *args), TH
        status, lo, hi, f1, f2, f3, f4, f5 = self._period_call(*args)
        if status:
            return False
        # the sensor frame before the servos' step: what the general path holds while the row is
        # committed (its subscribers may ask for it); turned into rows only if asked
        self._sensor_rows, self._rows_in = None, R
        self._e = E
        self.reference.took_targets(self.context)
        self._period_done(lo, hi, (f1, f2, f3, f4, f5) if step else None)
        return True

    def _stepped(self, forces) -> None:
        """The physics step of a one-step period whose servos' step was taken already (their URDF
        joint torques ``forces``): :meth:`_physics`'s three PyBullet calls and the state after."""
        sim = self.sim
        calls = self._pb_calls
        if calls is None:
            calls = self._pb_calls = (sim.robot, sim.client, JOINT_INDICES, pb.TORQUE_CONTROL,
                                      pb.setJointMotorControlArray, pb.stepSimulation, pb.getJointStates)
        robot, client, ji, torque_mode, set_torques, pb_step, get_states = calls
        set_torques(robot, ji, torque_mode, forces=forces, physicsClientId=client)
        pb_step(physicsClientId=client)
        dt = self.dt
        sim.time += dt
        (t1, w1, _, _), (t2, w2, _, _), (q3, w3, _, _), (t4, w4, _, _), (t5, w5, _, _) = get_states(
            robot, ji, physicsClientId=client)
        steps = self.steps + 1
        self.steps, self.t = steps, steps * dt
        self._th, self._dth = [t1, t2, t2 + q3, t4, t5], [w1, w2, w2 + w3, w4, w5]  # θ3 = q2 + q3
        self._sensor_rows = self._rows_in = None
        self._p_meas, self._readings_in_state = None, True
        self._u_cmd = self._u = None

    def _fused_constants(self) -> _Fixed:
        """What the compiled periods take that is fixed for a session: the supervision's constants,
        the positional loop's period and anti-windup, the arm (m), scratch for e, the feed-forward
        and the sensor frame's rows, the spring balance, and a zero feed-forward."""
        arm, ctrl, v = self.cfg.arm, self.ctrl, _jit.vector
        return _Fixed(v(self.supervisor.constants()), ctrl.T, ctrl.params.anti_windup, arm.a2, arm.a3, arm.D, arm.B,
                      v([0.0] * 5), v([0.0] * 5), v([0.0] * 12), self.sim.balance_constants(), v([0.0] * 5))

    def _tail_arguments(self, uff) -> tuple:
        """:func:`~trainer.engine.period.control_tail`'s arguments around the errors — (t, θ (5) rad,
        θ̇ (5) rad/s) and (the bank's and controller's state and constants, …, the spring balance)
        with the valve feed-forward ``uff`` (None: none) — and whether the period's first physics
        step is taken in the call (no sample falls at it)."""
        bank, ctrl, dt = self.bank, self.ctrl, self.dt
        fx = self._tail_fixed
        if fx is None:
            fx = self._tail_fixed = self._fused_constants()
        SP, T, anti_windup, _, _, _, _, E, _, _, (g2, g3), ZERO = fx  # (unpacked at once: read every period)
        step = self._first_step_free()
        NZ = bank.noise_rows(self.rng)[0] if step else bank.noise_block()[0]
        head = (self.t, *self._th, *self._dth)
        tail = (bank.state, bank.step_constants(dt), SP, ctrl.state, ctrl.positional_plan, T, anti_windup, E,
                ZERO if uff is None else _jit.operand(uff), self.telemetry.row, step, NZ, bank.noisy, ctrl.inner_plan,
                dt, g2, g3)
        return head, tail, step

    def _period_done(self, lo: float, hi: float, forces) -> None:
        """After a one-call period: the pressure figures (lowest, highest chamber pressure, Pa), the
        reference's path error into the scratch row, the row committed, the period's physics steps
        (``forces``: the first step's torques if the call took that step, else None)."""
        self._stats.pressure_range(lo, hi)
        tel = self.telemetry
        tel.row[_PATH_ERR] = self.reference.path_error
        tel.commit()
        self._physics(forces)

    def _first_step_free(self) -> bool:
        """Whether no recorded sample falls at the period's first physics step (the step may then
        be taken in the period's compiled call; a sample's step takes its readings first)."""
        rec = self.recorder
        return rec is None or self.steps * self.dt < rec.next_t - 1e-9

    def _control_tail(self, e, u_ff) -> bool:
        """The period after the reference's errors ``e`` (and feed-forward ``u_ff`` or None) in one
        call, :func:`~trainer.engine.period.control_tail`: the checks, the positional loop, the
        telemetry row and the first physics step of the servos when no sample falls at it. False,
        with nothing done, when a check or e needs the general path of :meth:`control_step`."""
        if type(e) is not list:  # (e.g. S·e, an array): as floats, as the controller takes them
            e = [float(v) for v in e]
        head, tail, step = self._tail_arguments(u_ff)
        args = (*head, *e, *tail)
        # bound to the argument types (robot_models._jit.direct), unless a reference's own feed-forward
        call = self._tail_call if u_ff is None else control_tail
        if call is None:
            call = self._tail_call = _jit.direct(control_tail, *args)
        status, lo, hi, f1, f2, f3, f4, f5 = call(*args)
        if status:
            return False
        self._e = e
        pd, marker, rad = self._reading_columns()
        S0, S1, S2 = self.true_sensor_rows()
        row = self.telemetry.row
        row[_PD:_PD + 12] = pd
        row[_MARKER:_MARKER + 6] = [*marker, S0[3], S1[3], S2[3]]
        row[_RAD] = rad
        self._period_done(lo, hi, (f1, f2, f3, f4, f5) if step else None)
        return True

    def _physics_hooked(self, n_steps: int) -> None:
        """``n_steps`` physics steps through the models' calls one by one, with the fault hooks
        between them (pressures, valves) and the probes after each step."""
        rec = self.recorder
        bank, ctrl, sim, rng, dt, faults = self.bank, self.ctrl, self.sim, self.rng, self.dt, self.faults
        inv_ks3 = bank.inv_ks[2]
        probes = self.probes
        # the next recording time (the recorder moves it on at each sample it takes)
        next_rec = rec.next_t - 1e-9 if rec is not None else math.inf
        steps = self.steps
        for _ in range(n_steps):
            p_meas = bank.measured_pressure_list(rng)
            if faults:
                p_meas = np.array(p_meas)
                for f in faults:
                    p_meas = f.modify_pressures(self, self.t, p_meas)
            self._p_meas = p_meas
            if self.t >= next_rec:
                self._record_sample()
                next_rec = rec.next_t - 1e-9
            theta, dtheta = self._th, self._dth
            if inv_ks3:  # the joint sensors read the lever angle θ3 + τ3/ks (7.40)
                theta_meas = theta[:]
                theta_meas[2] += bank.link3_deflection()
            else:
                theta_meas = theta
            u = ctrl.command_list(theta_meas, dtheta, p_meas)
            self._u_cmd = u
            if faults:
                u = np.array(u)
                for f in faults:
                    u = f.modify_valves(self, self.t, u)
            self._u = u
            sim.apply_torques(bank.step_list(u, theta, dtheta, dt), theta)
            sim.step()
            steps += 1
            self.steps = steps
            self.t = steps * dt
            self._th, self._dth = sim.read_state_lists()
            self._sensor_rows = self._rows_in = None
            for probe in probes:
                probe(self)

    def _physics(self, first=None) -> None:
        """The period's physics steps, one :func:`~trainer.engine.servo_step.servo_step` call and
        the three PyBullet calls each. At a step where a sample is recorded, the bank takes that
        step's pressure readings first (the step then uses them) and the sample is taken.
        ``first``: the first step's torques, if the servos' step was taken already (by a one-call
        period, for a step where no sample falls); a one-step period is then :meth:`_stepped`."""
        if first is not None and self.n_sub == 1:  # the period is that one step
            self._stepped(first)
            return
        rec, sim, rng, dt, bank, ctrl = self.recorder, self.sim, self.rng, self.dt, self.bank, self.ctrl
        next_rec = rec.next_t - 1e-9 if rec is not None else math.inf
        K, noisy = bank.step_constants(dt), bank.noisy
        # rows left in the pressure-noise block (after the first step's readings, if it was taken)
        NZ, left = bank.noise_rows(rng) if first is None else bank.noise_block()
        t1, t2, t3, t4, t5 = self._th
        w1, w2, w3, w4, w5 = self._dth
        fixed = self._fixed
        if fixed is None or fixed[0] is not bank.state or fixed[1] is not ctrl.state or fixed[2] is not ctrl.inner_plan:
            g2, g3 = sim.balance_constants()
            S, CS, IP = bank.state, ctrl.state, ctrl.inner_plan
            # the step bound to its argument types (robot_models._jit.direct): it is called every 1 ms
            step = _jit.direct(servo_step, t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, True, S, K, NZ, noisy, CS, IP,
                               dt, g2, g3)
            fixed = self._fixed = (S, CS, IP, g2, g3, step, sim.robot, sim.client, JOINT_INDICES, pb.TORQUE_CONTROL,
                                   pb.setJointMotorControlArray, pb.stepSimulation, pb.getJointStates)
        S, CS, IP, g2, g3, step, robot, client, ji, torque_mode, set_torques, pb_step, get_states = fixed
        steps = self.steps
        for _ in range(self.n_sub):
            if first is not None:  # the servos' step taken already
                forces, first = first, None
            else:
                read = True
                if steps * dt >= next_rec:
                    self.steps, self.t = steps, steps * dt
                    self._th, self._dth = [t1, t2, t3, t4, t5], [w1, w2, w3, w4, w5]
                    self._sensor_rows = self._rows_in = None
                    bank.read_pressures(rng)  # this step's readings, into bank.state
                    self._p_meas, self._readings_in_state = None, True
                    NZ, left = bank.noise_block()
                    read = False
                    self._record_sample()
                    next_rec = rec.next_t - 1e-9
                elif left <= 0:
                    NZ, left = bank.noise_rows(rng)
                left -= read
                forces = step(t1, t2, t3, t4, t5, w1, w2, w3, w4, w5, read, S, K, NZ, noisy, CS, IP, dt, g2, g3)
            set_torques(robot, ji, torque_mode, forces=forces, physicsClientId=client)
            pb_step(physicsClientId=client)
            sim.time += dt
            steps += 1
            (t1, w1, _, _), (t2, w2, _, _), (q3, w3, _, _), (t4, w4, _, _), (t5, w5, _, _) = get_states(
                robot, ji, physicsClientId=client)
            t3, w3 = t2 + q3, w2 + w3  # q_to_theta: θ3 = q2 + q3 (ArmSim.read_state_lists)
        self._p_meas, self._readings_in_state = None, True  # in bank.state (bank.readings())
        self._u_cmd = self._u = None  # the controller's last commands, in ctrl.state (last_command())
        self.steps, self.t = steps, steps * dt
        self._th, self._dth = [t1, t2, t3, t4, t5], [w1, w2, w3, w4, w5]
        self._sensor_rows = self._rows_in = None

    def _record_sample(self) -> None:
        ref = self.reference
        try:
            if self.recorder.mode == "hand-operated":
                D = ref.measured_deviation(self.context, self.t)  # also puts the marker at its pose at t
            else:
                D = None
                ref.place_marker(self.context, self.t)
        except (SensorRangeError, InvalidMeasurement):
            return  # the supervision stops the robot at the next control period
        C_true = ref.C if self.true_marker else None
        joints = self.bank.actuator_angle_list(self._th)  # measured_theta's angles, as floats
        self.recorder.add(self.t, self.recording_theta(joints), D, C_true, joints=joints)

    def _telemetry_row(self) -> None:
        """One telemetry row (the layout of ``telemetry.COLUMNS``), built as one list of floats
        and written with one assignment. Values a reference does not provide (no sensor in
        playback, no marker yet) keep the previous row's."""
        tel = self.telemetry
        pd, marker, rad = self._reading_columns()
        P = _jit.floats(self.bank.state, S_P1, S_P1 + 10)  # p1 ×5, p2 ×5: the columns pa1…pb5
        self._stats.pressure_range(min(P), max(P))
        u = self._u
        if u is None:
            u = _jit.floats(self.ctrl.state, C_OUT, C_OUT + 5)
        S0, S1, S2 = self.true_sensor_rows()
        tel.row[:] = [self.t, *pd, *self._e, *self._th, *self._dth, *P, *u, *marker,
                      S0[3], S1[3], S2[3], self.reference.path_error, rad]
        tel.commit()

    def _reading_columns(self) -> tuple[list, list, float]:
        """The telemetry's sensor columns (p and ᴹd, 12 floats), the marker's position (3 floats, m)
        and the radial deviation (m) of this period; the deviation's running figures taken. A value
        the reference does not give (no sensor in playback, no marker yet) is the last one given:
        the scratch row's, which keeps the last committed row's values."""
        ref, row = self.reference, self.telemetry.row
        reading = ref.sensor_reading()
        if reading is not None:
            p, d = reading
            rad = max(math.hypot(p[0], p[1]), math.hypot(p[2], p[3]))
            self._stats.deviation(rad, abs(p[4]))
            pd = [*p, *d]
        else:
            pd, rad = row[_PD:_PD + 12].tolist(), float(row[_RAD])
        C = ref.C
        marker = C[:3, 3].tolist() if C is not None else row[_MARKER:_MARKER + 3].tolist()
        return pd, marker, rad

    def _protective_stop(self, ev: StopEvent) -> bool:
        """Valves closed, robot held for a short while; the reason and time are kept."""
        self.stop = ev
        hold = int(round(self.supervisor.p.hold_time / self.dt))
        zero = np.zeros(5)
        for _ in range(hold):
            tau = self.bank.step(zero, self._th, self._dth, self.dt)
            self.sim.apply_torques(tau, self._th)
            self.sim.step()
            self._th, self._dth = self.sim.read_state_lists()
            self._sensor_rows = self._rows_in = None
        self._u = zero
        return False

    def run(self, duration: float | None = None) -> RunResult:
        """Run flat out for ``duration`` simulated seconds (default: the reference's)."""
        if duration is None:
            duration = self.reference.duration
        if duration is None or not math.isfinite(duration) or duration <= 0:
            raise ConfigError("the run needs a positive, finite duration")
        end_steps = int(round(duration / self.dt))
        w0 = time.perf_counter()
        with collector_paused():
            n = 0
            while self.steps < end_steps and self.control_step():
                n += 1
                if n == COLLECT_EVERY:  # whatever cycles the periods' hooks may have left
                    gc.collect(0)
                    n = 0
        self.wall_time += time.perf_counter() - w0
        return self.result()

    def tick(self, wall_elapsed: float, rate: float = 1.0, budget_s: float = 0.02, end_time: float | None = None) -> float:
        """Advance by ``rate × wall_elapsed`` simulated seconds, within ``budget_s`` of wall time.

        Returns the simulated time actually advanced (less than asked if the budget ran out).
        ``rate = math.inf`` runs as far as the budget allows.
        """
        w0 = time.perf_counter()
        target = self.t + (rate * wall_elapsed if math.isfinite(rate) else math.inf)
        if end_time is not None:
            target = min(target, end_time)
        t_start = self.t
        # One control step advances n_sub physics steps: stop within half of one of the target,
        # except at the end of the run, which is always reached (as run() does).
        slack = 0.5 * self.n_sub * self.dt
        if end_time is not None and target >= end_time:
            slack = 0.5 * self.dt
        with collector_paused():
            while self.t + slack < target and self.stop is None:
                if not self.control_step():
                    break
                if time.perf_counter() - w0 > budget_s:
                    break
        self.wall_time += time.perf_counter() - w0
        return self.t - t_start

    # ---- results ----
    def result(self) -> RunResult:
        rep = {
            "sim_time_s": self.t,
            "wall_time_s": self.wall_time,
            "real_time_factor": (self.t / self.wall_time) if self.wall_time > 0 else None,
            "stop_reason": None if self.stop is None else self.stop.reason,
            "stop_kind": None if self.stop is None else self.stop.kind,
            "stop_time_s": None if self.stop is None else self.stop.time_s,
            "preset": self.cfg.control.preset,
        }
        rep.update(self._stats.figures())
        rep.update(self.reference.figures())  # e.g. playback's path errors
        program = None
        if self.recorder is not None:
            rep["samples"] = len(self.recorder)
            rep.update(self.recorder.error_figures())
            program = self.recorder.program(preset=self.cfg.control.preset,
                                            stop_reason=rep["stop_reason"])
        return RunResult(rep, program, self.stop, self.telemetry)

    def close(self) -> None:
        self.sim.close()


class _Stats:
    """Running figures over the whole run (telemetry is bounded; these are not)."""

    def __init__(self):
        self.n = 0
        self.sum_rad2 = 0.0
        self.max_rad = 0.0
        self.max_axial = 0.0
        self.p_max = -math.inf
        self.p_min = math.inf

    def deviation(self, radial: float, axial: float) -> None:
        self.n += 1
        self.sum_rad2 += radial * radial
        self.max_rad = max(self.max_rad, radial)
        self.max_axial = max(self.max_axial, axial)

    def pressure(self, P) -> None:
        self.p_max = max(self.p_max, float(P.max()))
        self.p_min = min(self.p_min, float(P.min()))

    def pressure_range(self, lo: float, hi: float) -> None:
        """:meth:`pressure` for the lowest and highest chamber pressure of a period (Pa)."""
        if hi > self.p_max:
            self.p_max = hi
        if lo < self.p_min:
            self.p_min = lo

    def figures(self) -> dict:
        return {
            "max_radial_deviation_m": self.max_rad if self.n else None,
            "rms_radial_deviation_m": math.sqrt(self.sum_rad2 / self.n) if self.n else None,
            "max_axial_deviation_m": self.max_axial if self.n else None,
            "max_pressure_pa": self.p_max if math.isfinite(self.p_max) else None,
            "min_pressure_pa": self.p_min if math.isfinite(self.p_min) else None,
        }
