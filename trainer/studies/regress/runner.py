"""One scenario run, in whatever process an executor hands it to: ``execute(payload) -> dict``.

The payload and the answer are plain JSON-able dicts (they cross process and machine
boundaries: a local process pool or Dask workers). ``execute`` never raises for a failing
run: a bad configuration or an engine error comes back as ``{"status": "error", ...}``; only
the death of the worker process itself (a signal, a crash in C) is left to the executor.

Payload::

    {"spec": Scenario.spec,          # see trainer.studies.regress.scenario
     "overrides": ["path=value"],    # applied after the scenario's own, to every run
     "seed": int | None,             # overrides sim.seed
     "program_text": str | None,     # for a playback of another scenario's recording
     "want_program": bool}           # return the recorded program as motion-file text

Answer: ``{"status": "ok" | "error", "report": {...}, "program_text": str | None,
"error": str | None, "wall_s": float, "pid": int}``. The report has the engine's metrics
(SI units) with non-finite numbers as None; :data:`TIMING_KEYS` are the ones that depend on
the machine and are left out of result tables.
"""
from __future__ import annotations

import math
import os
import tempfile
import time
import traceback

#: Report keys measured in wall-clock time (they differ between runs of the same seed).
TIMING_KEYS = frozenset({"wall_time_s", "real_time_factor", "retime_wall_s", "plan_wall_s", "wall_s"})


def _clean(v):
    """JSON-able copy: numpy scalars/arrays to Python, non-finite floats to None."""
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if np is not None and isinstance(v, np.ndarray):
        return _clean(v.tolist())
    if np is not None and isinstance(v, (np.floating, np.integer, np.bool_)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


def build_config(spec: dict, overrides=(), seed: int | None = None):
    """The run's Config: scenario preset, scenario ``set``, then ``overrides``, then ``seed``."""
    from trainer.config import apply_override, make_config

    cfg = make_config()
    pre = [f"control.preset={spec['preset']}"] if spec.get("preset") is not None else []
    for a in pre + list(spec.get("set", [])) + list(overrides or ()):
        apply_override(cfg, a)
    from trainer.config import apply_override

    if spec.get("seed") is not None:
        apply_override(cfg, f"sim.seed={int(spec['seed'])}")  # (validated: seed >= 0)
    if seed is not None:
        apply_override(cfg, f"sim.seed={int(seed)}")
    return cfg


def _record(cfg, spec: dict, want_program: bool):
    from trainer.engine.faults import parse_fault
    from trainer.files.motion_file import dumps_program
    from trainer.record.operators import make_operator
    from trainer.record.run import record_run

    r = spec.get("record", {})
    op = make_operator(r.get("operator", "zigzag"), float(r.get("speed", 1.0)))
    res = record_run(cfg, op, duration=spec.get("duration"), mode=r.get("mode", "hand-operated"),
                     rate_hz=r.get("rate_hz"), faults=[parse_fault(f) for f in spec.get("faults", [])])
    inner = getattr(op, "inner", op)
    if getattr(inner, "speed", None) is not None:  # path speed of the built-in strokes, m/s
        res.report["operator_speed_mps"] = float(inner.speed) * float(getattr(op, "factor", 1.0))
    text = dumps_program(res.program) if want_program and res.program is not None and len(res.program) else None
    return res.report, text, res


def _program(spec: dict, program_text: str | None, tmp: str):
    """The program to play: another scenario's recording (through a file in ``tmp``), a file, or
    a synthetic zigzag written to ``tmp`` and read back — always through the motion-file loader."""
    from trainer.errors import ConfigError
    from trainer.files.motion_file import load_program, save_program

    prog = spec["playback"]["program"]
    if "file" in prog:
        return load_program(prog["file"])
    path = os.path.join(tmp, "program.motion.json")
    if "scenario" in prog:
        if not program_text:
            raise ConfigError(f"scenario {prog['scenario']!r} recorded no program to play back")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(program_text)
    else:
        from trainer.playback.synthetic import zigzag_program

        save_program(zigzag_program(**prog["synthetic"]), path)
    return load_program(path)


def _playback(cfg, spec: dict, program_text: str | None):
    from trainer.engine.faults import parse_fault
    from trainer.playback import frame_from_flag, plan_playback, tool_from_flag
    from trainer.playback.run import playback_run

    pb = spec["playback"]
    with tempfile.TemporaryDirectory(prefix="tr400-regress-") as tmp:
        program = _program(spec, program_text, tmp)
    B = frame_from_flag(pb["frame"]) if pb.get("frame") else None
    F = tool_from_flag(pb["tool"]) if pb.get("tool") else None
    plan = plan_playback(program, frame=B, tool=F, timing=pb.get("timing", "optimal"),
                         velocity_scale=float(pb.get("velocity_scale", 1.0)),
                         time_factor=float(pb.get("time_factor", 1.0)), arm=cfg.arm, hydraulics=cfg.hydraulics)
    res = playback_run(cfg, plan, faults=[parse_fault(f) for f in spec.get("faults", [])])
    res.report["program_samples"] = len(program)
    from trainer.paint.report import paint_playback

    res.report.update(paint_playback(plan, program, res, cfg.paint))
    return res.report, None, res


def _step(cfg, spec: dict):
    from trainer.studies.step import run_step

    st = spec.get("step", {})
    w0 = time.perf_counter()
    res = run_step(cfg, servo=int(st.get("servo", 3)), size=float(st.get("size_mm", 10.0)) * 1e-3,
                   preset=cfg.control.preset, duration=float(spec.get("duration") or 1.0))
    rep = res.report()
    rep.update({"stop_reason": res.stopped, "sim_time_s": float(res.t[-1]) if len(res.t) else 0.0,
                "wall_time_s": time.perf_counter() - w0})
    return rep, None, res


def run_spec(spec: dict, overrides=(), seed: int | None = None, program_text: str | None = None,
             want_program: bool = False):
    """Run one scenario spec in this process: ``(report, program_text, engine result)``.

    Raises the engine's errors (ConfigError, PlaybackError, ...) for the caller to report.
    """
    cfg = build_config(spec, overrides, seed)
    mode = spec["mode"]
    if mode == "record":
        rep, text, res = _record(cfg, spec, want_program)
    elif mode == "playback":
        rep, text, res = _playback(cfg, spec, program_text)
    else:
        rep, text, res = _step(cfg, spec)
    rep = dict(rep)
    rep.setdefault("preset", cfg.control.preset)
    rep["seed"] = cfg.sim.seed
    return rep, text, res


def execute(payload: dict) -> dict:
    """Worker entry point (picklable, top level): run ``payload`` and answer (module docstring)."""
    w0 = time.perf_counter()
    spec = payload["spec"]
    try:
        rep, text, _ = run_spec(spec, payload.get("overrides", ()), payload.get("seed"),
                                payload.get("program_text"), bool(payload.get("want_program")))
        return {"status": "ok", "report": _clean(rep), "program_text": text, "error": None,
                "wall_s": time.perf_counter() - w0, "pid": os.getpid()}
    except Exception as exc:  # noqa: BLE001 - a failing run is a result, not a crash of the suite
        from trainer.errors import TrainerError

        msg = str(exc) if isinstance(exc, TrainerError) else \
            f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}"
        return {"status": "error", "report": {}, "program_text": None, "error": msg,
                "wall_s": time.perf_counter() - w0, "pid": os.getpid()}
