"""Progress bars (tqdm) on stderr for long commands: only on a terminal, never with ``--quiet``
or ``TR400_NO_PROGRESS=1``, so CI logs and pipes get none."""
from __future__ import annotations

import os
import sys


def add_quiet(parser) -> None:
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar on stderr")


def enabled(args=None, stream=None) -> bool:
    stream = sys.stderr if stream is None else stream
    if args is not None and getattr(args, "quiet", False):
        return False
    if os.environ.get("TR400_NO_PROGRESS", "") not in ("", "0"):
        return False
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def bar(total, desc: str, args=None, unit: str = "run"):
    """A tqdm bar on stderr (disabled unless :func:`enabled`); ``update(n)``, ``write(text)``, ``close()``."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=not enabled(args), leave=False,
                dynamic_ncols=True)


class RunProgress:
    """A run observer (``attach``/``finish``, as ``record_run(observers=...)`` takes) that shows the
    simulated time on a bar, updated from the telemetry every ``every`` rows."""

    def __init__(self, duration_s: float, args=None, every: int = 100):
        self.duration = float(duration_s)
        self.args = args
        self.every = int(every)
        self._bar = None
        self._shown = 0.0

    def attach(self, session) -> None:
        self._bar = bar(round(self.duration, 2), "simulating", self.args, unit="s")
        if self._bar.disable:
            return
        tel = session.telemetry
        every = self.every

        def on_row(row, tel=tel):
            if tel.total_rows % every == 0:
                t = min(float(row[0]), self.duration)
                self._bar.update(round(t - self._shown, 2))
                self._shown = round(t, 2)

        tel.subscribers.append(on_row)

    def finish(self, result) -> None:
        if self._bar is not None:
            self._bar.close()
