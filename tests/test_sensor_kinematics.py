"""Sensor internal kinematics (3.2)-(3.15): p -> ᴹD -> p is exact; (3.2) is its first order."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from robot_models import tr400
from robot_models.errors import SensorRangeError
from robot_models.sensor import J_pM, SensorGeometry, deviation_transform, deviation_vector, internal_deviation

G = SensorGeometry()
R = G.radial_limit * 0.999
coord = st.floats(-R / math.sqrt(2), R / math.sqrt(2), allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, st.floats(-0.05, 0.05), st.floats(-3.1, 3.1))
def test_internal_deviation_inverts_the_transform(p1, p2, p3, p4, p5, p6):
    p = np.array([p1, p2, p3, p4, p5, p6])
    D = deviation_transform(p)
    R3 = D[:3, :3]
    assert np.allclose(R3.T @ R3, np.eye(3), atol=1e-14)
    assert np.max(np.abs(internal_deviation(D) - p)) < 1e-12


def test_marker_axis_crosses_the_planes_at_p():
    p = np.array([0.004, -0.003, 0.002, 0.005, 0.01, 0.2])
    D = deviation_transform(p)
    o, a = D[:3, 3], D[:3, 2]
    for z, (x, y) in ((G.b / 2, p[:2]), (-G.b / 2, p[2:4])):
        pt = o + (z - o[2]) / a[2] * a
        assert np.allclose(pt[:2], [x, y], atol=1e-15)
    # p5 is the travel along the axis from its crossing of z = 0
    pt0 = o - o[2] / a[2] * a
    assert np.isclose(np.linalg.norm(o - pt0), p[4], atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_first_order_agrees_with_the_exact_transform(seed):
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1, 1, 6) * [0.005, 0.005, 0.005, 0.005, 0.02, 0.3]
    errs = []
    for eps in (1e-2, 1e-3):
        D = deviation_transform(eps * p)
        d_exact = tr400.delta_vector(D - np.eye(4))   # (2.6), (2.7)
        errs.append(np.max(np.abs(d_exact - deviation_vector(eps * p))))
    # the difference is second order: 10x smaller deviation -> ~100x smaller difference
    assert errs[1] < errs[0] / 50
    assert errs[1] < 1e-7


def test_J_pM_is_3_3():
    p = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * 1e-3
    assert np.allclose(J_pM() @ p, deviation_vector(p))
    d = deviation_vector(p)
    assert np.isclose(d[3], (p[3] - p[1]) / G.b) and np.isclose(d[4], (p[0] - p[2]) / G.b)


def test_reversed_marker_is_a_range_error():
    D = np.diag([1.0, -1.0, -1.0, 1.0])
    with pytest.raises(SensorRangeError):
        internal_deviation(D)

