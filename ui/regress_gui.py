"""``regress --gui-offscreen``: the suite's scenarios once more, through the application's window.

``main.py`` registers :func:`run` with :mod:`trainer.studies.regress.hooks` when the flag is given (the
engine never imports ``ui``). Each record or playback scenario runs in a fresh
:class:`ui.main_window.MainWindow` on its own :class:`trainer.app.model.AppModel`, flat out
(``QT_QPA_PLATFORM=offscreen``, the software 3D view), driven by the same ``AppModel.tick`` the
window's timer calls; then the window and its live plots are saved as
``OUT/<scenario>.window.png`` and ``OUT/<scenario>.plots.png``. The step experiment has no
window (it is a headless experiment) and is skipped. The figures of the window's run are
compared with the headless run's report (same engine, same seed: they should agree).
"""
from __future__ import annotations

import math
import os
import tempfile
import time

#: Report keys compared between the window's run and the headless run.
COMPARED = ("max_radial_deviation_m", "tool_path_error_rms_m", "samples", "stop_reason")


def _program(sc, out_dir):
    from trainer.files.motion_file import load_program
    from trainer.playback.synthetic import zigzag_program

    prog = sc.spec["playback"]["program"]
    if "file" in prog:
        return load_program(prog["file"])
    if "scenario" in prog:
        return load_program(os.path.join(out_dir, f"{prog['scenario']}.motion.json"))
    return zigzag_program(**prog["synthetic"])


def _start(model, sc, out_dir) -> None:
    from trainer.engine.faults import parse_fault
    from trainer.playback import frame_from_flag, tool_from_flag

    spec = sc.spec
    if sc.mode == "record":
        r = spec.get("record", {})
        model.start_record(r.get("operator", "zigzag"), mode=r.get("mode", "hand-operated"),
                           rate_hz=r.get("rate_hz"), speed=float(r.get("speed", 1.0)))
        if spec.get("duration"):
            model.end_at(float(spec["duration"]))
    else:
        pb = spec["playback"]
        plan = model.plan_playback(_program(sc, out_dir),
                                   frame=frame_from_flag(pb["frame"]) if pb.get("frame") else None,
                                   tool=tool_from_flag(pb["tool"]) if pb.get("tool") else None,
                                   timing=pb.get("timing", "optimal"),
                                   velocity_scale=float(pb.get("velocity_scale", 1.0)),
                                   time_factor=float(pb.get("time_factor", 1.0)))
        model.start_playback(plan)
    if spec.get("faults") and model.session is not None:
        model.inject_faults([parse_fault(f) for f in spec["faults"]])


def run(scenarios, out_dir: str, overrides=(), seed=None, reports: dict | None = None,
        timeout_s: float = 120.0) -> list[str]:
    """Run ``scenarios`` through the window; returns the PNG paths written to ``out_dir``."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from trainer.app.model import AppModel
    from trainer.studies.regress.runner import build_config

    from .app import make_app
    from .main_window import MainWindow

    app = make_app()
    pngs: list[str] = []
    autosave = tempfile.mkdtemp(prefix="tr400-regress-gui-")
    for sc in scenarios:
        if sc.mode == "step":
            print(f"  gui {sc.name}: skipped (the step experiment has no window)")
            continue
        model = AppModel(cfg=build_config(sc.spec, overrides, seed), autosave_dir=autosave)
        win = MainWindow(model, prefer_opengl=False)
        win.resize(1400, 900)
        win.show()
        app.processEvents()
        try:
            model.set_rate(math.inf)
            _start(model, sc, out_dir)
            end = time.perf_counter() + timeout_s
            last = 0.0
            while model.state in ("running", "starting") and time.perf_counter() < end:
                model.tick(0.05)
                if time.perf_counter() - last > 0.25:
                    win.render()
                    app.processEvents()
                    last = time.perf_counter()
            win.render()
            app.processEvents()
            for part, widget in (("window", win), ("plots", win.plot_dock)):
                path = os.path.join(out_dir, f"{sc.name}.{part}.png")
                widget.grab().save(path)
                pngs.append(path)
            rep = model.last_result.report if model.last_result is not None else {}
            head = (reports or {}).get(sc.name, {})
            keys = [k for k in COMPARED if k in head and k in rep]
            same = all(rep[k] == head[k] for k in keys)
            print(f"  gui {sc.name}: {model.state}, t = {model.session.t if model.session else 0:.2f} s"
                  + (f", {', '.join(keys)} {'equal to' if same else 'DIFFER from'} the headless run" if keys else ""))
        finally:
            model.discard_unsaved()
            model.shutdown()
            win.close()
            win.deleteLater()
            app.processEvents()
    return pngs
