"""The film map as a PNG (matplotlib, Agg): one coat, or the program's, the executed and their
difference side by side, each with a colour bar in µm. Axes: the panel frame (u to the right as
seen from the gun, v up), in cm."""
from __future__ import annotations

import io
import os

import numpy as np

from trainer.files.atomic import atomic_write_bytes


def coat_png(path, coats: list, titles: list[str], difference: bool = False) -> None:
    """Write the maps of ``coats`` (:class:`trainer.paint.coat.Coat`) to ``path`` atomically; with
    ``difference`` a last panel shows coats[1] − coats[0] (µm, diverging colours)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    n = len(coats) + (1 if difference else 0)
    fig = Figure(figsize=(5.2 * n, 3.9), dpi=110, layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    u0, u1, v0, v1 = (x * 100 for x in coats[0].extent_m())
    vmax = max(float(c.film.max()) for c in coats) * 1e6 or 1.0
    maps = [(c.film * 1e6, t, "viridis", 0.0, vmax) for c, t in zip(coats, titles)]
    if difference:
        d = (coats[1].film - coats[0].film) * 1e6
        lim = float(np.abs(d).max()) or 1.0
        maps.append((d, "executed − program", "RdBu_r", -lim, lim))
    for ax, (img, title, cmap, lo, hi) in zip(axes, maps):
        im = ax.imshow(img, origin="lower", extent=(u0, u1, v0, v1), cmap=cmap, vmin=lo, vmax=hi,
                       interpolation="nearest")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("u (cm, panel frame)")
        ax.set_ylabel("v (cm)")
        fig.colorbar(im, ax=ax, shrink=0.8, label="wet film (µm)")
    buf = io.BytesIO()
    fig.savefig(buf, format=os.path.splitext(str(path))[1][1:].lower() or "png")
    atomic_write_bytes(path, buf.getvalue())
