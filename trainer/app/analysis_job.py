"""One Analysis-tab picture, computed and drawn away from the UI: the report of a dissertation
figure (``trainer.studies.analysis.figures.compute``) rendered by matplotlib's Agg canvas
to RGBA pixels, with its verdict.

:func:`render` is what the GUI's worker process runs: the window only puts the pixels on
screen, so dragging a slider never waits for a root locus or for matplotlib.
"""
from __future__ import annotations

from dataclasses import dataclass

COMPACT_BELOW_PX = 700   # narrower pictures stack their panels (``plot.draw(compact=True)``)


@dataclass
class Picture:
    """``report`` (the figure's numbers), ``stable`` and ``verdict`` (one line), the picture as
    ``rgba`` bytes of ``width`` × ``height`` pixels."""

    report: dict
    stable: bool
    verdict: str
    rgba: bytes
    width: int
    height: int


def render(figure: str, cfg, preset: str | None, width_px: int, height_px: int, dpi: float = 96.0) -> Picture:
    """Compute ``figure`` for ``cfg`` and ``preset`` and draw it ``width_px`` × ``height_px``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from trainer.studies.analysis.figures import compute, verdict
    from trainer.studies.analysis.plot import draw

    rep = compute(figure, cfg, preset)
    ok, text = verdict(rep)
    w, h = max(int(width_px), 200), max(int(height_px), 150)
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    draw(rep, fig, compact=w < COMPACT_BELOW_PX)
    canvas.draw()
    buf = canvas.buffer_rgba()
    return Picture(rep, bool(ok), text, bytes(buf), int(buf.shape[1]), int(buf.shape[0]))


def render_with(figure: str, base_cfg: bytes, overrides: list[str], preset: str | None, width_px: int,
                height_px: int, dpi: float = 96.0) -> Picture:
    """:func:`render` for the pickled configuration ``base_cfg`` with ``--set`` style ``overrides``
    applied here, in the worker: the UI thread pickles the base once and sends only a few words."""
    import pickle

    from trainer.config import apply_override

    cfg = pickle.loads(base_cfg)
    for a in overrides:
        apply_override(cfg, a)
    return render(figure, cfg, preset, width_px, height_px, dpi)
