"""Playback-mode controls: the program, the frame change (6 fields), the tool, timing, velocity scale.

"Preview" plans the playback (``trainer.playback.plan_playback``) and shows the original and
the retimed joint velocity profiles side by side; "Run playback" runs the plan. The window
does both through the application model; this panel only collects the settings.
"""
from __future__ import annotations

import math

import numpy as np
from PySide6 import QtCore, QtWidgets

from .plots import VelocityProfiles

try:
    from trainer.playback.retime import TIMINGS as TIMING_MODES
except ImportError:  # pragma: no cover
    TIMING_MODES = ("optimal", "recorded", "scaled")


def _spin(lo, hi, step, suffix, decimals=1):
    s = QtWidgets.QDoubleSpinBox()
    s.setRange(lo, hi)
    s.setSingleStep(step)
    s.setDecimals(decimals)
    s.setSuffix(suffix)
    return s


class PoseFields(QtWidgets.QWidget):
    """Six fields: dx, dy, dz (mm) and rx, ry, rz (deg; R = Rz·Ry·Rx about the base axes)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        grid = QtWidgets.QGridLayout(self)
        grid.setContentsMargins(0, 0, 0, 0)
        grid.setHorizontalSpacing(4)
        self.fields = []
        for i, name in enumerate(("x", "y", "z")):
            s = _spin(-2000, 2000, 10, " mm")
            grid.addWidget(QtWidgets.QLabel(f"d{name}"), 0, 2 * i)
            grid.addWidget(s, 0, 2 * i + 1)
            self.fields.append(s)
        for i, name in enumerate(("x", "y", "z")):
            s = _spin(-180, 180, 1, "°")
            grid.addWidget(QtWidgets.QLabel(f"r{name}"), 1, 2 * i)
            grid.addWidget(s, 1, 2 * i + 1)
            self.fields.append(s)

    def values(self) -> list[float]:
        return [f.value() for f in self.fields]

    def set_values(self, vals) -> None:
        for f, v in zip(self.fields, vals):
            f.setValue(v)

    def pose(self) -> np.ndarray:
        """4×4 base-frame pose, m and rad (``trainer.playback.frames.pose_from_xyz_rpy``)."""
        from trainer.playback.frames import pose_from_xyz_rpy

        dx, dy, dz, rx, ry, rz = self.values()
        return pose_from_xyz_rpy(dx * 1e-3, dy * 1e-3, dz * 1e-3, math.radians(rx), math.radians(ry), math.radians(rz))

    def is_identity(self) -> bool:
        return all(abs(v) < 1e-12 for v in self.values())


class PlaybackPanel(QtWidgets.QWidget):
    open_requested = QtCore.Signal()
    preview_requested = QtCore.Signal()
    run_requested = QtCore.Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        lay = QtWidgets.QVBoxLayout(self)
        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("program"))
        self.program = QtWidgets.QComboBox()
        self.program.setSizeAdjustPolicy(QtWidgets.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.program.setMinimumContentsLength(16)
        row.addWidget(self.program, 1)
        openb = QtWidgets.QPushButton("Open…")
        openb.clicked.connect(self.open_requested.emit)
        row.addWidget(openb)
        lay.addLayout(row)
        box = QtWidgets.QGroupBox("frame change B (work frame in the robot base)")
        QtWidgets.QVBoxLayout(box).addWidget(frame := PoseFields())
        self.frame = frame
        lay.addWidget(box)
        tbox = QtWidgets.QGroupBox("tool F′ (tool tip in the sensor/dummy frame)")
        tl = QtWidgets.QVBoxLayout(tbox)
        self.tool_as_recorded = QtWidgets.QCheckBox("as recorded")
        self.tool_as_recorded.setChecked(True)
        tl.addWidget(self.tool_as_recorded)
        self.tool = PoseFields()
        self.tool.setVisible(False)  # shown when "as recorded" is unticked (room for the profiles)
        self.tool_as_recorded.toggled.connect(lambda on: self.tool.setVisible(not on))
        tl.addWidget(self.tool)
        lay.addWidget(tbox)
        form = QtWidgets.QFormLayout()
        self.timing = QtWidgets.QComboBox()
        self.timing.addItems(list(TIMING_MODES))
        form.addRow("timing", self.timing)
        self.vscale = _spin(0.05, 1.0, 0.05, " ×", 2)
        self.vscale.setValue(1.0)
        self.vscale.setToolTip("fraction of the robot's velocity/acceleration limits the retiming may use")
        form.addRow("velocity scale", self.vscale)
        lay.addLayout(form)
        btns = QtWidgets.QHBoxLayout()
        self.preview = QtWidgets.QPushButton("Preview")
        self.preview.clicked.connect(self.preview_requested.emit)
        self.run = QtWidgets.QPushButton("Run playback")
        self.run.setStyleSheet("font-weight: bold;")
        self.run.clicked.connect(self.run_requested.emit)
        btns.addWidget(self.preview)
        btns.addWidget(self.run)
        lay.addLayout(btns)
        self.summary = QtWidgets.QLabel("")
        self.summary.setWordWrap(True)
        lay.addWidget(self.summary)
        self.problems = QtWidgets.QLabel("")
        self.problems.setWordWrap(True)
        self.problems.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        self.problems.setStyleSheet("color: #b71c1c;")
        self.problems.setToolTip("Samples drawn red on the path in the 3D view cannot be played with "
                                 "this frame and tool")
        self.problems.hide()
        lay.addWidget(self.problems)
        self.profiles = VelocityProfiles()
        lay.addWidget(self.profiles, 1)

    def show_problems(self, lines: list[str] | None) -> None:
        """The reasons a plan was refused, one line per reason (naming the samples), or none."""
        self.problems.setText("\n".join(lines or []))
        self.problems.setVisible(bool(lines))

    def set_programs(self, names: list[str], current: int | None = None) -> None:
        keep = self.program.currentIndex()
        self.program.blockSignals(True)
        self.program.clear()
        self.program.addItems(names)
        idx = current if current is not None else keep
        if 0 <= idx < len(names):
            self.program.setCurrentIndex(idx)
        self.program.blockSignals(False)

    def plan_kwargs(self) -> dict:
        """Keywords of ``plan_playback``: frame (4×4 or None), tool (4×4 or None), timing, velocity_scale."""
        return {"frame": None if self.frame.is_identity() else self.frame.pose(),
                "tool": None if self.tool_as_recorded.isChecked() else self.tool.pose(),
                "timing": self.timing.currentText(), "velocity_scale": self.vscale.value()}
