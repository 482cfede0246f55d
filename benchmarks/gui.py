"""Desktop-application benchmark: plot refresh rate and event-loop stalls while the engine runs.

    python -m benchmarks.gui [--seconds 8] [--offscreen] [--json FILE] [--profile] [--startup [--against DIR]]

**Start-up** first (``--startup``: only that): seconds from launching a process to the first
paint of the window with the robot drawn (``ui.startup``) and to the usable main window (its
Start button painted and enabled), against a bare PySide6 window's first paint in the same run
(best of three, alternating); then Start is clicked at once, and the time until the recording
runs says what the loading behind the window still makes a user wait.

Opens the real window (:class:`ui.main_window.MainWindow`), records a slow zigzag (operator speed
0.2 ×, so the run outlasts the measurement even at maximum speed) with every live
plot showing a 10 s window, once at 1 × real time and once at maximum speed, and measures per
phase (after a 1 s warm-up that is not counted):

- **plot refresh rate**: refreshes of the plot dock with new data per wall second (what a
  person sees move), and its paints per second (a paint without new data shows nothing new);
- **3D view frame rate**: scene updates (posed robot, paths) per wall second;
- **longest stall**: the longest gap of a 5 ms timer beyond its interval (``ui.stall``), and
  the 99th percentile of the gaps — how long the window did not respond;
- the simulation's real-time factor, the process's CPU share, and the load average
  (``os.getloadavg``) — on a shared machine other processes' load stretches every figure.

Without a display it starts ``Xvfb`` and reruns itself there (the 3D view then uses OpenGL,
Mesa); ``--offscreen`` uses Qt's offscreen platform instead (software 3D view). ``--profile``
also prints where the UI thread was during the longest stalls (``ui.stall.StallSampler``).
"""
from __future__ import annotations

import argparse
import gc
import os
import subprocess
import sys
import time

import numpy as np


def _exec_for(seconds: float) -> None:
    """Run a real event loop for ``seconds`` (as ``app.exec()`` does: no polling, no sleeps)."""
    from PySide6 import QtCore

    loop = QtCore.QEventLoop()
    QtCore.QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()


def _phase(app, win, speed_index: int, seconds: float, warmup_s: float = 1.0) -> dict:
    """Record the zigzag at one speed; the figures of ``seconds`` of wall time after the warm-up."""
    from PySide6 import QtCore

    from ui.screenshots import _wait_for

    win.model.stop()
    win.model.discard_unsaved()
    win.speed.setCurrentIndex(speed_index)
    win.record_panel.operator.setCurrentText("zigzag")
    win.record_panel.speed.setValue(0.2)  # a slow zigzag (~2 min simulated): the run outlasts the phase at max
    win.plots.window_s = 10.0
    win.start_record()
    _wait_for(app, lambda: win.model.state == "running", 120.0)
    _exec_for(warmup_s)
    gaps, last = [], [None]

    def beat():
        now = time.perf_counter()
        if last[0] is not None:
            gaps.append(now - last[0])
        last[0] = now

    timer = QtCore.QTimer()
    timer.setTimerType(QtCore.Qt.PreciseTimer)
    timer.setInterval(5)
    timer.timeout.connect(beat)
    win.stall.reset()
    paints0, refresh0, frames0 = win.plots.paints, win.plots.refreshes, win.view3d.frames
    s0 = win.model.session.t
    c0, w0 = time.process_time(), time.perf_counter()
    load0 = os.getloadavg()[0]
    gc_ms, gc_t0 = [0.0, 0], [0.0]

    def on_gc(phase, info):
        if phase == "start":
            gc_t0[0] = time.perf_counter()
        else:
            gc_ms[0] = max(gc_ms[0], (time.perf_counter() - gc_t0[0]) * 1e3)
            gc_ms[1] += info["generation"] == 2

    gc.callbacks.append(on_gc)
    timer.start()
    _exec_for(seconds)
    timer.stop()
    gc.callbacks.remove(on_gc)
    wall = time.perf_counter() - w0
    g = np.asarray(gaps) * 1e3
    out = {
        "speed": win.speed.currentText(),
        "wall_s": round(wall, 2),
        "sim_s": round(win.model.session.t - s0, 2),
        "real_time_factor": round((win.model.session.t - s0) / wall, 2),
        "plot_frames_per_s": round((win.plots.paints - paints0) / wall, 1),
        "plot_refreshes_per_s": round((win.plots.refreshes - refresh0) / wall, 1),
        "view3d_frames_per_s": round((win.view3d.frames - frames0) / wall, 1),
        "longest_stall_ms": round(win.stall.max_stall_s * 1e3, 1),
        "gap_p50_ms": round(float(np.median(g)), 1) if len(g) else None,
        "gap_p99_ms": round(float(np.percentile(g, 99)), 1) if len(g) else None,
        "gaps_over_100_ms": int((g > 105).sum()),
        "longest_plot_paint_ms": round(win.plots.max_paint_s * 1e3, 1),
        "longest_gc_pause_ms": round(gc_ms[0], 1),
        "full_collections": gc_ms[1],
        "cpu_share": round((time.process_time() - c0) / wall, 2),
        "load_average_1min": round((load0 + os.getloadavg()[0]) / 2, 2),
        "state_at_end": win.model.state,
    }
    return out


def run(seconds: float = 8.0, profile: bool = False) -> dict:
    from ui.screenshots import open_window
    from ui.stall import StallSampler

    app, win, _ = open_window("tr400-bench-gui-")
    from PySide6 import QtGui

    res = {"platform": QtGui.QGuiApplication.platformName(), "view3d": win.view3d.kind,
           "window_s": 10.0, "cpus": os.cpu_count(), "phases": []}
    for idx in (3, win.speed.count() - 1):  # 1 × real time, max
        sampler = StallSampler(win.stall).start() if profile else None
        ph = _phase(app, win, idx, seconds)
        if sampler is not None:
            sampler.stop()
            ph["stalls"] = sampler.report(3, 3)
        res["phases"].append(ph)
    win.model.stop()
    win.model.discard_unsaved()
    win.close()
    return res


def _print(res: dict) -> None:
    print(f"GUI benchmark: platform {res['platform']}, 3D view {res['view3d']}, plots over a "
          f"{res['window_s']:g} s window, {res['cpus']} CPUs")
    for ph in res["phases"]:
        print(f"  engine at {ph['speed']:>14s}: plots refreshed with new data {ph['plot_refreshes_per_s']:5.1f} /s "
              f"({ph['plot_frames_per_s']:.1f} paints/s), 3D view {ph['view3d_frames_per_s']:.1f} frames/s, longest stall {ph['longest_stall_ms']:6.1f} ms "
              f"(gaps p50 {ph['gap_p50_ms']} / p99 {ph['gap_p99_ms']} ms, {ph['gaps_over_100_ms']} over 100 ms), "
              f"longest plot paint {ph['longest_plot_paint_ms']} ms, longest GC pause {ph['longest_gc_pause_ms']} ms "
              f"({ph['full_collections']} full), real-time factor {ph['real_time_factor']}, "
              f"CPU {100 * ph['cpu_share']:.0f} %, load average {ph['load_average_1min']}, run {ph['state_at_end']} at the end")
        if "stalls" in ph:
            print("    " + ph["stalls"].replace("\n", "\n    "))


STARTUP_CHILD = r"""
import sys, time
t0 = time.perf_counter()
from PySide6 import QtCore, QtWidgets
kind = sys.argv[1]
if kind == "bare":
    app = QtWidgets.QApplication([])
    w = QtWidgets.QMainWindow()
    w.setCentralWidget(QtWidgets.QLabel("a bare PySide6 window"))
    w.resize(1600, 1000)
    lab = w.centralWidget()
    class F(QtCore.QObject):
        def eventFilter(self, o, e):
            if e.type() == QtCore.QEvent.Paint:
                QtCore.QTimer.singleShot(0, lambda: (print("PAINTED", time.perf_counter() - t0, flush=True), app.quit()))
            return False
    f = F(); lab.installEventFilter(f)
    w.show()
else:
    import os, tempfile
    os.environ.setdefault("TR400_AUTOSAVE_DIR", tempfile.mkdtemp(prefix="tr400-bench-startup-"))
    from ui.app import make_app
    app = make_app()
    from ui.startup import open_main_window
    state = {}
    class Usable(QtCore.QObject):
        # the main window is usable when its Start button is painted, enabled; then it is clicked
        def eventFilter(self, o, e):
            if e.type() == QtCore.QEvent.Paint and o.isEnabled() and "win" in state and "usable" not in state:
                state["usable"] = time.perf_counter()
                QtCore.QTimer.singleShot(0, click)
            return False
    usable = Usable()
    def on_ready(win):
        state["win"] = win
        win.record_panel.start.installEventFilter(usable)
    def click():
        print("USABLE", state["usable"] - t0, flush=True)
        win = state["win"]
        gaps, last = [], [time.perf_counter()]
        def beat():
            now = time.perf_counter(); gaps.append(now - last[0]); last[0] = now
            if win.model.state == "running" and win.model.session is not None and win.model.session.t > 0:
                beater.stop()
                print("RUNNING", now - state["clicked"], flush=True)
                print("STALL", max(gaps), flush=True)
                win.model.stop(); win.model.discard_unsaved(); win.ask_unsaved = lambda n: "discard"
                app.quit()
        beater = QtCore.QTimer(); beater.setInterval(5); beater.timeout.connect(beat)
        state["beater"] = beater
        state["clicked"] = time.perf_counter()
        win.record_panel.start.click()
        beater.start()
    s = open_main_window(app, on_ready=on_ready)
    def first():
        if s.painted_at is not None:
            print("PAINTED", s.painted_at - t0, flush=True)
        else:
            QtCore.QTimer.singleShot(5, first)
    QtCore.QTimer.singleShot(0, first)
app.exec()
"""


def startup(repeats: int = 3, against: str | None = None) -> dict:
    """Seconds from launching a process to (a) the first paint and (b) a usable main window (its
    Start button painted and enabled), for a bare PySide6 window and for the application (robot
    drawn; main window shown), best of ``repeats``, run alternately in one session so that the
    ratio is fair; and (c) from a click on Start the moment the window is usable until the
    recording runs (what the compiled kernels and the simulation loading behind the window make
    a user wait), with the longest event-loop stall meanwhile. ``against``: another checkout of
    the project (e.g. the main branch) measured the same way in the same rounds (key "against")."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    roots = {"bare": root, "app": root}
    if against:
        roots["against"] = os.path.abspath(against)
    best: dict = {}
    for _ in range(repeats):
        for kind, where in roots.items():
            env = dict(os.environ, PYTHONPATH=where + os.pathsep + os.environ.get("PYTHONPATH", ""))
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-c", STARTUP_CHILD, "bare" if kind == "bare" else "app"], env=env,
                               capture_output=True, text=True, timeout=300, cwd=where)
            wall = time.perf_counter() - t0
            got = {ln.split()[0]: float(ln.split()[1]) for ln in r.stdout.splitlines() if ln[:1].isupper()}
            got["process_s"] = wall
            for k, v in got.items():
                best.setdefault(kind, {})
                best[kind][k] = min(v, best[kind].get(k, float("inf")))
    bare = best["bare"]
    nan = float("nan")

    def figures(app):
        return {"bare_first_paint_s": round(bare["PAINTED"], 3), "app_first_paint_s": round(app.get("PAINTED", nan), 3),
                "app_usable_s": round(app.get("USABLE", nan), 3),
                "click_to_running_s": round(app.get("RUNNING", nan), 3),
                "stall_until_running_ms": round(app.get("STALL", nan) * 1e3, 1),
                "first_paint_ratio": round(app.get("PAINTED", nan) / bare["PAINTED"], 2),
                "usable_ratio": round(app.get("USABLE", nan) / bare["PAINTED"], 2)}

    out = figures(best["app"])
    if against:
        out["against"] = figures(best.get("against", {}))
        out["against"]["root"] = roots["against"]
    return out


def _print_startup(st: dict, label: str = "start-up") -> None:
    print(f"{label}: first paint (the robot drawn) {st['app_first_paint_s']:.2f} s, usable main window "
          f"(Start painted, enabled) {st['app_usable_s']:.2f} s; a bare PySide6 window {st['bare_first_paint_s']:.2f} s "
          f"(ratios {st['first_paint_ratio']} and {st['usable_ratio']}); Start clicked then: recording after "
          f"{st['click_to_running_s']:.2f} s, longest stall meanwhile {st['stall_until_running_ms']:.0f} ms")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=8.0, help="wall seconds measured per speed")
    ap.add_argument("--offscreen", action="store_true", help="Qt offscreen platform (no X server, software 3D)")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    ap.add_argument("--profile", action="store_true", help="print where the UI thread was in the longest stalls")
    ap.add_argument("--startup", action="store_true",
                    help="only the start-up time: first paint and usable window against a bare PySide6 window")
    ap.add_argument("--against", metavar="DIR",
                    help="with --startup: also measure another checkout (e.g. /work/main) in the same rounds")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.offscreen:
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    elif not a.child and not os.environ.get("DISPLAY"):
        from ui.screenshots import start_xvfb

        try:
            proc, disp = start_xvfb()
        except FileNotFoundError as exc:
            print(f"benchmarks.gui: {exc}; or run with --offscreen", file=sys.stderr)
            return 2
        try:
            env = dict(os.environ, DISPLAY=disp, QT_QPA_PLATFORM="xcb")
            args = [sys.executable, "-m", "benchmarks.gui", "--child", "--seconds", str(a.seconds)]
            args += ["--startup"] if a.startup else []
            args += ["--against", a.against] if a.against else []
            args += (["--json", a.json] if a.json else []) + (["--profile"] if a.profile else [])
            return subprocess.call(args, env=env)
        finally:
            proc.terminate()
            proc.wait(5)
    else:
        os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
    st = startup(against=a.against)
    _print_startup(st)
    if a.against:
        _print_startup(st["against"], f"start-up of {st['against']['root']}")
    if a.startup:
        return 0
    res = run(a.seconds, a.profile)
    res["startup"] = st
    _print(res)
    if a.json:
        from trainer.files.atomic import write_json

        write_json(a.json, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
