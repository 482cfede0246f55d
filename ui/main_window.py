"""The main window: 3D view, cross-section, live plots, record/playback controls, program list.

The window is a view of :class:`trainer.app.model.AppModel`: buttons call the model's commands;
three timers drive it:

- the simulation timer calls ``model.tick(elapsed)`` (a bounded time slice, ≤ 12 ms of wall time
  by default); what a slice falls short of or runs past its target by (the engine advances in
  whole 5 ms control steps) is carried to the next, so a run at 1× keeps real time;
- the render timer (every 33 ms, ~30 fps; 50 ms, 20 fps, while the engine runs at max, which
  leaves the engine ~15 % more time) redraws the 3D view, the cross-section and the status bar
  from the session's telemetry snapshot and link poses;
- the plot timer (every 30 ms) puts new data on every plot at once, so the dock is painted once
  per refresh (~1.5 ms of data handling and ~4 ms of painting; three partial paints per round,
  the former scheme, cost more than one whole one).

Both drawing timers slow down when drawing is costly (drawing at most ~40 % of the time), and
change their interval only when it differs (``setInterval`` restarts a timer: done after every
firing it stretched the 30 ms period to ~35 ms). Errors become dialogs that say what to do (never a
traceback); unsaved recordings are autosaved and asked about on close; journals and
autosaves left behind are offered for recovery at start.
"""
from __future__ import annotations

import gc
import math
import os
import time

import numpy as np
from PySide6 import QtCore, QtWidgets

from robot_models import tr400
from trainer.app.safety_text import explain_stop, preset_follow_speed
from trainer.app.model import (GAIN_FIELDS, SPEEDS, AppModel, Message, explain, preset_gain_table,
                               unplayable_lines)
from trainer.engine.scene import RobotScene

from .analysis_tab import AnalysisTab
from .cross_section import CrossSection
from .playback_panel import PlaybackPanel
from .plots import PlotDock
from .record_panel import RecordPanel
from .safety_banner import SafetyBanner
from .stall import StallMeter
from .view3d import make_view3d

RENDER_INTERVAL_MS = 33   # ≥ 30 fps: the 3D view, cross-section and status bar
RENDER_INTERVAL_MAX_MS = 50  # 20 fps while the engine runs flat out: ~6 ms a frame more for the engine
PLOT_INTERVAL_MS = 30     # the whole plot dock per firing (one paint): ≥ 30 refreshes/s
SIM_INTERVAL_MS = 5       # simulation slices at real-time rates (0 = as often as possible at "max")
PATH_SECONDS = 10.0       # s of marker/tool path drawn in 3D


def _retime(timer: QtCore.QTimer, interval_ms: int) -> None:
    """Change a running timer's interval only if it differs: ``setInterval`` restarts the timer,
    so calling it after every firing would add the firing's own work to every period (a 30 ms
    timer then fires every ~35 ms)."""
    if timer.interval() != interval_ms:
        timer.setInterval(interval_ms)


def _speed_label(s: float) -> str:
    return "max" if math.isinf(s) else f"{s:g} × real time"


class MainWindow(QtWidgets.QMainWindow):
    def __init__(self, model: AppModel | None = None, prefer_opengl: bool = True, autosave_interval_s: float = 30.0):
        super().__init__()
        self.model = model or AppModel()
        self.setWindowTitle("TR400 direct-training simulator")
        self.shown_messages: list[Message] = []
        self._gain_cache: dict = {}
        self.scene = RobotScene(self.model.cfg.arm)
        self._home = tr400.home_theta(self.model.cfg.arm)

        # centre: 3D view and cross-section | plots
        self.view3d = make_view3d(self.scene, prefer_opengl=prefer_opengl)
        self.cross = CrossSection()
        self.plot_dock = PlotDock()
        self.plots = self.plot_dock.plots
        self.banner = SafetyBanner()
        view_box = QtWidgets.QWidget()
        vb = QtWidgets.QVBoxLayout(view_box)
        vb.setContentsMargins(0, 0, 0, 0)
        vb.setSpacing(2)
        vb.addWidget(self.banner)
        vb.addWidget(self.view3d, 1)
        left = QtWidgets.QSplitter(QtCore.Qt.Vertical)
        left.addWidget(view_box)
        cbox = QtWidgets.QGroupBox("Sensor cross-section (marker in the housing)")
        QtWidgets.QVBoxLayout(cbox).addWidget(self.cross)
        left.addWidget(cbox)
        self.view3d.setMinimumSize(300, 240)
        cbox.setMaximumHeight(230)
        left.setStretchFactor(0, 4)
        left.setStretchFactor(1, 1)
        left.setSizes([720, 200])
        centre = QtWidgets.QSplitter(QtCore.Qt.Horizontal)
        centre.addWidget(left)
        centre.addWidget(self.plot_dock)
        centre.setStretchFactor(0, 3)
        centre.setStretchFactor(1, 2)
        self.setCentralWidget(centre)

        # control dock
        self.record_panel = RecordPanel()
        self.playback_panel = PlaybackPanel()
        self.tabs = QtWidgets.QTabWidget()
        self.tabs.addTab(self._scrolled(self.record_panel), "Record")
        self.tabs.addTab(self._scrolled(self.playback_panel), "Playback")
        self.analysis_tab = AnalysisTab(self.model.cfg)
        self.tabs.addTab(self._scrolled(self.analysis_tab), "Analysis")
        progs = QtWidgets.QGroupBox("Programs")
        pl = QtWidgets.QVBoxLayout(progs)
        self.program_list = QtWidgets.QListWidget()
        self.program_list.setMaximumHeight(110)
        pl.addWidget(self.program_list)
        pr = QtWidgets.QHBoxLayout()
        for text, slot in (("Save…", self._save_clicked), ("Open…", self._open_clicked),
                           ("Export CSV…", self._export_clicked)):
            b = QtWidgets.QPushButton(text)
            b.clicked.connect(slot)
            pr.addWidget(b)
        pl.addLayout(pr)
        dock_w = QtWidgets.QWidget()
        dl = QtWidgets.QVBoxLayout(dock_w)
        dl.setContentsMargins(2, 2, 2, 2)
        dl.addWidget(self.tabs, 1)
        dl.addWidget(progs)
        dock = QtWidgets.QDockWidget("Control", self)
        dock.setObjectName("control")
        dock.setFeatures(QtWidgets.QDockWidget.DockWidgetMovable | QtWidgets.QDockWidget.DockWidgetFloatable)
        dock.setWidget(dock_w)
        dock.setMinimumWidth(330)
        self.addDockWidget(QtCore.Qt.LeftDockWidgetArea, dock)

        # transport toolbar
        tb = self.addToolBar("Run")
        tb.setObjectName("run")
        self.pause_action = tb.addAction("Pause")
        self.pause_action.triggered.connect(self._pause_clicked)
        self.stop_action = tb.addAction("Stop")
        self.stop_action.triggered.connect(self._stop_clicked)
        tb.addSeparator()
        tb.addWidget(QtWidgets.QLabel(" speed "))
        self.speed = QtWidgets.QComboBox()
        for s in SPEEDS:
            self.speed.addItem(_speed_label(s), s)
        self.speed.setCurrentIndex(SPEEDS.index(1.0))
        self.speed.currentIndexChanged.connect(self._speed_changed)
        tb.addWidget(self.speed)
        self.stall_label = QtWidgets.QLabel("")
        tb.addSeparator()
        tb.addWidget(self.stall_label)

        # status bar
        sb = self.statusBar()
        self.status_time = QtWidgets.QLabel()
        self.status_rtf = QtWidgets.QLabel()
        self.status_mode = QtWidgets.QLabel()
        self.status_safety = QtWidgets.QLabel()
        for w, tip in ((self.status_time, "simulated time of the run"),
                       (self.status_rtf, "simulated seconds per wall-clock second, averaged over 1 s"),
                       (self.status_mode, "what runs and its state")):
            w.setToolTip(tip)
            sb.addWidget(w)
        self.status_safety.setMinimumWidth(80)
        self.status_safety.setSizePolicy(QtWidgets.QSizePolicy.Ignored, QtWidgets.QSizePolicy.Preferred)
        sb.addWidget(self.status_safety, 1)

        # wiring
        self.record_panel.start_requested.connect(self.start_record)
        self.record_panel.preset_changed.connect(self._show_gains)
        self.record_panel.target_changed.connect(self._target_changed)
        self.playback_panel.open_requested.connect(self._open_clicked)
        self.playback_panel.preview_requested.connect(self.preview_playback)
        self.playback_panel.run_requested.connect(self.run_playback)
        self._show_gains(self.record_panel.preset.currentText())

        # timers
        self._last_tick = time.perf_counter()
        self._owed_s = 0.0  # wall s of simulation the last tick fell short (> 0) or ran ahead (see _sim_tick)
        self.sim_timer = self._start_timer(self._sim_tick, SIM_INTERVAL_MS, precise=True)
        self.render_timer = self._start_timer(self.render, RENDER_INTERVAL_MS)
        self.plot_timer = self._start_timer(self.refresh_plots, PLOT_INTERVAL_MS, precise=True)
        self.autosave_timer = self._start_timer(self._autosave, int(autosave_interval_s * 1000))
        self.stall = StallMeter(5, self)
        self.stall.start()
        self.render_wall_max_s = 0.0
        self._plan = None
        self._plan_key = None
        self._plan_future = None
        self._run_after_plan = False
        self._ghost = None
        self._recovery_offered = False
        self._closing_ok = False
        self.resize(1600, 1000)
        self._drawn_key = None
        self._plots_key = None  # the data the plots show: (session, telemetry rows, window, mode, size)
        self.render()
        # what exists now (modules, Qt wrappers, the scene) lives as long as the window: keep it
        # out of the garbage collector's full passes, which otherwise pause the UI thread
        # (~80 ms at maximum speed, where the engine's allocations trigger them every few seconds)
        gc.collect()
        gc.freeze()

    @staticmethod
    def _scrolled(w):
        sa = QtWidgets.QScrollArea()
        sa.setWidgetResizable(True)
        sa.setFrameShape(QtWidgets.QFrame.NoFrame)
        sa.setWidget(w)
        return sa

    # ---- messages ----
    def show_message(self, msg: Message) -> None:
        """A non-blocking dialog: what happened and what to do (never a traceback)."""
        self.shown_messages.append(msg)
        box = QtWidgets.QMessageBox(self)
        box.setIcon({"error": QtWidgets.QMessageBox.Critical, "warning": QtWidgets.QMessageBox.Warning}
                    .get(msg.level, QtWidgets.QMessageBox.Information))
        box.setWindowTitle(msg.title)
        box.setText(msg.text)
        box.setInformativeText(msg.advice)
        box.setAttribute(QtCore.Qt.WA_DeleteOnClose)
        box.open()

    def _guard(self, doing: str, fn, *a, **kw):
        try:
            return fn(*a, **kw)
        except Exception as exc:
            self.show_message(explain(exc, doing))
            return None

    # ---- record ----
    def _show_gains(self, preset: str) -> None:
        try:
            if preset not in self._gain_cache:
                self._gain_cache[preset] = preset_gain_table(self.model.cfg, preset)
            rows = self._gain_cache[preset]
        except Exception as exc:  # the control section may be missing in a partial engine
            self.record_panel.gains.setToolTip(str(exc))
            return
        self.record_panel.gains.show_gains(rows, GAIN_FIELDS)

    def start_record(self, _settings=None) -> bool:
        def go():
            s = self.record_panel.settings()
            op = s["operator"]
            if s["interactive"]:
                from trainer.record.operator_interactive import InteractiveOperator

                op = InteractiveOperator()
                self.record_panel._emit_target()
            self.model.start_record(op, mode=s["mode"], preset=s["preset"], rate_hz=s["rate_hz"],
                                    speed=s["speed"], gains=s["gains"], background=True)
            return True

        ok = self._guard("starting the recording", go)
        if ok:
            self.stall.reset()  # the toolbar shows the longest stall of the current run
            self.plots.clear_data()
            self.plots.set_playback(False)
            self.view3d.set_ghost(None)
            self._last_tick = time.perf_counter()
        return bool(ok)

    def _target_changed(self, target: dict) -> None:
        op = self.model.operator
        if op is not None and hasattr(op, "set_target"):
            op.set_target(**target)

    # ---- playback ----
    def _selected_program(self):
        i = self.playback_panel.program.currentIndex()
        if not 0 <= i < len(self.model.programs):
            raise ValueError("no program selected: record one or open a motion file first")
        return self.model.programs[i].program

    def preview_playback(self, run_after: bool = False) -> bool:
        """Plan the selected program with the panel's settings (in the background); show it when done."""
        def go():
            prog = self._selected_program()
            kw = self.playback_panel.plan_kwargs()
            self._plan = None
            self._plan_key = (id(prog), repr(kw))
            self._plan_future = self.model.request_plan(prog, with_view=True, **kw)
            self._run_after_plan = run_after
            self.playback_panel.summary.setText("planning…")
            self.playback_panel.preview.setEnabled(False)
            return True

        return bool(self._guard("planning the playback", go))

    def _poll_plan(self) -> None:
        fut = self._plan_future
        if fut is None or not fut.done():
            return
        self._plan_future = None
        self.playback_panel.preview.setEnabled(True)
        try:
            plan, view = fut.result()
        except Exception as exc:
            self._plan_failed(exc)
            return
        self._plan = plan
        self.playback_panel.show_problems(None)
        self._guard("showing the plan", self._show_plan, view)
        if self._run_after_plan:
            self._run_after_plan = False
            self._start_plan()

    def _plan_failed(self, exc: BaseException) -> None:
        """A refused plan: the old one is gone (profiles, ghost); the panel names the samples
        that cannot be played and the 3D view draws them red on the wanted path."""
        self._plan, self._ghost, self._run_after_plan = None, None, False
        self.playback_panel.profiles.show_profiles(None, None)
        lines = unplayable_lines(exc)
        path = getattr(exc, "tool_path", None)
        self.view3d.set_ghost(path, getattr(exc, "samples", None))
        if lines:
            n_bad = len(getattr(exc, "samples", ()))
            n = len(path) if path is not None else "?"
            self.playback_panel.summary.setText(
                f"{n_bad} of {n} samples cannot be played with this frame and tool (red in the 3D view); "
                "nothing has moved. Change the frame or the tool and preview again.")
            self.playback_panel.show_problems(lines)
        else:
            self.playback_panel.summary.setText("the program cannot be played with these settings")
            self.playback_panel.show_problems([str(exc)])
            self.show_message(explain(exc, "planning the playback"))

    def _show_plan(self, view) -> None:
        """Show a :class:`trainer.app.model.PlanView` (computed with the plan, off the UI thread)."""
        self.playback_panel.profiles.show_profiles(view.original, view.retimed)
        self.playback_panel.summary.setText(view.summary)
        self._ghost = view.tool_path
        self.view3d.set_ghost(self._ghost)

    def _current_plan_key(self):
        try:
            prog = self._selected_program()
        except ValueError:
            return None
        return (id(prog), repr(self.playback_panel.plan_kwargs()))

    def run_playback(self) -> bool:
        """Run the previewed plan; plan first (then run) if the settings changed since the preview."""
        if self._plan is not None and self._plan_key == self._current_plan_key():
            return self._start_plan()
        return self.preview_playback(run_after=True)

    def _start_plan(self) -> bool:
        self._guard("starting the playback", self.model.start_playback, self._plan,
                    preset=self.record_panel.preset.currentText(), background=True)
        if self.model.state in ("starting", "running"):
            self.stall.reset()
            self.plots.clear_data()
            self.plots.set_playback(True)
            self.view3d.set_ghost(self._ghost)
            self._last_tick = time.perf_counter()
            return True
        return False

    # ---- transport ----
    def _pause_clicked(self) -> None:
        if self.model.state == "running":
            self.model.pause()
        elif self.model.state == "paused":
            self.model.resume()
            self._last_tick = time.perf_counter()

    def _stop_clicked(self) -> None:
        self.model.stop()

    def _speed_changed(self, i: int) -> None:
        rate = self.speed.itemData(i)
        self.model.set_rate(rate)
        self.sim_timer.setInterval(0 if math.isinf(rate) else SIM_INTERVAL_MS)

    # ---- programs ----
    def _refresh_programs(self) -> None:
        names = [e.name + ("" if e.saved else "  ● unsaved") for e in self.model.programs]
        if [self.program_list.item(i).text() for i in range(self.program_list.count())] != names:
            cur = self.program_list.currentRow()
            self.program_list.clear()
            self.program_list.addItems(names)
            self.program_list.setCurrentRow(min(max(cur, len(names) - 1 if cur < 0 else cur), len(names) - 1))
            self.playback_panel.set_programs([e.name for e in self.model.programs], len(names) - 1)

    def save_program(self, index: int, path: str) -> str | None:
        return self._guard("saving the program", self.model.save, index, path)

    def open_program(self, path: str) -> int | None:
        i = self._guard("opening the program", self.model.open, path)
        if i is not None:
            self._refresh_programs()
            self.playback_panel.program.setCurrentIndex(i)
        return i

    def _save_clicked(self) -> None:
        i = self.program_list.currentRow()
        if i < 0:
            self.show_message(Message("Nothing to save", "No program is selected.",
                                      "Record a program first, then select it in the list.", "info"))
            return
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save program", "program.motion.json",
                                                        "Motion files (*.motion.json)")
        if path:
            self.save_program(i, path)
            self._refresh_programs()

    def _open_clicked(self) -> None:
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open program", "", "Motion files (*.motion.json *.json)")
        if path:
            self.open_program(path)

    def _export_clicked(self) -> None:
        i = self.program_list.currentRow()
        if i < 0:
            return
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Export samples", "program.csv", "CSV (*.csv)")
        if path:
            from trainer.files.motion_file import export_csv

            self._guard("exporting the samples", export_csv, self.model.programs[i].program, path)

    def _autosave(self) -> None:
        self._guard("autosaving", self.model.autosave)

    # ---- the loop ----
    def _start_timer(self, slot, interval_ms: int, precise: bool = False) -> QtCore.QTimer:
        """A running timer of this window calling ``slot`` every ``interval_ms`` (``precise``: to
        the millisecond, for the simulation's pacing and the plot rate)."""
        timer = QtCore.QTimer(self)
        if precise:
            timer.setTimerType(QtCore.Qt.PreciseTimer)
        timer.timeout.connect(slot)
        timer.start(interval_ms)
        return timer

    def _sim_tick(self) -> None:
        now = time.perf_counter()
        elapsed, self._last_tick = now - self._last_tick, now
        self._advance(elapsed)

    def _advance(self, elapsed: float) -> None:
        """One simulation slice for ``elapsed`` s of wall time (plus what the last one owed)."""
        m = self.model
        if m.state != "running" or not math.isfinite(m.rate):
            self._owed_s = 0.0
            m.tick(elapsed)
            return
        # The engine advances in whole control steps (5 ms), ending up to half of one short of or
        # past a tick's target; the difference is carried to the next tick (within ±50 ms of wall
        # time), else it is lost and the run drifts off 1× real time by a frame-rate-dependent share.
        want = elapsed + self._owed_s
        adv = m.tick(want)
        self._owed_s = min(max(want - adv / m.rate, -0.05), 0.05)

    def render(self, force: bool = False) -> None:
        """Redraw from the model: the 3D scene, its paths and the cross-section when the
        simulation advanced (or ``force``); the status bar, messages and the plan poll every
        time. The plots are refreshed by their own timer (:meth:`refresh_plots`), except after a
        run (then here, all of them)."""
        w0 = time.perf_counter()
        m = self.model
        key = m.view.key
        if key != self._drawn_key or force:
            self._drawn_key = key
            self._draw_scene()
        if m.state != "running":
            self.refresh_plots()
        self._draw_status()
        dt = time.perf_counter() - w0
        self.render_wall_max_s = max(self.render_wall_max_s, dt)
        # adaptive frame rate: drawing takes at most ~40 % of the time, the simulation the rest
        floor_ms = RENDER_INTERVAL_MAX_MS if math.isinf(m.rate) else RENDER_INTERVAL_MS
        _retime(self.render_timer, int(max(floor_ms, min(200.0, 2500.0 * dt))))

    def refresh_plots(self) -> None:
        """The plot timer: redraw every plot from the latest snapshot when the data changed."""
        w0 = time.perf_counter()
        m = self.model
        v = m.view
        if not v.active:
            return
        key = (v.key, self.plots.window_s, self.plots.width(), self.plots.height())
        if key == self._plots_key:
            return
        snap = v.snapshot(self.plots.window_s)
        if snap is None or not len(snap.data):
            return
        self.plots.refresh(snap, v.supply_pressure, playback=m.mode == "playback")
        self._plots_key = key
        cost = time.perf_counter() - w0 + self.plots.last_paint_s
        _retime(self.plot_timer, int(max(PLOT_INTERVAL_MS, min(200.0, 2500.0 * cost))))

    def _draw_scene(self) -> None:
        m = self.model
        v = m.view
        snap = v.snapshot(PATH_SECONDS) if v.active else None
        if v.active:
            self.view3d.update_scene(v.link_poses(self.scene.n_links), v.marker_pose())
        else:
            links = self.scene.link_poses_from_theta(self._home)
            self.view3d.update_scene(links, links[5] @ np.eye(4))
        if snap is not None and len(snap.data):
            k = max(1, len(snap.data) // 500)
            tool = np.column_stack([snap["tool_x"], snap["tool_y"], snap["tool_z"]])[::k]
            marker = np.column_stack([snap["marker_x"], snap["marker_y"], snap["marker_z"]])[::k]
            if m.mode == "playback" or not np.any(marker):
                marker = None
            self.view3d.set_paths(marker, tool)
            self.cross.set_deviation(snap.latest[1:6])

    def _draw_status(self) -> None:
        m = self.model
        st = m.status()
        self.view3d.set_stop(st.stop_reason)
        stop_text = self._stop_text(st)
        self.banner.show_stop(stop_text)
        self.plots.mark_stop(None if st.stop is None else st.stop.time_s)
        self.status_time.setText(f"time {st.t:6.2f} s")
        rtf = st.real_time_factor
        self.status_rtf.setText("speed —" if rtf is None else f"speed {rtf:4.2f}× real time")
        self.status_mode.setText(f"{'recording' if st.mode == 'record' else 'playback'} · {st.state}")
        if st.safety_ok:
            text, tip = " SAFE ", "No protective stop: the robot follows its commands."
            style = "background: #2e9d3e; color: white; font-weight: bold;"
        else:
            text, tip = f" {stop_text.short} ", f"{stop_text.cause}\n{stop_text.fix}\n(engine: {st.stop_reason})"
            style = "background: #d22; color: white; font-weight: bold;"
        self.status_safety.setToolTip(tip)
        fm = self.status_safety.fontMetrics()
        self.status_safety.setText(fm.elidedText(text, QtCore.Qt.ElideRight, max(40, self.status_safety.width())))
        if self.status_safety.styleSheet() != style:  # re-styling every frame re-polishes the status bar
            self.status_safety.setStyleSheet(style)
        self.pause_action.setText("Resume" if st.state == "paused" else "Pause")
        self.pause_action.setEnabled(st.state in ("running", "paused"))
        self.record_panel.start.setEnabled(st.state != "starting")
        self.stop_action.setEnabled(st.state in ("running", "paused"))
        self._refresh_programs()
        self._poll_plan()
        while m.messages:
            self.show_message(m.messages.popleft())
        self.stall_label.setText(f" longest UI stall this run {self.stall.max_stall_s * 1e3:.0f} ms ")

    def _stop_text(self, st):
        if st.stop is None:
            return None
        key = (st.stop.time_s, st.stop.kind, st.mode, st.preset)
        if getattr(self, "_stop_key", None) != key:
            follow = None
            if st.stop.kind == "sensor-range" and st.preset is not None:
                try:
                    follow = preset_follow_speed(self.model.cfg, st.preset)
                except Exception:  # a preset the control module does not know: say less
                    follow = None
            self._stop_key, self._stop_words = key, explain_stop(st.stop, st.mode, st.preset, follow)
        return self._stop_words

    # ---- start and close ----
    def showEvent(self, ev):
        super().showEvent(ev)
        if not self._recovery_offered:
            self._recovery_offered = True
            QtCore.QTimer.singleShot(0, self.offer_recovery)

    def ask_recover(self, paths: list[str]) -> str:
        """Ask what to do with left-over journals/autosaves: "recover", "discard" or "later"."""
        box = QtWidgets.QMessageBox(self)
        box.setIcon(QtWidgets.QMessageBox.Question)
        box.setWindowTitle("Recover recordings")
        box.setText(f"{len(paths)} recording(s) were not saved last time (a crash or a close without saving).")
        box.setInformativeText("Recover them into the program list? You can then save them.\n"
                               + "\n".join(os.path.basename(p) for p in paths[:8]))
        rec = box.addButton("Recover", QtWidgets.QMessageBox.AcceptRole)
        dis = box.addButton("Discard", QtWidgets.QMessageBox.DestructiveRole)
        box.addButton("Later", QtWidgets.QMessageBox.RejectRole)
        box.exec()
        return "recover" if box.clickedButton() is rec else ("discard" if box.clickedButton() is dis else "later")

    def offer_recovery(self) -> None:
        paths = self.model.recoverable()
        if not paths:
            return
        answer = self.ask_recover(paths)
        if answer == "recover":
            for p in paths:
                self._guard(f"recovering {os.path.basename(p)}", self.model.recover, p)
            self._refresh_programs()
        elif answer == "discard":
            self.model.forget_recoverable(paths)

    def ask_unsaved(self, n: int) -> str:
        """Ask about unsaved recordings on close: "save", "discard" or "cancel"."""
        r = QtWidgets.QMessageBox.question(
            self, "Unsaved recordings",
            f"{n} recording(s) are not saved. Save them before closing?\n"
            "(They are autosaved too and will be offered for recovery at the next start.)",
            QtWidgets.QMessageBox.Save | QtWidgets.QMessageBox.Discard | QtWidgets.QMessageBox.Cancel)
        return {QtWidgets.QMessageBox.Save: "save", QtWidgets.QMessageBox.Discard: "discard"}.get(r, "cancel")

    def save_all_to(self, folder: str) -> None:
        for i, e in enumerate(list(self.model.programs)):
            if not e.saved:
                base = "".join(c if c.isalnum() or c in "-_." else "_" for c in e.name.split(" (")[0])
                self.save_program(i, os.path.join(folder, base + ".motion.json"))

    def closeEvent(self, ev):
        self.model.stop()
        unsaved = self.model.unsaved()
        if unsaved:
            self._guard("autosaving", self.model.autosave)
            answer = self.ask_unsaved(len(unsaved))
            if answer == "cancel":
                ev.ignore()
                return
            if answer == "save":
                folder = QtWidgets.QFileDialog.getExistingDirectory(self, "Save the recordings into")
                if not folder:
                    ev.ignore()
                    return
                self.save_all_to(folder)
                if self.model.unsaved():
                    ev.ignore()
                    return
            elif answer == "discard":
                self.model.discard_unsaved()
        for t in (self.sim_timer, self.render_timer, self.plot_timer, self.autosave_timer):
            t.stop()
        self.stall.stop()
        self.model.shutdown()
        super().closeEvent(ev)
