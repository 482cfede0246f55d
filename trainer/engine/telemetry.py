"""Bounded telemetry: a preallocated ring buffer of the session's signals, and snapshots of it.

One row per control period (5 ms by default). Columns are named (``COLUMNS``); a row is
written with one slice assignment, so the buffer costs nothing to grow and its memory is
fixed (capacity × columns × 8 bytes: 60 s at 200 Hz × 64 columns ≈ 6 MB).

Readers (plots, reports, the GUI) take a :class:`Snapshot`: a copy of the last N rows in
time order plus the latest values, safe to hand to another thread.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _names(prefix: str, n: int) -> list[str]:
    return [f"{prefix}{i + 1}" for i in range(n)]


#: Column layout. Units: t s; p1-p5 m, p6 rad (internal deviation, true); d1-d3 m, d4-d6 rad
#: (deviation vector as measured); e1-e5 rad (joint errors); theta1-5 rad; dtheta1-5 rad/s;
#: pa1-5, pb1-5 Pa (chamber pressures); u1-5 (valve commands); marker xyz and tool xyz m
#: (marker: where the operator holds it; tool: T·M, where the robot is); path_err m (playback).
COLUMNS = (
    ["t"] + _names("p", 6) + _names("d", 6) + _names("e", 5) + _names("theta", 5) + _names("dtheta", 5)
    + _names("pa", 5) + _names("pb", 5) + _names("u", 5)
    + ["marker_x", "marker_y", "marker_z", "tool_x", "tool_y", "tool_z", "path_err", "radial_dev"]
)
INDEX = {name: i for i, name in enumerate(COLUMNS)}
N_COLUMNS = len(COLUMNS)


def col(name: str) -> int:
    return INDEX[name]


def cols(prefix: str, n: int) -> slice:
    """Slice of the columns ``prefix1 … prefixn`` (they are contiguous)."""
    start = INDEX[f"{prefix}1"]
    return slice(start, start + n)


@dataclass
class Snapshot:
    """Rows in time order (``data``: (n, N_COLUMNS)) and the number of rows ever written."""

    data: np.ndarray
    total_rows: int

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, INDEX[name]]

    def block(self, prefix: str, n: int) -> np.ndarray:
        return self.data[:, cols(prefix, n)]

    @property
    def latest(self) -> np.ndarray | None:
        return self.data[-1] if len(self.data) else None


class Telemetry:
    """Ring buffer of ``capacity`` rows; subscribers are called with each new row (optional)."""

    def __init__(self, capacity: int = 12000):
        if capacity < 2:
            raise ValueError("telemetry capacity must be at least 2 rows")
        self.capacity = int(capacity)
        self._buf = np.zeros((self.capacity, N_COLUMNS))
        self._n = 0  # rows ever written
        self.subscribers: list = []
        self.row = np.zeros(N_COLUMNS)  # scratch row the session fills, then commits

    def commit(self) -> None:
        """Append the scratch row ``self.row``."""
        self._buf[self._n % self.capacity] = self.row
        self._n += 1
        for fn in self.subscribers:
            fn(self.row)

    def set_column(self, rows, column: int, values) -> None:
        """Overwrite ``column`` in rows already committed (``rows``: their numbers as counted by
        :attr:`total_rows`; rows no longer held are skipped): for a value known only after its
        row was written, such as playback's path error, measured in batches."""
        r = np.asarray(rows, dtype=np.int64)
        keep = (r >= self._n - self.capacity) & (r < self._n)
        self._buf[r[keep] % self.capacity, column] = np.asarray(values, dtype=float)[keep]

    def __len__(self) -> int:
        return min(self._n, self.capacity)

    @property
    def total_rows(self) -> int:
        return self._n

    def rows(self, start: int, stop: int) -> np.ndarray:
        """A copy of the rows numbered ``start`` … ``stop`` − 1 (as :attr:`total_rows` counts
        them), in time order; they must still be held."""
        cap = self.capacity
        if not max(0, self._n - cap) <= start <= stop <= self._n:
            raise ValueError(f"rows {start}..{stop} are not held (rows {max(0, self._n - cap)}..{self._n})")
        a, n = start % cap, stop - start
        if a + n <= cap:
            return self._buf[a:a + n].copy()
        return np.concatenate([self._buf[a:], self._buf[:a + n - cap]])

    def snapshot(self, last: int | None = None) -> Snapshot:
        n = len(self)
        k = n if last is None else max(0, min(int(last), n))
        return Snapshot(self.rows(self._n - k, self._n), self._n)
