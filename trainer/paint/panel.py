"""The paint panel's own frame and its film grid (DESIGN.md 7).

The panel (``trainer.engine.scene.PANEL_*``) is a vertical plate whose painted face is the
plane z = ``PANEL_Z_M`` of the base frame, facing the robot (−z). Its frame P, in the base
frame: origin at the corner (x max, y min) of the painted face, u = −x (lateral: to the right
as seen from the gun), v = +y (up), w = u × v = −z (the outward normal, towards the gun). Film
maps are grids in (u, v), so a coat made with the work piece moved by a frame B (panel at
B·P) compares cell by cell with the taught one.
"""
from __future__ import annotations

import numpy as np

from robot_models.paint import PanelGrid
from trainer.engine.scene import PANEL_X_M, PANEL_Y_M, PANEL_Z_M

PANEL_WIDTH_M = PANEL_X_M[1] - PANEL_X_M[0]
PANEL_HEIGHT_M = PANEL_Y_M[1] - PANEL_Y_M[0]


def panel_pose() -> np.ndarray:
    """P: the panel frame in the base frame (4×4, m)."""
    P = np.eye(4)
    P[:3, 0] = (-1.0, 0.0, 0.0)
    P[:3, 1] = (0.0, 1.0, 0.0)
    P[:3, 2] = (0.0, 0.0, -1.0)
    P[:3, 3] = (PANEL_X_M[1], PANEL_Y_M[0], PANEL_Z_M)
    return P


def panel_grid(cell_m: float) -> PanelGrid:
    """The film grid over the whole panel with square cells of ``cell_m`` m."""
    return PanelGrid(PANEL_WIDTH_M, PANEL_HEIGHT_M, float(cell_m))
