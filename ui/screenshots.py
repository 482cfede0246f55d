"""Screenshots of the running window in every state, at several sizes (for the README).

    python -m ui.screenshots [--out docs] [--size 1024x700 --size 1920x1080]

Runs the real application at each size: records the zigzag (at maximum speed) and grabs it
mid-run (the coat growing on the panel: also ``coat_recording``) and finished (``coat_recorded``), a refused preview
(unreachable samples red), a playback in a changed frame mid-run and finished (``coat_played``:
the robot's coat on the panel moved with the frame; ``coat_difference``: the Coat tab's
difference map), the Analysis tab and a protective stop; ``docs/screenshot_<state>_<W>x<H>.png``.
Without a display it starts ``Xvfb`` on a free display number and reruns itself there, so
the 3D view uses OpenGL (Mesa). Prints the longest event-loop stall of each run
(``TR400_PROFILE_STALLS=1``: and where the UI thread was in the longest ones).
"""
from __future__ import annotations

import argparse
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


def open_window(prefix: str = "tr400-window-", size=(1600, 1000)):
    """The application and its main window, shown at ``size`` with autosave and settings in a new
    temporary folder, after a second of events (shaders, the arm). Returns (app, window, folder)."""
    from trainer.app.model import AppModel

    from .app import make_app
    from .main_window import MainWindow

    from PySide6 import QtCore

    app = make_app()
    tmp = tempfile.mkdtemp(prefix=prefix)
    settings = QtCore.QSettings(os.path.join(tmp, "gui.ini"), QtCore.QSettings.IniFormat)
    win = MainWindow(AppModel(autosave_dir=os.path.join(tmp, "autosave")), settings=settings)
    win.resize(*size)
    win.show()
    _pump(app, 1.0)
    return app, win, tmp


def _shot(app, win, out_dir: str, name: str, out: dict) -> None:
    w, h = win.width(), win.height()
    path = os.path.join(out_dir, f"screenshot_{name}_{w}x{h}.png")
    win.render()
    _pump(app, 0.3)
    grab_window(app, win).save(path)
    out.setdefault("shots", []).append(path)


def take(out_dir: str, record_s: float = 6.0, playback_fraction: float = 0.55, size=(1600, 1000)) -> dict:
    """Screenshots of every state into ``out_dir`` at ``size``; returns figures (paths, stalls).

    Record (the zigzag, grabbed mid-run at ``record_s`` simulated seconds; below 1280 px also
    the plots' own tab), a refused preview (dz = 1000 mm: the unreachable samples red), a
    playback in a changed frame (grabbed at ``playback_fraction`` of it, the ghost line in 3D),
    the Analysis tab, and a protective stop (preset 1 loses the zigzag) with its banner.
    """
    app, win, tmp = open_window("tr400-shots-", size)
    os.makedirs(out_dir, exist_ok=True)
    out = {"view": win.view3d.kind}
    win.stall.reset()  # the first frames compile shaders and load the arm: not counted
    _shoot_recording(app, win, out_dir, out, record_s)
    _shoot_refused(app, win, out_dir, out)
    _shoot_playback(app, win, out_dir, out, playback_fraction)
    # 4. the analysis tab
    win.centre_tabs.setCurrentWidget(win.analysis_tab)
    _pump(app, 0.3)
    win.analysis_tab.wait()
    _pump(app, 0.3)
    _shot(app, win, out_dir, "analysis", out)
    win.centre_tabs.setCurrentIndex(0)
    _pad_and_jog(app, win, out_dir, out)
    _shoot_stop(app, win, out_dir, out)
    out["messages"] = [f"{m.title}: {m.text}" for m in win.shown_messages]
    win.model.stop()
    win.model.discard_unsaved()
    win.close()
    return out


def _shoot_recording(app, win, out_dir: str, out: dict, record_s: float) -> None:
    """1. The zigzag recorded at maximum speed: grabbed at ``record_s`` simulated seconds (below
    1280 px also the plots' tab) and finished, its coat on the panel."""
    top = win.speed.count() - 1
    win.speed.setCurrentIndex(top)  # max
    win.record_panel.operator.setCurrentText("zigzag")
    win.start_record()
    _run_until(app, win, record_s)
    win.speed.setCurrentIndex(3)  # 1 × real time: the status bar shows a real-time factor
    _pump(app, 0.5)
    _shot(app, win, out_dir, "record", out)
    _shot(app, win, out_dir, "coat_recording", out)  # the same moment, under the coat's name
    if win.narrow:
        win.centre_tabs.setCurrentIndex(1)
        _pump(app, 0.3)
        _shot(app, win, out_dir, "plots", out)
        win.centre_tabs.setCurrentIndex(0)
    out["record_run_max_stall_ms"] = round(win.stall.max_stall_s * 1e3, 1)
    win.speed.setCurrentIndex(top)
    _run_until(app, win, 1e9, 120.0)  # the whole zigzag: its finished coat on the panel
    _wait_for(app, lambda: win.coat_tab._shown not in (None, "none") and win.coat_tab._shown[0] != "live", 30.0)
    _shot(app, win, out_dir, "coat_recorded", out)
    win.model.stop()
    _pump(app, 0.2)


def _shoot_refused(app, win, out_dir: str, out: dict) -> None:
    """2. A preview refused: the frame moved 1000 mm along z, the unreachable samples red."""
    win.tabs.setCurrentIndex(1)
    win.playback_panel.frame.set_values([0.0, 0.0, 1000.0, 0.0, 0.0, 0.0])
    if win.preview_playback():
        _wait_for(app, lambda: win._plan_future is None, 120.0)
        _shot(app, win, out_dir, "refused", out)


def _shoot_playback(app, win, out_dir: str, out: dict, playback_fraction: float) -> None:
    """3. A playback in a changed frame: grabbed at ``playback_fraction`` of it, then finished
    (its coat, and the Coat tab's difference against the taught one)."""
    top = win.speed.count() - 1
    win.playback_panel.frame.set_values([0.0, -100.0, 0.0, 0.0, 10.0, 0.0])
    win.speed.setCurrentIndex(top)
    if win.preview_playback() and _wait_for(app, lambda: win._plan_future is None, 120.0) and win._plan is not None:
        dur = float(getattr(win._plan, "duration", 1.0))
        if win.run_playback() and _wait_for(app, lambda: win.model.mode == "playback" or bool(win.shown_messages)):
            _run_until(app, win, playback_fraction * dur)
            win.speed.setCurrentIndex(3)
            _pump(app, 0.5)
            _shot(app, win, out_dir, "playback", out)
            out["playback_run_max_stall_ms"] = round(win.stall.max_stall_s * 1e3, 1)
            # the whole playback, then its coat against the taught one (the Coat tab, difference)
            win.speed.setCurrentIndex(top)
            _run_until(app, win, 1e9, 120.0)
            ct = win.coat_tab
            _wait_for(app, lambda: isinstance(ct._shown, tuple) and len(ct._shown) == 4 and ct._shown[2] is not None,
                      60.0)
            _shot(app, win, out_dir, "coat_played", out)
            win.centre_tabs.setCurrentWidget(ct)
            ct.map.buttons["difference"].click()
            _pump(app, 0.3)
            _shot(app, win, out_dir, "coat_difference", out)
            ct.map.buttons["taught"].click()
            win.centre_tabs.setCurrentIndex(0)
        win.model.stop()


def _shoot_stop(app, win, out_dir: str, out: dict) -> None:
    """5. A protective stop: preset 1 cannot follow the 0.3 m/s zigzag."""
    win.tabs.setCurrentIndex(0)
    win.record_panel.preset.setCurrentText("1")
    win.speed.setCurrentIndex(win.speed.count() - 1)
    win.start_record()
    _wait_for(app, lambda: win.model.state not in ("running", "starting"), 120.0)
    _pump(app, 0.3)
    _shot(app, win, out_dir, "stop", out)


def _pad_and_jog(app, win, out_dir: str, out: dict) -> None:
    """The pad spraying during an interactive recording; the Jog tab with the robot jogged."""
    rp = win.record_panel
    win.tabs.setCurrentIndex(0)
    rp.operator.setCurrentText("interactive (pad)")
    win.speed.setCurrentIndex(3)
    if win.start_record() and _wait_for(app, lambda: win.model.state == "running", 60.0):
        win.tabs.currentWidget().ensureWidgetVisible(rp.spray_button)
        rp.spray_button.setChecked(True)  # the trigger latched: the cursor is a spray cone
        for k in range(30):
            rp.pad.set_uv(0.012 * k, 0.004 * k)
            _pump(app, 0.04)
        _shot(app, win, out_dir, "pad", out)
        rp.spray_button.setChecked(False)
    win.model.stop()
    win.model.discard_unsaved()
    rp.operator.setCurrentText("zigzag")
    win.tabs.setCurrentWidget(win.tabs.widget(2))
    jp = win.jog_panel
    for j, deg in enumerate((35.0, 30.0, -20.0, 40.0, -30.0)):
        jp.spins[j].setValue(deg)
    _pump(app, 0.3)
    _shot(app, win, out_dir, "jog", out)
    win.jog_home()
    win.tabs.setCurrentIndex(0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs")
    ap.add_argument("--record-seconds", type=float, default=6.0, help="simulated s of the record screenshot")
    ap.add_argument("--size", action="append", default=None,
                    help="window size WxH (repeatable; default 1024x700 and 1920x1080)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    sizes = a.size or ["1024x700", "1920x1080"]
    if not a.child:  # one process per size: one window per process, as the application has
        proc = disp = None
        if not os.environ.get("DISPLAY"):
            proc, disp = start_xvfb("2560x1440x24")
        try:
            env = dict(os.environ, QT_QPA_PLATFORM="xcb", **({"DISPLAY": disp} if disp else {}))
            rc = 0
            for size in sizes:
                rc |= subprocess.call([sys.executable, "-m", "ui.screenshots", "--child", "--out", a.out,
                                       "--record-seconds", str(a.record_seconds), "--size", size], env=env)
            return rc
        finally:
            if proc is not None:
                proc.terminate()
                proc.wait(5)
    os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
    ok = True
    for size in sizes:
        w, h = (int(v) for v in size.lower().split("x"))
        res = take(a.out, a.record_seconds, size=(w, h))
        for k, v in res.items():
            print(f"{size} {k}: {v}")
        ok = ok and len(res.get("shots", [])) >= 4
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
