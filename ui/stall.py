"""Event-loop stall meter: a fast QTimer that records the longest gap between its firings.

A gap much longer than the timer's interval means the event loop was blocked (by a long
simulation slice or a slow redraw) — the window did not respond for that long.
"""
from __future__ import annotations

import time

from PySide6 import QtCore


class StallMeter(QtCore.QObject):
    """``max_stall_s``: the longest gap minus the interval since :meth:`reset` (s)."""

    def __init__(self, interval_ms: int = 5, parent=None):
        super().__init__(parent)
        self.interval_s = interval_ms / 1000.0
        self.timer = QtCore.QTimer(self)
        self.timer.setTimerType(QtCore.Qt.PreciseTimer)
        self.timer.setInterval(interval_ms)
        self.timer.timeout.connect(self._beat)
        self.reset()

    def start(self) -> None:
        self.reset()
        self.timer.start()

    def stop(self) -> None:
        self.timer.stop()

    def reset(self) -> None:
        self._last = None
        self.max_stall_s = 0.0
        self.beats = 0

    def _beat(self) -> None:
        now = time.perf_counter()
        if self._last is not None:
            self.max_stall_s = max(self.max_stall_s, now - self._last - self.interval_s)
        self._last = now
        self.beats += 1
