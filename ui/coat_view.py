"""The Coat tab: the film on the panel as a 2D map, and the coat on the panel in the 3D view.

:class:`CoatMap` draws one map of the panel in its own frame (axes in mm: u to the right as
seen from the gun, v up) with a colour bar: the **taught** coat (the program's samples), the
**played-back** coat (the executed tool of the program's last playback, the panel moved with the
frame B) or their **difference** (played − taught, in % of the taught mean over its painted area,
on a diverging scale centred on zero) — one click apart — and their figures beside it.

:class:`CoatTab` keeps it and the 3D panel (``ui.coat3d``) up to date from the application
model: while a run goes, the coat grows from the run's samples (``trainer.app.coats.RunCoat``,
at most every :data:`REFRESH_MS`); when idle it shows the coats of the program selected in the
Programs list (``trainer.app.coats.CoatBook``, computed in a worker thread). Everything but the
drawing is in ``trainer.app.coats``.
"""
from __future__ import annotations

import time

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtWidgets

from trainer.app.coats import Comparison, CoatBook, RunCoat, map_rgba, nice_ceiling
from trainer.errors import ConfigError

from .coat3d import PanelCoatLayer

REFRESH_MS = 100          # the live coat: at most 10 texture uploads per second
LIVE_TEXEL_CELLS = 2      # film cells per texel of the live 3D texture (each way)
VIEWS = ("taught", "played", "difference")
VIEW_TEXT = {"taught": "Taught", "played": "Played back", "difference": "Difference"}
VIEW_TIPS = {
    "taught": "The coat the program describes: its recorded samples and trigger, the panel where it was taught",
    "played": "The coat the robot laid down in the program's last playback (the executed tool, the panel "
              "moved with the playback's frame B, compared cell by cell in the panel's own frame)",
    "difference": "Played-back minus taught coat, cell by cell, in % of the taught coat's mean over its "
                  "painted area (blue: thinner, red: thicker)",
}
FILM_CMAP = "viridis"
DIFF_CMAP = "CET-D1"      # blue – white – red, white at zero
NARROW_MAP_PX = 720       # below this width the figures go under the map


def _um(v) -> str:
    return "–" if v is None else f"{v * 1e6:.1f}"


def _pct(v) -> str:
    return "–" if v is None else f"{v * 100:.1f} %"


def figures_html(comp: Comparison | None, live: str | None = None, wide: bool = True) -> str:
    """The figures beside the map: the taught and the played coat (µm, %), as the reports name
    them; ``wide``: the notes under the table (beside the map), else beside it (under the map)."""
    if comp is None:
        return "<i>No program selected.</i>" if live is None else f"<i>{live}</i>"
    t, p = comp.taught_figures, comp.played_figures
    rows = [("mean (µm)", "film_mean_m", _um), ("std (µm)", "film_std_m", _um), ("min (µm)", "film_min_m", _um),
            ("max (µm)", "film_max_m", _um), ("uniformity", "film_uniformity", _pct),
            ("coverage of the panel", "film_coverage", _pct),
            ("on the panel (ml)", "deposited_volume_m3", lambda v: "–" if v is None else f"{v * 1e6:.1f}"),
            ("sprayed (s)", "spray_on_s", lambda v: "–" if v is None else f"{v:.1f}")]
    head = "<tr><th></th><th align='right'>taught</th><th align='right'>played</th></tr>"
    body = "".join(f"<tr><td>{name}</td><td align='right'>{fmt(t.get(k))}</td>"
                   f"<td align='right'>{fmt(None if p is None else p.get(k))}</td></tr>" for name, k, fmt in rows)
    table = f"<table cellspacing='0' cellpadding='2'>{head}{body}</table>"
    html = ""
    if p is not None:
        html += (f"<p><b>difference</b> played − taught<br>rms {_pct(p.get('film_diff_rms_rel'))}, "
                 f"max {_pct(p.get('film_diff_max_rel'))}<br>of the taught mean</p>")
    else:
        html += "<p>Play the program back (Playback tab) to compare the robot's coat with it.</p>"
    if not t.get("deposited_volume_m3"):
        html += "<p>Nothing of this program lands on the panel: its gun is off, or aims beside the panel.</p>"
    if t.get("spray_assumed"):
        html += "<p>The program has no trigger: the gun was taken as on throughout.</p>"
    if live:
        html += f"<p><i>{live}</i></p>"
    if wide:
        return table + html
    return f"<table><tr><td valign='top'>{table}</td><td width='16'></td><td valign='top'>{html}</td></tr></table>"


class CoatMap(QtWidgets.QWidget):
    """The 2D map with its colour bar, the three views one click apart, the figures beside."""

    view_changed = QtCore.Signal(str)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.view = "taught"
        self.values: np.ndarray | None = None   # what the image shows: µm, or % for the difference
        self._figures = (None, None)
        self._film_map = pg.colormap.get(FILM_CMAP)
        self._diff_map = pg.colormap.get(DIFF_CMAP)
        bar = QtWidgets.QHBoxLayout()
        bar.setSpacing(0)
        self.group = QtWidgets.QButtonGroup(self)
        self.group.setExclusive(True)
        self.buttons: dict[str, QtWidgets.QPushButton] = {}
        for v in VIEWS:
            b = QtWidgets.QPushButton(VIEW_TEXT[v])
            b.setCheckable(True)
            b.setToolTip(VIEW_TIPS[v])
            b.clicked.connect(lambda _=False, v=v: self.set_view(v))
            self.group.addButton(b)
            self.buttons[v] = b
            bar.addWidget(b)
        self.buttons["taught"].setChecked(True)
        bar.addSpacing(12)
        self.title = QtWidgets.QLabel()
        self.title.setToolTip("Which program's coat is shown (the one highlighted in the Programs list)")
        bar.addWidget(self.title, 1)
        self.plot = pg.PlotWidget()
        self.plot.setBackground("w")
        self.plot.setToolTip("The film on the panel in its own frame: u to the right as seen from the gun, "
                             "v up (mm). Wheel to zoom, drag to pan, right-click for the view menu.")
        pi = self.plot.getPlotItem()
        pi.setAspectLocked(True)
        pi.setLabel("bottom", "u (mm, panel frame)")
        pi.setLabel("left", "v (mm)")
        pi.showGrid(x=True, y=True, alpha=0.15)
        self.image = pg.ImageItem(axisOrder="row-major")
        pi.addItem(self.image)
        self.colour_bar = pg.ColorBarItem(values=(0.0, 1.0), colorMap=self._film_map, label="wet film (µm)",
                                          interactive=False, width=18)
        self.colour_bar.setImageItem(self.image, insert_in=pi)
        self.figures = QtWidgets.QLabel()
        self.figures.setTextFormat(QtCore.Qt.RichText)
        self.figures.setWordWrap(True)
        self.figures.setAlignment(QtCore.Qt.AlignTop | QtCore.Qt.AlignLeft)
        self.figures.setMinimumWidth(190)
        self.figures.setToolTip("Over the taught coat's painted area (cells with at least half its median film); "
                                "coverage: the share of the panel painted that thick — as in the film reports")
        self.body = QtWidgets.QBoxLayout(QtWidgets.QBoxLayout.LeftToRight)
        self.body.addWidget(self.plot, 1)
        self.body.addWidget(self.figures)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addLayout(bar)
        lay.addLayout(self.body, 1)
        self.set_buttons(played=False)

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        want = QtWidgets.QBoxLayout.LeftToRight if self.width() >= NARROW_MAP_PX else QtWidgets.QBoxLayout.TopToBottom
        if self.body.direction() != want:
            self.body.setDirection(want)
            self.figures.setMaximumHeight(16777215 if want == QtWidgets.QBoxLayout.LeftToRight else 190)
            self.set_figures(*self._figures)

    def set_figures(self, comp: Comparison | None, live: str | None = None) -> None:
        self._figures = (comp, live)
        self.figures.setText(figures_html(comp, live, wide=self.body.direction() == QtWidgets.QBoxLayout.LeftToRight))

    def set_buttons(self, played: bool) -> None:
        """Played back and Difference only when there is a played coat to show."""
        for v in ("played", "difference"):
            self.buttons[v].setEnabled(played)

    def set_view(self, view: str) -> None:
        if view not in VIEWS:
            raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
        self.buttons[view].setChecked(True)
        if view != self.view:
            self.view = view
            self.view_changed.emit(view)

    def show_film(self, film_m: np.ndarray, cell_m: float, vmax_m: float | None = None) -> None:
        """A coat (wet film, m, row = v) in µm on the film colour scale 0 … vmax."""
        um = np.asarray(film_m) * 1e6
        top = nice_ceiling(max(float(um.max()) if vmax_m is None else vmax_m * 1e6, 1e-3))
        self._show(um, cell_m, self._film_map, (0.0, top), "wet film (µm)")

    def show_difference(self, pct: np.ndarray, cell_m: float, limit: float) -> None:
        self._show(np.asarray(pct), cell_m, self._diff_map, (-limit, limit), "played − taught (% of taught mean)")

    def _show(self, values, cell_m, cmap, levels, label) -> None:
        self.values = values
        if self.colour_bar.colorMap() is not cmap:
            self.colour_bar.setColorMap(cmap)
            self.colour_bar.getAxis("left").setLabel(label)
        self.image.setImage(values, autoLevels=False)
        self.colour_bar.setLevels(levels)
        nv, nu = values.shape
        self.image.setRect(QtCore.QRectF(0.0, 0.0, nu * cell_m * 1e3, nv * cell_m * 1e3))

    def clear(self) -> None:
        self.values = None
        self.image.clear()


class CoatTab(QtWidgets.QWidget):
    """The Coat tab of the main window, and the coat on the 3D view's panel.

    ``window``: the :class:`ui.main_window.MainWindow` (its model, library and 3D view).
    """

    def __init__(self, window, parent=None):
        super().__init__(parent)
        self.win = window
        self.model = window.model
        self.book = CoatBook(self.model.cfg.paint)  # (its kernel loads with the first coat asked for)
        self.map = CoatMap()
        QtWidgets.QVBoxLayout(self).addWidget(self.map)
        self.layout().setContentsMargins(4, 4, 4, 4)
        self.layer = PanelCoatLayer(window.view3d)
        lut = pg.colormap.get(FILM_CMAP).getLookupTable(nPts=256, alpha=False)
        self._lut = np.asarray(lut, dtype=np.uint8)
        self._diff_lut = np.asarray(pg.colormap.get(DIFF_CMAP).getLookupTable(nPts=256, alpha=False), dtype=np.uint8)
        self.run_coat: RunCoat | None = None
        self._playback_program = None
        self._handed = None      # id of the session whose result went to the book
        self._shown = None       # key of what is drawn
        self.live_updates = 0    # live redraws (3D and map) this process
        self.refresh_wall_max_s = 0.0  # the longest refresh on the UI thread (s)
        self.map.view_changed.connect(lambda _v: self.refresh(force=True))
        window.library.selected.connect(lambda _i: QtCore.QTimer.singleShot(0, self.refresh))
        self.timer = QtCore.QTimer(self)
        self.timer.timeout.connect(self.refresh)
        self.timer.start(REFRESH_MS)

    # ---- the window's hooks ----
    def playback_started(self, program) -> None:
        """The program the next playback plays (its taught coat is the played one's reference)."""
        self._playback_program = program

    def shutdown(self) -> None:
        self.timer.stop()
        self.book.shutdown()

    # ---- drawing ----
    def _selected(self):
        """The entry selected in the Programs list, or None."""
        try:
            return self.model.library.current()
        except ConfigError:  # none selected
            return None

    def refresh(self, force: bool = False) -> None:
        w0 = time.perf_counter()
        try:
            self._refresh(force)
        finally:
            self.refresh_wall_max_s = max(self.refresh_wall_max_s, time.perf_counter() - w0)

    def _refresh(self, force: bool) -> None:
        if self.layer.view3d is not self.win.view3d:  # the window took the OpenGL view in (lazy start)
            self.layer = PanelCoatLayer(self.win.view3d)
            self._shown = None
        m = self.model
        s = m.session
        running = m.state in ("running", "paused") and s is not None
        if running and (self.run_coat is None or self.run_coat.session is not s):
            self._begin_run(s)
        rc = self.run_coat
        if rc is not None and running and rc.session is s:
            if not self.book.warm_up().done():
                return  # the kernel still loads in the worker: on this thread it would wait for it
            if rc.update() or force or self._shown != ("live", id(rc)):
                self._draw_live(rc)
            return
        if rc is not None and m.state == "finished" and self._handed != id(rc.session) and m.last_result is not None:
            self._handed = id(rc.session)
            # the samples taken since the last refresh of the run (a loaded machine refreshes seldom)
            if self.book.warm_up().done():
                rc.update()
            if rc.plan is not None and rc.program is not None and m.last_result.program is not None \
                    and len(m.last_result.program) > 1:
                self.book.playback_finished(rc.program, rc.plan, m.last_result.program)
                self.map.set_view("played")
        self._draw_selected(force)

    def _begin_run(self, session) -> None:
        if self.model.mode == "playback":
            program = self._playback_program
            if program is None:
                self.run_coat = None
                return
            self.run_coat = RunCoat(session, self.model.cfg.paint, plan=self.model.run.plan, program=program)
            self.book.taught(program)  # the colour scale of the live coat
        else:
            self.run_coat = RunCoat(session, self.model.cfg.paint)
        self._shown = None

    def _scale_m(self, rc: RunCoat) -> float | None:
        """The live coat's colour scale: the taught coat's in playback (the played one fills it)."""
        if rc.program is not None:
            fut = self.book.taught(rc.program)
            if fut.done() and fut.exception() is None:
                return float(fut.result().film.max())
        return None

    def _draw_live(self, rc: RunCoat) -> None:
        c = rc.coat
        top = nice_ceiling(max((self._scale_m(rc) or float(c.film.max())) * 1e6, 1e-3)) * 1e-6
        k = LIVE_TEXEL_CELLS  # the live texture at a coarser pitch: a quarter of the cells to colour and upload
        self.layer.show(map_rgba(c.film[::k, ::k], 0.0, top, self._lut, fade=True), k * c.grid.cell,
                        rc.live.work_frame)
        kind = "played" if rc.plan is not None else "taught"
        self.map.set_buttons(played=kind == "played")
        self.map.set_view(kind)
        if self.map.isVisible():
            self.map.show_film(c.film, c.grid.cell, top)
        what = "playing back" if kind == "played" else "recording"
        self.map.title.setText(f"{what}: the coat so far ({c.spray_on_s:.1f} s sprayed)")
        self.map.set_figures(None, f"The coat grows while {what}; the figures follow at the end.")
        self._shown = ("live", id(rc))
        self.live_updates += 1

    def _draw_selected(self, force: bool) -> None:
        entry = self._selected()
        program = None if entry is None else entry.program
        if program is None:
            if self._shown != "none" or force:
                self.layer.hide()
                self.map.clear()
                self.map.set_buttons(played=False)
                self.map.title.setText("no program selected")
                self.map.set_figures(None)
                self._shown = "none"
            return
        comp = self.book.comparison(program)
        if comp is None:
            err = self.book.error(program)
            if err is not None:
                self.map.figures.setText(f"<i>The coat cannot be computed: {err}</i>")
            return  # still computing: what is drawn (the live coat, or the last program's) stays
        if comp.played is None and self.book.has_playback(program) and self.book.error(program) is None:
            return  # its last playback's coat is being computed: the live coat stays until then
        played_frame = self.book.played_frame(program)
        key = (id(program), id(comp.taught), id(comp.played), self.map.view)
        if key == self._shown and not force:
            return
        self._shown = key
        self.map.set_buttons(played=comp.played is not None)
        view = self.map.view if comp.played is not None else "taught"
        if view != self.map.view:
            self.map.set_view(view)  # (emits: drawn again through refresh)
            return
        cell = comp.taught.grid.cell
        top = max(float(comp.taught.film.max()), 0.0 if comp.played is None else float(comp.played.film.max()))
        top = nice_ceiling(max(top * 1e6, 1e-3)) * 1e-6
        name = entry.name
        base = np.asarray(program.base_frame, dtype=float)
        if view == "difference":
            pct, lim = comp.difference_pct(), comp.difference_limit()
            self.map.show_difference(pct, cell, lim)
            self.layer.show(map_rgba(pct, -lim, lim, self._diff_lut), cell, base)
            self.map.title.setText(f"{name}: played back − taught")
        else:
            c = comp.taught if view == "taught" else comp.played
            self.map.show_film(c.film, cell, top)
            frame = base if view == "taught" else played_frame
            self.layer.show(map_rgba(c.film, 0.0, top, self._lut, fade=True), cell, frame)
            self.map.title.setText(f"{name}: {VIEW_TEXT[view].lower()} coat")
        self.map.set_figures(comp)
