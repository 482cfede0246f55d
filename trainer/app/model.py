"""The desktop application's model: run control, program library and recovery behind one face.

Qt-free (the window only drives it and draws from it), so it is tested without a display.
:class:`AppModel` composes

- :class:`trainer.app.run_control.RunControl`: the state machine and runtime (what runs, in
  which mode, at what speed);
- :class:`trainer.app.library.ProgramLibrary`: the programs, their one selection, save/open;
- :class:`trainer.app.recovery.Recovery`: the journal while recording, recovery at start;
- :class:`trainer.app.planner.Planner`: playback planning in a worker process;
- :class:`trainer.app.view.RunView`: the read-only view the window draws from;
- :class:`trainer.app.jog.Jog`: the idle robot's joints, jogged where the next playback starts;

and keeps the commands the window and the tests use in one place.
"""
from __future__ import annotations

import time

from trainer.app.gains import GAIN_FIELDS, apply_gains, preset_gain_table  # noqa: F401  (the editor's API)
from trainer.app.jog import Jog
from trainer.app.library import ProgramEntry, ProgramLibrary, default_autosave_dir  # noqa: F401
from trainer.app.messages import Message, explain  # noqa: F401
from trainer.app.planner import Planner, PlanView, plan_view, unplayable_lines, wanted_tool_path  # noqa: F401
from trainer.app.recovery import Recovery
from trainer.app.run_control import (ACTIVE, MAX_CATCH_UP_S, SPEEDS, AppStatus, RunControl,  # noqa: F401
                                     RunMode, RunState)
from trainer.app.view import RunView
from trainer.config import Config


class AppModel:
    """The application: ``cfg`` base configuration (copied for each run); ``autosave_dir``
    where unsaved recordings and journals go; ``clock`` the wall clock (s), for tests."""

    def __init__(self, cfg: Config | None = None, autosave_dir: str | None = None, budget_s: float = 0.012,
                 clock=time.perf_counter):
        self.library = ProgramLibrary(autosave_dir)
        self.recovery = Recovery(self.library)
        self.run = RunControl(cfg, self.library, self.recovery, budget_s=budget_s, clock=clock)
        self.planner = Planner(self.run.cfg, where=lambda: self.run.robot_theta)
        self.view = RunView(self.run)
        self.jog = Jog(self.run)
        self._warm = None  # the warm-up's Future (warm_up)

    # ---- read-only state (the run's) ----
    cfg = property(lambda self: self.run.cfg)
    state = property(lambda self: self.run.state)
    mode = property(lambda self: self.run.mode)
    rate = property(lambda self: self.run.rate)
    session = property(lambda self: self.run.session)
    operator = property(lambda self: self.run.operator)
    duration = property(lambda self: self.run.duration)
    last_result = property(lambda self: self.run.last_result)
    messages = property(lambda self: self.run.messages)
    max_tick_wall_s = property(lambda self: self.run.max_tick_wall_s)
    autosave_dir = property(lambda self: self.library.autosave_dir)
    programs = property(lambda self: self.library.entries)
    _pending = property(lambda self: self.run._pending)
    _planner = property(lambda self: self.planner.pool)

    @property
    def running(self) -> bool:
        """A run is starting, running or paused (Stop would end it)."""
        return self.run.state in ACTIVE

    # ---- run commands ----
    def set_rate(self, rate: float) -> None:
        self.run.set_rate(rate)

    def start_record(self, operator, **kw) -> None:
        self._skip_warm_up()
        self.run.start_record(operator, **kw)

    def start_playback(self, plan, **kw) -> None:
        self._skip_warm_up()
        self.run.start_playback(plan, **kw)

    def _skip_warm_up(self) -> None:
        """A run's own start loads the kernels: a warm-up not begun yet is not needed."""
        fut = self._warm
        if fut is not None:
            fut.cancel()  # (no effect once it runs: the start then waits for it)
            self._warm = None

    def end_at(self, seconds: float) -> None:
        self.run.end_at(seconds)

    def inject_faults(self, faults) -> None:
        self.run.inject_faults(faults)

    def pause(self) -> None:
        self.run.pause()

    def resume(self) -> None:
        self.run.resume()

    def toggle_pause(self) -> None:
        self.run.toggle_pause()

    def stop(self) -> None:
        self.run.stop()

    def tick(self, wall_elapsed: float) -> float:
        return self.run.tick(wall_elapsed)

    def status(self) -> AppStatus:
        return self.run.status()

    def snapshot(self, seconds: float):
        return self.run.snapshot(seconds)

    def real_time_factor(self):
        return self.run.real_time_factor()

    def set_gains(self, gains) -> None:
        """Edited gains onto the running session's controller (see :func:`apply_gains`)."""
        if self.run.session is None:
            from trainer.errors import ConfigError

            raise ConfigError("no run: gains are applied when a recording starts")
        apply_gains(self.run.session, gains)

    # ---- behind the window at start-up ----
    def preset_figures(self, preset: str):
        """``(gain table, following speed v_P m/s or None)`` of ``preset`` for the current
        configuration (the controller design: seconds on a cold process)."""
        from trainer.app.safety_text import preset_follow_speed

        rows = preset_gain_table(self.cfg, preset)
        try:
            follow = preset_follow_speed(self.cfg, preset)
        except Exception:  # a preset the control module cannot describe: no warning, not no table
            follow = None
        return rows, follow

    def request_preset_figures(self, preset: str):
        """A ``Future`` of :meth:`preset_figures`, computed on the engine's worker thread."""
        return self.run.worker().submit(self.preset_figures, preset)

    def warm_up(self):
        """Load the compiled kernels and the simulation behind the window: a 20 ms record run
        (``trainer.record.warmup``) on the engine's worker thread, which also builds the sessions,
        so a Start given meanwhile waits for it rather than competing with it. A ``Future``."""
        from trainer.record import warmup

        self._warm = self.run.worker().submit(warmup.warm_up)
        return self._warm

    # ---- planning ----
    def set_params(self, name: str) -> None:
        """The parameter set (``printed`` or ``identified``) the next runs start from."""
        self.run.set_params(name)

    def plan_playback(self, program, **kw):
        """A playback plan for ``program`` on this thread (``trainer.playback.plan_playback`` keywords)."""
        return self.planner.plan_now(program, **kw)

    def request_plan(self, program, with_view: bool = False, **kw):
        """A ``Future`` of the plan, planned in the worker process (see :class:`Planner`)."""
        return self.planner.request(program, with_view=with_view, **kw)

    # ---- programs ----
    def unsaved(self) -> list[ProgramEntry]:
        return self.library.unsaved()

    def save(self, index: int, path) -> str:
        return self.library.save(index, path)

    def open(self, path) -> int:
        return self.library.open(path)

    def discard_unsaved(self) -> None:
        self.library.discard_unsaved()

    def autosave(self) -> list[str]:
        return self.library.autosave()

    # ---- recovery ----
    def recoverable(self) -> list[str]:
        return self.recovery.recoverable()

    def recover(self, path: str) -> int:
        return self.recovery.recover(path)

    def forget_recoverable(self, paths) -> None:
        self.recovery.forget(paths)

    def shutdown(self) -> None:
        """Finish any run (keeping its recording, autosaved), release the simulation and workers."""
        self.run.shutdown()
        self.planner.shutdown()



