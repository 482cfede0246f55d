"""The main window: 3D view with its safety banner, cross-section, live plots, the control dock
(record, playback, jog, the program library), menus, shortcuts and the analysis and coat tabs.

The window is a view of :class:`trainer.app.model.AppModel`: buttons, menus and shortcuts call
the model's commands; it draws from the model's read-only :class:`trainer.app.view.RunView`.
Three timers drive it:

- the simulation timer calls ``model.tick(elapsed)`` (a bounded time slice, ≤ 12 ms of wall time
  by default); what a slice falls short of or runs past its target by (the engine advances in
  whole 5 ms control steps) is carried to the next, so a run at 1× keeps real time;
- the render timer (~30 fps; 20 fps while the engine runs at max) redraws the 3D view, the
  cross-section and the status bar;
- the plot timer puts new data on every plot at once, so the plots are painted once per refresh.

Both drawing timers slow down when drawing is costly (drawing at most ~40 % of the time), and
change their interval only when it differs (``setInterval`` restarts a timer). Errors become
dialogs that say what to do (never a traceback); unsaved recordings are autosaved and asked
about on close; journals and autosaves left behind are offered for recovery at start.

Layout: below :data:`NARROW_PX` the plots move from beside the 3D view into their own tab of
the central area, so no plot is squeezed; the window remembers its geometry and docks
(QSettings).
"""
from __future__ import annotations

import gc
import math
import os
import sys
import time

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from robot_models import tr400
from trainer.app.model import GAIN_FIELDS, SPEEDS, AppModel, Message, RunMode, RunState, explain, unplayable_lines
from trainer.app.safety_text import explain_stop, preset_follow_speed
from trainer.engine.scene import RobotScene

from .analysis_tab import AnalysisTab
from .cross_section import CrossSection
from .dialogs import DiagnosticsDialog, about_text, shortcuts_text
from .jog_panel import JogPanel
from .library_panel import LibraryPanel, entry_row
from .playback_panel import PlaybackPanel
from .plots import PlotDock
from .record_panel import GAINS_TIP, PAD_KEYS, RecordPanel
from .safety_banner import SafetyBanner
from .stall import StallMeter
from .view3d import make_view3d

RENDER_INTERVAL_MS = 33   # ≥ 30 fps: the 3D view, cross-section and status bar
RENDER_INTERVAL_MAX_MS = 50  # 20 fps while the engine runs flat out: more time for the engine
PLOT_INTERVAL_MS = 30     # the whole plot dock per firing (one paint): ≥ 30 refreshes/s
SIM_INTERVAL_MS = 5       # simulation slices at real-time rates (0 = as often as possible at "max")
PATH_SECONDS = 10.0       # s of marker/tool path drawn in 3D
NARROW_PX = 1280          # below this window width the plots get their own tab
PLOTS_MIN_PX = 380        # the plots' share of the centre beside the 3D view (each plot ≥ 300 px)
CONTROL_DOCK_PX = 356     # the control dock's width by default
RECENT_MAX = 8            # files in File → Open Recent
PROGRAM_FILES = "Programs (*.motion.json *.json *.csv);;Motion files (*.motion.json *.json);;CSV (*.csv)"


def _import_opengl() -> None:
    """(A thread at start-up) PyOpenGL and pyqtgraph's GL items: seconds of imports."""
    try:
        import pyqtgraph.opengl  # noqa: F401
    except Exception:  # no PyOpenGL: the software view stays
        pass


def _retime(timer: QtCore.QTimer, interval_ms: int) -> None:
    """Change a running timer's interval only if it differs: ``setInterval`` restarts the timer,
    so calling it after every firing would add the firing's own work to every period."""
    if timer.interval() != interval_ms:
        timer.setInterval(interval_ms)


def _speed_label(s: float) -> str:
    return "max" if math.isinf(s) else f"{s:g} × real time"


def settings_store() -> QtCore.QSettings:
    """Where the window keeps its layout and recent files (``TR400_SETTINGS``: an ini file)."""
    path = os.environ.get("TR400_SETTINGS")
    if path:
        return QtCore.QSettings(path, QtCore.QSettings.IniFormat)
    return QtCore.QSettings("tr400-trainer", "trainer")


class MainWindow(QtWidgets.QMainWindow):
    def __init__(self, model: AppModel | None = None, prefer_opengl: bool = True,
                 autosave_interval_s: float = 30.0, settings: QtCore.QSettings | None = None,
                 lazy: bool = False):
        """``lazy`` (the application's start, ``ui.startup``): show the window first and load
        behind it what a user does not need in its first seconds — the OpenGL view (the software
        view draws the robot meanwhile), the preset's gain table, the compiled kernels."""
        super().__init__()
        self._lazy = lazy
        self._behind = False  # (lazy) loading behind the window has begun
        self._gains_pending = self._gl_loader = self._warm_future = None
        self._want_opengl = prefer_opengl and lazy
        self.model = model or AppModel()
        self.settings = settings if settings is not None else settings_store()
        self.setWindowTitle("TR400 direct-training simulator")
        self.shown_messages: list[Message] = []
        self._gain_cache: dict = {}
        self.scene = RobotScene(self.model.cfg.arm)
        self._home = tr400.home_theta(self.model.cfg.arm)
        self._plan = self._plan_key = self._plan_future = self._ghost = None
        self._run_after_plan = False
        self._recovery_offered = self._closing_ok = False
        self._drawn_key = self._plots_key = None
        self.render_wall_max_s = 0.0
        self._build_centre(prefer_opengl)
        self._build_controls()
        self._build_actions()
        self._build_toolbar()
        self._build_menus()
        self._build_status()
        self._wire()
        self._build_coat()
        self._start_timers(autosave_interval_s)
        self.diagnostics = DiagnosticsDialog(self)
        self.setAcceptDrops(True)
        self.resize(1600, 1000)
        self._restore_layout()
        self.render()
        # what exists now (modules, Qt wrappers, the scene) lives as long as the window: keep it
        # out of the garbage collector's full passes, which otherwise pause the UI thread (a lazy
        # window freezes without collecting first: that pass alone would delay its showing)
        if not lazy:
            gc.collect()
        gc.freeze()

    # ---- building ----
    def _build_centre(self, prefer_opengl: bool) -> None:
        """3D view (banner above it) and cross-section | plots, in a tab beside the analysis."""
        self.view3d = make_view3d(self.scene, prefer_opengl=prefer_opengl and not self._lazy)
        if self._want_opengl:
            self.view3d.note = "software view while OpenGL loads"
        self._dress_view()
        self.cross = CrossSection()
        self.cross.setToolTip("The marker inside the sensor housing: the robot keeps it centred while it tracks")
        self.plot_dock = PlotDock()
        self.plots = self.plot_dock.plots
        self.banner = SafetyBanner()
        view_box = QtWidgets.QWidget()
        vb = QtWidgets.QVBoxLayout(view_box)
        vb.setContentsMargins(0, 0, 0, 0)
        vb.setSpacing(2)
        vb.addWidget(self.banner)
        vb.addWidget(self.view3d, 1)
        self._view_box = vb
        self.left_split = left = QtWidgets.QSplitter(QtCore.Qt.Vertical)
        left.setObjectName("left_split")
        left.addWidget(view_box)
        cbox = QtWidgets.QGroupBox("Sensor cross-section (marker in the housing)")
        QtWidgets.QVBoxLayout(cbox).addWidget(self.cross)
        left.addWidget(cbox)
        cbox.setMaximumHeight(230)
        left.setStretchFactor(0, 4)
        left.setStretchFactor(1, 1)
        left.setSizes([720, 200])
        self.live_split = QtWidgets.QSplitter(QtCore.Qt.Horizontal)
        self.live_split.setObjectName("live_split")
        self.live_split.addWidget(left)
        self.live_split.addWidget(self.plot_dock)
        self.live_split.setStretchFactor(0, 3)
        self.live_split.setStretchFactor(1, 2)
        self.centre_tabs = QtWidgets.QTabWidget()
        self.centre_tabs.addTab(self.live_split, "Robot and plots")
        self.analysis_tab = AnalysisTab(self.model.cfg)
        self.centre_tabs.addTab(self.analysis_tab, "Analysis")
        self.centre_tabs.setTabToolTip(1, "The dissertation's control-analysis figures for the gains being tried")
        self.setCentralWidget(self.centre_tabs)

    def _build_coat(self) -> None:
        """The Coat tab (2D map) and the coat on the 3D view's panel (``ui.coat_view``)."""
        from .coat_view import CoatTab

        self.coat_tab = CoatTab(self)
        i = self.centre_tabs.addTab(self.coat_tab, "Coat")
        self.centre_tabs.setTabToolTip(i, "The paint film on the panel: taught, played back and their difference")

    def _dress_view(self) -> None:
        self.view3d.setToolTip("The robot as simulated. Drag to orbit, wheel to zoom. Green: the "
                               "operator's marker path; red: the robot's tool path; blue: the program in playback.")
        self.view3d.setMinimumSize(300, 240)

    # ---- loading behind the shown window (lazy) ----
    def _load_behind(self) -> None:
        """Start loading what the lazy window left out, after its first paint, one after the
        other where they would compete for the interpreter: the preset's gains (the Record tab
        shows them), then the compiled kernels (engine worker) and PyOpenGL (a thread; the
        OpenGL view replaces the software view when it is in)."""
        self._behind = True
        self._show_gains(self.record_panel.preset.currentText())
        self._warm_future = self._guard("loading the engine", self.model.warm_up)

    def _start_opengl_import(self) -> None:
        if self._want_opengl:
            import threading

            self._want_opengl = False
            self._gl_loader = threading.Thread(target=_import_opengl, name="opengl import", daemon=True)
            self._gl_loader.start()

    def _poll_behind(self) -> None:
        """(Every status refresh) take in what finished loading behind the window."""
        pend = self._gains_pending
        if pend is not None and pend[1].done():
            self._gains_pending = None
            try:
                self._gain_cache[pend[0]] = pend[1].result()
            except Exception as exc:  # the control section may be missing in a partial engine
                self.record_panel.gains.show_pending(f"no gains: {exc}")
            else:
                self._show_gains(self.record_panel.preset.currentText())
            self._start_opengl_import()
        warm = self._warm_future
        if warm is not None and warm.done():
            self._warm_future = None
            if not warm.cancelled() and warm.exception() is not None:  # the first run will say it again
                print(f"tr400: warming up the engine: {warm.exception()}", file=sys.stderr)
            gc.freeze()  # the loaded kernels and modules, like the window, out of the full passes
        if self._gl_loader is not None and not self._gl_loader.is_alive():
            self._gl_loader = None
            self._upgrade_view()

    def _upgrade_view(self) -> None:
        """The OpenGL view in place of the software one (same place, same paths and ghost)."""
        from .view3d import GLView3D, opengl_available

        if self.view3d.kind == "opengl" or not opengl_available():
            return
        try:
            new = GLView3D(self.scene)
        except Exception:  # a driver that makes a context but not this view: keep the software view
            return
        old, self.view3d = self.view3d, new
        self._dress_view()
        self._view_box.replaceWidget(old, new)
        old.hide()
        old.deleteLater()
        new.set_ghost(self._ghost)
        self._drawn_key = None  # the robot, its paths and the stop drawn again on the next frame

    def _build_controls(self) -> None:
        """The control dock: Record and Playback tabs above the program library."""
        self.record_panel = RecordPanel()
        self.playback_panel = PlaybackPanel()
        self.tabs = QtWidgets.QTabWidget()
        self.tabs.addTab(self._scrolled(self.record_panel), "Record")
        self.tabs.addTab(self._scrolled(self.playback_panel), "Playback")
        self.jog_panel = JogPanel(self.model.jog.ranges())
        self.jog_panel.show_theta(self.model.jog.theta)
        self.tabs.addTab(self._scrolled(self.jog_panel), "Jog")
        self.tabs.setTabToolTip(2, "Move the idle robot (home, or joint by joint) where a playback should start")
        self.library = LibraryPanel()
        progs = QtWidgets.QGroupBox("Programs")
        QtWidgets.QVBoxLayout(progs).addWidget(self.library)
        split = QtWidgets.QSplitter(QtCore.Qt.Vertical)
        split.setObjectName("control_split")
        split.addWidget(self.tabs)
        split.addWidget(progs)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 1)
        self.control_split = split
        dock = QtWidgets.QDockWidget("Control", self)
        dock.setObjectName("control")
        dock.setFeatures(QtWidgets.QDockWidget.DockWidgetMovable | QtWidgets.QDockWidget.DockWidgetFloatable)
        dock.setWidget(split)
        dock.setMinimumWidth(330)
        self.addDockWidget(QtCore.Qt.LeftDockWidgetArea, dock)
        float_button = dock.findChild(QtWidgets.QAbstractButton, "qt_dockwidget_floatbutton")
        if float_button is not None:
            float_button.setToolTip("Detach the control dock into its own window (double-click its title to dock it)")
        self.control_dock = dock

    def _action(self, text: str, slot, shortcut=None, tip: str = "") -> QtGui.QAction:
        a = QtGui.QAction(text, self)
        if shortcut is not None:
            a.setShortcut(QtGui.QKeySequence(shortcut))
        a.setToolTip(tip or text)
        a.setStatusTip(tip or text)
        a.triggered.connect(slot)
        self.addAction(a)  # shortcuts work wherever the focus is in the window
        return a

    def _build_actions(self) -> None:
        K = QtGui.QKeySequence
        self.open_action = self._action("&Open…", self._open_clicked, K.Open, "Open a motion file or a CSV (Ctrl+O)")
        self.save_action = self._action("&Save", self._save_clicked, K.Save, "Save the highlighted program (Ctrl+S)")
        self.save_as_action = self._action("Save &As…", self._save_as_clicked, K.SaveAs,
                                           "Save the highlighted program to a new file")
        self.export_action = self._action("&Export CSV…", self._export_clicked, None,
                                          "Write the highlighted program's samples as CSV")
        self.quit_action = self._action("&Quit", self.close, K.Quit, "Close the application (asks about unsaved work)")
        self.start_action = self._action("Start &recording", self._start_stop_clicked, "Ctrl+R",
                                         "Start recording with the Record tab's settings; while a run goes: stop it")
        self.pause_action = self._action("Pause", self._pause_clicked, "Space", "Pause or resume the run (Space)")
        self.stop_action = self._action("Stop", self._stop_clicked, "Esc",
                                        "Stop the run now and keep what it recorded (Esc)")
        self.diag_action = self._action("&Diagnostics…", lambda: self.diagnostics.show(), None,
                                        "Developer figures: event-loop stalls, engine slices, drawing times")
        self.reset_layout_action = self._action("Reset &layout", self.reset_layout, None, "Back to the default layout")
        self.shortcuts_action = self._action("&Keyboard shortcuts", self._show_shortcuts, K.HelpContents,
                                             "The keyboard shortcuts")
        self.about_action = self._action("&About", self._show_about, None, "Version and the dissertation it is built from")

    def _build_toolbar(self) -> None:
        tb = self.addToolBar("Run")
        tb.setObjectName("run")
        tb.addAction(self.pause_action)
        tb.addAction(self.stop_action)
        tb.addSeparator()
        tb.addWidget(QtWidgets.QLabel(" speed "))
        self.speed = QtWidgets.QComboBox()
        for s in SPEEDS:
            self.speed.addItem(_speed_label(s), s)
        self.speed.setCurrentIndex(SPEEDS.index(1.0))
        self.speed.setToolTip("How fast the simulation runs against the wall clock; max: as fast as it can")
        tb.addWidget(self.speed)

    def _build_menus(self) -> None:
        mb = self.menuBar()
        f = mb.addMenu("&File")
        f.addAction(self.open_action)
        self.recent_menu = f.addMenu("Open &Recent")
        f.addSeparator()
        for a in (self.save_action, self.save_as_action, self.export_action):
            f.addAction(a)
        f.addSeparator()
        f.addAction(self.quit_action)
        r = mb.addMenu("&Run")
        for a in (self.start_action, self.pause_action, self.stop_action):
            r.addAction(a)
        v = mb.addMenu("&View")
        v.addAction(self.diag_action)
        v.addAction(self.reset_layout_action)
        h = mb.addMenu("&Help")
        h.addAction(self.shortcuts_action)
        h.addAction(self.about_action)
        self._fill_recent()

    def _build_status(self) -> None:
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
        sb.addPermanentWidget(self.status_safety, 1)  # never hidden by a passing status message

    def _wire(self) -> None:
        rp, pp, lib = self.record_panel, self.playback_panel, self.library
        for signal, slot in ((rp.start_requested, self._start_stop_clicked), (rp.preset_changed, self._show_gains),
                             (rp.target_changed, self._target_changed), (pp.open_requested, self._open_clicked),
                             (pp.preview_requested, self.preview_playback), (pp.run_requested, self._run_stop_clicked),
                             (lib.selected, self._library_selected), (lib.open_requested, self._open_clicked),
                             (lib.save_requested, self._save_clicked), (lib.save_as_requested, self._save_as_clicked),
                             (lib.export_requested, self._export_clicked), (lib.rename_requested, self._rename),
                             (lib.delete_requested, self.delete_program),
                             (self.jog_panel.jogged, self.jog_joint), (self.jog_panel.home_requested, self.jog_home),
                             (self.speed.currentIndexChanged, self._speed_changed),
                             (rp.params.currentTextChanged, self.model.set_params)):
            signal.connect(slot)
        self._show_gains(rp.preset.currentText())

    def _start_timers(self, autosave_interval_s: float) -> None:
        self._last_tick = time.perf_counter()
        self._owed_s = 0.0  # wall s of simulation the last tick fell short (> 0) or ran ahead (see _sim_tick)
        self.sim_timer = self._start_timer(self._sim_tick, SIM_INTERVAL_MS, precise=True)
        self.render_timer = self._start_timer(self.render, RENDER_INTERVAL_MS)
        self.plot_timer = self._start_timer(self.refresh_plots, PLOT_INTERVAL_MS, precise=True)
        self.autosave_timer = self._start_timer(self._autosave, int(autosave_interval_s * 1000))
        self.stall = StallMeter(5, self)
        self.stall.start()

    @staticmethod
    def _scrolled(w):
        sa = QtWidgets.QScrollArea()
        sa.setWidgetResizable(True)
        sa.setFrameShape(QtWidgets.QFrame.NoFrame)
        sa.setWidget(w)
        return sa

    # ---- layout ----
    @property
    def narrow(self) -> bool:
        """The plots sit in their own tab (the window is narrower than :data:`NARROW_PX`)."""
        return self.centre_tabs.indexOf(self.plot_dock) >= 0

    def _apply_layout(self) -> None:
        want_narrow = self.width() < NARROW_PX
        if want_narrow == self.narrow:
            return
        if want_narrow:
            self.centre_tabs.insertTab(1, self.plot_dock, "Plots")
            self.centre_tabs.setTabText(0, "Robot")
        else:
            self.centre_tabs.removeTab(self.centre_tabs.indexOf(self.plot_dock))
            self.live_split.addWidget(self.plot_dock)
            self.centre_tabs.setTabText(0, "Robot and plots")
            self.plot_dock.show()  # (a tab page's visibility was the tab widget's to decide)
            self._size_live_split()

    def _size_live_split(self) -> None:
        """The plots get 2/5 of the centre, never less than :data:`PLOTS_MIN_PX`."""
        total = max(1, sum(self.live_split.sizes()) or self.centralWidget().width())
        plots = min(max(PLOTS_MIN_PX, 2 * total // 5), total - 320)
        self.live_split.setSizes([total - plots, plots])

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        self._apply_layout()
        if not self.narrow and self.live_split.sizes()[-1] < PLOTS_MIN_PX:
            self._size_live_split()

    def _restore_layout(self) -> None:
        st = self.settings
        self.resizeDocks([self.control_dock], [max(CONTROL_DOCK_PX, self.width() // 5)], QtCore.Qt.Horizontal)
        geo, state, size = st.value("window/geometry"), st.value("window/state"), st.value("window/size")
        if geo is not None:
            self.restoreGeometry(geo)
        if size is not None:  # (some platforms restore the position but not the size)
            self.resize(QtCore.QSize(size))
        if state is not None:
            self.restoreState(state)
        self._apply_layout()

    def _restore_splitters(self) -> None:
        """The splitters' sizes once the window has its size (restored earlier they would be
        scaled to the first, provisional size); without a saved layout, the dock's default width."""
        if self.settings.value("window/state") is None:
            self.resizeDocks([self.control_dock], [max(CONTROL_DOCK_PX, self.width() // 5)], QtCore.Qt.Horizontal)
        for sp in (self.left_split, self.live_split, self.control_split):
            v = self.settings.value(f"window/{sp.objectName()}")
            if v is not None:
                sp.restoreState(v)

    def save_layout(self) -> None:
        st = self.settings
        st.setValue("window/geometry", self.saveGeometry())
        st.setValue("window/state", self.saveState())
        st.setValue("window/size", self.size())
        for sp in (self.left_split, self.live_split, self.control_split):
            st.setValue(f"window/{sp.objectName()}", sp.saveState())
        st.sync()

    def reset_layout(self) -> None:
        for k in self.settings.allKeys():
            if k.startswith("window/"):
                self.settings.remove(k)
        self.addDockWidget(QtCore.Qt.LeftDockWidgetArea, self.control_dock)
        self.control_dock.setFloating(False)
        self.resize(1600, 1000)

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

    def _show_about(self) -> None:
        QtWidgets.QMessageBox.about(self, "About tr400-trainer", about_text())

    def _show_shortcuts(self) -> None:
        QtWidgets.QMessageBox.information(self, "Keyboard shortcuts", shortcuts_text(self, PAD_KEYS))

    # ---- record ----
    def _show_gains(self, preset: str) -> None:
        """The preset's gain table and following speed; computed on the engine's worker when
        the window is lazy (the table fills when they are in), else here."""
        if preset not in self._gain_cache:
            if self._lazy:
                self.record_panel.gains.show_pending("computing the preset's gains …")
                if self._behind and (self._gains_pending is None or self._gains_pending[0] != preset):
                    self._gains_pending = (preset, self.model.request_preset_figures(preset))
                return
            try:
                self._gain_cache[preset] = self.model.preset_figures(preset)
            except Exception as exc:  # the control section may be missing in a partial engine
                self.record_panel.gains.setToolTip(str(exc))
                return
        rows, follow = self._gain_cache[preset]
        self.record_panel.gains.setToolTip(GAINS_TIP)
        self.record_panel.gains.show_gains(rows, GAIN_FIELDS)
        self.record_panel.set_follow_speed(follow)

    def _start_stop_clicked(self, *_):
        """The Start button (and Ctrl+R): start recording, or stop the run that goes."""
        if self.model.running:
            self._stop_clicked()
            return False
        return self.start_record()

    def start_record(self, _settings=None) -> bool:
        def go():
            s = self.record_panel.settings()
            op = s["operator"]
            if s["interactive"]:
                from trainer.record.operator_interactive import InteractiveOperator

                op = InteractiveOperator()
                self.record_panel._emit_target()
                self.record_panel.pad.setFocus()  # the trigger key T reaches it whatever had the focus
            self.model.start_record(op, mode=s["mode"], preset=s["preset"], rate_hz=s["rate_hz"],
                                    speed=s["speed"], gains=s["gains"], background=True)
            return True

        ok = self._guard("starting the recording", go)
        if ok:
            self.stall.reset()  # the diagnostics show the longest stall of the current run
            self.plots.clear_data()
            self.plots.set_playback(False)
            self.view3d.set_ghost(None)
            self._last_tick = time.perf_counter()
        return bool(ok)

    def _target_changed(self, target: dict) -> None:
        op = self.model.operator
        if op is not None and hasattr(op, "set_target"):
            op.set_target(**target)

    # ---- jog ----
    def jog_joint(self, j: int, rad: float) -> None:
        """Jog joint ``j`` (0…4) to ``rad``; the 3D view shows the robot there."""
        if self._guard("jogging", self.model.jog.set_joint, j, rad) is not None:
            self._jogged()

    def jog_home(self) -> None:
        if self._guard("jogging home", self.model.jog.go_home) is not None:
            self._jogged()

    def _jogged(self) -> None:
        self.jog_panel.show_theta(self.model.jog.theta)
        self.render(force=True)

    # ---- the program library ----
    def _refresh_programs(self) -> None:
        lib = self.model.library
        rows = [entry_row(e.info(), e.name) for e in lib.entries]
        self.library.show_entries(rows, lib.selected)
        try:
            name = lib.current().name
        except Exception:
            name = None
        self.playback_panel.set_program_name(name)

    def _library_selected(self, i: int) -> None:
        self.model.library.select(i if i >= 0 else None)
        self._refresh_programs()

    def _rename(self, i: int, name: str) -> None:
        self._guard("renaming the program", self.model.library.rename, i, name)
        self._refresh_programs()

    def ask_delete(self, name: str, saved: bool) -> bool:
        """Confirm a delete (the tests replace this)."""
        note = "Its file on disk stays." if saved else "It is not saved: the recording is lost."
        r = QtWidgets.QMessageBox.question(self, "Delete program", f"Remove “{name}” from the list?\n{note}",
                                           QtWidgets.QMessageBox.Yes | QtWidgets.QMessageBox.No,
                                           QtWidgets.QMessageBox.No)
        return r == QtWidgets.QMessageBox.Yes

    def delete_program(self, i: int) -> bool:
        lib = self.model.library
        if not 0 <= i < len(lib.entries):
            return False
        e = lib.entries[i]
        if not self.ask_delete(e.name, e.saved):
            return False
        self._guard("deleting the program", lib.delete, i)
        self._plan = None
        self._refresh_programs()
        return True

    def save_program(self, index: int, path: str) -> str | None:
        out = self._guard("saving the program", self.model.save, index, path)
        if out is not None:
            self._add_recent(out)
            self.statusBar().showMessage(f"Saved {os.path.basename(out)}", 5000)
            self._refresh_programs()
        return out

    def open_program(self, path: str) -> int | None:
        i = self._guard("opening the program", self.model.open, path)
        if i is not None:
            self._add_recent(str(path))
            self._refresh_programs()
        return i

    def _selected_entry(self, doing: str):
        try:
            return self.model.library.current()
        except Exception as exc:
            self.show_message(Message(f"Nothing to {doing}", str(exc).capitalize() + ".",
                                      "Record a program or open one (File → Open…), then highlight it in "
                                      "the Programs list.", "info"))
            return None

    def _save_clicked(self) -> None:
        e = self._selected_entry("save")
        if e is None:
            return
        if e.saved and e.path:
            self.statusBar().showMessage(f"{e.name} is saved in {e.path}", 5000)
        elif e.path:
            self.save_program(self.model.library.selected, e.path)
        else:
            self._save_as_clicked()

    def _save_as_clicked(self) -> None:
        e = self._selected_entry("save")
        if e is None:
            return
        base = "".join(c if c.isalnum() or c in "-_." else "_" for c in e.name.split(" (")[0])
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save program", base + ".motion.json",
                                                        "Motion files (*.motion.json)")
        if path:
            self.save_program(self.model.library.selected, path)

    def _open_clicked(self) -> None:
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open program", "", PROGRAM_FILES)
        if path:
            self.open_program(path)

    def export_program(self, index: int, path: str) -> str | None:
        out = self._guard("exporting the samples", self.model.library.export_csv, index, path)
        if out is not None:
            n = len(self.model.programs[index].program)
            self.statusBar().showMessage(f"Exported {n} samples to {os.path.basename(out)}", 6000)
        return out

    def _export_clicked(self) -> None:
        e = self._selected_entry("export")
        if e is None:
            return
        base = "".join(c if c.isalnum() or c in "-_." else "_" for c in e.name.split(" (")[0])
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Export samples", base.replace(".motion.json", "")
                                                        + ".csv", "CSV (*.csv)")
        if path:
            self.export_program(self.model.library.selected, path)

    def _add_recent(self, path: str) -> None:
        path = os.path.abspath(path)
        recent = [p for p in (self.settings.value("recent") or []) if p != path]
        self.settings.setValue("recent", [path] + recent[:RECENT_MAX - 1])
        self._fill_recent()

    def _fill_recent(self) -> None:
        self.recent_menu.clear()
        recent = self.settings.value("recent") or []
        if isinstance(recent, str):
            recent = [recent]
        for p in recent:
            a = self.recent_menu.addAction(os.path.basename(p))
            a.setToolTip(p)
            a.triggered.connect(lambda _=False, p=p: self.open_program(p))
        self.recent_menu.setEnabled(bool(recent))

    # drag and drop of program files onto the window
    @staticmethod
    def _dropped_files(ev) -> list[str]:
        md = ev.mimeData()
        if not md.hasUrls():
            return []
        return [u.toLocalFile() for u in md.urls()
                if u.isLocalFile() and u.toLocalFile().lower().endswith((".json", ".csv"))]

    def dragEnterEvent(self, ev):
        if self._dropped_files(ev):
            ev.acceptProposedAction()
        else:
            ev.ignore()

    def dropEvent(self, ev):
        files = self._dropped_files(ev)
        for p in files:
            self.open_program(p)
        if files:
            ev.acceptProposedAction()

    # ---- playback ----
    def _selected_program(self):
        return self.model.library.current().program

    def preview_playback(self, run_after: bool = False) -> bool:
        """Plan the selected program with the panel's settings (in the background); show it when done."""
        def go():
            prog = self._selected_program()
            kw = self.playback_panel.plan_kwargs()
            self._plan = None
            self._plan_key = self._plan_key_of(prog, kw)
            self._plan_future = self.model.request_plan(prog, with_view=True, **kw)
            self._run_after_plan = run_after
            self.playback_panel.summary.setText("planning…")
            self.playback_panel.show_problems(None)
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
        """Show a :class:`trainer.app.planner.PlanView` (computed with the plan, off the UI thread)."""
        self.playback_panel.profiles.show_profiles(view.original, view.retimed)
        self.playback_panel.summary.setText(view.summary)
        self._ghost = view.tool_path
        self.view3d.set_ghost(self._ghost)

    def _plan_key_of(self, prog, kw: dict) -> tuple:
        """What a plan was made from: the program, the panel's keywords and where the robot is
        (the approach starts there)."""
        return (id(prog), repr(kw), repr(self.model.run.robot_theta))

    def _current_plan_key(self):
        try:
            prog = self._selected_program()
        except Exception:
            return None
        return self._plan_key_of(prog, self.playback_panel.plan_kwargs())

    def _run_stop_clicked(self) -> bool:
        """The Run playback button: run, or stop the run that goes."""
        if self.model.running:
            self._stop_clicked()
            return False
        return self.run_playback()

    def run_playback(self) -> bool:
        """Run the previewed plan; plan first (then run) if the settings changed since the preview."""
        if self._plan is not None and self._plan_key == self._current_plan_key():
            return self._start_plan()
        return self.preview_playback(run_after=True)

    def _start_plan(self) -> bool:
        self.coat_tab.playback_started(self._selected_program())
        self._guard("starting the playback", self.model.start_playback, self._plan,
                    preset=self.record_panel.preset.currentText(), background=True)
        if self.model.state in (RunState.STARTING, RunState.RUNNING):
            self.stall.reset()
            self.plots.clear_data()
            self.plots.set_playback(True)
            self.view3d.set_ghost(self._ghost)
            self._last_tick = time.perf_counter()
            return True
        return False

    # ---- transport ----
    def _pause_clicked(self) -> None:
        was_paused = self.model.state == RunState.PAUSED
        self.model.toggle_pause()
        if was_paused:
            self._last_tick = time.perf_counter()

    def _stop_clicked(self) -> None:
        self.model.stop()

    def _speed_changed(self, i: int) -> None:
        rate = self.speed.itemData(i)
        self.model.set_rate(rate)
        self.sim_timer.setInterval(0 if math.isinf(rate) else SIM_INTERVAL_MS)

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
        if m.state != RunState.RUNNING or not math.isfinite(m.rate):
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
        if m.state != RunState.RUNNING:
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
        self.plots.refresh(snap, v.supply_pressure, playback=m.mode == RunMode.PLAYBACK)
        self._plots_key = key
        cost = time.perf_counter() - w0 + self.plots.last_paint_s
        _retime(self.plot_timer, int(max(PLOT_INTERVAL_MS, min(200.0, 2500.0 * cost))))

    def _draw_scene(self) -> None:
        m = self.model
        v = m.view
        snap = v.snapshot(PATH_SECONDS) if v.active else None
        if v.active and not m.jog.active:
            self.view3d.update_scene(v.link_poses(self.scene.n_links), v.marker_pose())
        else:  # idle: home, or where it was jogged to
            links = self.scene.link_poses_from_theta(np.asarray(m.jog.theta if m.jog.active else self._home))
            self.view3d.update_scene(links, links[5] @ np.eye(4))
        if snap is not None and len(snap.data):
            k = max(1, len(snap.data) // 500)
            tool = np.column_stack([snap["tool_x"], snap["tool_y"], snap["tool_z"]])[::k]
            marker = np.column_stack([snap["marker_x"], snap["marker_y"], snap["marker_z"]])[::k]
            if m.mode == RunMode.PLAYBACK or not np.any(marker):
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
        self.status_mode.setText(f"{'recording' if st.mode == RunMode.RECORD else 'playback'} · {st.state}")
        if st.safety_ok:
            text, tip = " SAFE ", "No protective stop: the robot follows its commands."
            style = "background: #2e9d3e; color: white; font-weight: bold;"
        else:
            text, tip = f" {stop_text.short} ", f"{stop_text.cause}\n{stop_text.fix}\n(engine: {st.stop_reason})"
            style = "background: #d22; color: white; font-weight: bold;"
        if self.status_safety.toolTip() != tip:
            self.status_safety.setToolTip(tip)
        fm = self.status_safety.fontMetrics()
        self.status_safety.setText(fm.elidedText(text, QtCore.Qt.ElideRight, max(40, self.status_safety.width())))
        if self.status_safety.styleSheet() != style:  # re-styling every frame re-polishes the status bar
            self.status_safety.setStyleSheet(style)
        self._draw_run_controls(st)
        self._refresh_programs()
        self._poll_plan()
        self._poll_behind()
        while m.messages:
            self.show_message(m.messages.popleft())
        if self.diagnostics.isVisible():
            self.diagnostics.show_figures(self.diagnostic_figures())

    def _draw_run_controls(self, st) -> None:
        """Start becomes Stop while a run goes; Pause/Resume; playback's Run likewise."""
        active = st.state in (RunState.STARTING, RunState.RUNNING, RunState.PAUSED)
        recording = active and st.mode == RunMode.RECORD and self.model.operator is not None
        playing = active and not recording
        rp, pp = self.record_panel, self.playback_panel
        rp.set_running(recording, enabled=not playing)
        pp.set_running(playing, enabled=not recording)
        self.start_action.setText("Stop &recording" if recording else "Start &recording")
        self.start_action.setEnabled(not playing)
        self.pause_action.setText("Resume" if st.state == RunState.PAUSED else "Pause")
        self.pause_action.setEnabled(st.state in (RunState.RUNNING, RunState.PAUSED))
        self.stop_action.setEnabled(active)
        if self.jog_panel.isEnabled() == active:  # no jogging while a run moves the robot
            self.jog_panel.setEnabled(not active)
            if not active:  # where the run left it
                self.jog_panel.show_theta(self.model.jog.theta)

    def diagnostic_figures(self) -> dict:
        """Developer figures for the diagnostics dialog (ms)."""
        m = self.model
        return {"longest event-loop stall this run (ms)": self.stall.max_stall_s * 1e3,
                "longest engine slice (ms)": m.max_tick_wall_s * 1e3,
                "longest redraw (ms)": self.render_wall_max_s * 1e3,
                "plot refreshes": self.plots.refreshes,
                "3D view": self.view3d.kind,
                "render interval (ms)": self.render_timer.interval(),
                "plot interval (ms)": self.plot_timer.interval()}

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
            self._stop_key, self._stop_words = key, explain_stop(st.stop, str(st.mode), st.preset, follow)
        return self._stop_words

    # ---- start and close ----
    def showEvent(self, ev):
        super().showEvent(ev)
        if not self._recovery_offered:
            self._restore_splitters()
            self._recovery_offered = True
            QtCore.QTimer.singleShot(0, self.offer_recovery)
            if self._lazy:  # after the window's first paint: loading must not delay it
                self.centre_tabs.installEventFilter(self)

    # the pad's trigger: T anywhere in the window that does not take the key itself
    def keyPressEvent(self, ev):
        if not (self.record_panel.pad_box.isVisible() and self.record_panel.pad.trigger_key(ev, True)):
            super().keyPressEvent(ev)

    def keyReleaseEvent(self, ev):
        if not (self.record_panel.pad_box.isVisible() and self.record_panel.pad.trigger_key(ev, False)):
            super().keyReleaseEvent(ev)

    def changeEvent(self, ev):
        super().changeEvent(ev)
        if ev.type() == QtCore.QEvent.ActivationChange and not self.isActiveWindow():
            self.record_panel.pad.hold_trigger(False)  # its release would go to another window

    def eventFilter(self, obj, ev):
        if obj is self.centre_tabs and ev.type() == QtCore.QEvent.Paint:
            self.centre_tabs.removeEventFilter(self)
            QtCore.QTimer.singleShot(0, self._load_behind)
        return False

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
        self._guard("saving the window layout", self.save_layout)
        for t in (self.sim_timer, self.render_timer, self.plot_timer, self.autosave_timer):
            t.stop()
        self.stall.stop()
        self.analysis_tab.shutdown()
        self.coat_tab.shutdown()
        self.model.shutdown()
        super().closeEvent(ev)
