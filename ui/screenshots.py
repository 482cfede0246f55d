"""Screenshots of the running window, record mode and playback mode (for the README).

    python -m ui.screenshots [--out docs]

Runs the real application: records the zigzag (at maximum speed), grabs the window mid-zigzag
(``docs/screenshot_record.png``), lets the recording run to the zigzag's end, then previews
(original and retimed joint velocity profiles) and runs a playback of the recording with a
frame change and grabs it mid-playback (``docs/screenshot_playback.png``).
Without a display it starts ``Xvfb`` on a free display number and reruns itself there, so
the 3D view uses OpenGL (Mesa). Prints the longest event-loop stall of each run
(``TR400_PROFILE_STALLS=1``: and where the UI thread was in the longest ones).
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time


def free_display(start: int = 91) -> int:
    for n in range(start, start + 60):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            return n
    raise RuntimeError("no free X display number")


def start_xvfb(size: str = "1600x1000x24"):
    """Start Xvfb on a free display; returns (process, ":N"). Raises FileNotFoundError without Xvfb."""
    exe = shutil.which("Xvfb")
    if exe is None:
        raise FileNotFoundError("Xvfb is not installed (apt-get install xvfb)")
    n = free_display()
    proc = subprocess.Popen([exe, f":{n}", "-screen", "0", size, "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        if os.path.exists(f"/tmp/.X11-unix/X{n}"):
            break
        if proc.poll() is not None:
            raise RuntimeError(f"Xvfb exited with code {proc.returncode}")
        time.sleep(0.05)
    return proc, f":{n}"


def _pump(app, seconds: float) -> None:
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        app.processEvents()
        time.sleep(0.002)


def _run_until(app, win, sim_t: float, timeout_s: float = 60.0) -> None:
    end = time.perf_counter() + timeout_s
    while time.perf_counter() < end:
        app.processEvents()
        m = win.model
        if m.state not in ("running", "starting") or (m.session is not None and m.session.t >= sim_t):
            break
        time.sleep(0.001)


def grab_window(app, win):
    """The window as the screen shows it (X server framebuffer under Xvfb), else ``QWidget.grab``.

    ``QWidget.grab`` of a window holding an OpenGL widget can come out blank for the raster
    widgets under some drivers; the screen's copy is what a person sees.
    """
    from PySide6 import QtGui

    if QtGui.QGuiApplication.platformName() == "xcb":
        win.raise_()
        win.activateWindow()
        app.processEvents()
        pix = app.primaryScreen().grabWindow(int(win.winId()))
        if not pix.isNull() and pix.width() >= win.width() - 2:
            return pix
    return win.grab()


def _wait_for(app, cond, timeout_s: float = 60.0) -> bool:
    end = time.perf_counter() + timeout_s
    while time.perf_counter() < end:
        app.processEvents()
        if cond():
            return True
        time.sleep(0.002)
    return False


def _settle_and_grab(app, win, path: str) -> None:
    """A few frames at real time (so the status bar shows a real-time factor), then the window."""
    win.speed.setCurrentIndex(3)  # 1 × real time
    win._speed_changed(3)
    _pump(app, 0.4)
    win.render()
    _pump(app, 0.3)
    grab_window(app, win).save(path)


def open_window(prefix: str = "tr400-window-"):
    """The application and its main window, shown at 1600 × 1000 with autosave in a new temporary
    folder, after a second of events (shaders, the arm). Returns (app, window, temporary folder)."""
    from trainer.app.model import AppModel

    from .app import make_app
    from .main_window import MainWindow

    app = make_app()
    tmp = tempfile.mkdtemp(prefix=prefix)
    win = MainWindow(AppModel(autosave_dir=os.path.join(tmp, "autosave")))
    win.resize(1600, 1000)
    win.show()
    _pump(app, 1.0)
    return app, win, tmp


def take(out_dir: str, record_s: float = 9.0, playback_fraction: float = 0.55) -> dict:
    """Take both screenshots into ``out_dir``; returns figures (paths, view kind, stall, run facts).

    Record: the zigzag at maximum speed, grabbed mid-run at ``record_s`` simulated seconds;
    the recording then runs to the end of the zigzag (it is not stopped early). Playback: that
    recording, previewed (original and retimed velocity profiles) and run in a changed frame,
    grabbed at ``playback_fraction`` of the playback with the program's ghost line in 3D.
    """
    app, win, tmp = open_window("tr400-shots-")
    win.stall.reset()  # the first frames compile shaders and load the arm: not counted
    from .stall import StallSampler

    sampler = StallSampler(win.stall).start() if os.environ.get("TR400_PROFILE_STALLS") else None
    top = win.speed.count() - 1
    win.speed.setCurrentIndex(top)  # max
    win.record_panel.operator.setCurrentText("zigzag")
    phases = {"record": time.perf_counter()}
    win.start_record()
    _run_until(app, win, record_s)
    os.makedirs(out_dir, exist_ok=True)
    rec = os.path.join(out_dir, "screenshot_record.png")
    _settle_and_grab(app, win, rec)
    out = {"record": rec, "view": win.view3d.kind, "record_grab_t_s": round(win.model.session.t, 2),
           "record_run_max_stall_ms": round(win.stall.max_stall_s * 1e3, 1)}
    win.speed.setCurrentIndex(top)
    _wait_for(app, lambda: win.model.state not in ("running", "starting"), timeout_s=180.0)
    res = win.model.last_result
    out["recording"] = {"state": win.model.state, "sim_time_s": round(win.model.session.t, 2),
                        "operator_duration_s": round(win.model.duration or math.nan, 2),
                        "stop_reason": None if res is None else res.report.get("stop_reason")}
    path = os.path.join(tmp, "zigzag.motion.json")
    phases["save+preview"] = time.perf_counter()
    win.save_program(0, path)
    win._refresh_programs()
    win.tabs.setCurrentIndex(1)
    pp = win.playback_panel
    pp.program.setCurrentIndex(0)
    pp.frame.set_values([0.0, -100.0, 0.0, 0.0, 10.0, 0.0])
    win.speed.setCurrentIndex(top)
    if win.preview_playback() and _wait_for(app, lambda: win._plan is not None or bool(win.shown_messages), 120.0) \
            and win._plan is not None:
        dur = float(getattr(win._plan, "duration", 1.0))
        phases["playback"] = time.perf_counter()
        if win.run_playback() and _wait_for(app, lambda: win.model.mode == "playback" or bool(win.shown_messages)):
            _run_until(app, win, playback_fraction * dur)
            pb = os.path.join(out_dir, "screenshot_playback.png")
            _settle_and_grab(app, win, pb)
            out["playback"] = pb
            out["playback_grab_t_s"] = round(win.model.session.t, 2)
            out["playback_run_max_stall_ms"] = round(win.stall.max_stall_s * 1e3, 1)
            out["plan_duration_s"] = round(dur, 2)
    out["messages"] = [f"{m.title}: {m.text}" for m in win.shown_messages]
    if sampler is not None:
        sampler.stop()
        out["phases"] = {k: round(v, 2) for k, v in phases.items()}
        out["stall_stacks"] = "\n" + sampler.report(6, 3)
    win.model.stop()
    win.model.discard_unsaved()
    win.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs")
    ap.add_argument("--record-seconds", type=float, default=9.0, help="simulated s of the record screenshot")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if not a.child and not os.environ.get("DISPLAY"):
        proc, disp = start_xvfb()
        try:
            env = dict(os.environ, DISPLAY=disp, QT_QPA_PLATFORM="xcb")
            return subprocess.call([sys.executable, "-m", "ui.screenshots", "--child", "--out", a.out,
                                    "--record-seconds", str(a.record_seconds)], env=env)
        finally:
            proc.terminate()
            proc.wait(5)
    os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
    res = take(a.out, a.record_seconds)
    for k, v in res.items():
        print(f"{k}: {v}")
    return 0 if "record" in res else 1


if __name__ == "__main__":
    sys.exit(main())
