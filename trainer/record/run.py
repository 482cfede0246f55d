"""Record mode end to end: operator → session → program file and report.

``record_run`` builds the sensor, the tracking reference, the recorder (with its journal) and
the session from a :class:`trainer.config.Config`, runs it, and saves what was recorded —
also after a protective stop (the recording up to the stop is kept), and after a stop asked
for from outside (``stop``: a signal handler sets it; the run ends after the control step in
progress, so the recording is whole).
"""
from __future__ import annotations

import math
import time

import numpy as np

from robot_models import tr400

from trainer.config import Config
from trainer.errors import ConfigError
from trainer.record.recorder import Recorder
from trainer.record.tracking import SensorTracking
from trainer.engine.session import RunResult, Session


def journal_header(cfg: Config, operator, mode: str, rate_hz: float, name: str) -> dict:
    """The crash journal's header for a recording of ``operator`` (named ``name``): what
    ``recover`` needs to rebuild the program (mode, rate in Hz, the sensor mount, the preset, and
    the gun's process when the operator sprays)."""
    return {"mode": mode, "sample_rate_hz": rate_hz, "sensor_mount": tr400.sensor_mount(cfg.arm).tolist(),
            "operator": name, "preset": cfg.control.preset,
            "process": cfg.paint.process() if getattr(operator, "spray", None) else None}


def make_sensor(cfg: Config, rng):
    from robot_models.sensor import DeviationSensor

    return DeviationSensor.from_params(cfg.sensor, rng)


def build_record_session(cfg: Config, operator, mode: str = "hand-operated", rate_hz: float | None = None,
                         journal=None, faults=(), recording_method: str | None = None, S=None) -> Session:
    if mode not in ("hand-operated", "assisted"):
        raise ConfigError(f"mode must be hand-operated or assisted, got {mode!r}", parameter="mode")
    rate = cfg.sim.record_rate_hz if rate_hz is None else float(rate_hz)
    if not rate > 0 or rate > 1.0 / cfg.sim.dt:
        raise ConfigError(f"rate_hz must be in (0, {1.0 / cfg.sim.dt:.0f}] Hz, got {rate}", parameter="rate_hz")
    rng = np.random.default_rng(cfg.sim.seed + 1)
    sensor = make_sensor(cfg, rng)
    ref = SensorTracking(operator, sensor, cfg.sensor.tracking_inverse,
                         recording_method or cfg.sensor.recording_inverse, S=S,
                         tracking_iterations=cfg.sensor.tracking_iterations,
                         recording_iterations=cfg.sensor.recording_iterations)
    M = tr400.sensor_mount(cfg.arm)
    recorder = Recorder(mode, rate, cfg.arm, M, journal=journal, trigger=getattr(operator, "spray", None))
    return Session(cfg, ref, recorder, faults=faults)


def record_run(cfg: Config, operator, duration: float | None = None, stop=None, observers=(), **kw) -> RunResult:
    """Record ``operator`` for ``duration`` simulated seconds (default: its whole motion).

    stop: an object with ``is_set()`` (e.g. :class:`threading.Event`), checked after every
    control step; when set the run ends there and ``report["interrupted"]`` is True.
    observers: objects with ``attach(session)`` (before the run) and ``finish(result)`` (after
    it), e.g. :class:`trainer.exchange.mcap_log.McapRunLog`."""
    from robot_models.errors import IKError

    try:
        session = build_record_session(cfg, operator, **kw)
    except IKError as exc:  # the start pose is the operator's (or the settings'): bad input, not a failure
        raise ConfigError(f"the operator's first pose cannot be reached by the arm ({exc})") from None
    duration = duration if duration is not None else operator.duration
    for ob in observers:
        ob.attach(session)
    try:
        if stop is None:
            res = session.run(duration)
        else:
            res = _run_until(session, duration, stop)
    finally:
        session.close()
    res.report["tracking_lost"] = res.stop is not None and res.stop.kind == "sensor-range"
    res.report["mode"] = session.recorder.mode
    res.report["operator"] = getattr(operator, "name", "file")
    from trainer.paint.report import paint_record

    paint_record(res, operator, cfg.paint)
    for ob in observers:
        ob.finish(res)
    return res


def _run_until(session: Session, duration: float, stop) -> RunResult:
    """:meth:`Session.run` that also ends when ``stop.is_set()`` (checked every control step)."""
    if duration is None or not math.isfinite(duration) or duration <= 0:
        raise ConfigError("the run needs a positive, finite duration")
    end_steps = int(round(duration / session.dt))
    w0 = time.perf_counter()
    while not stop.is_set() and session.steps < end_steps and session.control_step():
        pass
    session.wall_time += time.perf_counter() - w0
    res = session.result()
    res.report["interrupted"] = bool(stop.is_set())
    return res
