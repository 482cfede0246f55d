"""Run control: what runs, in which mode, at what speed — the application's state machine.

- **runtime**: :meth:`RunControl.tick` advances the current :class:`trainer.engine.session.Session`
  by ``rate × elapsed`` simulated seconds within a wall-time budget (``budget_s``, ≤ 20 ms), the
  way dm_control's viewer runtime does; ``rate = math.inf`` runs flat out within the budget.
  A slow frame never makes the simulation "catch up" by more than :data:`MAX_CATCH_UP_S`.
- **state machine** (:class:`RunState`): ``idle → starting → running ⇄ paused → finished`` (a
  run ends by its duration, by the Stop command or by a protective stop); the mode
  (:class:`RunMode`) is record or playback.
- a finished recording goes into the :class:`trainer.app.library.ProgramLibrary`, its journal
  (:class:`trainer.app.recovery.Recovery`) committed to the autosave in a worker thread.
"""
from __future__ import annotations

import collections
import enum
import math
import time
from dataclasses import dataclass

from trainer.app.gains import apply_gains
from trainer.app.library import ProgramEntry, ProgramLibrary
from trainer.app.messages import Message, explain
from trainer.app.recovery import Recovery
from trainer.config import Config, clone, make_config
from trainer.errors import ConfigError

MAX_CATCH_UP_S = 0.1   # s of wall time one tick may account for (a stalled frame is not caught up)
RTF_WINDOW_S = 1.0     # s of wall time the real-time factor is averaged over
SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, math.inf)  # the speed control's steps (× real time)


class RunState(enum.StrEnum):
    IDLE = "idle"
    STARTING = "starting"
    RUNNING = "running"
    PAUSED = "paused"
    FINISHED = "finished"


class RunMode(enum.StrEnum):
    RECORD = "record"
    PLAYBACK = "playback"


ACTIVE = (RunState.STARTING, RunState.RUNNING, RunState.PAUSED)  # a run that Stop would end


@dataclass
class AppStatus:
    """What the status bar shows: simulated time (s), real-time factor, mode, state, safety."""

    t: float
    real_time_factor: float | None
    mode: RunMode
    state: RunState
    safety_ok: bool
    stop_reason: str | None
    rate: float
    stop: object = None          # the trainer.engine.safety.StopEvent (time_s, reason, kind), or None
    preset: str | None = None    # the controller preset of the run


class RunControl:
    """Starts, paces, pauses and ends runs; ``messages`` collects what the user must be told."""

    def __init__(self, cfg: Config | None, library: ProgramLibrary, recovery: Recovery,
                 budget_s: float = 0.012, clock=time.perf_counter):
        self.cfg = cfg if cfg is not None else make_config()
        if not 0 < budget_s <= 0.02:
            raise ConfigError(f"tick budget must be in (0, 20 ms], got {budget_s}")
        self.library, self.recovery = library, recovery
        self.budget_s = budget_s
        self.clock = clock
        self.rate = 1.0
        self.mode = RunMode.RECORD
        self.state = RunState.IDLE
        self.session = None
        self.operator = None
        self.plan = None
        self.preset: str | None = None
        self.duration: float | None = None
        self.messages: collections.deque[Message] = collections.deque()
        self.last_result = None
        self.robot_theta = None  # where the last run left the robot (θ1…θ5, rad); None: at home
        self.params = "printed"  # the parameter set every run starts from (trainer/parameter_sets)
        self._rtf = collections.deque()
        self._count = 0
        self.max_tick_wall_s = 0.0
        self._executor = None
        self._pending = None

    # ---- settings ----
    def set_rate(self, rate: float) -> None:
        """Speed as a factor of real time (0.1 … ∞); ``math.inf`` is flat out."""
        rate = float(rate)
        if not (rate > 0):
            raise ConfigError(f"speed must be positive, got {rate:g}")
        self.rate = rate

    def set_params(self, name: str) -> None:
        """The parameter set of the next runs: ``printed`` (the dissertation's constants) or
        ``identified`` (fitted to Appendix A4's experiments), as ``--params`` on the command line."""
        from trainer.parameter_sets import overrides as set_overrides

        set_overrides(name)  # an unknown name is refused here, not at the next Start
        self.params = name

    def run_config(self, preset: str | None = None, overrides=()) -> Config:
        from trainer.config import apply_override
        from trainer.parameter_sets import overrides as set_overrides

        cfg = clone(self.cfg)
        for o in set_overrides(self.params):  # none for the printed set
            apply_override(cfg, o)
        if preset is not None:
            if not hasattr(cfg, "control"):
                raise ConfigError("controller presets need the control section (trainer.engine.control)")
            cfg.control.preset = str(preset)
        for a in overrides:
            apply_override(cfg, a)
        return cfg

    # ---- starting runs ----
    def start_record(self, operator, mode: str = "hand-operated", preset: str | None = None,
                     rate_hz: float | None = None, speed: float = 1.0, overrides=(), gains=None,
                     background: bool = False) -> None:
        """Start recording. ``operator``: a built-in name, a file path or an OperatorMotion.

        ``background``: build the session (PyBullet world, controller design: ~0.5 s) in a worker
        thread; the state is ``starting`` until :meth:`tick` picks it up.
        """
        from trainer.record.operators import OperatorMotion, make_operator
        from trainer.record.run import build_record_session, journal_header

        self._end_session()
        op = operator if isinstance(operator, OperatorMotion) else make_operator(str(operator), speed)
        cfg = self.run_config(preset, overrides)
        rate = cfg.sim.record_rate_hz if rate_hz is None else float(rate_hz)
        rec = self.recovery

        def build():
            journal = rec.open_journal(journal_header(cfg, op, mode, rate, getattr(op, "name", "motion")))
            try:
                session = build_record_session(cfg, op, mode=mode, rate_hz=rate_hz, journal=journal)
                if gains:
                    apply_gains(session, gains)
            except BaseException:
                rec.close_journal(remove=True)
                raise
            return session, RunMode.RECORD, op.duration

        self.operator = op
        self.preset = cfg.control.preset if hasattr(cfg, "control") else preset
        self._start(build, background)

    def start_playback(self, plan, preset: str | None = None, overrides=(), background: bool = False) -> None:
        from trainer.playback.run import build_playback_session

        self._end_session()
        cfg = self.run_config(preset, overrides)

        def build():
            session = build_playback_session(cfg, plan)
            dur = getattr(session.reference, "duration", None)
            if dur is None:
                dur = getattr(plan, "duration", None)
            return session, RunMode.PLAYBACK, dur

        self.plan = plan
        self.operator = None
        self.preset = cfg.control.preset if hasattr(cfg, "control") else preset
        self._start(build, background)

    def _start(self, build, background: bool) -> None:
        if not background:
            self._begin(*build())
            return
        self.state = RunState.STARTING
        self._pending = self.worker().submit(_warmed, build)

    def worker(self):
        """The engine's worker thread (session builds, journal commits)."""
        import concurrent.futures

        if self._executor is None:
            self._executor = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="engine")
        return self._executor

    def _poll_pending(self) -> None:
        fut = self._pending
        if fut is None or not fut.done():
            return
        self._pending = None
        try:
            session, mode, duration = fut.result()
        except Exception as exc:
            self.state = RunState.IDLE
            self.messages.append(explain(exc, "starting the run"))
            return
        self._begin(session, mode, duration)

    def _begin(self, session, mode, duration) -> None:
        self.session = session
        self.mode = RunMode(mode)
        self.duration = duration if duration is not None and math.isfinite(duration) else None
        self.state = RunState.RUNNING
        self.last_result = None
        self._rtf.clear()

    def end_at(self, seconds: float) -> None:
        """End the run at ``seconds`` of simulated time (or at its own end, if sooner)."""
        self.duration = min(self.duration if self.duration is not None else math.inf, float(seconds))

    def inject_faults(self, faults) -> None:
        """Faults (``trainer.engine.faults``) for the running session, as a scenario gives them."""
        if self.session is None:
            raise ConfigError("faults need a run: start one first")
        self.session.faults = list(faults)

    # ---- commands ----
    def pause(self) -> None:
        if self.state == RunState.RUNNING:
            self.state = RunState.PAUSED

    def resume(self) -> None:
        if self.state == RunState.PAUSED:
            self.state = RunState.RUNNING
            self._rtf.clear()

    def toggle_pause(self) -> None:
        """Space: pause a running run, resume a paused one."""
        if self.state == RunState.RUNNING:
            self.pause()
        else:
            self.resume()

    def stop(self) -> None:
        """The Stop button: end the run now and keep what it recorded."""
        if self.state == RunState.STARTING:
            self._end_session()
            self.state = RunState.FINISHED
        elif self.state in (RunState.RUNNING, RunState.PAUSED):
            self._finish()

    # ---- the runtime ----
    def tick(self, wall_elapsed: float) -> float:
        """Advance the running session by ``rate × wall_elapsed`` within the budget; simulated s advanced."""
        if self.state == RunState.STARTING:
            self._poll_pending()
            return 0.0
        if self.state != RunState.RUNNING or self.session is None:
            return 0.0
        s = self.session
        w0 = self.clock()
        try:
            adv = s.tick(min(max(wall_elapsed, 0.0), MAX_CATCH_UP_S), rate=self.rate, budget_s=self.budget_s,
                         end_time=self.duration)
        except Exception as exc:  # an engine failure: stop, keep what was recorded, tell the user
            self.messages.append(explain(exc, f"running the {self.mode}"))
            self._finish()
            return 0.0
        w1 = self.clock()
        self.max_tick_wall_s = max(self.max_tick_wall_s, w1 - w0)
        self._rtf.append((w1, s.t))
        while len(self._rtf) > 2 and w1 - self._rtf[0][0] > RTF_WINDOW_S:
            self._rtf.popleft()
        if s.stop is not None:
            self._finish()
        elif self.duration is not None and s.t >= self.duration - 0.5 * s.dt:
            self._finish()
        return adv

    def real_time_factor(self) -> float | None:
        if len(self._rtf) < 2:
            return None
        (w0, t0), (w1, t1) = self._rtf[0], self._rtf[-1]
        return (t1 - t0) / (w1 - w0) if w1 > w0 else None

    def status(self) -> AppStatus:
        s = self.session
        stop = None if s is None else s.stop
        return AppStatus(t=0.0 if s is None else s.t,
                         real_time_factor=self.real_time_factor() if self.state == RunState.RUNNING else None,
                         mode=self.mode, state=self.state, safety_ok=stop is None,
                         stop_reason=None if stop is None else stop.reason, rate=self.rate,
                         stop=stop, preset=self.preset)

    def snapshot(self, seconds: float):
        """Telemetry of the last ``seconds`` (a ``trainer.engine.telemetry.Snapshot``) or None."""
        s = self.session
        if s is None:
            return None
        n = int(math.ceil(seconds / s.cfg.sim.control_period)) + 1
        return s.telemetry.snapshot(last=n)

    def _finish(self) -> None:
        s = self.session
        self.state = RunState.FINISHED
        if s is None:
            return
        self.robot_theta = [float(v) for v in s.joint_state()[0]]  # the next playback's approach starts here
        try:
            res = s.result()
        except Exception as exc:
            self.messages.append(explain(exc, "collecting the run's results"))
            self.recovery.close_journal(remove=False)
            return
        self.last_result = res
        if self.mode == RunMode.RECORD and res.program is not None and len(res.program) > 0:
            self._count += 1
            name = f"recording {self._count} ({getattr(self.operator, 'name', 'motion')}, {res.program.duration:.1f} s)"
            entry = ProgramEntry(name, res.program, report=dict(res.report), preset=self.preset)
            self.library.add(entry)
            try:
                journal, target = self.recovery.take_journal()
                if journal is not None:  # the journal's target is the autosave: commit = save + delete journal
                    entry.autosave_path = target
                    # save + verify + fsync scale with the recording: in the worker, not on the UI thread
                    entry.committing = self.worker().submit(self._commit, journal, res.program)
                else:
                    self.library.autosave_entry(entry)
            except Exception as exc:
                self.recovery.close_journal(remove=False)
                self.messages.append(explain(exc, "autosaving the recording"))
        else:
            self.recovery.close_journal(remove=True)

    def _commit(self, journal, program) -> None:
        """Worker: save the recording to the journal's target (the autosave), delete the journal."""
        try:
            journal.commit(program)
        except Exception as exc:  # the journal is kept for recovery
            try:
                journal.close(final=False)
            except Exception:
                pass
            self.messages.append(explain(exc, "autosaving the recording"))

    def _end_session(self) -> None:
        if self._pending is not None:  # a start still building: wait for it, then drop it
            fut, self._pending = self._pending, None
            try:
                session = fut.result()[0]
                self.session = session
                self.state = RunState.RUNNING
            except Exception:
                self.state = RunState.IDLE
        if self.state in (RunState.RUNNING, RunState.PAUSED):
            self._finish()
        if self.session is not None:
            try:
                self.session.close()
            finally:
                self.session = None
        self.state = RunState.IDLE

    def shutdown(self) -> None:
        """Finish any run (keeping its recording, autosaved) and release the simulation."""
        self._end_session()
        self.library.settle_all()
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
            self._executor = None


def _warmed(build):
    """Build a session in the worker thread and run its first control step there too.

    The first step builds what the engine makes lazily (the valve discretisation's matrix
    exponentials, the sensor inverter's tables); on the UI thread it would freeze the window
    for that long. It is the run's own first step (nothing is skipped or repeated).
    """
    session, mode, duration = build()
    if session.stop is None and (duration is None or session.t < duration):
        session.control_step()
    return session, mode, duration
