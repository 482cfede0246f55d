"""Sensor cross-section (Fig. 3.3 / 9.2): the two radial measurement planes and the axial reading.

Each plane shows the housing's inner circle (a1 = 17 mm), the marker's circle (a2 = 5 mm)
centred where the marker axis crosses the plane — (p1, p2) in plane 1, (p3, p4) in plane 2 —
and the dashed circle of the marker centre's range (a1 − a2 = 12 mm). A bar shows the axial
deviation p5 against ±b/2 = ±33 mm. The marker turns orange beyond 75 % of the range and red
outside it.
"""
from __future__ import annotations

import math

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

A1_MM, A2_MM, AXIAL_MM = 17.0, 5.0, 33.0  # (A5.1)


def _colour(frac: float) -> QtGui.QColor:
    if frac >= 1.0:
        return QtGui.QColor(220, 30, 30)
    if frac >= 0.75:
        return QtGui.QColor(240, 150, 20)
    return QtGui.QColor(40, 150, 60)


class CrossSection(QtWidgets.QWidget):
    """Live view of the marker inside the housing; ``set_deviation(p)`` with p = [p1..p5] in m."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.p_mm = np.zeros(5)
        self.setMinimumSize(300, 150)
        self.setSizePolicy(QtWidgets.QSizePolicy.Expanding, QtWidgets.QSizePolicy.Preferred)

    def set_deviation(self, p_m) -> None:
        p = np.asarray(p_m, dtype=float)[:5] * 1e3
        if np.all(np.isfinite(p)):
            self.p_mm = p
        self.update()

    def sizeHint(self):
        return QtCore.QSize(360, 170)

    def paintEvent(self, ev):
        qp = QtGui.QPainter(self)
        qp.setRenderHint(QtGui.QPainter.Antialiasing, True)
        qp.fillRect(self.rect(), QtGui.QColor(250, 250, 252))
        w, h = self.width(), self.height()
        bar_w = 46
        cell = min((w - bar_w - 10) / 2.0, h - 34)
        r_px = 0.45 * cell
        k = r_px / A1_MM  # px per mm
        small = qp.font()
        small.setPointSizeF(8)
        qp.setFont(small)
        for j, (x_mm, y_mm, label) in enumerate(((self.p_mm[0], self.p_mm[1], "plane 1: p1, p2"),
                                                 (self.p_mm[2], self.p_mm[3], "plane 2: p3, p4"))):
            cx = 5 + cell * (j + 0.5)
            cy = 16 + 0.5 * cell
            qp.setPen(QtGui.QColor(60, 60, 60))
            qp.drawText(QtCore.QRectF(cx - cell / 2, 0, cell, 14), QtCore.Qt.AlignCenter, label)
            qp.setPen(QtGui.QPen(QtGui.QColor(30, 60, 160), 3))
            qp.setBrush(QtGui.QColor(225, 230, 245))
            qp.drawEllipse(QtCore.QPointF(cx, cy), r_px, r_px)
            qp.setPen(QtGui.QPen(QtGui.QColor(120, 120, 120), 1, QtCore.Qt.DashLine))
            qp.setBrush(QtCore.Qt.NoBrush)
            rr = (A1_MM - A2_MM) * k
            qp.drawEllipse(QtCore.QPointF(cx, cy), rr, rr)
            qp.drawLine(QtCore.QPointF(cx - r_px, cy), QtCore.QPointF(cx + r_px, cy))
            qp.drawLine(QtCore.QPointF(cx, cy - r_px), QtCore.QPointF(cx, cy + r_px))
            rad = math.hypot(x_mm, y_mm)
            frac = rad / (A1_MM - A2_MM)
            # draw clamped inside the housing: the marker cannot pass the wall
            s = 1.0 if rad <= A1_MM - A2_MM else (A1_MM - A2_MM) / rad
            mx, my = cx + k * x_mm * s, cy - k * y_mm * s
            col = _colour(frac)
            qp.setPen(QtGui.QPen(col.darker(130), 1.5))
            qp.setBrush(col)
            qp.drawEllipse(QtCore.QPointF(mx, my), A2_MM * k, A2_MM * k)
            qp.setPen(QtGui.QColor(40, 40, 40))
            qp.drawText(QtCore.QRectF(cx - cell / 2, cy + 0.5 * cell + 1, cell, 14), QtCore.Qt.AlignCenter,
                        f"{rad:.2f} mm of 12" if rad < 10 else f"{rad:.1f} mm of 12")
        # axial bar
        bx = w - bar_w + 4
        top, bot = 18, h - 20
        qp.setPen(QtGui.QColor(60, 60, 60))
        qp.drawText(QtCore.QRectF(bx - 12, 0, bar_w, 14), QtCore.Qt.AlignCenter, "p5 axial")
        qp.setPen(QtGui.QPen(QtGui.QColor(30, 60, 160), 1.5))
        qp.setBrush(QtGui.QColor(225, 230, 245))
        qp.drawRect(QtCore.QRectF(bx, top, 14, bot - top))
        mid = 0.5 * (top + bot)
        frac = self.p_mm[4] / AXIAL_MM
        y = mid - max(-1.0, min(1.0, frac)) * 0.5 * (bot - top)
        col = _colour(abs(frac))
        qp.setPen(QtCore.Qt.NoPen)
        qp.setBrush(col)
        qp.drawRect(QtCore.QRectF(bx + 1, min(mid, y), 12, abs(y - mid)))
        qp.setPen(QtGui.QColor(40, 40, 40))
        qp.drawText(QtCore.QRectF(bx - 30, bot + 2, bar_w + 26, 14), QtCore.Qt.AlignCenter, f"{self.p_mm[4]:+.2f} mm")
        qp.end()
