"""``python main.py`` (no arguments): the desktop application.

``run()`` makes the QApplication, shows the robot in a start-up window and then the
:class:`ui.main_window.MainWindow` in its place (:mod:`ui.startup`), and runs the event loop. An exception that escapes a slot is shown as a dialog that says what to do (never a
traceback in the window); the traceback goes to stderr for the developer.
"""
from __future__ import annotations

import sys
import traceback


def make_app(argv=None):
    from PySide6 import QtCore, QtWidgets

    # the OpenGL view is a native child window; keep its siblings (the plots) ordinary widgets
    QtCore.QCoreApplication.setAttribute(QtCore.Qt.AA_DontCreateNativeWidgetSiblings, True)
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(list(argv or sys.argv[:1]))
    app.setApplicationName("tr400-trainer")
    return app


def install_excepthook(window) -> None:
    from trainer.app.model import explain

    def hook(etype, value, tb):
        traceback.print_exception(etype, value, tb, file=sys.stderr)
        try:
            window.show_message(explain(value))
        except Exception:
            pass

    sys.excepthook = hook


def no_display_reason() -> str | None:
    """Why no window can open here (Linux without an X or Wayland display), or None.

    Qt aborts the process when its platform plugin cannot connect; say it in one line instead.
    """
    import os

    if not sys.platform.startswith("linux") or os.environ.get("QT_QPA_PLATFORM"):
        return None
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return ("no display: set DISPLAY (or run under Xvfb: xvfb-run python main.py), or "
            "QT_QPA_PLATFORM=offscreen for a window nobody sees")


def run(argv=None) -> int:
    reason = no_display_reason()
    if reason:
        print(f"tr400: cannot open the desktop application: {reason}", file=sys.stderr)
        print("tr400: the headless commands need no display: python main.py --help", file=sys.stderr)
        return 1
    app = make_app(argv)
    from .startup import open_main_window

    # the robot is drawn at once; the main window next; the engine's compiled kernels, PyOpenGL
    # and the gains load behind it, in this process (ui.startup)
    keep = open_main_window(app, on_ready=install_excepthook)  # noqa: F841  (alive while the loop runs)
    return app.exec()
