"""The safety banner above the 3D view: a protective stop's cause and fix in plain words.

An ordinary widget laid out *above* the 3D view, not over it: the OpenGL view is a native
child window, which the window system draws on top of any sibling widget placed over it (so
a banner drawn over the view is on a widget grab but never on the screen).
"""
from __future__ import annotations

from PySide6 import QtWidgets

BANNER_RGB = (198, 24, 24)


class SafetyBanner(QtWidgets.QFrame):
    """Hidden while the robot is safe; on a stop a red band: headline, cause, fix."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("safetyBanner")
        r, g, b = BANNER_RGB
        self.setStyleSheet(f"#safetyBanner {{ background: rgb({r}, {g}, {b}); border-radius: 3px; }}"
                           "QLabel { color: white; }")
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(10, 6, 10, 6)
        lay.setSpacing(2)
        self.headline = QtWidgets.QLabel()
        self.headline.setStyleSheet("font-weight: bold; font-size: 13pt;")
        self.cause = QtWidgets.QLabel()
        self.fix = QtWidgets.QLabel()
        for w in (self.headline, self.cause, self.fix):
            w.setWordWrap(True)
            w.setMinimumWidth(100)
        self.fix.setStyleSheet("font-weight: bold;")
        for w in (self.headline, self.cause, self.fix):
            lay.addWidget(w)
        self.setSizePolicy(QtWidgets.QSizePolicy.Preferred, QtWidgets.QSizePolicy.Maximum)
        self.hide()
        self._shown = None

    def show_stop(self, text) -> None:
        """``text``: a ``trainer.app.safety_text.StopText``, or None to hide the banner."""
        if text == self._shown:
            return
        self._shown = text
        if text is None:
            self.hide()
            return
        self.headline.setText(f"PROTECTIVE STOP — {text.headline}. The robot is held.")
        self.cause.setText(text.cause)
        self.fix.setText(text.fix)
        self.setToolTip(f"{text.cause}\n{text.fix}")
        self.show()
