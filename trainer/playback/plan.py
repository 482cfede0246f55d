"""Playback planning: from a recorded program to an executable joint trajectory (Fig. 2.4).

``plan_playback`` runs the stages in order and stops, before anything moves, at the first
that cannot be done:

1. frames (frames.py): desired tool-tip poses P = B·C·F_rec, wrist → tool W = M'·F';
2. joint path (joint_path.py): 5-DOF IK per sample; every unreachable/singular/out-of-limit
   sample is listed in one :class:`UnplayableSamplesError` (PlaybackError, exit 3);
3. preparation (prepare.py): near-duplicates out, smoothing within ``smooth_tol_rad``, grid;
4. retiming (retime.py) under the hydraulic limits (limits.py); if toppra finds nothing on the
   grids it tries, the path is prepared once more with a 4× relaxed smoothing tolerance and
   retimed again before :class:`RetimeInfeasible` is raised.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from robot_models import tr400

from trainer.errors import ConfigError
from trainer.playback.frames import ProgramFrames
from trainer.playback.joint_path import JointPath, solve_joint_path, tool_error
from trainer.playback.limits import LimitModel, LimitParams
from trainer.playback.prepare import PreparedPath, prepare_path
from trainer.playback.retime import TIMINGS, JointTrajectory, RetimeInfeasible, retime


@dataclass
class PlaybackPlan:
    """Everything playback needs before the robot moves.

    ``frames``: the ProgramFrames; ``desired_poses`` (N,4,4): desired tool-tip poses P in the
    robot base frame (for the default tool and mount: the sensor poses S = B·C);
    ``desired_marker_poses`` (N,4,4): B·C; ``joint_path``: θ per sample; ``prepared``: the path
    handed to toppra; ``trajectory``: the timed :class:`JointTrajectory`;
    ``recorded_duration_s``: the program's own duration; ``figures``: a JSON-able dict of the
    measured figures (wall times in s, ratios, smoothing deviation).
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

    @property
    def duration(self) -> float:
        return self.trajectory.duration

    def tool_pose_error(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(position error m, axis error rad) (N,) of joint angles θ (N,5) against the desired poses."""
        return tool_error(theta, self.desired_poses, self.frames.wrist_to_tool, self.limits.arm)


def plan_playback(program, frame=None, tool=None, mount=None, timing: str = "optimal",
                  velocity_scale: float = 1.0, time_factor: float = 1.0,
                  arm: tr400.TR400Params | None = None, hydraulics=None,
                  limit_params: LimitParams | None = None, start=None,
                  smooth_tol_rad: float = 1e-4) -> PlaybackPlan:
    """Plan the playback of ``program`` (a MotionProgram).

    ``frame`` B, ``tool`` F', ``mount`` M': 4×4 poses or None (see frames.py);
    ``timing``: ``optimal`` | ``recorded`` | ``scaled``; ``velocity_scale`` K in (0, 1]: joint
    velocity limits × K, torque limits × K² (all timings); ``time_factor``: for ``scaled``, the
    recorded times × this factor (2 = half speed), still slowed where a limit would break;
    ``arm``: TR400Params; ``hydraulics``: HydraulicsParams (robot_models.hydraulics, default its
    defaults); ``start``: the robot's joint angles now (rad; the first IK's starting point);
    ``smooth_tol_rad``: smoothing tolerance. Raises PlaybackError (exit 3) if the program cannot
    be played, ConfigError (exit 2) for bad arguments.
    """
    t_all = time.perf_counter()
    arm = arm or tr400.DEFAULT
    if timing not in TIMINGS:
        raise ConfigError(f"timing {timing!r}: expected one of {', '.join(TIMINGS)}", parameter="timing")
    if not 0 < velocity_scale <= 1:
        raise ConfigError(f"velocity_scale {velocity_scale}: expected a number in (0, 1]", parameter="velocity_scale")
    if timing == "scaled" and not time_factor > 0:
        raise ConfigError(f"time factor {time_factor}: expected a positive number")
    limits = LimitModel(hydraulics, arm, limit_params, scale=velocity_scale)

    frames = ProgramFrames.for_program(program, frame=frame, tool=tool, mount=mount, arm=arm)
    C = program.poses()
    marker = np.einsum("ij,njk->nik", frames.B, C)
    P = frames.desired_tool_poses(C)
    jp = solve_joint_path(P, frames.wrist_to_tool, arm, start=start)

    prep = prepare_path(program.t, jp.theta, frames.wrist_to_tool, arm, tol_rad=smooth_tol_rad)
    try:
        traj = retime(prep, limits, timing, time_factor)
        relaxed = False
    except RetimeInfeasible:
        prep = prepare_path(program.t, jp.theta, frames.wrist_to_tool, arm, tol_rad=4 * smooth_tol_rad)
        traj = retime(prep, limits, timing, time_factor)
        relaxed = True
    figures = {
        "ik_s": jp.ik_s,
        "prepare_s": prep.prepare_s,
        "retime_wall_s": traj.timings.get("retime_s", float("nan")),
        "raw_toppra_s": traj.timings.get("toppra_s", float("nan")),
        "plan_wall_s": time.perf_counter() - t_all,
        "duration_s": traj.duration,
        "recorded_duration_s": program.duration,
        "max_joint_velocity_ratio": traj.velocity_ratio,
        "max_joint_acceleration_ratio": traj.acceleration_ratio,
        "unreachable_samples": [],
        "smoothing_deviation_rad": prep.deviation_rad,
        "smoothing_deviation_m": prep.deviation_m,
        "smoothing_tolerance_rad": prep.tol_rad,
        "smoothing_relaxed": relaxed,
        "samples": len(program),
        "samples_kept": int(len(prep.kept)),
        "waypoints": int(len(prep.knots)),
        "gridpoints": traj.timings.get("gridpoints", int(len(prep.gridpoints))),
        "retime_attempts": traj.timings.get("attempts", 1),
        "timing": timing,
        "velocity_scale": velocity_scale,
    }
    return PlaybackPlan(frames=frames, desired_poses=P, desired_marker_poses=marker, joint_path=jp,
                        prepared=prep, trajectory=traj, limits=limits,
                        recorded_duration_s=program.duration, figures=figures)
