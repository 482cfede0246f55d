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


class StallSampler:
    """Where the UI thread is while the event loop is stalled: a watchdog thread samples its stack.

    ``meter`` is a running :class:`StallMeter` (its beats say the loop is alive). Every
    ``period_s`` the watchdog looks at the time since the last beat; beyond ``threshold_s`` it
    records the UI thread's innermost ``depth`` frames, grouped into *episodes* (one stall
    each). :meth:`worst` gives the longest episodes with their stacks — what blocked the loop.
    A stack that ends in the event loop's caller means the UI thread was in Qt's own C++ code
    (painting, flushing the window to the X server, OpenGL). The watchdog needs the GIL to
    sample, so code that holds the GIL for long is seen only at its end.
    """

    def __init__(self, meter: StallMeter, threshold_s: float = 0.04, period_s: float = 0.005, depth: int = 8):
        import threading

        self.meter = meter
        self.threshold_s = threshold_s
        self.period_s = period_s
        self.depth = depth
        self.episodes: list[tuple[float, float, dict]] = []  # (start s, length s, {stack: samples})
        self._ui = threading.get_ident()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="stall sampler", daemon=True)

    def start(self) -> "StallSampler":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(1.0)

    def _run(self) -> None:
        import os
        import sys
        import traceback

        cur_last, cur = None, None
        while not self._stop.wait(self.period_s):
            last = self.meter._last
            now = time.perf_counter()
            if last is None:
                continue
            if cur is not None and last != cur_last:  # the loop beat again: the episode ended
                self.episodes.append((cur_last, last - cur_last, cur))
                cur = None
            if now - last < self.threshold_s:
                continue
            frame = sys._current_frames().get(self._ui)
            if frame is None:
                continue
            stack = traceback.extract_stack(frame)[-self.depth:]
            key = " < ".join(f"{os.path.basename(f.filename)}:{f.lineno} {f.name}" for f in reversed(stack))
            if cur is None:
                cur_last, cur = last, {}
            cur[key] = cur.get(key, 0) + 1

    def worst(self, n: int = 5) -> list[tuple[float, float, list[tuple[int, str]]]]:
        """The ``n`` longest episodes: (start s on the perf_counter clock, length s, [(samples, stack)])."""
        eps = sorted(self.episodes, key=lambda e: -e[1])[:n]
        return [(t0, d, sorted(((k, s) for s, k in st.items()), reverse=True)) for t0, d, st in eps]

    def report(self, n: int = 5, stacks: int = 3) -> str:
        lines = []
        for t0, d, st in self.worst(n):
            lines.append(f"stall {d * 1e3:.0f} ms at {t0:.2f} s:")
            lines += [f"  {k:3d} × {s}" for k, s in st[:stacks]]
        return "\n".join(lines)
