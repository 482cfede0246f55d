"""The desktop application's model: what runs, in which mode, at what speed; the program list.

Qt-free (the window only drives it and draws from it), so it is tested without a display:

- **runtime**: :meth:`AppModel.tick` advances the current :class:`trainer.engine.session.Session` by
  ``rate × elapsed`` simulated seconds within a wall-time budget (``budget_s``, ≤ 20 ms), the
  way dm_control's viewer runtime does; ``rate = math.inf`` runs flat out within the budget.
  A slow frame never makes the simulation "catch up" by more than :data:`MAX_CATCH_UP_S`.
- **state machine**: ``idle → running ⇄ paused → finished`` (a run ends by its duration, by
  the Stop command or by a protective stop); the mode is ``"record"`` or ``"playback"``.
- **programs**: recordings and opened files, with a saved/unsaved flag, save/open through
  ``trainer.files.motion_file``, an autosave of every unsaved recording (and a crash journal while
  recording, when ``trainer.files.journal`` is there) in ``autosave_dir``, and recovery of journals
  found at start.
- **messages**: :func:`explain` turns any exception into a title, a sentence of what went
  wrong and one of what to do — the GUI shows these, never a traceback.
"""
from __future__ import annotations

import collections
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from trainer.config import Config, clone, make_config
from trainer.errors import ConfigError, MotionFileError, PlaybackError, TrainerError

MAX_CATCH_UP_S = 0.1   # s of wall time one tick may account for (a stalled frame is not caught up)
RTF_WINDOW_S = 1.0     # s of wall time the real-time factor is averaged over
SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, math.inf)  # the speed control's steps (× real time)


@dataclass
class ProgramEntry:
    """A program in the list: ``name``; ``program`` (MotionProgram); ``path`` once saved/opened."""

    name: str
    program: object
    path: str | None = None
    saved: bool = False
    autosave_path: str | None = None
    report: dict = field(default_factory=dict)
    committing: object = field(default=None, repr=False)  # Future of the journal's commit (autosave)

    def settle(self) -> None:
        """Wait for the journal's commit of this recording (the autosave), if one is running."""
        fut, self.committing = self.committing, None
        if fut is not None:
            fut.result()


@dataclass
class AppStatus:
    """What the status bar shows: simulated time (s), real-time factor, mode, state, safety."""

    t: float
    real_time_factor: float | None
    mode: str
    state: str
    safety_ok: bool
    stop_reason: str | None
    rate: float
    stop: object = None          # the trainer.engine.safety.StopEvent (time_s, reason, kind), or None
    preset: str | None = None    # the controller preset of the run


@dataclass
class Message:
    """A user-facing message: ``title``, what happened (``text``), what to do (``advice``)."""

    title: str
    text: str
    advice: str
    level: str = "error"  # "error" | "warning" | "info"


def explain(exc: BaseException, doing: str = "") -> Message:
    """A :class:`Message` for an exception: never a traceback, always what to do next."""
    what = f"while {doing}: " if doing else ""
    text = f"{what}{exc}" if str(exc) else f"{what}{type(exc).__name__}"
    if isinstance(exc, MotionFileError):
        return Message("Cannot read the motion file", text,
                       "Choose another file, or re-save the program from a recording (File → Save).")
    if isinstance(exc, PlaybackError):
        return Message("Cannot play this program back", text,
                       "Change the frame, the tool or the velocity scale so that the path stays "
                       "within the robot's reach and limits, then preview again.")
    if isinstance(exc, ConfigError):
        return Message("Invalid setting", text, "Correct the value named above and try again.")
    if isinstance(exc, TrainerError):
        return Message("The engine stopped", text, "Check the settings and start again.")
    if isinstance(exc, OSError):
        return Message("File error", text,
                       "Check that the folder exists and is writable, and that the disk is not full.")
    if isinstance(exc, ImportError):
        return Message("A part of the engine is missing", text,
                       "This feature needs an engine module that is not installed or not built yet.")
    return Message("Unexpected error", text,
                   "The run was stopped; your recordings are kept. Start again; if it repeats, "
                   "report the message above.")


def default_autosave_dir() -> str:
    base = os.environ.get("TR400_AUTOSAVE_DIR")
    if base:
        return base
    root = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return os.path.join(root, "tr400-trainer", "autosave")


class AppModel:
    """The application's runtime state machine.

    ``cfg``: base :class:`trainer.config.Config` (copied for each run); ``autosave_dir``: where
    unsaved recordings and journals go; ``clock``: wall clock (s), injectable for tests.
    """

    def __init__(self, cfg: Config | None = None, autosave_dir: str | None = None, budget_s: float = 0.012,
                 clock=time.perf_counter):
        self.cfg = cfg if cfg is not None else make_config()
        self.autosave_dir = autosave_dir or default_autosave_dir()
        if not 0 < budget_s <= 0.02:
            raise ConfigError(f"tick budget must be in (0, 20 ms], got {budget_s}")
        self.budget_s = budget_s
        self.clock = clock
        self.rate = 1.0
        self.mode = "record"
        self.state = "idle"
        self.session = None
        self.operator = None
        self.plan = None
        self.preset: str | None = None
        self.duration: float | None = None
        self.programs: list[ProgramEntry] = []
        self.messages: collections.deque[Message] = collections.deque()
        self.last_result = None
        self._journal = None
        self._journal_target: str | None = None
        self._rtf = collections.deque()
        self._count = 0
        self.max_tick_wall_s = 0.0
        self._executor = None
        self._planner = None
        self._pending = None

    # ---- settings ----
    def set_rate(self, rate: float) -> None:
        """Speed as a factor of real time (0.1 … ∞); ``math.inf`` is flat out."""
        rate = float(rate)
        if not (rate > 0):
            raise ConfigError(f"speed must be positive, got {rate}")
        self.rate = rate

    def run_config(self, preset: str | None = None, overrides=()) -> Config:
        cfg = clone(self.cfg)
        if preset is not None:
            if not hasattr(cfg, "control"):
                raise ConfigError("controller presets need the control section (trainer.engine.control)")
            cfg.control.preset = str(preset)
        from trainer.config import apply_override

        for a in overrides:
            apply_override(cfg, a)
        return cfg

    # ---- starting runs ----
    def start_record(self, operator, mode: str = "hand-operated", preset: str | None = None,
                     rate_hz: float | None = None, speed: float = 1.0, overrides=(), gains=None,
                     background: bool = False) -> None:
        """Start recording. ``operator``: a built-in name, a file path or an OperatorMotion.

        ``background``: build the session (PyBullet world, controller design: ~0.5 s) in a worker
        thread; the state is ``"starting"`` until :meth:`tick` picks it up.
        """
        from trainer.record.operators import OperatorMotion, make_operator
        from trainer.record.run import build_record_session

        self._end_session()
        op = operator if isinstance(operator, OperatorMotion) else make_operator(str(operator), speed)
        cfg = self.run_config(preset, overrides)
        rate = cfg.sim.record_rate_hz if rate_hz is None else float(rate_hz)

        def build():
            journal = self._open_journal({"mode": mode, "sample_rate_hz": rate,
                                          "sensor_mount": _sensor_mount(cfg).tolist(),
                                          "operator": getattr(op, "name", "motion")})
            try:
                session = build_record_session(cfg, op, mode=mode, rate_hz=rate_hz, journal=journal)
                if gains:
                    apply_gains(session, gains)
            except BaseException:
                self._close_journal(remove=True)
                raise
            return session, "record", op.duration

        self.operator = op
        self.preset = cfg.control.preset if hasattr(cfg, "control") else preset
        self._start(build, background)

    def _start(self, build, background: bool) -> None:
        if not background:
            self._begin(*build())
            return
        self.state = "starting"
        self._pending = self._worker().submit(_warmed, build)

    def _worker(self):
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
            self.state = "idle"
            self.messages.append(explain(exc, "starting the run"))
            return
        self._begin(session, mode, duration)

    def plan_playback(self, program, **kw):
        """A playback plan for ``program`` (``trainer.playback.plan_playback`` keywords)."""
        from trainer.playback import plan_playback

        kw.setdefault("arm", self.cfg.arm)
        if hasattr(self.cfg, "hydraulics"):
            kw.setdefault("hydraulics", self.cfg.hydraulics)
        return plan_playback(program, **kw)

    def request_plan(self, program, with_view: bool = False, **kw):
        """Plan in a worker *process* (planning takes seconds, and toppra's solver holds the GIL,
        so a thread would stall the UI); returns a ``concurrent.futures.Future`` of the plan,
        or with ``with_view`` of ``(plan, PlanView)`` — what the window shows of it, computed
        in the worker too (the ghost line's forward kinematics per sample took ~1 s of the UI
        thread on a loaded machine).

        The window polls it; the UI thread never waits for toppra.
        """
        import concurrent.futures
        import multiprocessing

        from concurrent.futures.process import BrokenProcessPool

        kw.setdefault("arm", self.cfg.arm)
        if hasattr(self.cfg, "hydraulics"):
            kw.setdefault("hydraulics", self.cfg.hydraulics)
        fn = _plan_with_view if with_view else _plan
        for _attempt in range(2):
            if self._planner is None or getattr(self._planner, "_broken", False):
                # a pool whose worker died (a crash, a kill) refuses every later job: replace it
                if self._planner is not None:
                    self._planner.shutdown(wait=False, cancel_futures=True)
                self._planner = concurrent.futures.ProcessPoolExecutor(
                    max_workers=1, mp_context=multiprocessing.get_context("spawn"))
            try:
                return self._planner.submit(fn, program, kw)
            except BrokenProcessPool:
                self._planner = None
        raise TrainerError("the playback planner process cannot be started")

    def start_playback(self, plan, preset: str | None = None, overrides=(), background: bool = False) -> None:
        from trainer.playback.run import build_playback_session

        self._end_session()
        cfg = self.run_config(preset, overrides)

        def build():
            session = build_playback_session(cfg, plan)
            dur = getattr(session.reference, "duration", None)
            if dur is None:
                dur = getattr(plan, "duration", None)
            return session, "playback", dur

        self.plan = plan
        self.operator = None
        self.preset = cfg.control.preset if hasattr(cfg, "control") else preset
        self._start(build, background)

    def _begin(self, session, mode: str, duration) -> None:
        self.session = session
        self.mode = mode
        self.duration = duration if duration is not None and math.isfinite(duration) else None
        self.state = "running"
        self.last_result = None
        self._rtf.clear()

    # ---- commands ----
    def pause(self) -> None:
        if self.state == "running":
            self.state = "paused"

    def resume(self) -> None:
        if self.state == "paused":
            self.state = "running"
            self._rtf.clear()

    def stop(self) -> None:
        """The Stop button: end the run now and keep what it recorded."""
        if self.state in ("running", "paused"):
            self._finish()

    # ---- the runtime ----
    def tick(self, wall_elapsed: float) -> float:
        """Advance the running session by ``rate × wall_elapsed`` within the budget; simulated s advanced."""
        if self.state == "starting":
            self._poll_pending()
            return 0.0
        if self.state != "running" or self.session is None:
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
            st = s.stop
            self.messages.append(Message("Protective stop", f"at t = {st.time_s:.3f} s: {st.reason}",
                                         "The robot is held. What was recorded up to the stop is kept in the "
                                         "program list; start a new run when ready.", "warning"))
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
        return AppStatus(t=0.0 if s is None else s.t, real_time_factor=self.real_time_factor() if self.state == "running" else None,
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
        self.state = "finished"
        if s is None:
            return
        try:
            res = s.result()
        except Exception as exc:
            self.messages.append(explain(exc, "collecting the run's results"))
            self._close_journal(remove=False)
            return
        self.last_result = res
        if self.mode == "record" and res.program is not None and len(res.program) > 0:
            self._count += 1
            name = f"recording {self._count} ({getattr(self.operator, 'name', 'motion')}, {res.program.duration:.1f} s)"
            entry = ProgramEntry(name, res.program, report=dict(res.report))
            self.programs.append(entry)
            try:
                if self._journal is not None:  # the journal's target is the autosave: commit = save + delete journal
                    entry.autosave_path = self._journal_target
                    journal, self._journal, self._journal_target = self._journal, None, None
                    # save + verify + fsync take ~0.1 s per 15 s recorded: in the worker, not on the UI thread
                    entry.committing = self._worker().submit(self._commit, journal, res.program)
                else:
                    self._autosave_entry(entry)
            except Exception as exc:
                self._close_journal(remove=False)
                self.messages.append(explain(exc, "autosaving the recording"))
        else:
            self._close_journal(remove=True)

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

    def _settle_all(self) -> None:
        for e in self.programs:
            e.settle()

    def _end_session(self) -> None:
        if self._pending is not None:  # a start still building: wait for it, then drop it
            fut, self._pending = self._pending, None
            try:
                session = fut.result()[0]
                self.session = session
                self.state = "running"
            except Exception:
                self.state = "idle"
        if self.state in ("running", "paused"):
            self._finish()
        if self.session is not None:
            try:
                self.session.close()
            finally:
                self.session = None
        self.state = "idle"

    def shutdown(self) -> None:
        """Finish any run (keeping its recording, autosaved) and release the simulation."""
        self._end_session()
        self._settle_all()
        for name in ("_executor", "_planner"):
            ex = getattr(self, name)
            if ex is not None:
                ex.shutdown(wait=False, cancel_futures=True)
                setattr(self, name, None)

    # ---- programs and files ----
    def unsaved(self) -> list[ProgramEntry]:
        return [e for e in self.programs if not e.saved]

    def save(self, index: int, path) -> str:
        from trainer.files.motion_file import save_program

        path = str(path)
        if not path.endswith(".json"):
            path += ".motion.json"
        e = self.programs[index]
        e.settle()
        save_program(e.program, path)
        e.path, e.saved = path, True
        e.name = Path(path).name
        self._remove_autosave(e)
        return path

    def open(self, path) -> int:
        from trainer.files.motion_file import load_program

        program = load_program(path)
        self.programs.append(ProgramEntry(Path(path).name, program, path=str(path), saved=True))
        return len(self.programs) - 1

    def discard_unsaved(self) -> None:
        """The person chose not to keep the unsaved recordings: drop them and their autosaves."""
        for e in self.unsaved():
            e.settle()
            self._remove_autosave(e)
        self.programs = [e for e in self.programs if e.saved]

    def autosave(self) -> list[str]:
        """Write every unsaved program to the autosave folder; returns the paths."""
        return [self._autosave_entry(e) for e in self.unsaved()]

    def _autosave_entry(self, e: ProgramEntry) -> str:
        from trainer.files.motion_file import save_program

        e.settle()
        if e.autosave_path is not None and os.path.exists(e.autosave_path):
            return e.autosave_path  # a program does not change once recorded: written once is enough
        if e.autosave_path is None:
            os.makedirs(self.autosave_dir, exist_ok=True)
            e.autosave_path = self._new_autosave_path()
        save_program(e.program, e.autosave_path)
        return e.autosave_path

    def _new_autosave_path(self) -> str:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        k = 0
        while True:
            p = os.path.join(self.autosave_dir, f"autosave-{stamp}-{k}.motion.json")
            if not os.path.exists(p) and not os.path.exists(p + ".journal"):
                return p
            k += 1

    @staticmethod
    def _remove_autosave(e: ProgramEntry) -> None:
        if e.autosave_path and os.path.exists(e.autosave_path):
            os.remove(e.autosave_path)
        e.autosave_path = None

    # ---- journals (crash safety while recording) ----
    def _open_journal(self, header: dict):
        try:
            from trainer.files.journal import JournalWriter
        except ImportError:
            return None
        os.makedirs(self.autosave_dir, exist_ok=True)
        self._journal_target = self._new_autosave_path()
        self._journal = _JournalOffThread(JournalWriter(self._journal_target, header))
        return self._journal

    def _close_journal(self, remove: bool) -> None:
        """Close the journal; ``remove``: nothing worth keeping was recorded (else keep it to recover)."""
        j = self._journal
        self._journal = None
        if j is None:
            return
        try:
            j.close(final=False)
        finally:
            if remove and os.path.exists(j.path):
                os.remove(j.path)
            self._journal_target = None

    def recoverable(self) -> list[str]:
        """Journals and autosaves left in the autosave folder (a crash, or a close without saving)."""
        d = Path(self.autosave_dir)
        if not d.is_dir():
            return []
        live = {self._journal_target, None if self._journal_target is None else self._journal_target + ".journal"}
        live |= {e.autosave_path for e in self.programs}
        live |= {e.autosave_path + ".journal" for e in self.programs if e.committing is not None and e.autosave_path}
        found = [str(p) for p in list(d.glob("*.journal")) + list(d.glob("autosave-*.motion.json"))]
        return sorted(p for p in found if p not in live)

    def recover(self, path: str) -> int:
        """Bring a journal or an autosave back into the program list (unsaved); returns its index."""
        if path.endswith(".journal"):
            from trainer.files.journal import recover_journal

            program = recover_journal(path)
            program = getattr(program, "program", program)
            name = f"recovered {Path(path).stem}"
        else:
            from trainer.files.motion_file import load_program

            program = load_program(path)
            name = f"recovered {Path(path).name}"
        e = ProgramEntry(name, program, saved=False)
        self.programs.append(e)
        self._autosave_entry(e)
        if os.path.exists(path) and path != e.autosave_path:
            os.remove(path)
        return len(self.programs) - 1

    def forget_recoverable(self, paths) -> None:
        for p in paths:
            if os.path.exists(p):
                os.remove(p)


class _JournalOffThread:
    """A :class:`trainer.files.journal.JournalWriter` fed from its own thread.

    The session runs on the UI thread (in :meth:`AppModel.tick` slices) and the writer's
    ``append`` flushes and fsyncs the journal there when its deadline has passed (~20 ms, more
    on a busy disk: a stall of the window). Here ``append`` only queues the sample; a thread
    hands it to the writer, so the flush and the fsync happen off the UI thread. Samples wait
    in the queue for microseconds, so the writer's crash guarantee is unchanged. A sample the
    writer refused raises its MotionFileError at the next ``append`` (or at ``flush``/``commit``/
    ``close``), as the writer itself does for write errors.
    """

    def __init__(self, writer):
        import queue
        import threading

        self.writer = writer
        self.path = writer.path
        self.target = writer.target
        self._q = queue.SimpleQueue()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=f"journal feed {writer.path.name}", daemon=True)
        self._thread.start()

    @property
    def samples(self) -> int:
        return self.writer.samples

    def append(self, t, position, quaternion, joints=None) -> None:
        if self._error is not None:
            raise self._error
        self._q.put((t, list(position), list(quaternion), None if joints is None else list(joints)))

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            if hasattr(item, "set"):  # a barrier: everything before it is with the writer
                item.set()
                continue
            if self._error is None:
                try:
                    self.writer.append(*item)
                except Exception as exc:  # kept for the appending side
                    self._error = exc

    def _drain(self) -> None:
        if self._thread.is_alive():
            self._q.put(None)
            self._thread.join()
        if self._error is not None:
            raise self._error

    def flush(self) -> None:
        """Hand every queued sample to the writer, then flush and fsync it."""
        import threading

        if self._thread.is_alive():
            done = threading.Event()
            self._q.put(done)
            done.wait()
        if self._error is not None:
            raise self._error
        self.writer.flush()

    def commit(self, program) -> None:
        self._drain()
        self.writer.commit(program)

    def close(self, final: bool = True) -> None:
        try:
            self._drain()
        finally:
            self.writer.close(final=final)


def _warmed(build):
    """Build a session in the worker thread and run its first control step there too.

    The first step builds what the engine makes lazily (the valve discretisation's matrix
    exponentials, the sensor inverter's tables: ~0.2 s); on the UI thread it would freeze the
    window for that long. It is the run's own first step (nothing is skipped or repeated).
    """
    session, mode, duration = build()
    if session.stop is None and (duration is None or session.t < duration):
        session.control_step()
    return session, mode, duration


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


def _sensor_mount(cfg: Config):
    from robot_models import tr400

    return tr400.sensor_mount(cfg.arm)


#: The editable gains of each controller kind (``trainer.engine.control.ServoGains``), with units.
GAIN_FIELDS = {
    "table": (("cp", "1/rad"), ("cd", "1/rad"), ("ct", "1/Pa"), ("ci", "1/rad")),
    "scaled": (("kp", "1/s"), ("Ti", "s")),
    "fb": (("kp", "1/s"), ("Ti", "s"), ("g_tau", "1/(N m)"), ("g_v", "s/rad")),
}


def preset_gain_table(cfg: Config, preset: str) -> list[dict]:
    """The five servos' editable gains of ``preset`` for the configuration's models.

    One dict per servo: ``kind`` and the fields of :data:`GAIN_FIELDS` (Ti = inf for P).
    """
    from trainer.engine.control import preset_gains

    rows = []
    for g in preset_gains(str(preset), cfg.hydraulics, cfg.arm):
        row = {"kind": g.kind}
        for name, _unit in GAIN_FIELDS[g.kind]:
            row[name] = float(getattr(g, name))
        rows.append(row)
    return rows


def apply_gains(session, gains) -> None:
    """Edited gains onto a session's controller: ``gains`` is a list of 5 dicts (see
    :func:`preset_gain_table`) or a dict ``{servo index: {field: value}}``."""
    import dataclasses

    items = enumerate(gains) if isinstance(gains, (list, tuple)) else gains.items()
    ctrl = session.ctrl
    for j, changes in items:
        g = ctrl.gains[int(j)]
        allowed = {n for n, _ in GAIN_FIELDS[g.kind]}
        upd = {}
        for k, v in changes.items():
            if k == "kind":
                continue
            if k not in allowed:
                raise ConfigError(f"servo {int(j) + 1}: gain {k!r} does not apply to a {g.kind!r} controller")
            v = float(v)
            if not (v >= 0) or (k != "Ti" and not math.isfinite(v)) or (k == "Ti" and v <= 0):
                raise ConfigError(f"servo {int(j) + 1}: gain {k} = {v} must be non-negative and finite "
                                  f"(Ti positive, inf for P)")
            upd[k] = v
        ctrl.gains[int(j)] = dataclasses.replace(g, **upd)
