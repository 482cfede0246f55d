"""GUI responsiveness while the engine runs (issue 8): plot frame rate and event-loop stalls.

The real window (``ui.main_window.MainWindow``, offscreen Qt platform unless ``--platform``
says otherwise, software 3D view there) records a looping circle — so the run lasts as long as
the measurement — with all live plots showing a ``--window`` s (10 s) window. For each engine
speed (1× real time, then maximum) it waits until the plots' window is full of data, resets
the counters, and runs the event loop for ``--seconds`` of wall time. Reported:

- plot frames per second: paints of the live plots (their ``paintEvent``) and telemetry
  refreshes (new data drawn) per wall second — target ≥ 30 at 1×;
- the longest event-loop stall: the largest gap of a 5 ms timer beyond its interval
  (``ui.stall.StallMeter``) — target ≤ 50 ms, also at maximum speed;
- the longest simulation slice and render call, and the real-time factor reached.

    python -m benchmarks.gui [--seconds 10] [--window 10] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.gui", description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds measured per speed")
    ap.add_argument("--window", type=float, default=10.0, help="plot window, s of simulated time")
    ap.add_argument("--platform", default="offscreen", help="Qt platform (offscreen, xcb under Xvfb, ...)")
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    os.environ.setdefault("QT_QPA_PLATFORM", args.platform)

    from PySide6 import QtCore, QtWidgets

    from trainer.app_model import SPEEDS, AppModel
    from trainer.operator import OperatorMotion, make_operator
    from ui.app import make_app
    from ui.main_window import MainWindow

    class LoopedCircle(OperatorMotion):
        """The circle, over and over (it starts and ends at rest at the same point)."""

        name = "circle (looped)"
        duration = math.inf

        def __init__(self):
            self.base = make_operator("circle")
            self._T = float(self.base.duration)

        def pose(self, t):
            return self.base.pose(t % self._T)

    app = make_app()
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        w = MainWindow(AppModel(autosave_dir=tmp))
        w.ask_unsaved = lambda n: "discard"
        w.show()
        w.plot_dock.window.setValue(args.window)
        w.plots.window_s = float(args.window)

        def spin(seconds: float, until=None) -> None:
            end = time.perf_counter() + seconds
            while time.perf_counter() < end:
                app.processEvents(QtCore.QEventLoop.AllEvents, 20)
                if until is not None and until():
                    return

        w.model.start_record(LoopedCircle(), background=True)
        w.plots.clear_data()
        w.plots.set_playback(False)
        spin(60.0, until=lambda: w.model.state == "running")
        for label, rate in (("1x", 1.0), ("max", math.inf)):
            w.speed.setCurrentIndex(SPEEDS.index(rate))
            s = w.model.session
            # the plots' window full of data (at 1x this takes --window s of wall time)
            t_full = s.t + args.window if rate == 1.0 else s.t
            spin(args.window * 3 + 30.0, until=lambda: w.model.session.t >= t_full)
            s = w.model.session
            p0, r0, sim0 = w.plots.paints, w.plots.refreshes, s.t
            w.stall.reset()
            w.model.max_tick_wall_s = 0.0
            w.render_wall_max_s = 0.0
            w.plots.max_paint_s = 0.0
            c0 = time.perf_counter()
            spin(args.seconds)
            wall = time.perf_counter() - c0
            if w.model.session is None or w.model.session.stop is not None:
                raise RuntimeError(f"the recording stopped during the measurement: {w.model.status().stop_reason}")
            res = {"paints_per_s": (w.plots.paints - p0) / wall, "refreshes_per_s": (w.plots.refreshes - r0) / wall,
                   "max_stall_ms": w.stall.max_stall_s * 1e3, "max_tick_ms": w.model.max_tick_wall_s * 1e3,
                   "max_render_ms": w.render_wall_max_s * 1e3, "max_plot_paint_ms": w.plots.max_paint_s * 1e3,
                   "real_time_factor": (w.model.session.t - sim0) / wall, "wall_s": wall,
                   "view3d": w.view3d.kind}
            results[label] = res
            print(f"{label:>3s}: {res['paints_per_s']:5.1f} plot frames/s ({res['refreshes_per_s']:5.1f} data refreshes/s), "
                  f"longest stall {res['max_stall_ms']:5.1f} ms, longest sim slice {res['max_tick_ms']:5.1f} ms, "
                  f"longest render {res['max_render_ms']:5.1f} ms (plot paint {res['max_plot_paint_ms']:5.1f} ms), "
                  f"real-time factor {res['real_time_factor']:5.2f}; 3D view: {res['view3d']}", flush=True)
        w.model.stop()
        w.model.discard_unsaved()
        w.close()
        QtWidgets.QApplication.processEvents()
    print(f"targets: >= 30 plot frames/s at 1x, no stall > 50 ms; load average {os.getloadavg()[0]:.1f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
