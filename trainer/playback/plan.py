"""Playback planning: from a recorded program to an executable joint trajectory (Fig. 2.4).

``plan_playback`` runs the stages in order and stops, before anything moves, at the first
that cannot be done:

1. frames (frames.py): desired tool-tip poses P = B·C·F_rec, wrist → tool W = M'·F'; a
   program of two or three samples that moves gets points inserted on the straight tool line
   (and the slerp of its orientations) between them, so that it plays as a straight move;
2. joint path (joint_path.py): 5-DOF IK per sample; every unreachable/singular/out-of-limit
   sample is listed in one :class:`UnplayableSamplesError` (PlaybackError, exit 3);
3. preparation (prepare.py): holds where the program stands still, smoothing within the
   tolerance at the tool (``tol_m``, ``tol_axis_rad``) checked at every sample — less smoothing
   where it cannot be met, PlaybackError (exit 3) where even interpolation cannot;
4. retiming (retime.py) under the hydraulic limits (limits.py) and the timing's speed cap,
   verified on a dense grid (retime.py's retry sequence); RetimeInfeasible (exit 3) if none;
5. approach (approach.py): from the robot's present joint angles ``start`` to the program's
   first pose, a time-optimal rest-to-rest joint move, reported apart (``approach_s``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from robot_models import tr400

from trainer.config import MAX_DURATION_S
from trainer.errors import ConfigError, PlaybackError
from trainer.playback import ik
from trainer.playback.frames import ProgramFrames
from trainer.playback.joint_path import JointPath, solve_joint_path, tool_error
from trainer.playback.limits import LimitModel, LimitParams
from trainer.playback.prepare import PreparedPath, prepare_path
from trainer.playback.retime import DEFAULT_TIMING, TIMINGS, JointTrajectory, retime

TINY_POINTS = 9   # -, points a 2- or 3-sample program is resampled to along its straight tool line


@dataclass
class PlaybackPlan:
    """Everything playback needs before the robot moves.

    ``frames``: the ProgramFrames; ``desired_poses`` (N,4,4): desired tool-tip poses P in the
    robot base frame (for the default tool and mount: the sensor poses S = B·C);
    ``desired_marker_poses`` (N,4,4): B·C; ``desired_t`` (N,): their recorded times (s);
    ``joint_path``: θ per sample; ``prepared``: the path handed to toppra; ``trajectory``: the
    timed :class:`JointTrajectory`; ``approach``: the move from ``start`` to the first pose (a
    JointTrajectory) or None; ``recorded_duration_s``: the program's own duration;
    ``figures``: a JSON-able dict of the measured figures.
    """

    frames: ProgramFrames
    desired_poses: np.ndarray
    desired_marker_poses: np.ndarray
    joint_path: JointPath
    prepared: PreparedPath
    trajectory: JointTrajectory
    limits: LimitModel
    recorded_duration_s: float
    figures: dict = field(default_factory=dict)
    approach: JointTrajectory | None = None
    desired_t: np.ndarray | None = None

    @property
    def duration(self) -> float:
        return self.trajectory.duration

    @property
    def approach_s(self) -> float:
        """The move to the start and its settling dwell (s); 0 without an approach."""
        if self.approach is None:
            return 0.0
        return self.approach.duration + getattr(self.approach, "settle_s", 0.0)

    def tool_pose_error(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(position error m, axis error rad) (N,) of joint angles θ (N,5) against the desired poses."""
        return tool_error(theta, self.desired_poses, self.frames.wrist_to_tool, self.limits.arm)


def chord_length(points: np.ndarray, min_step: float = 1e-3) -> float:
    """Arc length (m) of a polyline counted in chords of at least ``min_step`` m (a point is
    taken when it is that far from the last one taken, and the end): jitter below the step
    does not add length; the same rule for the program and for the executed path."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return 0.0
    total = 0.0
    last = pts[0]
    step2 = min_step * min_step
    for p in pts[1:]:
        d = p - last
        dd = float(d @ d)
        if dd >= step2:
            total += dd**0.5
            last = p
    total += float(np.linalg.norm(pts[-1] - last))
    return total


def resample_tiny(t: np.ndarray, C: np.ndarray, points: int = TINY_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """A program of 2–3 samples as ``points`` samples on the straight lines between them
    (positions linear in t, orientations by slerp): it plays as a straight move."""
    tt = np.linspace(t[0], t[-1], points)
    tt = np.union1d(tt, t)
    pos = np.stack([np.interp(tt, t, C[:, i, 3]) for i in range(3)], axis=1)
    rots = Slerp(t, Rotation.from_matrix(C[:, :3, :3]))(tt).as_matrix()
    H = np.zeros((len(tt), 4, 4))
    H[:, :3, :3] = rots
    H[:, :3, 3] = pos
    H[:, 3, 3] = 1.0
    return tt, H


def plan_playback(program, frame=None, tool=None, mount=None, timing: str | None = None,
                  velocity_scale: float = 1.0, time_factor: float = 1.0,
                  arm: tr400.TR400Params | None = None, hydraulics=None,
                  limit_params: LimitParams | None = None, start=None,
                  smooth_tol_rad: float = 1e-4, tol_m: float = 5e-4, tol_axis_rad: float = 2e-3,
                  approach: bool = True) -> PlaybackPlan:
    """Plan the playback of ``program`` (a MotionProgram).

    ``frame`` B, ``tool`` F', ``mount`` M': 4×4 poses or None (see frames.py);
    ``timing``: ``process`` | ``recorded`` | ``optimal`` | ``scaled`` (retime.SPEED_CAPS); None
    (default): ``process`` for a program with a trigger (``spray``), else ``recorded``;
    ``velocity_scale`` K in (0, 1]: joint velocity limits × K, torque limits × K² (all
    timings); ``time_factor``: for ``scaled``, the recorded times × this factor (2 = half
    speed), still slowed where a limit would break; ``arm``: TR400Params; ``hydraulics``:
    HydraulicsParams (default its defaults); ``start``: the robot's joint angles now (rad;
    default home): the approach starts there and the first IK from it; ``approach``: False to
    plan no approach (the run then starts at the program's first pose); ``smooth_tol_rad``:
    joint smoothing tolerance; ``tol_m``/``tol_axis_rad``: tolerance at the tool at every
    sample. Raises PlaybackError (exit 3) if the program cannot be played, ConfigError (exit 2)
    for bad arguments.
    """
    from trainer.playback.approach import plan_approach

    t_all = time.perf_counter()
    arm = arm or tr400.DEFAULT
    timing = _check_arguments(program, timing, velocity_scale, time_factor)
    limits = LimitModel(hydraulics, arm, limit_params, scale=velocity_scale)

    frames = ProgramFrames.for_program(program, frame=frame, tool=tool, mount=mount, arm=arm)
    C = program.poses()
    t = np.asarray(program.t, dtype=float)
    if 2 <= len(t) < 4 and np.all(np.diff(t) > 0):
        t, C = resample_tiny(t, C)
    marker = np.einsum("ij,njk->nik", frames.B, C)
    P = frames.desired_tool_poses(C)
    jp = solve_joint_path(P, frames.wrist_to_tool, arm, start=start)

    prep = prepare_path(t, jp.theta, frames.wrist_to_tool, arm, tol_rad=smooth_tol_rad,
                        tol_m=tol_m, tol_axis_rad=tol_axis_rad)
    prep.program = program
    traj = retime(prep, limits, timing, time_factor)
    if timing == "process":
        from trainer.playback.process_timing import film_gain

        for st in traj.slowed:
            st["film_gain"] = film_gain(st)
    home = np.asarray(tr400.home_theta(arm) if start is None else start, dtype=float)
    appr = plan_approach(home, traj.sample(0.0)[0], limits) if approach else None
    figures = _plan_figures(program, frames, arm, P, len(t), jp, prep, traj, appr,
                            timing=timing, velocity_scale=velocity_scale, tol_m=tol_m, t_all=t_all)
    plan = PlaybackPlan(frames=frames, desired_poses=P, desired_marker_poses=marker, joint_path=jp,
                        prepared=prep, trajectory=traj, limits=limits,
                        recorded_duration_s=program.duration, figures=figures, approach=appr,
                        desired_t=t)
    _check_total_duration(plan, velocity_scale, time_factor)
    return plan


def _check_arguments(program, timing: str | None, velocity_scale: float, time_factor: float) -> str:
    """The timing to plan with (None: ``process`` for a program with a trigger, else the default);
    ConfigError (exit 2) for an unknown timing, a velocity_scale outside (0, 1] or a time_factor ≤ 0."""
    if timing is None:
        timing = "process" if getattr(program, "spray", None) is not None else DEFAULT_TIMING
    if timing not in TIMINGS:
        raise ConfigError(f"timing {timing!r}: expected one of {', '.join(TIMINGS)}", parameter="timing")
    if not 0 < velocity_scale <= 1:
        raise ConfigError(f"velocity_scale {velocity_scale}: expected a number in (0, 1]", parameter="velocity_scale")
    if timing == "scaled" and not time_factor > 0:
        raise ConfigError(f"time_factor {time_factor}: expected a positive number", parameter="time_factor")
    return timing


def _plan_figures(program, frames: ProgramFrames, arm: tr400.TR400Params, P: np.ndarray, n_samples: int,
                  jp: JointPath, prep: PreparedPath, traj: JointTrajectory, appr: JointTrajectory | None, *,
                  timing: str, velocity_scale: float, tol_m: float, t_all: float) -> dict:
    """The plan's figures (JSON-able): wall times (s; ``t_all`` is perf_counter at the start of
    planning), durations, limit ratios, smoothing, holds and arc lengths of the ``n_samples``
    planned samples with desired poses ``P``."""
    # the planned tool path against the program's: arc lengths in ≥ 1 mm chords
    s_dense = np.linspace(0.0, prep.path.path_interval[1], max(4 * n_samples, 2))
    planned = ik.tool_frames(prep.path(s_dense), frames.wrist_to_tool, arm)[0]
    prog_len = chord_length(P[:, :3, 3])
    plan_len = chord_length(planned)
    return {
        "ik_s": jp.ik_s,
        "prepare_s": prep.prepare_s,
        "retime_wall_s": traj.timings.get("retime_s", float("nan")),
        "raw_toppra_s": traj.timings.get("toppra_s", float("nan")),
        "plan_wall_s": time.perf_counter() - t_all,
        "duration_s": traj.duration,
        "recorded_duration_s": program.duration,
        "approach_s": 0.0 if appr is None else appr.duration + getattr(appr, "settle_s", 0.0),
        "max_joint_velocity_ratio": traj.velocity_ratio,
        "max_joint_acceleration_ratio": traj.acceleration_ratio,
        "limit_check_points_per_step": 10,
        "unreachable_samples": [],
        "smoothing_deviation_rad": prep.deviation_rad,
        "smoothing_deviation_m": prep.deviation_m,
        "smoothing_axis_deviation_rad": prep.deviation_axis_rad,
        "smoothing_tolerance_rad": prep.tol_rad,
        "smoothing_tolerance_m": prep.tol_m,
        "smoothing_axis_tolerance_rad": prep.tol_axis_rad,
        "smoothing": prep.smoothing,
        "smoothing_relaxed": False,
        "holds": [{"start_s": prep.t0 + a, "end_s": prep.t0 + b} for a, b in prep.holds],
        "program_arc_length_m": prog_len,
        "planned_arc_length_ratio": plan_len / prog_len if prog_len > tol_m else 1.0,
        "slowed": traj.slowed,
        "samples": len(program),
        "samples_kept": int(len(prep.kept)),
        "waypoints": int(len(prep.knots)),
        "gridpoints": traj.timings.get("gridpoints", int(len(prep.gridpoints))),
        "retime_attempts": traj.timings.get("attempts", 1),
        "limit_shrink": traj.timings.get("shrink", 1.0),
        "timing": timing,
        "velocity_scale": velocity_scale,
    }


def _check_total_duration(plan: PlaybackPlan, velocity_scale: float, time_factor: float) -> None:
    """PlaybackError if the approach and the program together take more than MAX_DURATION_S."""
    total = plan.approach_s + plan.duration
    if not total <= MAX_DURATION_S:  # e.g. velocity_scale 1e-9: it would simulate for decades
        raise PlaybackError(f"the plan takes {total:.3g} s (approach {plan.approach_s:.3g} s, program "
                            f"{plan.duration:.3g} s), more than a week ({MAX_DURATION_S:.0f} s): "
                            f"velocity_scale {velocity_scale:g}, time_factor {time_factor:g}")
