"""Record-mode controls: operator motion, configuration, controller preset and gains, speed, rate.

The interactive operator is driven from :class:`OperatorPad`: drag in the pad to move the
marker in the stroke plane (lateral, height), the mouse wheel over the pad moves it along the
gun axis (depth), two sliders tilt it about the marker's x and y axes. The pad only sets the
target of a :class:`trainer.record.operator_interactive.InteractiveOperator`; the operator smooths it.
"""
from __future__ import annotations

import math

from PySide6 import QtCore, QtGui, QtWidgets

from trainer.errors import ConfigError
from trainer.record.operators import BUILTINS
from trainer.record.operator_interactive import InteractiveLimits

from trainer.params import PRESET_NAMES

INTERACTIVE = "interactive (pad)"
FROM_FILE = "from file…"


_SPEEDS: dict = {}


def builtin_speed(name: str, factor: float) -> float | None:
    """m/s the built-in operator ``name`` moves its marker at with the speed ``factor``
    (None for motions without a path speed: a step, a hold)."""
    key = (name, round(float(factor), 3))
    if key not in _SPEEDS:
        from trainer.record.operators import make_operator

        try:
            _SPEEDS[key] = getattr(make_operator(name, float(factor)), "speed", None)
        except Exception:
            _SPEEDS[key] = None
    return _SPEEDS[key]


#: The pad's keys and mouse, for Help → Keyboard shortcuts.
PAD_KEYS = (("T (hold)", "spray while held: the interactive operator's gun trigger"),
            ("drag", "move the marker in the stroke plane (on the pad)"),
            ("wheel", "move the marker along the gun axis (on the pad)"))
TRIGGER_KEY = QtCore.Qt.Key_T
SPRAY_RGB = (230, 100, 20)   # the cursor's colour while the gun sprays


class OperatorPad(QtWidgets.QWidget):
    """A 2D pad: the target (u, v) in the stroke plane; wheel = depth w. Emits ``moved(u, v, w)`` in m.

    The stroke plane is drawn in its true proportions (``2·u_m`` by ``2·v_m``) with a mm scale,
    inside a margin so the cursor is never cut at the edges; ``tilt`` (rad, about x and y) is
    shown with the position and depth. The gun trigger: hold T (as a gun's trigger is held) or
    latch the Spray button; while it sprays the cursor is a paint-coloured spray cone
    (``spraying``; ``trigger_changed(bool)``).
    """

    moved = QtCore.Signal(float, float, float)
    trigger_changed = QtCore.Signal(bool)
    MARGIN = 22  # px around the plane: the cursor and the scale's labels

    def __init__(self, limits: InteractiveLimits | None = None, parent=None):
        super().__init__(parent)
        self.lim = limits or InteractiveLimits()
        self.u = self.v = self.w = 0.0
        self.tilt = (0.0, 0.0)
        self._held = self._latched = False
        self.setMinimumSize(220, 190)
        self.setCursor(QtCore.Qt.CrossCursor)
        self.setFocusPolicy(QtCore.Qt.StrongFocus)  # the trigger key reaches it once clicked
        self.setToolTip("Drag to move the marker in the stroke plane (true proportions, mm); the wheel moves "
                        "it along the gun axis (depth); hold T to spray")

    # ---- the trigger ----
    @property
    def spraying(self) -> bool:
        """The gun sprays: T held or the Spray button latched."""
        return self._held or self._latched

    def _set_trigger(self, held=None, latched=None) -> None:
        was = self.spraying
        self._held = self._held if held is None else bool(held)
        self._latched = self._latched if latched is None else bool(latched)
        if self.spraying != was:
            self.trigger_changed.emit(self.spraying)
            self.update()

    def hold_trigger(self, on: bool) -> None:
        self._set_trigger(held=on)

    def latch_trigger(self, on: bool) -> None:
        self._set_trigger(latched=on)

    def trigger_key(self, ev, pressed: bool) -> bool:
        """Take a T press/release (not the keyboard's auto-repeat); True if it was the trigger."""
        if ev.key() != TRIGGER_KEY or ev.modifiers() & ~QtCore.Qt.KeypadModifier:
            return False
        if not ev.isAutoRepeat():
            self.hold_trigger(pressed)
        return True

    def keyPressEvent(self, ev):
        if not self.trigger_key(ev, True):
            super().keyPressEvent(ev)

    def keyReleaseEvent(self, ev):
        if not self.trigger_key(ev, False):
            super().keyReleaseEvent(ev)

    def plane_rect(self) -> QtCore.QRectF:
        """Where the stroke plane is drawn: the largest rectangle of its proportions inside the margin."""
        m = self.MARGIN
        W, H = max(1, self.width() - 2 * m), max(1, self.height() - 2 * m - 16)
        aspect = self.lim.u_m / self.lim.v_m
        w, h = (W, W / aspect) if W / aspect <= H else (H * aspect, H)
        return QtCore.QRectF(m + (W - w) / 2, m + (H - h) / 2, w, h)

    def _to_uv(self, pos: QtCore.QPointF):
        r = self.plane_rect()
        fx = (pos.x() - r.left()) / r.width()
        fy = (pos.y() - r.top()) / r.height()
        u = (2 * fx - 1) * self.lim.u_m
        v = (1 - 2 * fy) * self.lim.v_m
        return max(-self.lim.u_m, min(self.lim.u_m, u)), max(-self.lim.v_m, min(self.lim.v_m, v))

    def set_uv(self, u: float, v: float) -> None:
        self.u, self.v = u, v
        self.moved.emit(self.u, self.v, self.w)
        self.update()

    def set_tilt(self, tx: float, ty: float) -> None:
        self.tilt = (tx, ty)
        self.update()

    def mousePressEvent(self, ev):
        self.set_uv(*self._to_uv(ev.position()))

    def mouseMoveEvent(self, ev):
        if ev.buttons() & QtCore.Qt.LeftButton:
            self.set_uv(*self._to_uv(ev.position()))

    def wheelEvent(self, ev):
        self.w = max(self.lim.w_min_m, min(self.lim.w_max_m, self.w + 0.01 * ev.angleDelta().y() / 120))
        self.moved.emit(self.u, self.v, self.w)
        self.update()

    def paintEvent(self, ev):
        p = QtGui.QPainter(self)
        p.setRenderHint(QtGui.QPainter.Antialiasing, True)
        p.fillRect(self.rect(), QtGui.QColor(250, 250, 247))
        r = self.plane_rect()
        p.fillRect(r, QtGui.QColor(240, 240, 228))
        p.setPen(QtGui.QPen(QtGui.QColor(150, 150, 140), 1))
        p.drawRect(r)
        # mm scale: a tick every 100 mm, labelled every 200 mm, on the bottom and left edges
        p.setFont(QtGui.QFont(p.font().family(), 7))
        sx, sy = r.width() / (2e3 * self.lim.u_m), r.height() / (2e3 * self.lim.v_m)  # px per mm
        for mm in range(-int(self.lim.u_m * 1e3) // 100 * 100, int(self.lim.u_m * 1e3) + 1, 100):
            x = r.center().x() + mm * sx
            p.drawLine(QtCore.QPointF(x, r.bottom()), QtCore.QPointF(x, r.bottom() + 4))
            if mm % 200 == 0:
                p.drawText(QtCore.QRectF(x - 20, r.bottom() + 4, 40, 12), QtCore.Qt.AlignCenter, f"{mm}")
        for mm in range(-int(self.lim.v_m * 1e3) // 100 * 100, int(self.lim.v_m * 1e3) + 1, 100):
            y = r.center().y() - mm * sy
            p.drawLine(QtCore.QPointF(r.left() - 4, y), QtCore.QPointF(r.left(), y))
            if mm % 200 == 0:
                p.drawText(QtCore.QRectF(0, y - 6, r.left() - 5, 12), QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter,
                           f"{mm}")
        p.setPen(QtGui.QPen(QtGui.QColor(170, 170, 160), 1, QtCore.Qt.DashLine))
        p.drawLine(QtCore.QPointF(r.center().x(), r.top()), QtCore.QPointF(r.center().x(), r.bottom()))
        p.drawLine(QtCore.QPointF(r.left(), r.center().y()), QtCore.QPointF(r.right(), r.center().y()))
        x = r.left() + (self.u / self.lim.u_m + 1) * 0.5 * r.width()
        y = r.top() + (1 - self.v / self.lim.v_m) * 0.5 * r.height()
        rad = 5 + 14 * (self.w - self.lim.w_min_m) / (self.lim.w_max_m - self.lim.w_min_m)
        if self.spraying:  # a spray cone: the paint's colour, rays out of the gun's spot
            c = QtGui.QColor(*SPRAY_RGB)
            p.setPen(QtGui.QPen(c, 1.5))
            for k in range(12):
                a = k * math.pi / 6
                p.drawLine(QtCore.QPointF(x + 0.5 * rad * math.cos(a), y + 0.5 * rad * math.sin(a)),
                           QtCore.QPointF(x + 1.6 * rad * math.cos(a), y + 1.6 * rad * math.sin(a)))
            p.setPen(QtGui.QPen(c.darker(140), 2))
            p.setBrush(QtGui.QColor(*SPRAY_RGB, 170))
        else:
            p.setPen(QtGui.QPen(QtGui.QColor(20, 110, 20), 2))
            p.setBrush(QtGui.QColor(60, 170, 60, 90))
        p.drawEllipse(QtCore.QPointF(x, y), rad, rad)
        p.setPen(QtGui.QColor(60, 60, 60))
        p.setFont(QtGui.QFont(p.font().family(), 8))
        tx, ty = (math.degrees(a) for a in self.tilt)
        p.drawText(QtCore.QRectF(4, self.height() - 16, self.width() - 8, 14), QtCore.Qt.AlignLeft,
                   f"u {self.u * 1e3:+.0f}  v {self.v * 1e3:+.0f}  depth {self.w * 1e3:+.0f} mm  "
                   f"tilt {tx:+.0f}°/{ty:+.0f}°")
        p.drawText(QtCore.QRectF(4, 2, self.width() - 8, 14), QtCore.Qt.AlignRight, "mm")
        if self.spraying:
            p.setPen(QtGui.QColor(*SPRAY_RGB).darker(130))
            f = QtGui.QFont(p.font().family(), 8)
            f.setBold(True)
            p.setFont(f)
            p.drawText(QtCore.QRectF(4, 2, self.width() - 8, 14), QtCore.Qt.AlignLeft, "SPRAYING")
        p.end()


EXACT_ROLE = QtCore.Qt.UserRole + 1


def gain_text(v: float) -> str:
    """A gain in at most ~7 characters: 3 significant digits, a short exponent ("5.51e-4")."""
    if math.isinf(v):
        return "inf"
    t = f"{v:.3g}" if v == 0 or 0.01 <= abs(v) < 1e5 else f"{v:.2e}"
    if "e" in t:
        m, e = t.split("e")
        t = f"{m}e{int(e)}"
    return t


GAINS_TIP = "The preset's gains per servo; edit a cell to try another value (applied at Start)"

#: Short row names of the gain table (the full name and unit are the row's tooltip).
GAIN_SYMBOLS = {"g_tau": "gτ", "g_v": "gv"}


class GainsTable(QtWidgets.QTableWidget):
    """The preset's gains per servo, editable; ``gains()`` returns a list of 5 dicts."""

    def __init__(self, parent=None):
        super().__init__(0, 5, parent)
        self.setHorizontalHeaderLabels([f"S{j + 1}" for j in range(5)])
        for j in range(5):
            self.horizontalHeaderItem(j).setToolTip(f"servo {j + 1}")
        self.horizontalHeader().setSectionResizeMode(QtWidgets.QHeaderView.Stretch)
        self.verticalHeader().setDefaultSectionSize(20)
        self.setMaximumHeight(130)
        f = self.font()
        f.setPointSizeF(max(7.0, f.pointSizeF() - 1))  # five servos' values side by side in the dock
        self.setFont(f)
        self._rows: list[dict] = []
        self._names: list[str] = []

    def show_pending(self, text: str) -> None:
        """No gains yet: one row saying so (``gains()`` is then empty: the preset's own apply)."""
        self._rows, self._names = [], []
        self.setToolTip(text)
        self.setRowCount(1)
        self.setVerticalHeaderItem(0, QtWidgets.QTableWidgetItem(""))
        item = QtWidgets.QTableWidgetItem(text)
        item.setFlags(QtCore.Qt.ItemIsEnabled)
        self.setItem(0, 0, item)
        self.setSpan(0, 0, 1, self.columnCount())

    def show_gains(self, rows: list[dict], fields: dict) -> None:
        self.clearSpans()
        self._rows = [dict(r) for r in rows]
        names = []
        for r in rows:
            for n, unit in fields[r["kind"]]:
                label = f"{n} ({unit})"
                if (n, label) not in names:
                    names.append((n, label))
        self._names = [n for n, _ in names]
        self.blockSignals(True)
        self.setRowCount(len(names))
        for i, (n, lab) in enumerate(names):  # short row names (the columns need the width); units in the tooltip
            head = QtWidgets.QTableWidgetItem(GAIN_SYMBOLS.get(n, n))
            head.setToolTip(lab)
            self.setVerticalHeaderItem(i, head)
        for j, r in enumerate(rows):
            for i, n in enumerate(self._names):
                if n in r:
                    v = r[n]
                    item = QtWidgets.QTableWidgetItem(gain_text(v))
                    item.setData(EXACT_ROLE, (item.text(), v))  # the shown text stands for the exact value
                    item.setToolTip(f"{v!r}")
                else:
                    item = QtWidgets.QTableWidgetItem("—")
                    item.setFlags(QtCore.Qt.ItemIsEnabled)
                self.setItem(i, j, item)
        self.blockSignals(False)

    def gains(self) -> list[dict]:
        """The table's values (raises ConfigError naming a cell that is not a number)."""
        out = []
        for j, r in enumerate(self._rows):
            d = {"kind": r["kind"]}
            for i, n in enumerate(self._names):
                if n in r:
                    item = self.item(i, j)
                    text = item.text().strip()
                    exact = item.data(EXACT_ROLE)
                    if exact is not None and exact[0] == text:  # not edited: the preset's own value
                        d[n] = float(exact[1])
                        continue
                    try:
                        d[n] = float(text)
                    except ValueError:
                        raise ConfigError(f"gain table, servo {j + 1}, {n}: {text!r} is not a number") from None
            out.append(d)
        return out

    def edited(self) -> bool:
        try:
            now = self.gains()
        except ValueError:
            return True
        return any(abs(a[k] - b[k]) > 1e-12 * max(1.0, abs(b[k])) if math.isfinite(b[k]) else a[k] != b[k]
                   for a, b in zip(now, self._rows) for k in b if k != "kind")


class RecordPanel(QtWidgets.QWidget):
    """Emits ``start_requested`` with the settings dict; the window starts the run."""

    start_requested = QtCore.Signal(dict)
    preset_changed = QtCore.Signal(str)
    target_changed = QtCore.Signal(dict)

    def __init__(self, parent=None):
        super().__init__(parent)
        form = self._form = QtWidgets.QFormLayout()
        form.setFieldGrowthPolicy(QtWidgets.QFormLayout.AllNonFixedFieldsGrow)
        self._add_operator_rows(form)
        self._add_model_rows(form)
        self._make_start_controls()
        self._make_pad_box()

        lay = QtWidgets.QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(QtWidgets.QLabel("gains (editable; applied at start)"))
        lay.addWidget(self.gains)
        lay.addWidget(self.speed_warning)
        lay.addWidget(self.start)
        lay.addWidget(self.pad_box)
        lay.addStretch(1)
        self.operator.currentTextChanged.connect(self._operator_changed)
        self.preset.currentTextChanged.connect(self.preset_changed.emit)
        self.speed.valueChanged.connect(lambda *_: self._check_speed())
        self._operator_changed(self.operator.currentText())

    def _add_operator_rows(self, form: QtWidgets.QFormLayout) -> None:
        """The operator's rows: its motion, the file it reads (shown for "from file…"), its speed."""
        self.operator = QtWidgets.QComboBox()
        self.operator.addItems(list(BUILTINS) + [INTERACTIVE, FROM_FILE])
        self.operator.setToolTip("How the operator moves the marker: a built-in stroke pattern, the pad "
                                 "(you move it with the mouse) or a motion file")
        form.addRow("operator motion", self.operator)
        self.file_row = QtWidgets.QWidget()
        fr = QtWidgets.QHBoxLayout(self.file_row)
        fr.setContentsMargins(0, 0, 0, 0)
        self.file_edit = QtWidgets.QLineEdit()
        self.file_edit.setPlaceholderText("*.motion.json or *.csv")
        self.file_edit.setToolTip("The operator's motion: a motion file or a CSV of samples (t, x, y, z, qx, qy, qz, qw)")
        browse = QtWidgets.QPushButton("…")
        browse.setFixedWidth(28)
        browse.setToolTip("Choose the operator's motion file")
        browse.clicked.connect(self._browse)
        fr.addWidget(self.file_edit)
        fr.addWidget(browse)
        form.addRow("operator file", self.file_row)
        self.speed = QtWidgets.QDoubleSpinBox()
        self.speed.setRange(0.1, 5.0)
        self.speed.setSingleStep(0.1)
        self.speed.setValue(1.0)
        self.speed.setSuffix(" ×")
        self.speed.setToolTip("The operator's speed as a factor of the pattern's own (zigzag: 1 × = 0.3 m/s)")
        form.addRow("operator speed", self.speed)

    def _add_model_rows(self, form: QtWidgets.QFormLayout) -> None:
        """The robot's rows: configuration, controller preset, parameter set, recording rate."""
        self.config = QtWidgets.QComboBox()
        self.config.addItems(["hand-operated", "assisted"])
        self.config.setToolTip("hand-operated: the sensor is on the robot and the operator moves the marker "
                               "(2.11); assisted: the operator moves the tool itself (4.1)")
        form.addRow("configuration", self.config)
        self.preset = QtWidgets.QComboBox()
        self.preset.addItems(list(PRESET_NAMES))
        self.preset.setCurrentText("fb-pi")
        self.preset.setToolTip("The servo controllers: 1–6 Table A4.1, zn-* Ziegler–Nichols, fb-* with "
                               "pressure and velocity feedback (8.4; fb-pi follows the fastest strokes)")
        form.addRow("controller preset", self.preset)
        self.params = QtWidgets.QComboBox()
        self.params.addItems(["printed", "identified"])
        self.params.setToolTip("The model's parameter set for record and playback: printed (the dissertation's "
                               "constants) or identified (fitted so that Table A4.1 behaves as the experiments "
                               "did; docs/fidelity.md); as --params on the command line")
        form.addRow("parameter set", self.params)
        self.rate = QtWidgets.QDoubleSpinBox()
        self.rate.setRange(1.0, 1000.0)
        self.rate.setValue(80.0)
        self.rate.setSuffix(" Hz")
        self.rate.setToolTip("Samples per second written to the program")
        form.addRow("recording rate", self.rate)

    def _make_start_controls(self) -> None:
        """The gains table, the warning of a speed the pattern cannot have, the start button."""
        self.gains = GainsTable()
        self.gains.setToolTip(GAINS_TIP)
        self.speed_warning = QtWidgets.QLabel()
        self.speed_warning.setWordWrap(True)
        self.speed_warning.setStyleSheet("color: #8a4b00; background: #fff3cd; padding: 4px;")
        self.speed_warning.hide()
        self.start = QtWidgets.QPushButton("Start recording")
        self.start.setStyleSheet("font-weight: bold;")
        self.start.clicked.connect(self._start)
        self.start.setToolTip("Start recording with these settings (Ctrl+R); while recording: stop (Esc)")

    def _make_pad_box(self) -> None:
        """The interactive operator's box: the pad, the trigger button, the two tilt sliders."""
        self.pad_box = QtWidgets.QGroupBox("Interactive operator")
        pb = QtWidgets.QVBoxLayout(self.pad_box)
        self.pad = OperatorPad()
        pb.addWidget(self.pad)
        self.spray_button = QtWidgets.QPushButton("Spray (or hold T)")
        self.spray_button.setCheckable(True)
        self.spray_button.setStyleSheet("QPushButton:checked { background: rgb%s; color: white; font-weight: bold; }"
                                        % (SPRAY_RGB,))
        self.spray_button.setToolTip("The gun trigger: latched on while pressed in; or hold T over the window "
                                     "(the pad clicked) to spray only while held. Recorded with each sample.")
        self.spray_button.toggled.connect(self.pad.latch_trigger)
        pb.addWidget(self.spray_button)
        self.tilt_x = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.tilt_y = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        tl = QtWidgets.QFormLayout()
        lim = self.pad.lim
        for s, name in ((self.tilt_x, "tilt about x"), (self.tilt_y, "tilt about y")):
            s.setRange(-int(math.degrees(lim.tilt_rad)), int(math.degrees(lim.tilt_rad)))
            s.valueChanged.connect(self._emit_target)
            s.setToolTip(f"Tilt the marker {name[5:]} (degrees), within ±{math.degrees(lim.tilt_rad):.0f}°")
            tl.addRow(f"{name} (deg)", s)
        pb.addLayout(tl)
        self.pad.moved.connect(lambda *a: self._emit_target())
        self.pad.trigger_changed.connect(lambda *a: self._emit_target())

    def _operator_changed(self, text: str) -> None:
        self._form.setRowVisible(self.file_row, text == FROM_FILE)
        self.pad_box.setVisible(text == INTERACTIVE)
        if text == INTERACTIVE:  # the pad next (the operator box would take the trigger key T)
            QtCore.QTimer.singleShot(0, self.pad.setFocus)
        self.speed.setEnabled(text != INTERACTIVE)
        self._check_speed()

    def _browse(self) -> None:
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Operator motion file", "",
                                                        "Motion files (*.motion.json *.json *.csv)")
        if path:
            self.file_edit.setText(path)

    def _emit_target(self) -> None:
        self.pad.set_tilt(math.radians(self.tilt_x.value()), math.radians(self.tilt_y.value()))
        self.target_changed.emit({"u": self.pad.u, "v": self.pad.v, "w": self.pad.w,
                                  "tilt_x": math.radians(self.tilt_x.value()),
                                  "tilt_y": math.radians(self.tilt_y.value()),
                                  "spray": 1.0 if self.pad.spraying else 0.0})

    def settings(self) -> dict:
        op = self.operator.currentText()
        if op == FROM_FILE:
            op = self.file_edit.text().strip()
            if not op:
                raise ConfigError("operator file: none chosen (the … button picks one)")
        return {"operator": op, "interactive": op == INTERACTIVE, "speed": self.speed.value(),
                "mode": self.config.currentText(), "preset": self.preset.currentText(),
                "rate_hz": self.rate.value(), "gains": self.gains.gains() if self.gains.edited() else None}

    def set_running(self, running: bool, enabled: bool = True) -> None:
        """While a recording runs, Start is Stop; disabled while a playback runs."""
        text = "Stop recording" if running else "Start recording"
        if self.start.text() != text:
            self.start.setText(text)
            self.start.setStyleSheet("font-weight: bold;" + (" background: #c62828; color: white;" if running else ""))
        self.start.setEnabled(enabled)

    def set_follow_speed(self, v_mps: float | None) -> None:
        """The preset's following speed v_P (m/s, ``trainer.app.safety_text``): warn when the
        operator or the pad asks for more."""
        self._follow = v_mps
        self._check_speed()

    def _check_speed(self) -> None:
        v = getattr(self, "_follow", None)
        want = self.asked_speed()
        if v is not None and want is not None and want > v:
            self.speed_warning.setText(f"⚠ preset {self.preset.currentText()} follows at most ≈ "
                                       f"{v * 100:.0f} cm/s; this motion asks up to {want * 100:.0f} cm/s — "
                                       "the tool will leave the sensor. Choose fb-pi or slow down.")
            self.speed_warning.show()
        else:
            self.speed_warning.hide()

    def asked_speed(self) -> float | None:
        """m/s the chosen operator motion moves at (the pad: its fastest target speed)."""
        op = self.operator.currentText()
        if op == INTERACTIVE:
            return float(self.pad.lim.speed_mps) if hasattr(self.pad.lim, "speed_mps") else None
        if op in BUILTINS:
            return builtin_speed(op, self.speed.value())
        return None

    def _start(self) -> None:
        self.start_requested.emit({})
