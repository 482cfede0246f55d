"""Playback planning off the UI thread: a worker *process* runs ``trainer.playback.plan_playback``
(planning takes seconds, and toppra's solver holds the GIL, so a thread would stall the UI).

:class:`Planner` keeps the one worker; a pool whose worker died (a crash, a kill) is replaced
at the next request. The worker also computes what the window shows of a plan
(:class:`PlanView`) and, for a refused program, the wanted path with the refused samples.
"""
from __future__ import annotations

from dataclasses import dataclass

from trainer.errors import TrainerError

#: The playback timings (``trainer.playback.retime.TIMINGS``, the same order; a test keeps them
#: equal), here so that the window lists them without importing the planner (toppra, scipy).
TIMING_MODES = ("recorded", "optimal", "scaled", "process")

#: What each timing does, in words, where it is chosen.
TIMING_HELP = {
    "optimal": "optimal: as fast as the joints' velocity and torque limits allow (toppra), "
               "whatever the recording's pace.",
    "recorded": "recorded: the operator's own pace, slowed only where it would break a limit.",
    "scaled": "scaled: the recorded pace stretched by a time factor, still slowed where a limit would break.",
    "process": "process: the recorded pace wherever the gun sprays (so the coat stays as taught), "
               "as fast as the limits allow where it is off (approach, turns, pauses).",
}


class Planner:
    """``request(program, **kw)`` → ``concurrent.futures.Future`` of a plan (or ``(plan, PlanView)``)."""

    def __init__(self, cfg, where=None):
        self.cfg = cfg
        self.where = where  # () -> the robot's joint angles now (rad), or None at home
        self.pool = None

    def defaults(self, kw: dict) -> dict:
        """The run's arm and hydraulics, and the approach's start: where the last run left the robot."""
        kw.setdefault("arm", self.cfg.arm)
        if self.where is not None and "start" not in kw:
            theta = self.where()
            if theta is not None:
                kw["start"] = list(theta)
        if hasattr(self.cfg, "hydraulics"):
            kw.setdefault("hydraulics", self.cfg.hydraulics)
        return kw

    def plan_now(self, program, **kw):
        """A plan on this thread (tests, the command line)."""
        from trainer.playback import plan_playback

        return plan_playback(program, **self.defaults(kw))

    def request(self, program, with_view: bool = False, **kw):
        """Plan in the worker; with ``with_view`` the future's result is ``(plan, PlanView)``.
        The window polls it; the UI thread never waits for toppra."""
        import concurrent.futures
        import multiprocessing
        from concurrent.futures.process import BrokenProcessPool

        self.defaults(kw)
        fn = _plan_with_view if with_view else _plan
        for _attempt in range(2):
            if self.pool is None or getattr(self.pool, "_broken", False):
                # a pool whose worker died refuses every later job: replace it
                if self.pool is not None:
                    self.pool.shutdown(wait=False, cancel_futures=True)
                self.pool = concurrent.futures.ProcessPoolExecutor(
                    max_workers=1, mp_context=multiprocessing.get_context("spawn"))
            try:
                return self.pool.submit(fn, program, kw)
            except BrokenProcessPool:
                self.pool = None
        raise TrainerError("the playback planner process cannot be started")

    def shutdown(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = None


def _plan(program, kw):
    """Worker-process entry of :meth:`AppModel.request_plan`."""
    from trainer.playback import plan_playback

    return plan_playback(program, **kw)


@dataclass
class PlanView:
    """What the playback panel and the 3D view show of a plan (``trainer.playback.view``):
    ``original``/``retimed`` joint velocity profiles (t (n,) s, dθ/dt (n, 5) rad/s), the ghost
    line ``tool_path`` (n, 3) m in the base frame, and the one-line ``summary``."""

    original: tuple
    retimed: tuple
    tool_path: object
    summary: str


def plan_view(plan) -> PlanView:
    from trainer.playback.view import plan_profiles, plan_summary, plan_tool_path

    orig, ret = plan_profiles(plan)
    return PlanView(orig, ret, plan_tool_path(plan), plan_summary(plan))


def _plan_with_view(program, kw):
    """Worker-process entry of :meth:`AppModel.request_plan` with ``with_view``.

    A program with unplayable samples raises its ``UnplayableSamplesError`` carrying
    ``tool_path``: the wanted sensor-frame path (n, 3) m in the base frame, which the window
    draws as the ghost line with the refused samples (``samples``) in red.
    """
    from trainer.playback import UnplayableSamplesError

    try:
        plan = _plan(program, kw)
    except UnplayableSamplesError as exc:
        exc.tool_path = wanted_tool_path(program, kw.get("frame"), kw.get("tool"), kw.get("arm"))
        raise
    return plan, plan_view(plan)


def wanted_tool_path(program, frame=None, tool=None, arm=None):
    """Where the sensor frame would have to go for ``program`` with ``frame`` B and ``tool`` F′:
    positions (n, 3) m in the base frame, one per sample (B·C·F_rec·F′⁻¹, frames.py)."""
    import numpy as np

    from trainer.playback.frames import ProgramFrames

    fr = ProgramFrames.for_program(program, frame=frame, tool=tool, arm=arm)
    P = fr.desired_tool_poses(program.poses())
    return (P @ np.linalg.inv(fr.F))[:, :3, 3]


def unplayable_lines(exc) -> list[str]:
    """One line per reason of an ``UnplayableSamplesError``: "samples 3–9: out of reach: …"."""
    from trainer.playback.joint_path import compress_ranges

    problems = getattr(exc, "problems", None) or []
    return [f"samples {compress_ranges(idx)}: {why}" for why, idx in problems]
