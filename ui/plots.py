"""Live plots of a session's telemetry (pyqtgraph): deviation, servo pressures, tracking error.

Each refresh takes a :class:`trainer.engine.telemetry.Snapshot` of the last ``window_s`` seconds
(the session's preallocated ring buffer), peak-decimates it to about one point per pixel
column (``trainer.app.decimate``) and puts it on every curve; the window calls it every 30 ms and
the dock is then painted once (about 1.5 ms of refresh and 4 ms of paint per frame on this
machine under Xvfb, whatever the window length). What keeps a frame cheap:

- the curves scroll past a fixed axis: x is the time before the newest sample (−window … 0 s);
  the y ranges change only when the data leaves them or fills less than 40 % of them
  (:func:`y_range_with_hysteresis`). So the axes stay put and are not re-rendered every frame;
- the axes (with their grid) and the legends are cached as pixmaps (:func:`_cache`); the
  legends sit below each plot, outside its data (:func:`legend_outside`);
- curves are bare :class:`LiveCurve` (PlotCurveItem) items, not PlotDataItems, given their
  bounding rectangles and told when their data is finite, so pyqtgraph does not scan each
  curve's data again;
- live curves are drawn with 1-pixel (cosmetic, solid) pens: wide or dashed pens over noisy
  signals cost Qt's raster engine 3–4× the paint time (~95 ms instead of ~25 ms for the dock),
  which would stall the event loop.

The plots:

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

from trainer.app.decimate import peak_decimate

pg.setConfigOptions(antialias=False, foreground="k", background="w")  # (set before any plot is made)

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


def legend_outside(p, cols: int, text_size: str = "8pt", layout=None, row: int | None = None):
    """A legend laid out beside the data, never over it: below the plot's x axis, inside the
    plot item's own layout (so it hides with the plot), or at ``row`` of ``layout`` (one legend
    shared by plots stacked below it). It becomes ``p.legend``, so named curves enter it."""
    leg = pg.LegendItem(offset=None, labelTextSize=text_size, colCount=cols, verSpacing=-9, horSpacing=6)
    leg.layout.setContentsMargins(0, 0, 0, 0)
    if layout is None:
        p.layout.addItem(leg, 4, 0, 1, 3, alignment=QtCore.Qt.AlignHCenter)  # under the axis too: narrow plots
        p.layout.setRowStretchFactor(4, 0)
    else:
        layout.addItem(leg, row=row, col=0)
    p.legend = leg
    return leg


def _plot(layout, row, title, ylabel, yunits, legend_cols: int = 5):
    p = layout.addPlot(row=row, col=0)
    p.setTitle(title, size="9pt")
    _label_axes(p, ylabel, "time before now, t − t_now (s)")
    p.showGrid(x=True, y=True, alpha=0.25)
    p.setMouseEnabled(x=False, y=False)
    p.disableAutoRange()  # ranges are set by refresh (see _fit_y)
    legend_outside(p, legend_cols)
    _cache(p)
    return p


def _cache(p) -> None:
    """Keep the axes (with their grid lines and tick labels) and the legend as pixmaps, redrawn
    only when they change (a new range, a resize): otherwise each paint of the dock replays
    every axis's picture and lays out the legend's text again (~1.5 ms of a dock's ~7 ms)."""
    for name in ("left", "bottom"):
        p.getAxis(name).setCacheMode(QtWidgets.QGraphicsItem.DeviceCoordinateCache)
    p.legend.setCacheMode(QtWidgets.QGraphicsItem.DeviceCoordinateCache)


def y_range_with_hysteresis(current, lo: float, hi: float, pad: float = 0.08, min_use: float = 0.4):
    """The y range to show for data spanning [lo, hi], or None to keep ``current`` (lo, hi).

    The range is kept while the data stays inside it and fills at least ``min_use`` of it;
    otherwise the data's span gets a margin ``pad`` (fraction of the span) each side. Changing
    the range re-renders the axis, its tick labels and the grid (much of a dock's paint), so
    a range that followed every refresh would cost that every frame. (The legends are outside
    the data: no band is kept free for them.)
    """
    span = max(hi - lo, 1e-9)
    if current is not None:
        c_lo, c_hi = float(current[0]), float(current[1])
        if c_lo <= lo and hi <= c_hi and span >= min_use * (c_hi - c_lo):
            return None
    r_lo = lo - pad * span
    return r_lo, r_lo + (1.0 + 2.0 * pad) * span


def _fit_y(plot, y, include=(), floor=None, pad: float = 0.08) -> None:
    """Set the y range to the data (and the values ``include``), with a margin and hysteresis (:func:`y_range_with_hysteresis`); ``floor``: no lower
    limit below it (beyond the margin).

    Done here rather than by pyqtgraph's auto-range: that runs while painting and changes the
    range there, which makes every refresh paint the dock twice.
    """
    y = np.asarray(y, dtype=float)
    lo, hi = (float(np.nanmin(y)), float(np.nanmax(y))) if y.size and not np.isnan(y).all() else (np.inf, -np.inf)
    for v in include:
        lo, hi = min(lo, v), max(hi, v)
    if not np.isfinite(lo) or not np.isfinite(hi):
        return
    if floor is not None:
        lo = max(lo, floor)
    rng = y_range_with_hysteresis(plot.viewRange()[1], lo, hi, pad)
    if rng is not None:
        plot.setYRange(*rng, padding=0)


class LiveCurve(pg.PlotCurveItem):
    """A PlotCurveItem whose bounding rectangle comes with its data (:meth:`set_live`).

    pyqtgraph's own ``boundingRect`` scans the data twice (nanmin/nanmax per axis) and maps a
    pixel into data units for every curve after every ``setData``: ~3 ms per dock refresh for
    the 19 live curves. The live plots know each block's bounds (one vectorised min/max per
    plot group) and one pixel's size per plot, so they pass the rectangle in.
    """

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self._live_rect = None

    def set_live(self, x, y, rect: QtCore.QRectF | None, finite: bool) -> None:
        """``setData(x, y)`` with the bounding rectangle ``rect`` (data units; None: computed);
        ``finite``: the data is known to hold no NaN/inf (skips pyqtgraph's scan)."""
        self._live_rect = rect
        self.setData(x, y, skipFiniteCheck=finite)

    def setData(self, *a, **kw):
        if "skipFiniteCheck" not in kw:  # a plain setData (e.g. clearing): bounds are computed again
            self._live_rect = None
        super().setData(*a, **kw)

    def boundingRect(self):
        return super().boundingRect() if self._live_rect is None else self._live_rect

    def viewTransformChanged(self):
        self._live_rect = None  # its pixel margin was for the old range
        super().viewTransformChanged()


def _curve(plot, pen, name: str) -> LiveCurve:
    """A curve on ``plot`` with a legend entry: a bare PlotCurveItem, not a PlotDataItem
    (``plot.plot``), whose ``setData`` adds a second pass over the data (display dataset,
    bounds) for features the live plots do not use (symbols, log axes, its own downsampling)."""
    c = LiveCurve(pen=pen)
    plot.addItem(c)
    plot.legend.addItem(c, name)
    return c


def _set_block(plot, curves, t, Y) -> None:
    """Put the columns of ``Y`` (n, k) on the k ``curves`` of ``plot`` over the times ``t`` (n,),
    each with its bounding rectangle (the column's span, plus 2 pixels for the pen)."""
    if len(t) == 0:
        for c in curves:
            c.setData([], [])
        return
    fin = bool(np.isfinite(Y).all())
    if not fin:
        for i, c in enumerate(curves):
            c.set_live(t, Y[:, i], None, False)
        return
    px, py = plot.getViewBox().viewPixelSize()
    px, py = 2.0 * px, 2.0 * py
    lo, hi = Y.min(axis=0).tolist(), Y.max(axis=0).tolist()
    x0, w = float(t[0]) - px, float(t[-1] - t[0]) + 2 * px
    for i, c in enumerate(curves):
        c.set_live(t, Y[:, i], QtCore.QRectF(x0, lo[i] - py, w, hi[i] - lo[i] + 2 * py), True)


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
        self.dev = _plot(self, 0, "Sensor deviation", "p (mm)", "mm", legend_cols=3)
        band = pg.LinearRegionItem((-RADIAL_RANGE_MM, RADIAL_RANGE_MM), orientation="horizontal", movable=False,
                                   brush=pg.mkBrush(60, 170, 60, 28), pen=pg.mkPen(60, 150, 60, 120))
        band.setZValue(-10)
        self.dev.addItem(band)
        for y in (AXIAL_RANGE_MM, -AXIAL_RANGE_MM):
            self.dev.addItem(pg.InfiniteLine(y, angle=0, pen=pg.mkPen(120, 120, 120, 160, style=pg.QtCore.Qt.DashLine)))
        names = ["p1", "p2", "p3", "p4 (radial)", "p5 (axial)"]
        self.dev_curves = [_curve(self.dev, _pen(COLOURS[i]), n) for i, n in enumerate(names)]
        self.dev.setYRange(-15, 15, padding=0)  # the ±12 mm band in view

        self.pres = _plot(self, 1, "Servo pressures, servos 1–3", "pressure (bar)", "bar", legend_cols=3)
        self.supply_line = pg.InfiniteLine(70.0, angle=0, pen=pg.mkPen(200, 0, 0, 150, style=pg.QtCore.Qt.DashLine),
                                           label="supply", labelOpts={"position": 0.04, "color": (200, 0, 0), "anchors": [(0, 0), (0, 0)]})
        self.pres.addItem(self.supply_line)
        self.pres_curves = []
        for i in range(3):
            c = COLOURS[i]
            self.pres_curves.append((  # chamber a: the servo's colour; b: lighter; load pa − pb: darker
                _curve(self.pres, _pen(c), f"pa{i + 1}"),
                _curve(self.pres, _pen(_shade(c, 0.55)), f"pb{i + 1}"),
                _curve(self.pres, _pen(_shade(c, -0.45)), f"pL{i + 1}"),
            ))

        self.err = _plot(self, 2, "Tracking error", "joint error e (deg)", "deg")
        self.err_curves = [_curve(self.err, _pen(COLOURS[i]), f"e{i + 1}") for i in range(5)]

        self.path = _plot(self, 3, "Tool path error (playback)", "path error (mm)", "mm")
        self.path_curve = _curve(self.path, _pen(COLOURS[3]), "|programmed − executed|")
        # before any run: the axes a run will use (a window of past time, the supply's range)
        self.pres.setYRange(-5.0, 80.0, padding=0)
        self.err.setYRange(-1.0, 1.0, padding=0)
        self.path.setYRange(0.0, 2.0, padding=0)
        for p in (self.dev, self.pres, self.err, self.path):
            p.setXRange(-self.window_s, 0.0, padding=0)
        self.set_playback(False)

    def paintEvent(self, ev):
        """Paint, and keep the time it took (``last_paint_s``) and a count (``paints``): the
        window's adaptive frame rate and ``benchmarks.gui`` use them."""
        w0 = time.perf_counter()
        super().paintEvent(ev)
        self.last_paint_s = time.perf_counter() - w0
        self.max_paint_s = max(self.max_paint_s, self.last_paint_s)
        self.paints += 1

    def mark_stop(self, t_stop: float | None) -> None:
        """A red vertical line on every plot at the protective stop (simulated s), or none."""
        if t_stop == getattr(self, "_stop_t", None):
            return
        self._stop_t = t_stop
        for p in (self.dev, self.pres, self.err):
            line = getattr(p, "_stop_line", None)
            if line is None:
                line = p._stop_line = pg.InfiniteLine(angle=90, pen=pg.mkPen((200, 20, 20), width=2))
                line.setZValue(10)
                p.addItem(line, ignoreBounds=True)
            line.setVisible(t_stop is not None)
        self._place_stop()

    def _place_stop(self) -> None:
        t_stop = getattr(self, "_stop_t", None)
        if t_stop is None or getattr(self, "t_now", None) is None:
            return
        for p in (self.dev, self.pres, self.err):
            p._stop_line.setValue(t_stop - self.t_now)

    def set_playback(self, on: bool) -> None:
        """Playback shows the tool path error in place of the sensor deviation (no operator, no marker)."""
        self.path.setVisible(on)
        self.dev.setVisible(not on)

    def clear_data(self) -> None:
        """Empty every curve (a new run). Not ``clear``: GraphicsLayoutWidget binds ``self.clear`` to
        its layout's ``clear`` in ``__init__`` (an instance attribute that shadows any method of that
        name), which would remove the plots themselves and leave a blank white dock."""
        for c in self.dev_curves + self.err_curves + [self.path_curve]:
            c.setData([], [])
        for trio in self.pres_curves:
            for c in trio:
                c.setData([], [])

    def refresh(self, snap, supply_pa: float | None = None, playback: bool = False) -> None:
        """Draw a telemetry snapshot (SI inside; mm, bar, deg on the axes) on every plot;
        ``refreshes`` counts the calls (each puts new data on every plot, then one paint)."""
        if snap is None or len(snap.data) == 0:
            return
        t1 = float(snap["t"][-1])
        self.t_now = t1
        t_all = snap["t"] - t1  # s before now: the x range stays put, so the axes are not redrawn
        bins = max(100, int(self.width() * 0.8) // 2)  # 2 points per bin: about one per pixel column
        plots = [self.dev, self.pres, self.err]
        t, p = peak_decimate(t_all, snap.block("p", 5) * 1e3, bins)
        _set_block(self.dev, self.dev_curves, t, p)
        pa, pb = snap.block("pa", 3) * 1e-5, snap.block("pb", 3) * 1e-5
        t, P = peak_decimate(t_all, np.hstack([pa, pb, pa - pb]), bins)
        _set_block(self.pres, [trio[k] for k in range(3) for trio in self.pres_curves], t, P)
        if supply_pa is not None:
            self.supply_line.setValue(supply_pa * 1e-5)
        _fit_y(self.pres, P, include=(self.supply_line.value(), 0.0))
        t, e = peak_decimate(t_all, np.degrees(snap.block("e", 5)), bins)
        _set_block(self.err, self.err_curves, t, e)
        _fit_y(self.err, e)
        if playback:
            tp, ep = peak_decimate(t_all, snap["path_err"] * 1e3, bins)
            _set_block(self.path, [self.path_curve], tp, np.reshape(ep, (-1, 1)))
            _fit_y(self.path, ep, floor=0.0)
            plots.append(self.path)
        x_range = (-self.window_s, 0.0)
        for plot in plots:
            if tuple(plot.viewRange()[0]) != x_range:
                plot.setXRange(*x_range, padding=0)
        self._place_stop()
        self.points_drawn += len(t_all)
        self.refreshes += 1


class VelocityProfiles(pg.GraphicsLayoutWidget):
    """Original and retimed joint velocity profiles, one above the other (deg/s over s), before a playback runs.

    Both plots share one y range (the larger of the two profiles), so the retiming's speed-up
    reads at a glance; each has its own time axis (the retimed program is shorter or longer).
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setBackground("w")
        self.plots = []
        self.curves = []  # per plot, the five joints' curves
        for row, title in enumerate(("Original timing", "Retimed")):
            p = self.addPlot(row=row + 1, col=0)  # stacked: each as wide as the panel
            p.setTitle(title, size="9pt")
            _label_axes(p, "joint velocity (deg/s)", "t (s)")
            p.showGrid(x=True, y=True, alpha=0.25)
            p.setMouseEnabled(x=False, y=False)
            if row == 0:  # one legend for both, above them: the same five joints in the same colours
                self.legend = legend_outside(p, 5, "8pt", layout=self.ci, row=0)
            p.disableAutoRange()
            self.plots.append(p)
            self.curves.append([p.plot(pen=_pen(COLOURS[i]), name=f"θ{i + 1}" if row == 0 else None)
                                for i in range(5)])
        self.setMinimumHeight(340)

    def sizeHint(self):
        """Small preferred height: the panel's scroll area sizes its word-wrapped content by the
        preferred heights; this lets the profiles fill what is left instead of scrolling."""
        return QtCore.QSize(400, 360)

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
            p.setYRange(lo - pad, hi + pad, padding=0)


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
        self.window.setToolTip("How many seconds of the past the plots show")
        self.window.valueChanged.connect(lambda v: setattr(self.plots, "window_s", float(v)))
        row.addWidget(self.window)
        row.addStretch(1)
        lay.addLayout(row)
        lay.addWidget(self.plots, 1)
