"""The "Analysis" tab: the dissertation's control-analysis figures, live, for the gains being tried.

Pick a figure (5.3 … 8.4) and a preset; move the positional-gain slider or the oil bulk
modulus, or (Section 6.3) ω0 and S1's coupling term; the matplotlib figure is recomputed from
the models (in a worker thread: :func:`trainer.studies.analysis.figures.compute`) and redrawn on a
FigureCanvasQTAgg. Stable/unstable is said in words and colour. The tab works on a copy of the
application's configuration: nothing here changes the running simulation.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from PySide6 import QtCore, QtWidgets

from trainer.config import Config, apply_override, clone
from trainer.engine.control import PRESET_NAMES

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
#: Figures whose compact (narrow) form stacks panels and needs a tall canvas.
FIGS_TALL = ("5.3", "6.5", "8.1", "8.2", "8.3", "8.4")


class AnalysisTab(QtWidgets.QWidget):
    """Figure picker, gain/parameter controls, a verdict line and the figure."""

    redrawn = QtCore.Signal(bool)   # emitted after each redraw with the verdict (True = stable)

    def __init__(self, cfg: Config | None = None, parent=None):
        super().__init__(parent)
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
        from matplotlib.figure import Figure

        self._base = clone(cfg) if cfg is not None else Config()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="analysis")
        self._future = None
        self._gen = 0
        self.report = None
        self.stable = None

        form = QtWidgets.QFormLayout()
        self.figure_box = QtWidgets.QComboBox()
        for k, text in FIGURE_TEXT.items():
            self.figure_box.addItem(text, k)
        self.figure_box.setCurrentIndex(list(FIGURE_TEXT).index("8.4"))
        form.addRow("Figure", self.figure_box)
        self.preset_box = QtWidgets.QComboBox()
        self.preset_box.addItems([DEFAULT_PRESET, *PRESET_NAMES])
        form.addRow("Preset", self.preset_box)
        self.kp_slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.kp_slider.setRange(5, 300)            # kp × 0.05 … 3.00
        self.kp_slider.setValue(100)
        self.kp_label = QtWidgets.QLabel()
        row = QtWidgets.QHBoxLayout()
        row.addWidget(self.kp_slider, 1)
        row.addWidget(self.kp_label)
        form.addRow("kp × preset", row)
        self.beta = self._spin(0.1, 3.0, 0.05, self._base.hydraulics.beta / 1e9, 2)
        form.addRow("oil β [GPa]", self.beta)
        self.omega0 = self._spin(2.0, 200.0, 1.0, self._base.analysis.omega0, 1)
        form.addRow("ω0 (6.31) [rad/s]", self.omega0)
        self.s1_coupling = self._spin(0.0, 120.0, 1.0, self._base.analysis.S1[2], 1)
        form.addRow("S1 lower-left [1/s]", self.s1_coupling)
        self.verdict = QtWidgets.QLabel("—")
        self.verdict.setWordWrap(True)
        self.window_button = QtWidgets.QPushButton("Show in a window")
        self.window_button.clicked.connect(self._show_window)

        self.fig = Figure(figsize=(6, 5), layout="constrained")
        self.canvas = FigureCanvasQTAgg(self.fig)
        self.canvas.setMinimumHeight(420)
        self._window = None

        lay = QtWidgets.QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(self.verdict)
        lay.addWidget(self.canvas, 1)
        lay.addWidget(self.window_button)

        self._debounce = QtCore.QTimer(self, singleShot=True, interval=200)
        self._debounce.timeout.connect(self._start)
        self._poll = QtCore.QTimer(self, interval=50)
        self._poll.timeout.connect(self._check)
        for sig in (self.figure_box.currentIndexChanged, self.preset_box.currentIndexChanged,
                    self.kp_slider.valueChanged, self.beta.valueChanged, self.omega0.valueChanged,
                    self.s1_coupling.valueChanged):
            sig.connect(self.schedule)
        self._dirty = True            # computed when first shown: no work while the tab is hidden
        self._update_enabled()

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

    def config(self) -> Config:
        """A copy of the configuration with the tab's settings applied."""
        cfg = clone(self._base)
        S1 = list(cfg.analysis.S1)
        S1[2] = self.s1_coupling.value()
        for a in (f"analysis.kp_scale={self.kp_slider.value() / 100:g}", f"hydraulics.beta={self.beta.value() * 1e9:g}",
                  f"analysis.omega0={self.omega0.value():g}", "analysis.S1=" + ",".join(f"{v:g}" for v in S1)):
            apply_override(cfg, a)
        return cfg

    def _update_enabled(self) -> None:
        six = self.figure().startswith("6")
        for w in (self.preset_box, self.kp_slider, self.beta):
            w.setEnabled(not six)
        for w in (self.omega0, self.s1_coupling):
            w.setEnabled(six)
        self.kp_label.setText(f"{self.kp_slider.value() / 100:.2f}")

    # ---- recompute / redraw ----
    def schedule(self, *_):
        """Recompute soon (changes within 200 ms are merged); later if the tab is hidden."""
        self._update_enabled()
        if not self.isVisible():
            self._dirty = True
            return
        self._dirty = False
        self._debounce.start()

    def showEvent(self, ev):
        super().showEvent(ev)
        if self._dirty:
            self.schedule()

    def _start(self) -> None:
        from trainer.studies.analysis.figures import compute

        self._gen += 1
        try:
            cfg = self.config()
        except Exception as exc:                      # a bad value: say so, keep the last figure
            self._say(False, f"cannot compute: {exc}")
            return
        self._future = (self._gen, self._pool.submit(compute, self.figure(), cfg, self.preset()))
        self.verdict.setText("computing …")
        self._poll.start()

    def _check(self) -> None:
        if self._future is None:
            self._poll.stop()
            return
        gen, fut = self._future
        if not fut.done():
            return
        self._poll.stop()
        self._future = None
        if gen != self._gen:
            return
        try:
            rep = fut.result()
        except Exception as exc:                      # AnalysisError, ConfigError: in words
            self._say(False, f"cannot compute: {exc}")
            return
        self.show_report(rep)

    def wait(self, timeout_ms: int = 30000) -> bool:
        """Finish the pending computation now (tests, screenshots); True if a report is shown."""
        if self._dirty or self._debounce.isActive():
            self._dirty = False
            self._debounce.stop()
            self._start()
        if self._future is not None:
            self._future[1].result(timeout=timeout_ms / 1000)
            self._check()
        return self.report is not None

    def show_report(self, rep: dict) -> None:
        from trainer.studies.analysis.figures import verdict
        from trainer.studies.analysis.plot import draw

        self.report = rep
        self._draw_here()
        if self._window is not None and self._window.isVisible():
            draw(rep, self._window_fig)
            self._window_canvas.draw_idle()
        ok, text = verdict(rep)
        self._say(ok, ("STABLE — " if ok else "UNSTABLE — ") + text)
        self.redrawn.emit(ok)

    def _compact(self) -> bool:
        return self.canvas.width() < 700

    def _draw_here(self) -> None:
        from trainer.studies.analysis.plot import draw

        self._drawn_compact = self._compact()
        # stacked panels need height; the tab sits in a scroll area
        self.canvas.setMinimumHeight(820 if self._drawn_compact and self.report["figure"] in FIGS_TALL else 420)
        draw(self.report, self.fig, compact=self._drawn_compact)
        self.canvas.draw_idle()

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        if self.report is not None and self._compact() != getattr(self, "_drawn_compact", None):
            self._draw_here()

    def _say(self, ok: bool, text: str) -> None:
        self.stable = ok
        col = "#1a7f37" if ok else "#c62828"
        self.verdict.setText(text)
        self.verdict.setStyleSheet(f"color: {col}; font-weight: bold;")

    def _show_window(self) -> None:
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
        from matplotlib.figure import Figure

        from trainer.studies.analysis.plot import draw

        if self._window is None:
            self._window = QtWidgets.QWidget(self, QtCore.Qt.Window)
            self._window.setWindowTitle("Control analysis")
            self._window_fig = Figure(figsize=(12, 6.5), layout="constrained")
            self._window_canvas = FigureCanvasQTAgg(self._window_fig)
            QtWidgets.QVBoxLayout(self._window).addWidget(self._window_canvas)
            self._window.resize(1300, 720)
        if self.report is not None:
            draw(self.report, self._window_fig)
            self._window_canvas.draw_idle()
        self._window.show()
        self._window.raise_()

    def shutdown(self) -> None:
        """Stop the timers and the worker (call before the widget goes away)."""
        self._debounce.stop()
        self._poll.stop()
        self._pool.shutdown(wait=True, cancel_futures=True)

    def closeEvent(self, ev):
        self.shutdown()
        super().closeEvent(ev)
