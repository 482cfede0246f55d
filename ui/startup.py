"""Start-up in steps: a window with the robot drawn at once, the usable main window next, the
rest behind it.

:class:`StartupWindow` needs only Qt, numpy and the robot's URDF: it paints the robot in its
home pose (the software 3D view) at once, while a thread imports what the main window needs
(pyqtgraph, the application model: :data:`HEAVY_MODULES`). Then the
:class:`ui.main_window.MainWindow` takes its place, at the same geometry, built *lazy*: what a
user does not need in the first seconds loads behind it — PyOpenGL (the OpenGL view replaces
the software view), the preset's gain table, the compiled kernels and the simulation (a warm-up
run on the engine's worker; a Start meanwhile waits for it), toppra and scipy's optimisers (in
the planner's and the analysis' worker processes, at their first use).
"""
from __future__ import annotations

import threading
import time

from PySide6 import QtCore, QtWidgets

#: What the main window needs, imported off the UI thread while the start-up window shows
#: (not toppra, scipy's optimisers, PyOpenGL or PyBullet: those load behind the main window).
HEAVY_MODULES = ("numpy", "pyqtgraph", "trainer.app.model", "trainer.record.operators", "ui.main_window")


class StartupWindow(QtWidgets.QMainWindow):
    """The robot at home and a line saying what is loading; ``painted_at`` (perf_counter s)."""

    def __init__(self):
        super().__init__()
        from robot_models import tr400
        from trainer.engine.scene import RobotScene

        from .view3d import SoftwareView3D

        self.setWindowTitle("TR400 direct-training simulator")
        scene = RobotScene(tr400.DEFAULT)
        self.view = SoftwareView3D(scene)
        links = scene.link_poses_from_theta(tr400.home_theta(tr400.DEFAULT))
        self.view.update_scene(links, links[5])
        box = QtWidgets.QWidget()
        lay = QtWidgets.QVBoxLayout(box)
        self.label = QtWidgets.QLabel("Opening the window …")
        self.label.setStyleSheet("font-size: 12pt; padding: 6px;")
        lay.addWidget(self.label)
        lay.addWidget(self.view, 1)
        self.setCentralWidget(box)
        self.view.installEventFilter(self)
        self.resize(1600, 1000)
        self.painted_at = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._import, name="startup imports", daemon=True)

    def eventFilter(self, obj, ev):
        if obj is self.view and ev.type() == QtCore.QEvent.Paint and self.painted_at is None:
            QtCore.QTimer.singleShot(0, self._mark)  # once the view's paint is done
        return False

    def _mark(self) -> None:
        if self.painted_at is None:
            self.painted_at = time.perf_counter()

    def start_loading(self) -> None:
        self._thread.start()

    def loaded(self) -> bool:
        return not self._thread.is_alive() and self._thread.ident is not None

    def _import(self) -> None:
        import importlib

        try:
            for name in HEAVY_MODULES:
                importlib.import_module(name)
        except BaseException as exc:  # reported by the caller, on the UI thread
            self.error = exc


def open_main_window(app, startup: StartupWindow | None = None, on_ready=None):
    """Show the start-up window, import behind it, then build and show the main window.

    ``on_ready(window)`` is called with the main window once it is shown."""
    startup = startup or StartupWindow()
    startup.show()
    startup.start_loading()
    timer = QtCore.QTimer(startup)
    timer.setInterval(20)

    def poll():
        if not startup.loaded():
            return
        timer.stop()
        if startup.error is not None:
            startup.label.setText(f"Cannot start: {startup.error}")
            return
        from .main_window import MainWindow

        win = MainWindow(lazy=True)
        win.setGeometry(startup.geometry())
        win.show()
        startup.close()
        if on_ready is not None:
            on_ready(win)

    timer.timeout.connect(poll)
    timer.start()
    return startup
