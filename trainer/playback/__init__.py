"""Playback mode, planning half (Section 2.3, Fig. 2.4): frame changes, joint path, retiming.

``plan_playback(program, ...)`` → :class:`PlaybackPlan` with the timed joint trajectory
(``plan.trajectory.sample(t)`` → θ, θ̇, θ̈). See frames.py, joint_path.py, prepare.py,
limits.py, retime.py for the stages.
"""
from trainer.playback import toppra_import  # noqa: F401  (first: toppra without matplotlib.pyplot, see there)
from trainer.playback.frames import ProgramFrames, frame_from_flag, tool_from_flag
from trainer.playback.joint_path import UnplayableSamplesError
from trainer.playback.plan import PlaybackPlan, plan_playback
from trainer.playback.retime import JointTrajectory, RetimeInfeasible

__all__ = ["ProgramFrames", "frame_from_flag", "tool_from_flag", "UnplayableSamplesError",
           "PlaybackPlan", "plan_playback", "JointTrajectory", "RetimeInfeasible"]
