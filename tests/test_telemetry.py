import numpy as np
import pytest

from trainer.engine.telemetry import COLUMNS, Telemetry, col


def _wrapped_ring() -> Telemetry:
    """137 rows (t = row number) through a ring of 50: rows 87 … 136 held, row 100 at its start."""
    tel = Telemetry(capacity=50)
    for k in range(137):
        tel.row[:] = 0
        tel.row[col("t")] = k
        tel.commit()
    return tel


def test_ring_buffer_keeps_the_last_rows_in_order_and_stays_bounded():
    tel = _wrapped_ring()
    snap = tel.snapshot()
    assert len(snap.data) == 50 and snap.total_rows == 137
    assert np.array_equal(snap["t"], np.arange(87, 137))
    assert np.array_equal(tel.snapshot(last=5)["t"], np.arange(132, 137))
    assert tel._buf.shape == (50, len(COLUMNS))


def test_snapshot_before_wraparound_and_when_empty():
    tel = Telemetry(capacity=10)
    assert len(tel.snapshot().data) == 0
    for k in range(10):
        tel.row[0] = k
        tel.commit()
    assert np.array_equal(tel.snapshot()["t"], np.arange(10))
    assert np.array_equal(tel.snapshot(last=3)["t"], [7, 8, 9])


def test_snapshot_is_a_copy():
    tel = Telemetry(capacity=4)
    tel.row[0] = 1.0
    tel.commit()
    snap = tel.snapshot()
    tel.row[0] = 2.0
    tel.commit()
    assert snap["t"][0] == 1.0


def test_capacity_must_be_sensible():
    with pytest.raises(ValueError):
        Telemetry(capacity=1)


def test_set_column_rewrites_held_rows_and_skips_the_rest():
    tel = Telemetry(capacity=5)
    for k in range(8):              # rows 3…7 are held
        tel.row[:] = 0
        tel.row[0] = k
        tel.commit()
    c = col("path_err")
    tel.set_column([1, 4, 7, 9], c, [10.0, 40.0, 70.0, 90.0])  # 1 is gone, 9 not written yet
    snap = tel.snapshot()
    assert np.array_equal(snap["t"], [3, 4, 5, 6, 7])
    assert np.array_equal(snap["path_err"], [0, 40.0, 0, 0, 70.0])


def test_rows_by_number_across_the_wrap_and_only_while_held():
    tel = _wrapped_ring()
    for start, stop in ((87, 137), (95, 105), (99, 101), (120, 120), (130, 137)):  # 100 is where the ring wraps
        rows = tel.rows(start, stop)
        assert np.array_equal(rows[:, col("t")], np.arange(start, stop))
        rows[:] = -1  # a copy: the ring keeps its rows
    assert np.array_equal(tel.snapshot()["t"], np.arange(87, 137))
    for start, stop in ((86, 90), (130, 138), (120, 110)):
        with pytest.raises(ValueError, match="not held"):
            tel.rows(start, stop)
