"""Playback execution (Fig. 2.4): the position servos follow a planned joint trajectory.

The plan (``trainer.playback.plan_playback``) gives θ_ref(t); each control period this
module's :class:`TrajectoryTracking` hands the session loop the joint errors
e = θ_ref − θ (joint sensors) and a valve feed-forward (the "dynamic modification" block:
the valve flow for θ̇_ref plus what the preset's inner feedback would remove, see
:meth:`trainer.engine.control.ServoController.feedforward`, with τ_ref = M(θ_ref)·θ̈_ref).

The run begins with the plan's approach (the move from where the robot is to the program's
first pose, ``approach_s``), measured apart: the figures below cover the program only.

The executed tool — truly where the tool was, the robot's T·M'·F' with link 3's bending — is
compared every control period with the desired path B·C·F_rec:

- *path* error (``tool_path_error_*``): the distance from the desired path (geometric, timing
  aside), and the axis error (``tool_axis_error_*``) against the desired axis there;
- *along* error (``tool_path_error_along_*``): the distance from the program's point at the
  same path parameter s(t) (the recorded time the reference is at; linear between samples) —
  it sees motion along the path that the geometric distance is blind to (overshooting a stop);
  ``hold_error_max_m``: the along error while s is in a hold (the tool off the stop point);
- ``arc_length_ratio``: the executed tool's arc length over the program's (both in ≥ 1 mm
  chords, plan.chord_length);
- ``tool_tracking_error_*``: against the time reference θ_ref(t).

:func:`verdict` compares them with :class:`Tolerances`: the report's ``ok`` and ``not_ok``
(the reasons). The executed program is written in the frame of the input program (B⁻¹·…),
from the end of the approach on, so the two files overlay.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from robot_models import _jit, tr400
from robot_models._jit import jit

from trainer.config import Config
from trainer.engine.control import TABLE_A41

TABLE_PRESETS = tuple(TABLE_A41)
from trainer.files.program import MotionProgram
from trainer.record.recorder import Recorder
from trainer.engine.loop import LoopContext, ReferenceSource
from trainer.engine.period import tool_pose
from trainer.engine.session import RunResult, Session
from trainer.engine.telemetry import col
from trainer.playback.nearest import PointGrid

_PATH_ERR_COL = col("path_err")


@dataclass
class Tolerances:
    """What a playback must meet for ``ok`` (assumptions of this project, from issue 13).

    The error at the same path parameter is bounded only in holds (``hold_m``): elsewhere it
    includes the servos' lag along the path, a matter of timing rather than of where the tool goes.
    """

    path_rms_m: float = 1e-3        # m, geometric tool path error, RMS
    path_max_m: float = 3e-3        # m, geometric tool path error, largest
    axis_max_rad: float = 10e-3     # rad, tool axis error, largest
    arc_length_rel: float = 5e-3    # -, |arc_length_ratio − 1|
    hold_m: float = 5e-4            # m, the tool off the stop point during a hold
    smoothing_m: float = 5e-4       # m, smoothing deviation at the tool (prepare.py's tol_m)
    limit_ratio: float = 1.0        # -, dense joint velocity / acceleration ratios


def verdict(report: dict, tol: Tolerances | None = None) -> tuple[bool, list[str]]:
    """(ok, reasons): every tolerance of ``tol`` the report's figures break, in words."""
    tol = tol or Tolerances()
    why = []
    checks = (
        ("tool_path_error_rms_m", tol.path_rms_m, "tool path error rms {v:.3g} mm > {t:.3g} mm", 1e3),
        ("tool_path_error_max_m", tol.path_max_m, "tool path error max {v:.3g} mm > {t:.3g} mm", 1e3),
        ("tool_axis_error_max_rad", tol.axis_max_rad, "tool axis error max {v:.3g} mrad > {t:.3g} mrad", 1e3),
        ("hold_error_max_m", tol.hold_m, "the tool left a stop point by {v:.3g} mm > {t:.3g} mm", 1e3),
        ("smoothing_deviation_m", tol.smoothing_m, "smoothing deviation {v:.3g} mm > {t:.3g} mm", 1e3),
        ("max_joint_velocity_ratio", tol.limit_ratio, "joint velocity at {v:.4g} of its limit", 1.0),
        ("max_joint_acceleration_ratio", tol.limit_ratio, "joint acceleration at {v:.4g} of its limit", 1.0),
    )
    for key, lim, text, k in checks:
        v = report.get(key)
        if v is not None and v > lim * (1 + 1e-9):
            why.append(text.format(v=v * k, t=lim * k))
    r = report.get("arc_length_ratio")
    if r is not None and abs(r - 1.0) > tol.arc_length_rel:
        why.append(f"arc length ratio {r:.4f} (executed/program) off by more than {tol.arc_length_rel:.2%}")
    if report.get("stop_reason"):
        why.append(f"protective stop: {report['stop_reason']}")
    return not why, why


@jit
def tool_tips(TH, a2, a3, D, B, W, out):
    """The tool tip (m, base frame) for each row θ of ``TH`` (N, 5) into ``out`` (N, 3): the
    sensor frame's pose (:func:`robot_models.tr400.pose_elements`, (A1.20)) times the tool
    offset ``W`` (top three rows; :func:`trainer.engine.period.tool_pose`); ``a2``, ``a3``,
    ``D``, ``B``: the arm's lengths (m)."""
    C = np.empty((4, 4))
    for k in range(TH.shape[0]):
        r = tr400.pose_elements(TH[k, 0], TH[k, 1], TH[k, 2], TH[k, 3], TH[k, 4], a2, a3, D, B)
        tool_pose(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], W, C)
        for i in range(3):
            out[k, i] = C[i, 3]


class TrajectoryTracking(ReferenceSource):
    """Playback reference: the approach, then θ_ref(t) of a :class:`trainer.playback.plan.PlaybackPlan`."""

    def __init__(self, plan, hold_s: float = 0.3):
        self.plan = plan
        self.traj = plan.trajectory
        self.approach = getattr(plan, "approach", None)
        self.approach_s = getattr(plan, "approach_s", 0.0) if self.approach is not None else 0.0
        self.duration = self.approach_s + self.traj.duration + hold_s  # settle before the verdict
        first = self.approach if self.approach is not None else self.traj
        self.start_theta = np.asarray(first.sample(0.0)[0], dtype=float)
        # the program at path parameter s: positions (N,3) at s_k = t_k − t0, and the holds
        prep = plan.prepared
        dt_ = plan.desired_t if getattr(plan, "desired_t", None) is not None else prep.t0 + np.arange(len(plan.desired_poses))
        self._s_prog = np.asarray(dt_, dtype=float) - prep.t0
        self._p_prog = plan.desired_poses[:, :3, 3]
        self._holds = np.asarray(prep.holds, dtype=float).reshape(-1, 2)
        self._along = None
        self.program_arc_m = plan.figures.get("program_arc_length_m")
        if self.program_arc_m is None:
            from trainer.playback.plan import chord_length
            self.program_arc_m = chord_length(self._p_prog)
        self.C = None
        self.path_error = 0.0
        self._W_offset = plan.frames.sensor_offset  # sensor frame of tr400.sensor_pose → tool tip
        self._W = _jit.table(np.asarray(self._W_offset, dtype=float)[:3])
        P = plan.desired_poses
        self._pts, self._axes = _densify(P[:, :3, 3], P[:, :3, 2])
        self._grid = PointGrid(self._pts)
        # running figures (a long playback keeps no per-sample lists): the layout A_* of path_figures
        self._fig = np.zeros(N_A)
        # the pending points, slot by slot: the tool poses, their telemetry rows and their rows of the
        # reference's arrays; the runs of slots from one block of those arrays: (first slot, arrays)
        self._pend_C = np.empty((self.PATH_BATCH, 4, 4))
        self._pend_views = list(self._pend_C)  # (each slot's 4×4 view, taken once)
        self._pend_row, self._pend_i = np.empty(self.PATH_BATCH, np.int64), np.empty(self.PATH_BATCH, np.int64)
        self._n_pend, self._runs = 0, []
        self._tel = None
        self._block = None  # (k0, t (B,), θ_ref (B,5), θ̇_ref (B,5), τ_ref (B,5), (program point, …)) from k0·Tc on

    #: the loop may take a period in one call (:meth:`joint_targets`)
    gives_joint_targets = True

    def joint_targets(self, ctx: LoopContext, t: float):
        # the same rows as error() takes (its _reference), for the loop's tracking_period
        found = self._block_row(ctx, t)
        if found is None:
            return None
        blk, i = found
        self._along = (blk[5], i)
        return blk[2], blk[3], blk[4], i, self._W, self._pend_views[self._n_pend]

    def took_targets(self, ctx: LoopContext) -> None:
        """This period's tool pose (in the pending slot) joins the batch measured by :meth:`_flush_path`."""
        n = self._n_pend
        self.C = self._pend_views[n]
        self._tel = tel = ctx.telemetry
        src, i = self._along
        if not src[2][i]:  # the approach: not part of the program's figures
            return
        # this period's telemetry row is the next one committed
        self._pend_row[n], self._pend_i[n] = tel.total_rows, i
        runs = self._runs
        if not runs or runs[-1][1] is not src:
            runs.append((n, src))
        self._n_pend = n = n + 1
        if n >= self.PATH_BATCH:
            self._flush_path()

    def error(self, ctx: LoopContext, t: float, theta: np.ndarray):
        # ``theta``: the joint sensors (the lever angle θ3 + τ3/ks for servo 3, (7.40)). With the
        # loop closed on them every 1 ms (``control.playback_period``) the servos are plain joint
        # servos. Closing it every 5 ms makes servo 3 chatter: the lever angle moves with the torque
        # at once, a pressure path sampled at 5 ms about 5× the designed torque feedback (8.5);
        # closing it on a chord-angle estimate (θ3 − D·Δp/ks) turns that path positive and leaves a
        # ±50 bar limit cycle.
        th_ref, dth_ref, tau_ref = self._reference(ctx, t)
        u_ff = ctx.feedforward(theta, dth_ref, tau_ref)
        self._measure_path(ctx)
        return (th_ref - theta).tolist(), u_ff

    #: control periods of the reference sampled in one vectorised call (~200 kB a block)
    BLOCK = 1024

    def _reference(self, ctx: LoopContext, t: float):
        """(θ_ref, θ̇_ref, τ_ref) at t: rad, rad/s, and τ_ref = M(θ_ref)·θ̈_ref in N m, (5,) each.

        The loop asks at t = k·Tc (k whole); the trajectory and the mass matrix are evaluated for
        :data:`BLOCK` such periods at once (the same numbers as one call per period, without a
        spline evaluation and a mass matrix per 1 ms step); any other t is evaluated alone.
        """
        found = self._block_row(ctx, t)
        if found is None:  # off the control grid
            out = self._reference_at(np.asarray([t]), ctx.arm)
            self._along = (out[3:], 0)
            return out[0][0], out[1][0], out[2][0]
        blk, i = found
        self._along = (blk[5], i)  # (program point, hold, past the approach, reference tip) at row i
        return blk[2][i], blk[3][i], blk[4][i]

    def _block_row(self, ctx: LoopContext, t: float):
        """(the block holding t = k·Tc, its row for t), evaluating the next block if needed; None
        if t is off the control grid."""
        n_sub, dt = ctx.n_sub, ctx.dt
        k = int(round(t / (n_sub * dt)))
        blk = self._block
        if blk is None or not 0 <= k - blk[0] < len(blk[1]) or blk[1][k - blk[0]] != t:
            if (k * n_sub) * dt != t:
                return None
            tt = (np.arange(k, k + self.BLOCK) * n_sub) * dt
            th, dth, tau, *along = self._reference_at(tt, ctx.arm)
            # one tuple of the measurement's arrays per block: the batch measures runs of one block
            # together; the times as floats (compared each period)
            blk = self._block = (k, tt.tolist(), th, dth, tau, tuple(along))
        return blk, k - blk[0]

    def _reference_at(self, tt: np.ndarray, arm):
        """θ_ref, θ̇_ref, τ_ref, and for the measurement: the program's point at s(t) (3,), in a
        hold (bool), past the approach (bool), the time reference's tool tip (3,, m; the tool W on
        the sensor frame at θ_ref); per time of ``tt``."""
        ta = self.approach_s
        tp = tt - ta
        th, dth, ddth = self.traj.sample(tp)
        if self.approach is not None and np.any(tp < 0):
            a_th, a_dth, a_ddth = self.approach.sample(tt)
            pre = (tp < 0)[:, None]
            th, dth, ddth = np.where(pre, a_th, th), np.where(pre, a_dth, dth), np.where(pre, a_ddth, ddth)
        tau = np.matmul(self.plan.limits.mass_matrix(th), ddth[..., None])[..., 0]
        s = np.asarray(self.traj.path_state(np.maximum(tp, 0.0))[0], dtype=float)
        prog = np.stack([np.interp(s, self._s_prog, self._p_prog[:, i]) for i in range(3)], axis=1)
        hold = np.zeros(len(s), dtype=bool)
        for a, b in self._holds:
            hold |= (s >= a) & (s <= b)
        active = tp >= 0
        tips = np.empty((len(tt), 3))
        tool_tips(np.ascontiguousarray(th, dtype=float), arm.a2, arm.a3, arm.D, arm.B, self._W, tips)
        return th, dth, tau, prog, hold, active, tips

    #: executed tool points measured against the desired path in one vectorised query (a k-d
    #: tree query costs much more a call than a point); the telemetry rows written meanwhile get
    #: their path error when the batch is measured, ≤ PATH_BATCH control periods later
    PATH_BATCH = 128

    def _measure_path(self, ctx: LoopContext) -> None:
        """Executed tool (true pose) vs the desired path; also vs the time reference.

        ``C`` keeps the executed tool pose (4×4): the sensor frame's true rows times the tool
        offset W (:func:`tool_pose`); the pose joins the batch measured by :meth:`_flush_path`.
        """
        (a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23) = ctx.true_sensor_rows()
        tool_pose(a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, self._W,
                  self._pend_views[self._n_pend])
        self.took_targets(ctx)

    def _flush_path(self) -> None:
        """Measure the pending points: running figures (:func:`path_figures`), ``path_error``
        (the latest), the telemetry's path error column."""
        n, runs = self._n_pend, self._runs
        if not n:
            return
        self._n_pend, self._runs = 0, []
        Cs = self._pend_C[:n]
        X = np.ascontiguousarray(Cs[:, :3, 3])
        D, I = self._grid.query(X)
        # the program's point, hold and the reference's tip of each pending slot, run by run of one block
        prog, hold, ref = [], [], []
        for k, (a, src) in enumerate(runs):
            idx = self._pend_i[a:runs[k + 1][0] if k + 1 < len(runs) else n]
            prog.append(src[0][idx])
            hold.append(src[1][idx])
            ref.append(src[3][idx])
        path_figures(np.asarray(D, dtype=float), np.asarray(I, dtype=np.int64), X,
                     np.ascontiguousarray(Cs[:, :3, 2]), np.concatenate(ref), np.concatenate(prog),
                     np.concatenate(hold).astype(float), self._axes, self._fig)
        tel = self._tel
        rows = self._pend_row[:n]
        keep = rows < tel.total_rows
        self.path_error = float(D[-1])  # the row being written now (the last pending) takes it directly
        tel.set_column(rows[keep], _PATH_ERR_COL, D[keep])

    def figures(self) -> dict:
        self._flush_path()
        (n, sum_e2, max_e, max_axis, sum_tr2, max_tr, sum_ax2, max_along, max_hold, arc,
         has_last, *last_end) = self._fig.tolist()
        n = int(n)
        if has_last and n:
            arc += math.dist(last_end[:3], last_end[3:])
        n = max(n, 1)
        prog_arc = self.program_arc_m
        return {"tool_path_error_rms_m": math.sqrt(sum_e2 / n), "tool_path_error_max_m": max_e,
                "tool_path_error_along_max_m": max_along,
                "tool_axis_error_max_rad": max_axis,
                "tool_axis_error_rms_rad": math.sqrt(sum_ax2 / n),
                "hold_error_max_m": max_hold if len(self._holds) else None,
                "arc_length_m": arc, "program_arc_length_m": prog_arc,
                "arc_length_ratio": arc / prog_arc if prog_arc > 1e-3 else 1.0,
                "tool_tracking_error_rms_m": math.sqrt(sum_tr2 / n),
                "tool_tracking_error_max_m": max_tr}


# The running figures of path_figures: points measured, Σe², max e (path), max axis error, Σtr²,
# max tr (vs the time reference), Σaxis², max along, max in a hold (m, rad), the arc length (m),
# whether a last arc point exists, that point (3) and the latest point (3).
(A_N, A_SUM_E2, A_MAX_E, A_MAX_AXIS, A_SUM_TR2, A_MAX_TR, A_SUM_AX2, A_MAX_ALONG, A_MAX_HOLD, A_ARC,
 A_HAS_LAST, A_LAST, A_END) = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 14
N_A = 17


@jit
def path_figures(D, I, X, AX, REF, PROG, HOLD, axes, A):
    """The running figures ``A`` (layout ``A_*``) after the executed tool points ``X`` (n, 3; m)
    with axes ``AX`` (n, 3): their distance ``D`` (m) from the desired path's nearest point
    ``I`` (whose axis is ``axes[I]``), the axis angle there (rad), the distance from the time
    reference's tip ``REF`` and from the program's point at the same path parameter ``PROG``
    (``HOLD``: 1 in a hold), the arc length in ≥ 1 mm chords (plan.chord_length)."""
    step2 = 1e-6  # (1 mm)²
    for k in range(len(D)):
        d = D[k]
        a = axes[I[k]]
        c = AX[k][0] * a[0] + AX[k][1] * a[1] + AX[k][2] * a[2]
        if not c < 1.0:
            c = 1.0
        if not c > -1.0:
            c = -1.0
        axis = math.acos(c)
        x0, x1, x2 = X[k][0], X[k][1], X[k][2]
        tr = math.sqrt((REF[k][0] - x0) ** 2 + (REF[k][1] - x1) ** 2 + (REF[k][2] - x2) ** 2)
        A[A_N] += 1.0
        A[A_SUM_E2] += d * d
        if d > A[A_MAX_E]:
            A[A_MAX_E] = d
        if axis > A[A_MAX_AXIS]:
            A[A_MAX_AXIS] = axis
        A[A_SUM_TR2] += tr * tr
        if tr > A[A_MAX_TR]:
            A[A_MAX_TR] = tr
        A[A_SUM_AX2] += axis * axis
        al = math.sqrt((PROG[k][0] - x0) ** 2 + (PROG[k][1] - x1) ** 2 + (PROG[k][2] - x2) ** 2)
        if al > A[A_MAX_ALONG]:
            A[A_MAX_ALONG] = al
        if HOLD[k] != 0.0 and al > A[A_MAX_HOLD]:
            A[A_MAX_HOLD] = al
        if A[A_HAS_LAST] == 0.0:
            A[A_HAS_LAST] = 1.0
            A[A_LAST], A[A_LAST + 1], A[A_LAST + 2] = x0, x1, x2
        else:
            dd = (x0 - A[A_LAST]) ** 2 + (x1 - A[A_LAST + 1]) ** 2 + (x2 - A[A_LAST + 2]) ** 2
            if dd >= step2:
                A[A_ARC] += math.sqrt(dd)
                A[A_LAST], A[A_LAST + 1], A[A_LAST + 2] = x0, x1, x2
        A[A_END], A[A_END + 1], A[A_END + 2] = x0, x1, x2


def _densify(points: np.ndarray, axes: np.ndarray, step: float = 5e-4) -> tuple[np.ndarray, np.ndarray]:
    """The desired path as points at most ``step`` m apart (linear between samples), with axes."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    reps = np.maximum(1, np.ceil(seg / step).astype(int))
    idx = np.repeat(np.arange(len(seg)), reps)
    frac = np.concatenate([np.arange(r) / r for r in reps]) if len(seg) else np.zeros(0)
    pts = points[idx] + (points[idx + 1] - points[idx]) * frac[:, None] if len(seg) else points[:0]
    ax = axes[idx] if len(seg) else axes[:0]
    return np.vstack([pts, points[-1:]]), np.vstack([ax, axes[-1:]])


def playback_config(cfg: Config) -> Config:
    """The run's configuration with the positional loop at ``control.playback_period``.

    In playback the error is in joint space (θ_ref − θ): no Jacobian to update and no sensor to
    read, which is what set the experiments' 5 ms cycle (Appendix A4.1). Table A4.1's presets
    keep their own 5 ms: their cd and ci are per sample.
    """
    import copy

    out = copy.deepcopy(cfg)
    if cfg.control.preset not in TABLE_PRESETS:
        out.sim.control_period = cfg.control.playback_period
    return out


def build_playback_session(cfg: Config, plan, rate_hz: float | None = None, faults=(), safety=None) -> Session:
    """The playback session of ``plan`` (``safety``: the supervision's thresholds, default
    :class:`trainer.engine.safety.SafetyParams`)."""
    cfg = playback_config(cfg)
    ref = TrajectoryTracking(plan)
    rate = rate_hz or cfg.sim.record_rate_hz
    # The executed program: the tool fixed to the robot, C = T·E with E = M'·F'·F_rec⁻¹ (4.1).
    E = plan.frames.wrist_to_tool @ tr400.invert_pose(plan.frames.F_rec)
    recorder = Recorder("assisted", rate, cfg.arm, tr400.sensor_mount(cfg.arm), E=E)
    return Session(cfg, ref, recorder, start_theta=ref.start_theta, faults=faults, true_marker=False, safety=safety)


def playback_run(cfg: Config, plan, faults=(), rate_hz: float | None = None,
                 tolerances: Tolerances | None = None, observers=()) -> RunResult:
    """``observers``: ``attach(session)`` before the run, ``finish(result)`` after (see record_run)."""
    session = build_playback_session(cfg, plan, rate_hz=rate_hz, faults=faults)
    for ob in observers:
        ob.attach(session)
    try:
        res = session.run(session.reference.duration)
    finally:
        session.close()
    rep = res.report  # with the reference's path figures (Session.result)
    fig = plan.figures
    rep.update({
        "duration_s": plan.duration,
        "approach_s": plan.figures.get("approach_s", 0.0),
        "recorded_duration_s": plan.recorded_duration_s,
        "retime_wall_s": fig.get("retime_wall_s"),
        "plan_wall_s": fig.get("plan_wall_s"),
        "max_joint_velocity_ratio": fig.get("max_joint_velocity_ratio"),
        "max_joint_acceleration_ratio": fig.get("max_joint_acceleration_ratio"),
        "unreachable_samples": fig.get("unreachable_samples", []),
        "smoothing_deviation_m": fig.get("smoothing_deviation_m"),
        "smoothing_axis_deviation_rad": fig.get("smoothing_axis_deviation_rad"),
        "smoothing": fig.get("smoothing"),
        "planned_arc_length_ratio": fig.get("planned_arc_length_ratio"),
        "holds": fig.get("holds", []),
        "slowed": fig.get("slowed", []),
        "retime_attempts": fig.get("retime_attempts"),
        "timing": fig.get("timing"),
    })
    ok, why = verdict(rep, tolerances)
    rep["ok"] = ok
    rep["not_ok"] = why
    rep["tolerances"] = asdict(tolerances or Tolerances())
    res.program = executed_program(res.program, plan)
    for ob in observers:
        ob.finish(res)
    return res


def executed_program(rec: MotionProgram | None, plan) -> MotionProgram | None:
    """The executed samples referred back to the input program's frame: B⁻¹·T·E."""
    if rec is None or len(rec) == 0:
        return rec
    Binv = tr400.invert_pose(plan.frames.B)
    keep = np.asarray(rec.t) >= getattr(plan, "approach_s", 0.0) - 1e-9
    if not keep.any():
        keep[:] = True
    t = np.asarray(rec.t)[keep]
    t = t - t[0]
    poses = np.einsum("ij,njk->nik", Binv, rec.poses()[keep])
    joints = None if rec.joints is None else np.asarray(rec.joints)[keep]
    return MotionProgram.from_poses(t, poses, joints=joints, mode="assisted",
                                    sample_rate_hz=rec.sample_rate_hz, base_frame=plan.frames.B,
                                    tool=plan.frames.F_rec, sensor_mount=plan.frames.M,
                                    meta=dict(rec.meta, executed=True))
