"""Live plots of a session's telemetry (pyqtgraph): deviation, servo pressures, tracking error.

Each refresh takes a :class:`trainer.telemetry.Snapshot` of the last ``window_s`` seconds
(the session's preallocated ring buffer), peak-decimates it to about one point per pixel
column (``trainer.decimate``) and ``setData``s the curves, which scroll past a fixed axis: x
is the time before the newest sample (−window … 0 s), so the axes stay put and are not
re-rendered every frame (that halves a refresh's cost). A refresh costs about the same
whatever the window length. Live curves are drawn with 1-pixel (cosmetic, solid) pens: wide or dashed pens over noisy signals cost Qt's raster engine 3–4×
the paint time (~95 ms instead of ~25 ms for the dock), which would stall the event loop.

- **sensor deviation** p1…p5 (mm): the radial range ±(a1 − a2) = ±12 mm as a band (4.3) and
  the axial range ±b/2 = ±33 mm as lines (4.4);
- **servo pressures** (bar): chamber pressures pa, pb and load pressure pa − pb of servos 1–3,
  with the supply pressure line;
- **tracking error** e1…e5 (deg); in playback also the tool path error (mm).
"""
from __future__ import annotations

import time

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtWidgets

from trainer.decimate import peak_decimate

RADIAL_RANGE_MM = 12.0   # a1 − a2 = 17 − 5 mm (A5.1, 4.3)
AXIAL_RANGE_MM = 33.0    # b/2 = 66/2 mm (A5.1, 4.4)
COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75)]


def _pen(rgb, width: float = 1.0):
    """A cosmetic solid pen (cheap to draw, see the module docstring)."""
    pen = pg.mkPen(rgb, width=width)
    pen.setCosmetic(True)
    return pen


def _shade(rgb, f: float):
    """``rgb`` mixed with white (f > 0) or black (f < 0) by |f|."""
    return tuple(int(round(c + (255 - c) * f)) if f > 0 else int(round(c * (1 + f))) for c in rgb)


def _label_axes(p, ylabel: str, xlabel: str) -> None:
    """Axis labels with their units in the text; no automatic SI prefix (it would append "(x0.001)")."""
    p.setLabel("left", ylabel, **{"font-size": "9pt"})
    p.setLabel("bottom", xlabel, **{"font-size": "9pt"})
    for name in ("left", "bottom"):
        ax = p.getAxis(name)
        ax.enableAutoSIPrefix(False)
    p.getAxis("left").setWidth(58)


def _plot(layout, row, title, ylabel, yunits, legend_cols: int = 5):
    p = layout.addPlot(row=row, col=0)
    p.setTitle(title, size="9pt")
    _label_axes(p, ylabel, "time before now, t − t_now (s)")
    p.showGrid(x=True, y=True, alpha=0.25)
    p.setMouseEnabled(x=False, y=False)
    p.disableAutoRange()  # ranges are set by refresh (see _fit_y)
    leg = p.addLegend(offset=(-4, 2), labelTextSize="8pt", colCount=legend_cols, verSpacing=-6, horSpacing=6)
    leg.setBrush(pg.mkBrush(255, 255, 255, 190))
    return p


def _fit_y(plot, y, include=(), floor=None, pad: float = 0.06) -> None:
    """Set the y range to the data (and the values ``include``), with a margin.

    Done here rather than by pyqtgraph's auto-range: that runs while painting and changes the
    range there, which makes every refresh paint the dock twice.
    """
    y = np.asarray(y, dtype=float)
    fin = y[np.isfinite(y)]
    vals = list(include) + ([float(fin.min()), float(fin.max())] if fin.size else [])
    if not vals:
        return
    lo, hi = min(vals), max(vals)
    span = max(hi - lo, 1e-9)
    lo, hi = lo - pad * span, hi + pad * span
    if floor is not None:
        lo = max(lo, floor - pad * span)
    plot.setYRange(lo, hi, padding=0)


class LivePlots(pg.GraphicsLayoutWidget):
    """The plot dock's content. ``refresh(snapshot, supply_pa, playback)`` draws the latest data."""

    def __init__(self, window_s: float = 10.0, parent=None):
        super().__init__(parent)
        self.setBackground("w")
        self.window_s = float(window_s)
        self.points_drawn = 0
        self.refreshes = 0
        self.paints = 0
        self.t_now = 0.0  # s, simulated time of the newest sample drawn (x = 0)
        self.last_paint_s = 0.0
        self.max_paint_s = 0.0
        self.dev = _plot(self, 0, "Sensor deviation", "p (mm)", "mm")
        band = pg.LinearRegionItem((-RADIAL_RANGE_MM, RADIAL_RANGE_MM), orientation="horizontal", movable=False,
                                   brush=pg.mkBrush(60, 170, 60, 28), pen=pg.mkPen(60, 150, 60, 120))
        band.setZValue(-10)
        self.dev.addItem(band)
        for y in (AXIAL_RANGE_MM, -AXIAL_RANGE_MM):
            self.dev.addItem(pg.InfiniteLine(y, angle=0, pen=pg.mkPen(120, 120, 120, 160, style=pg.QtCore.Qt.DashLine)))
        names = ["p1", "p2", "p3", "p4 (radial)", "p5 (axial)"]
        self.dev_curves = [self.dev.plot(pen=_pen(COLOURS[i]), name=n) for i, n in enumerate(names)]
        self.dev.setYRange(-15, 19, padding=0)  # headroom above the +12 mm band for the legend
        self.dev.legend.setBrush(pg.mkBrush(None))  # the band shows through (curves here stay small)

        self.pres = _plot(self, 1, "Servo pressures, servos 1–3", "pressure (bar)", "bar", legend_cols=3)
        self.supply_line = pg.InfiniteLine(70.0, angle=0, pen=pg.mkPen(200, 0, 0, 150, style=pg.QtCore.Qt.DashLine),
                                           label="supply", labelOpts={"position": 0.04, "color": (200, 0, 0), "anchors": [(0, 0), (0, 0)]})
        self.pres.addItem(self.supply_line)
        self.pres_curves = []
        for i in range(3):
            c = COLOURS[i]
            self.pres_curves.append((  # chamber a: the servo's colour; b: lighter; load pa − pb: darker
                self.pres.plot(pen=_pen(c), name=f"pa{i + 1}"),
                self.pres.plot(pen=_pen(_shade(c, 0.55)), name=f"pb{i + 1}"),
                self.pres.plot(pen=_pen(_shade(c, -0.45)), name=f"pL{i + 1}"),
            ))

        self.err = _plot(self, 2, "Tracking error", "joint error e (deg)", "deg")
        self.err_curves = [self.err.plot(pen=_pen(COLOURS[i]), name=f"e{i + 1}") for i in range(5)]

        self.path = _plot(self, 3, "Tool path error (playback)", "path error (mm)", "mm")
        self.path_curve = self.path.plot(pen=_pen(COLOURS[3]), name="|programmed − executed|")
        self.set_playback(False)

    def paintEvent(self, ev):
        """Paint, and keep the time it took (``last_paint_s``) and a count (``paints``): the
        window's adaptive frame rate and ``benchmarks.gui`` use them."""
        w0 = time.perf_counter()
        super().paintEvent(ev)
        self.last_paint_s = time.perf_counter() - w0
        self.max_paint_s = max(self.max_paint_s, self.last_paint_s)
        self.paints += 1

    def set_playback(self, on: bool) -> None:
        self.path.setVisible(on)

    def clear_data(self) -> None:
        """Empty every curve (a new run). Not ``clear``: GraphicsLayoutWidget binds ``self.clear`` to
        its layout's ``clear`` in ``__init__`` (an instance attribute that shadows any method of that
        name), which would remove the plots themselves and leave a blank white dock."""
        for c in self.dev_curves + self.err_curves + [self.path_curve]:
            c.setData([], [])
        for trio in self.pres_curves:
            for c in trio:
                c.setData([], [])

    #: the groups of plots :meth:`refresh` can update on their own (``part``)
    PARTS = 3

    def refresh(self, snap, supply_pa: float | None = None, playback: bool = False, part: int | None = None) -> None:
        """Draw a telemetry snapshot (SI inside; mm, bar, deg on the axes).

        ``part``: only one group — 0 deviation, 1 pressures, 2 tracking (and path) error — or
        all (None). The window refreshes one group per frame in turn: each paint then redraws
        a third of the dock (about a third of the time the UI thread is busy per frame).
        ``refreshes`` counts full rounds (every plot redrawn once).
        """
        if snap is None or len(snap.data) == 0:
            return
        t1 = float(snap["t"][-1])
        self.t_now = t1
        t_all = snap["t"] - t1  # s before now: the x range stays put, so the axes are not redrawn
        bins = max(100, int(self.width() * 0.8) // 2)  # 2 points per bin: about one per pixel column
        plots = []
        if part in (None, 0):
            t, p = peak_decimate(t_all, snap.block("p", 5) * 1e3, bins)
            for i, c in enumerate(self.dev_curves):
                c.setData(t, p[:, i])
            plots.append(self.dev)
        if part in (None, 1):
            pa, pb = snap.block("pa", 3) * 1e-5, snap.block("pb", 3) * 1e-5
            t, P = peak_decimate(t_all, np.hstack([pa, pb, pa - pb]), bins)
            for i, (ca, cb, cl) in enumerate(self.pres_curves):
                ca.setData(t, P[:, i])
                cb.setData(t, P[:, 3 + i])
                cl.setData(t, P[:, 6 + i])
            if supply_pa is not None:
                self.supply_line.setValue(supply_pa * 1e-5)
            _fit_y(self.pres, P, include=(self.supply_line.value(), 0.0))
            plots.append(self.pres)
        if part in (None, 2):
            t, e = peak_decimate(t_all, np.degrees(snap.block("e", 5)), bins)
            for i, c in enumerate(self.err_curves):
                c.setData(t, e[:, i])
            _fit_y(self.err, e)
            plots.append(self.err)
            if playback:
                tp, ep = peak_decimate(t_all, snap["path_err"] * 1e3, bins)
                self.path_curve.setData(tp, ep)
                _fit_y(self.path, ep, floor=0.0)
                plots.append(self.path)
        x_range = (-self.window_s, 0.0)
        for plot in plots:
            if tuple(plot.viewRange()[0]) != x_range:
                plot.setXRange(*x_range, padding=0)
        self.points_drawn += len(t_all)
        if part in (None, self.PARTS - 1):
            self.refreshes += 1


class VelocityProfiles(pg.GraphicsLayoutWidget):
    """Original and retimed joint velocity profiles side by side (deg/s over s), before a playback runs.

    Both plots share one y range (the larger of the two profiles), so the retiming's speed-up
    reads at a glance; each has its own time axis (the retimed program is shorter or longer).
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setBackground("w")
        self.plots = []
        self.curves = []  # per plot, the five joints' curves
        for col, title in enumerate(("Original timing", "Retimed")):
            p = self.addPlot(row=0, col=col)
            p.setTitle(title, size="9pt")
            _label_axes(p, "joint velocity (deg/s)", "t (s)")
            p.showGrid(x=True, y=True, alpha=0.25)
            p.setMouseEnabled(x=False, y=False)
            leg = p.addLegend(offset=(-2, 2), labelTextSize="7pt", colCount=3, verSpacing=-8, horSpacing=2)
            leg.setBrush(pg.mkBrush(255, 255, 255, 190))
            p.disableAutoRange()
            self.plots.append(p)
            self.curves.append([p.plot(pen=_pen(COLOURS[i]), name=f"θ{i + 1}") for i in range(5)])
        self.setMinimumHeight(240)

    def sizeHint(self):
        """Small preferred height: the panel's scroll area sizes its word-wrapped content by the
        preferred heights; this lets the profiles fill what is left instead of scrolling."""
        return QtCore.QSize(400, 250)

    def show_profiles(self, original, retimed) -> None:
        """``original``/``retimed``: (t (n,) s, dθ (n, 5) rad/s) or None.

        The curves are made once and then only ``setData``-ed (peak-decimated to ≤ 800
        points), with the ranges set here: re-making them with their legend and auto-ranging
        cost ~50 ms of CPU on the UI thread.
        """
        lo, hi = 0.0, 0.0
        for p, curves, prof in zip(self.plots, self.curves, (original, retimed)):
            if prof is None:
                for c in curves:
                    c.setData([], [])
                continue
            t, dq = np.asarray(prof[0], dtype=float), np.degrees(np.asarray(prof[1], dtype=float))
            t, dq = peak_decimate(t, dq, 400)
            for i, c in enumerate(curves):
                c.setData(t, dq[:, i]) if i < dq.shape[1] else c.setData([], [])
            if len(t) > 1:
                p.setXRange(float(t[0]), float(t[-1]), padding=0.02)
            if np.isfinite(dq).any():
                lo, hi = min(lo, float(np.nanmin(dq))), max(hi, float(np.nanmax(dq)))
        pad = 0.08 * max(hi - lo, 1e-6)
        for p in self.plots:
            p.setYRange(lo - pad, hi + 2.5 * pad, padding=0)  # headroom for the legend


class PlotDock(QtWidgets.QWidget):
    """Plots plus the scrolling-window length control."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.plots = LivePlots()
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("window"))
        self.window = QtWidgets.QDoubleSpinBox()
        self.window.setRange(1.0, 60.0)
        self.window.setValue(self.plots.window_s)
        self.window.setSuffix(" s")
        self.window.valueChanged.connect(lambda v: setattr(self.plots, "window_s", float(v)))
        row.addWidget(self.window)
        row.addStretch(1)
        lay.addLayout(row)
        lay.addWidget(self.plots, 1)
