"""The coat on the paint panel in the 3D view: a textured quad just in front of the panel's face.

The texture is an RGBA map of the film grid (``trainer.app.coats.map_rgba``), one texel per
cell; the quad is posed at W·P (``trainer.paint.panel.panel_pose``), W the work piece's frame
(the frame B in playback, where the robot paints), 2 mm off the face towards the gun so that
it never fights the panel's own faces for depth. Uploads happen at the caller's pace (the coat
tab asks at most every :data:`ui.coat_view.REFRESH_MS`).

Only the OpenGL view shows it; in the software view (no OpenGL) the layer does nothing and
the coat is on the Coat tab.
"""
from __future__ import annotations

import numpy as np

from trainer.engine.scene import GL_FROM_BASE
from trainer.paint.panel import panel_pose

OFFSET_M = 0.002  # m, the quad in front of the painted face (along its outward normal)


def quad_transform(cell_m: float, work_frame=None) -> np.ndarray:
    """GL 4×4 that takes texel coordinates (column j, row i) to the view: base ← W·P ← cells."""
    W = np.eye(4) if work_frame is None else np.asarray(work_frame, dtype=float)
    S = np.diag([cell_m, cell_m, 1.0, 1.0])
    S[2, 3] = OFFSET_M
    return GL_FROM_BASE @ W @ panel_pose() @ S


class PanelCoatLayer:
    """The coat quad of a :class:`ui.view3d.GLView3D` (inert for the software view)."""

    def __init__(self, view3d):
        self.view3d = view3d
        self.item = None
        self.uploads = 0      # textures handed to the view
        self.shown = False
        if getattr(view3d, "kind", None) != "opengl":
            return
        from pyqtgraph.opengl import GLImageItem

        self.item = GLImageItem(np.zeros((2, 2, 4), dtype=np.ubyte), glOptions="opaque")
        self.item.hide()
        view3d.view.addItem(self.item)

    def show(self, rgba: np.ndarray, cell_m: float, work_frame=None) -> None:
        """Show ``rgba`` (nv, nu, 4) uint8 — row = v, column = u — on the panel at W·P."""
        if self.item is None:
            return
        from pyqtgraph import Transform3D

        self.item.setData(np.ascontiguousarray(np.asarray(rgba, dtype=np.ubyte).transpose(1, 0, 2)))
        self.item.setTransform(Transform3D(*quad_transform(cell_m, work_frame).ravel()))
        self.item.show()
        self.uploads += 1
        self.shown = True

    def hide(self) -> None:
        if self.item is not None and self.shown:
            self.item.hide()
            self.shown = False

    def texture(self) -> np.ndarray | None:
        """The RGBA map last shown (nv, nu, 4), or None."""
        if self.item is None or not self.shown:
            return None
        return np.asarray(self.item.data).transpose(1, 0, 2)
