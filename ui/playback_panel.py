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

from trainer.app.planner import TIMING_HELP, TIMING_MODES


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
        axes = {"x": "x (lateral)", "y": "y (up)", "z": "z (along the reach)"}
        # one row per axis: the shift and the rotation side by side (fits the dock's width)
        kinds = (("d", (-2000, 2000, 10, " mm"), "shift along the base {} axis, mm"),
                 ("r", (-180, 180, 1, "°"), "rotation about the base {} axis, degrees (R = Rz·Ry·Rx)"))
        for col, (prefix, spin, tip) in enumerate(kinds):
            for i, name in enumerate(("x", "y", "z")):
                s = _spin(*spin)
                s.setToolTip(tip.format(axes[name]))
                grid.addWidget(QtWidgets.QLabel(f"{prefix}{name}"), i, 2 * col)
                grid.addWidget(s, i, 2 * col + 1)
                self.fields.append(s)
        grid.setColumnStretch(1, 1)
        grid.setColumnStretch(3, 1)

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
        lay.addLayout(self._program_row())
        self._add_frame_and_tool(lay)
        lay.addLayout(self._timing_form())
        self._timing_changed(self.timing.currentText())
        lay.addLayout(self._buttons())
        self._add_messages(lay)
        # the profiles' two plots are made when first shown or used (they cost the start-up
        # a good share of the window's making, and sit on a tab that is not shown at first)
        self._profiles = None
        self._profiles_box = QtWidgets.QVBoxLayout()
        self._profiles_box.setContentsMargins(0, 0, 0, 0)
        lay.addLayout(self._profiles_box, 1)

    def _program_row(self) -> QtWidgets.QHBoxLayout:
        """The program Preview and Run use, and the Open… button."""
        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("program"))
        self.program = QtWidgets.QLabel("—")
        self.program.setToolTip("The program highlighted in the Programs list below: what Preview and Run use")
        self.program.setStyleSheet("font-weight: bold;")
        self.program.setMinimumWidth(60)
        self.program.setSizePolicy(QtWidgets.QSizePolicy.Ignored, QtWidgets.QSizePolicy.Preferred)
        row.addWidget(self.program, 1)
        openb = QtWidgets.QPushButton("Open…")
        openb.setToolTip("Open a motion file or a CSV into the Programs list (Ctrl+O)")
        openb.clicked.connect(self.open_requested.emit)
        row.addWidget(openb)
        return row

    def _add_frame_and_tool(self, lay: QtWidgets.QVBoxLayout) -> None:
        """The frame change B and the tool F′ (as recorded, or six fields of its own)."""
        box = QtWidgets.QGroupBox("frame change B (work frame in the robot base)")
        QtWidgets.QVBoxLayout(box).addWidget(frame := PoseFields())
        self.frame = frame
        lay.addWidget(box)
        tbox = QtWidgets.QGroupBox("tool F′ (tool tip in the sensor/dummy frame)")
        tl = QtWidgets.QVBoxLayout(tbox)
        self.tool_as_recorded = QtWidgets.QCheckBox("as recorded")
        self.tool_as_recorded.setChecked(True)
        self.tool_as_recorded.setToolTip("Play back with the tool of the recording; untick to give another tool F′")
        tl.addWidget(self.tool_as_recorded)
        self.tool = PoseFields()
        self.tool.setVisible(False)  # shown when "as recorded" is unticked (room for the profiles)
        self.tool_as_recorded.toggled.connect(lambda on: self.tool.setVisible(not on))
        tl.addWidget(self.tool)
        lay.addWidget(tbox)

    def _timing_form(self) -> QtWidgets.QFormLayout:
        """The timing mode (its help below it) and the velocity scale."""
        form = QtWidgets.QFormLayout()
        self.timing = QtWidgets.QComboBox()
        self.timing.addItem("default", None)  # plan_playback's own choice: process if sprayed, else recorded
        self.timing.setItemData(0, TIMING_HELP["default"], QtCore.Qt.ToolTipRole)
        for mode in TIMING_MODES:
            self.timing.addItem(mode, mode)
            self.timing.setItemData(self.timing.count() - 1, TIMING_HELP.get(mode, ""), QtCore.Qt.ToolTipRole)
        self.timing_help = QtWidgets.QLabel()
        self.timing_help.setWordWrap(True)
        self.timing_help.setStyleSheet("color: #555;")
        self.timing.setToolTip("How the program is timed when played back (each mode is explained below it)")
        self.timing.currentTextChanged.connect(self._timing_changed)
        form.addRow("timing", self.timing)
        form.addRow(self.timing_help)
        self.vscale = _spin(0.05, 1.0, 0.05, " ×", 2)
        self.vscale.setValue(1.0)
        self.vscale.setToolTip("fraction of the robot's velocity/acceleration limits the retiming may use")
        form.addRow("velocity scale", self.vscale)
        return form

    def _buttons(self) -> QtWidgets.QHBoxLayout:
        """Preview and Run playback."""
        btns = QtWidgets.QHBoxLayout()
        self.preview = QtWidgets.QPushButton("Preview")
        self.preview.setToolTip("Plan the playback with these settings and show the path and the velocity profiles")
        self.preview.clicked.connect(self.preview_requested.emit)
        self.run = QtWidgets.QPushButton("Run playback")
        self.run.setStyleSheet("font-weight: bold;")
        self.run.setToolTip("Play the program back (plans first if the settings changed); while it plays: stop it")
        self.run.clicked.connect(self.run_requested.emit)
        btns.addWidget(self.preview)
        btns.addWidget(self.run)
        return btns

    def _add_messages(self, lay: QtWidgets.QVBoxLayout) -> None:
        """The plan's summary and, in red, the samples it cannot play."""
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

    @property
    def profiles(self) -> VelocityProfiles:
        """The original and retimed velocity profiles (made at the first use)."""
        if self._profiles is None:
            self._profiles = VelocityProfiles()
            self._profiles_box.addWidget(self._profiles)
        return self._profiles

    def showEvent(self, ev):
        super().showEvent(ev)
        self.profiles  # noqa: B018  (made now, so the panel's layout has it)

    def _timing_changed(self, mode: str) -> None:
        self.timing_help.setText(TIMING_HELP.get(mode, ""))

    def set_program_name(self, name: str | None) -> None:
        text = name or "— (record or open one)"
        if self.program.text() != text:
            self.program.setText(text)
            self.program.setToolTip(f"{text}: the program highlighted in the Programs list")

    def set_running(self, running: bool, enabled: bool = True) -> None:
        """While a playback runs its button stops it; disabled while a recording runs."""
        text = "Stop playback" if running else "Run playback"
        if self.run.text() != text:
            self.run.setText(text)
        self.run.setEnabled(enabled)

    def show_problems(self, lines: list[str] | None) -> None:
        """The reasons a plan was refused, one line per reason (naming the samples), or none."""
        self.problems.setText("\n".join(lines or []))
        self.problems.setVisible(bool(lines))

    def plan_kwargs(self) -> dict:
        """Keywords of ``plan_playback``: frame (4×4 or None), tool (4×4 or None), timing, velocity_scale."""
        return {"frame": None if self.frame.is_identity() else self.frame.pose(),
                "tool": None if self.tool_as_recorded.isChecked() else self.tool.pose(),
                "timing": self.timing.currentData(), "velocity_scale": self.vscale.value()}
