"""Sensor measurement model against the dissertation's tables (A5.1, A5.2, A5.4, A5.6)."""
import dataclasses
import math

import numpy as np
import pytest

from robot_models.errors import SensorRangeError
from robot_models.sensor import DeviationSensor, SensorParams
from robot_models.sensor import reference_tables as ref
from robot_models.sensor import tables


def _arr(t):
    return np.array([[np.nan if v is None else v for v in row] for row in t], dtype=float) / 1000


def test_table_a5_2_is_reproduced_to_its_printed_digits():
    model = np.array(tables.table_a5_2(SensorParams()))
    printed = _arr(ref.A5_2_Y1)
    mask = ~np.isnan(printed)
    assert np.max(np.abs(model - printed)[mask]) <= 0.001


def test_table_a5_2_differs_from_measured_a5_1_as_printed():
    model = np.array(tables.table_a5_2(SensorParams()))
    measured, diff = _arr(ref.A5_1_Y1), _arr(ref.A5_2_DIFF)
    mask = ~np.isnan(measured)
    dev = np.abs(model - measured)[mask]
    # no more than the dissertation's second array shows (its sign is not always consistent
    # with the two printed tables; its magnitude is), plus rounding of the printed digits
    assert np.all(dev <= np.abs(diff[mask]) + 0.0015)
    assert dev.max() < 0.0095


def test_leakage_override_moves_the_table():
    base = np.array(tables.table_a5_2(SensorParams()))
    other = np.array(tables.table_a5_2(SensorParams(leakage=0.3)))
    assert other[0, 1] > base[0, 1] + 0.01   # less leakage -> more gain


def test_reduction_9_29_gives_9_26():
    s = DeviationSensor(misalignment=0.0, rotational_coupling=0.0)
    y = s.model([0.003, 0.004, 0.0, 0.0, 0.0])
    g = 2 * 0.017 / (0.017 ** 2 - 0.005 ** 2 + 0.005 ** 2)
    assert np.allclose(y[:2], [g * 0.003, g * 0.004])


def test_axial_within_0_02_of_table_a5_4():
    col, row = tables.table_a5_4(SensorParams())
    for (x, y), (xp, yp) in zip(col, ref.A5_4_X1_0):
        assert x == xp and abs(y - yp / 1000) <= 0.02
    for (x, y), (xp, yp) in zip(row, ref.A5_4_X5_10):   # the coupling (10.8), Fig. A5.6
        assert x == xp and abs(y - yp / 1000) <= 0.005
    ys = [y for _, y in col]
    assert all(b > a for a, b in zip(ys, ys[1:]))      # saturating, still monotone to 46 mm


def test_rotational_coupling_is_about_3_percent_and_is_removed():
    err = tables.rotational_coupling_error(SensorParams(), delta1=0.1)
    assert 0.02 <= err["newton"] <= 0.045
    assert err["sequential"] < 0.1 * err["newton"]
    assert err["iterative"] < 1e-4
    # and it is the coupling that does it
    none = tables.rotational_coupling_error(SensorParams(rotational_coupling=0.0), delta1=0.1)
    assert none["newton"] < 1e-3


@pytest.mark.parametrize("p,where", [
    ([0.0121, 0.0, 0.0, 0.0, 0.0], "plane 1"),
    ([0.0, 0.0, 0.009, -0.009, 0.0], "plane 2"),
    ([0.0, 0.0, 0.0, 0.0, 0.034], "axial"),
])
def test_leaving_the_range_raises(p, where):
    s = DeviationSensor()
    with pytest.raises(SensorRangeError) as ei:
        s.measure(p)
    assert where in str(ei.value) and "mm" in str(ei.value)
    assert ei.value.excess_m > 0


def test_inside_the_range_does_not_raise():
    s = DeviationSensor()
    s.measure([0.0119, 0.0, -0.0084, 0.0084, 0.0329])
    assert DeviationSensor(axial_limit=math.inf).measure([0, 0, 0, 0, 0.046])[4] > 0.9


def test_same_seed_same_noise():
    p = [0.002, 0.001, -0.001, 0.003, 0.01]
    a = DeviationSensor(noise_std=1e-3, rng=np.random.default_rng(7))
    b = DeviationSensor(noise_std=1e-3, rng=np.random.default_rng(7))
    c = DeviationSensor(noise_std=1e-3, rng=np.random.default_rng(8))
    ya = [a.measure(p) for _ in range(3)]
    yb = [b.measure(p) for _ in range(3)]
    assert np.array_equal(ya, yb)
    assert not np.array_equal(ya[0], c.measure(p))
    assert 1e-4 < np.std(np.array(ya) - DeviationSensor().model(p)) < 3e-3


def test_gain_error_and_roll():
    p = [0.002, 0.001, -0.001, 0.003, 0.01, 0.4]
    s0 = DeviationSensor(roll=True)
    s1 = DeviationSensor(roll=True, gain_error=(0.01, 0, 0, 0, 0, 0))
    y0, y1 = s0.measure(p), s1.measure(p)
    assert y0.shape == (6,) and y0[5] == pytest.approx(0.4)
    assert y1[0] == pytest.approx(1.01 * y0[0]) and y1[1] == y0[1]
    assert s0.invert(y0, "iterative")[5] == pytest.approx(0.4)
    assert DeviationSensor().invert(DeviationSensor().measure(p), "newton")[5] == 0.0


def test_from_params_follows_the_config():
    sp = dataclasses.replace(SensorParams(), leakage=0.3, reduction="9.25", noise_std=0.0)
    s = DeviationSensor.from_params(sp)
    assert s.leakage == 0.3 and s.reduction == "9.25"
    with pytest.raises(ValueError):
        DeviationSensor.from_params(dataclasses.replace(SensorParams(), reduction="9.3"))
