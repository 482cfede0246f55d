"""The "Analysis" tab: the dissertation's control-analysis figures, live, for the gains being tried.

Pick a figure (5.3 … 8.4) and a preset; move the positional-gain slider or the oil bulk
modulus, or (Section 6.3) ω0 and S1's coupling term. The figure is computed *and drawn* in a
worker process (:func:`trainer.app.analysis_job.render`: the models, then matplotlib's Agg
canvas to pixels); the tab only shows the pixels, so a slider drag never stalls the window.
While one picture is made, further changes are merged into the next. Stable/unstable is said
in words and colour above the figure, always in view. The tab works on a copy of the
application's configuration: nothing here changes the running simulation.
"""
from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from trainer.config import Config, apply_override, clone
from trainer.params import PRESET_NAMES  # (not trainer.engine.control: that loads scipy at start-up)

FIGURE_TEXT = {
    "5.3": "5.3  |h(jω)| of one servo, ωx, ωφ",
    "5.4": "5.4  error transfer |N(jω)|, P and PI",
    "6.3": "6.3  Nyquist plot, critical points of S",
    "6.4": "6.4  reciprocal plane, eigenvalues of −S",
    "6.5": "6.5  |N_ij(jω)| for S0 and S1",
    "8.1": "8.1  poles/zeros, P, input scaling",
    "8.2": "8.2  poles/zeros, PI, input scaling",
    "8.3": "8.3  poles/zeros, P, internal feedback",
    "8.4": "8.4  poles/zeros, PI, internal feedback",
}
DEFAULT_PRESET = "(the figure's own)"
DEBOUNCE_MS = 120


def _pool():
    import concurrent.futures
    import multiprocessing

    return concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))


class AnalysisTab(QtWidgets.QWidget):
    """Controls and verdict on the left, the figure (pixels from the worker) filling the rest."""

    redrawn = QtCore.Signal(bool)   # emitted after each new picture with the verdict (True = stable)

    def __init__(self, cfg: Config | None = None, parent=None):
        super().__init__(parent)
        self._base = clone(cfg) if cfg is not None else Config()
        self._pool = None
        self._base_bytes = None  # the base configuration, pickled once
        self._future = None      # (request, Future) being made
        self._wanted = None      # the request the controls ask for now
        self._shown = None       # the request of the picture on screen
        self.report = None
        self.stable = None
        self.image: QtGui.QImage | None = None
        self._build()
        self._debounce = QtCore.QTimer(self, singleShot=True, interval=DEBOUNCE_MS)
        self._debounce.timeout.connect(self._submit)
        self._poll = QtCore.QTimer(self, interval=30)
        self._poll.timeout.connect(self._check)
        for sig in (self.figure_box.currentIndexChanged, self.preset_box.currentIndexChanged,
                    self.kp_slider.valueChanged, self.beta.valueChanged, self.omega0.valueChanged,
                    self.s1_coupling.valueChanged):
            sig.connect(self.schedule)
        self._update_enabled()

    def _build(self) -> None:
        form = QtWidgets.QFormLayout()
        self.figure_box = QtWidgets.QComboBox()
        for k, text in FIGURE_TEXT.items():
            self.figure_box.addItem(text, k)
        self.figure_box.setCurrentIndex(list(FIGURE_TEXT).index("8.4"))
        self.figure_box.setSizeAdjustPolicy(QtWidgets.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.figure_box.setMinimumContentsLength(14)
        self.figure_box.setToolTip("Which figure of the dissertation to compute from the models")
        form.addRow("Figure", self.figure_box)
        self.preset_box = QtWidgets.QComboBox()
        self.preset_box.addItems([DEFAULT_PRESET, *PRESET_NAMES])
        self.preset_box.setToolTip("The controller preset whose gains the figure uses")
        form.addRow("Preset", self.preset_box)
        self.kp_slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.kp_slider.setRange(5, 300)            # kp × 0.05 … 3.00
        self.kp_slider.setValue(100)
        self.kp_slider.setToolTip("The positional gain kp as a multiple of the preset's")
        self.kp_label = QtWidgets.QLabel()
        row = QtWidgets.QHBoxLayout()
        row.addWidget(self.kp_slider, 1)
        row.addWidget(self.kp_label)
        form.addRow("kp × preset", row)
        self.beta = self._spin(0.1, 3.0, 0.05, self._base.hydraulics.beta / 1e9, 2)
        self.beta.setToolTip("The oil's bulk modulus β (GPa): stiffer oil, higher hydraulic resonance")
        form.addRow("oil β [GPa]", self.beta)
        self.omega0 = self._spin(2.0, 200.0, 1.0, self._base.analysis.omega0, 1)
        self.omega0.setToolTip("ω0 of (6.31): the bandwidth the Section 6.3 analysis assumes (rad/s)")
        form.addRow("ω0 (6.31) [rad/s]", self.omega0)
        self.s1_coupling = self._spin(0.0, 120.0, 1.0, self._base.analysis.S1[2], 1)
        self.s1_coupling.setToolTip("The lower-left coupling term of S1 (1/s), Section 6.3")
        form.addRow("S1 lower-left [1/s]", self.s1_coupling)
        self.verdict = QtWidgets.QLabel("—")
        self.verdict.setWordWrap(True)
        self.verdict.setMinimumHeight(40)
        self.verdict.setToolTip("What the figure says about stability, in words")
        side = QtWidgets.QWidget()
        sl = QtWidgets.QVBoxLayout(side)
        sl.setContentsMargins(0, 0, 0, 0)
        sl.addLayout(form)
        sl.addStretch(1)
        side.setMaximumWidth(260)
        self.picture = QtWidgets.QLabel()
        self.picture.setAlignment(QtCore.Qt.AlignCenter)
        self.picture.setMinimumSize(240, 200)
        self.picture.setSizePolicy(QtWidgets.QSizePolicy.Ignored, QtWidgets.QSizePolicy.Ignored)
        self.picture.setStyleSheet("background: white;")
        right = QtWidgets.QVBoxLayout()
        right.addWidget(self.verdict)
        right.addWidget(self.picture, 1)
        lay = QtWidgets.QHBoxLayout(self)
        lay.addWidget(side)
        lay.addLayout(right, 1)

    @staticmethod
    def _spin(lo, hi, step, value, decimals):
        s = QtWidgets.QDoubleSpinBox()
        s.setRange(lo, hi)
        s.setSingleStep(step)
        s.setDecimals(decimals)
        s.setValue(value)
        s.setKeyboardTracking(False)
        return s

    # ---- inputs ----
    def figure(self) -> str:
        return self.figure_box.currentData()

    def preset(self) -> str | None:
        p = self.preset_box.currentText()
        return None if p == DEFAULT_PRESET else p

    def overrides(self) -> list[str]:
        """The tab's settings as ``--set`` overrides of the configuration."""
        S1 = list(self._base.analysis.S1)
        S1[2] = self.s1_coupling.value()
        return [f"analysis.kp_scale={self.kp_slider.value() / 100:g}", f"hydraulics.beta={self.beta.value() * 1e9:g}",
                f"analysis.omega0={self.omega0.value():g}", "analysis.S1=" + ",".join(f"{v:g}" for v in S1)]

    def config(self) -> Config:
        """A copy of the configuration with the tab's settings applied."""
        cfg = clone(self._base)
        for a in self.overrides():
            apply_override(cfg, a)
        return cfg

    def _update_enabled(self) -> None:
        six = self.figure().startswith("6")
        for w in (self.preset_box, self.kp_slider, self.beta):
            w.setEnabled(not six)
        for w in (self.omega0, self.s1_coupling):
            w.setEnabled(six)
        self.kp_label.setText(f"{self.kp_slider.value() / 100:.2f}")

    def _request(self):
        """What the controls ask for now: (figure, preset, settings, picture size)."""
        return (self.figure(), self.preset(), self.kp_slider.value(), self.beta.value(), self.omega0.value(),
                self.s1_coupling.value(), self.picture.width(), self.picture.height())

    # ---- recompute / redraw ----
    def schedule(self, *_):
        """A new picture soon (changes within the debounce are merged); later if the tab is hidden."""
        self._update_enabled()
        if self.isVisible():
            self._debounce.start()

    def showEvent(self, ev):
        super().showEvent(ev)
        if self._shown != self._request():
            self._debounce.start()

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        if self.isVisible() and self._shown is not None:
            self._debounce.start()

    def _submit(self) -> None:
        import pickle

        from trainer.app.analysis_job import render_with

        req = self._request()
        self._wanted = req
        if self._future is not None:
            return  # one picture at a time: the newest request goes when this one is done
        if req == self._shown:
            return
        if self._pool is None:
            self._pool = _pool()
        if self._base_bytes is None:
            self._base_bytes = pickle.dumps(self._base)
        dpr = self.devicePixelRatioF()
        self._future = (req, self._pool.submit(render_with, req[0], self._base_bytes, self.overrides(), req[1],
                                               req[6] * dpr, req[7] * dpr, 96.0 * dpr))
        if self.report is None:
            self.verdict.setText("computing …")
        self._poll.start()

    def _check(self) -> None:
        if self._future is None:
            self._poll.stop()
            return
        req, fut = self._future
        if not fut.done():
            return
        self._future = None
        try:
            pic = fut.result()
        except Exception as exc:                      # AnalysisError, ConfigError (a bad value): in words
            if type(exc).__name__ == "BrokenProcessPool":
                self._pool = None
            self._shown = req
            self._say(False, f"cannot compute: {exc}")
        else:
            self._shown = req
            self._show(pic)
        if self._wanted is not None and self._wanted != self._shown:
            self._submit()
        else:
            self._poll.stop()

    def _show(self, pic) -> None:
        self.report = pic.report
        img = QtGui.QImage(pic.rgba, pic.width, pic.height, 4 * pic.width, QtGui.QImage.Format_RGBA8888).copy()
        img.setDevicePixelRatio(self.devicePixelRatioF())
        self.image = img
        self.picture.setPixmap(QtGui.QPixmap.fromImage(img))
        self._say(pic.stable, ("STABLE — " if pic.stable else "UNSTABLE — ") + pic.verdict)
        self.redrawn.emit(pic.stable)

    def wait(self, timeout_ms: int = 60000) -> bool:
        """Finish the pending picture now (tests, screenshots); True if a report is shown."""
        if self._debounce.isActive() or self._shown != self._request():
            self._debounce.stop()
            self._submit()
        while self._future is not None:
            self._future[1].result(timeout=timeout_ms / 1000)
            self._check()
        return self.report is not None

    def _say(self, ok: bool, text: str) -> None:
        self.stable = ok
        col = "#1a7f37" if ok else "#c62828"
        self.verdict.setText(text)
        self.verdict.setStyleSheet(f"color: {col}; font-weight: bold; font-size: 11pt;")

    def shutdown(self) -> None:
        """Stop the timers and the worker (call before the widget goes away)."""
        self._debounce.stop()
        self._poll.stop()
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def closeEvent(self, ev):
        self.shutdown()
        super().closeEvent(ev)
