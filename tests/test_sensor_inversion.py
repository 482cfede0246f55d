"""Sensor inversion (Section 10): accuracy of each method, the engine's chain, its cost."""
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from robot_models.sensor import DeviationSensor, SensorParams, deviation_transform, deviation_vector, internal_deviation
from robot_models.sensor import reference_tables as ref
from robot_models.sensor import tables
from robot_models.sensor.inversion import newton_relative_error, poly_max_error

A1, A2 = 0.017, 0.005


def test_newton_two_iterations_reach_the_dissertations_accuracy():
    errs = [newton_relative_error(A1, A2, n) for n in (1, 2, 3)]
    assert errs[1] <= 2e-3
    assert errs[0] > errs[1] > errs[2]


@pytest.mark.parametrize("order", [0, 2, 4])
def test_polynomial_errors_are_of_the_dissertations_order(order):
    # over the disc e <= 7.5 mm (tables.SECTION_10_1_RADIUS), least squares on the position error
    err_mm = poly_max_error(A1, A2, tables.SECTION_10_1_RADIUS, order) * 1e3
    printed = ref.POLY_MAX_ERROR_MM[order]
    assert printed / 2 <= err_mm <= printed * 2


def test_axial_polynomials_are_of_the_dissertations_order():
    ax = tables.inversion_errors(SensorParams())["axial_poly_mm"]
    for order, printed in ref.AXIAL_POLY_MAX_ERROR_MM.items():
        assert printed / 2.5 <= ax[order] <= printed * 2


def _random_p(rng, tilt=0.1, e_max=0.0115):
    while True:
        e, a = rng.uniform(0, e_max), rng.uniform(0, 2 * math.pi)
        t, b = rng.uniform(0, tilt * 0.066), rng.uniform(0, 2 * math.pi)
        c = np.array([e * math.cos(a), e * math.sin(a)])
        dv = 0.5 * t * np.array([math.cos(b), math.sin(b)])
        p1, p2 = c + dv, c - dv
        if max(np.hypot(*p1), np.hypot(*p2)) < e_max:
            return np.array([*p1, *p2, rng.uniform(-0.033, 0.033), 0.0])


# (9.28) folds near the housing (off the axes y -> 0 as e -> a1 - a2), so the (9.25)
# inverse is good to e ≈ 7.5 mm only; the experiments' (9.29) over the whole range.
@pytest.mark.parametrize("reduction,e_max", [("9.29", 0.0115), ("9.25", 0.007)])
def test_each_method_over_the_range(reduction, e_max):
    s = DeviationSensor(reduction=reduction)
    rng = np.random.default_rng(3)
    worst = {}
    for _ in range(150):
        p = _random_p(rng, e_max=e_max)
        y = s.model(p)
        for m in ("poly2", "newton", "sequential", "iterative"):
            worst[m] = max(worst.get(m, 0.0), float(np.max(np.abs(s.invert(y, m) - p))))
    assert worst["iterative"] < 1e-7            # exact on the model
    assert worst["sequential"] < (2e-5 if reduction == "9.29" else 1e-4)   # (9.25): unleak is approximate
    assert worst["newton"] < 1e-3               # rotational coupling of up to 0.1 rad ignored
    assert worst["poly2"] < 2e-3


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.008, 0.008), st.floats(-0.008, 0.008), st.floats(-0.008, 0.008),
       st.floats(-0.008, 0.008), st.floats(-0.03, 0.03))
def test_iterative_inverts_the_coupled_model(p1, p2, p3, p4, p5):
    s = _SENSOR
    p = np.array([p1, p2, p3, p4, p5, 0.0])
    assume(math.hypot(p1 - p3, p2 - p4) <= 0.12 * 0.066)   # tilt up to 0.12 rad
    assert np.max(np.abs(s.invert(s.model(p), "iterative") - p)) < 1e-7   # 0.1 µm, 4 iterations of (10.19)


_SENSOR = DeviationSensor()


def test_iterative_converges_at_large_tilt_given_iterations():
    s = _SENSOR
    p = np.array([0.0078125, 0.0, -0.0078125, 0.0, 0.0, 0.0])    # 0.24 rad
    errs = [np.max(np.abs(s.invert(s.model(p), "iterative", n) - p)) for n in (4, 20)]
    assert errs[1] < 1e-10 < errs[0]   # slower there: ~x0.1 per iteration


def test_engine_chain_recovers_the_pose():
    s = DeviationSensor.from_params(SensorParams(), np.random.default_rng(0))
    p_true = np.array([0.003, -0.002, 0.001, 0.004, 0.012, 0.0])
    D = deviation_transform(p_true)
    p = internal_deviation(D)
    y = s.measure(p)
    p_hat = s.invert(y, "iterative")
    # noise 5e-4 in y is a few µm
    assert np.max(np.abs(p_hat - p_true)) < 5e-5
    d = deviation_vector(s.invert(y, "poly2"))
    assert np.max(np.abs(d[:3] - deviation_vector(p_true)[:3])) < 1e-3


def test_unknown_method_is_an_error():
    with pytest.raises(ValueError):
        DeviationSensor().invert([0, 0, 0, 0, 0], "magic")
    assert DeviationSensor().invert([0.1, 0, 0, 0, 0], "newton3")[0] > 0


def test_non_finite_measurement_gives_nan_not_a_crash():
    p = DeviationSensor().invert([math.nan, 0, 0, 0, 0], "iterative")
    assert math.isnan(p[0])

