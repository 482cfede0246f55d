"""The Jog tab: move the idle robot home or joint by joint within its limits (degrees shown).

Only collects the values; the window jogs through :class:`trainer.app.jog.Jog` (which clamps
to the limits and refuses while a run goes) and disables the panel during runs.
"""
from __future__ import annotations

import math

from PySide6 import QtCore, QtWidgets


class JogPanel(QtWidgets.QWidget):
    """One spin box and slider per joint (deg, the arm's limits as their range) and Home.
    Emits ``jogged(joint, rad)`` and ``home_requested``."""

    jogged = QtCore.Signal(int, float)
    home_requested = QtCore.Signal()
    STEPS = 10  # slider steps per degree

    def __init__(self, ranges, parent=None):
        super().__init__(parent)
        lay = QtWidgets.QVBoxLayout(self)
        note = QtWidgets.QLabel("Put the robot where the next playback should start: its approach "
                                "move begins here. Only while no run goes.")
        note.setWordWrap(True)
        note.setStyleSheet("color: #555;")
        lay.addWidget(note)
        self.home = QtWidgets.QPushButton("Move to home")
        self.home.setToolTip("The home configuration (θ1…θ5 of the arm's parameters)")
        self.home.clicked.connect(self.home_requested.emit)
        lay.addWidget(self.home)
        self._ranges = list(ranges)
        grid = QtWidgets.QGridLayout()
        self.spins: list[QtWidgets.QDoubleSpinBox] = []
        self.sliders: list[QtWidgets.QSlider] = []
        for r in ranges:
            lo, hi = math.degrees(r.lo_rad), math.degrees(r.hi_rad)
            tip = f"{r.name}: {lo:.1f}° … {hi:.1f}° (the joint's limits)"
            name = QtWidgets.QLabel(r.name.split(" ")[0])
            name.setToolTip(tip)
            spin = QtWidgets.QDoubleSpinBox()
            spin.setRange(lo, hi)
            spin.setDecimals(1)
            spin.setSingleStep(1.0)
            spin.setSuffix("°")
            spin.setKeyboardTracking(False)
            spin.setToolTip(tip)
            slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
            slider.setRange(round(lo * self.STEPS), round(hi * self.STEPS))
            slider.setToolTip(tip)
            limits = QtWidgets.QLabel(f"{lo:.0f}° … {hi:.0f}°")
            limits.setStyleSheet("color: #777;")
            limits.setToolTip(tip)
            row = r.index
            grid.addWidget(name, 2 * row, 0)
            grid.addWidget(spin, 2 * row, 1)
            grid.addWidget(limits, 2 * row, 2)
            grid.addWidget(slider, 2 * row + 1, 0, 1, 3)
            spin.valueChanged.connect(lambda v, j=row: self._emit(j, v))
            slider.valueChanged.connect(lambda v, j=row: self._emit(j, v / self.STEPS))
            self.spins.append(spin)
            self.sliders.append(slider)
        lay.addLayout(grid)
        lay.addStretch(1)

    def _emit(self, j: int, deg: float) -> None:
        if self.signalsBlocked():
            return
        r, spin = self._ranges[j], self.spins[j]
        # the boxes show 0.1°: at either end of the range, the joint's own limit (not its rounding)
        rad = r.hi_rad if deg >= spin.maximum() else r.lo_rad if deg <= spin.minimum() else math.radians(deg)
        self.jogged.emit(j, rad)

    def show_theta(self, theta) -> None:
        """Show the joint angles ``theta`` (rad) without emitting ``jogged``."""
        self.blockSignals(True)
        try:
            for j, v in enumerate(theta):
                deg = math.degrees(v)
                for w, val in ((self.spins[j], deg), (self.sliders[j], round(deg * self.STEPS))):
                    w.blockSignals(True)
                    w.setValue(val)
                    w.blockSignals(False)
        finally:
            self.blockSignals(False)
