"""Internal kinematics of the deviation sensor (Dessen 1988, Section 3.2, (3.1)-(3.15)).

The internal deviation vector p = [p1, p2, p3, p4, p5, p6] (3.1): (p1, p2) and (p3, p4)
are where the marker axis crosses the radial measurement planes z = +b/2 and z = -b/2
of the sensor frame M (m); p5 is the axial displacement (m) and p6 the roll about the
marker axis (rad).

The marker axis is the line x = d1 + δ2·z, y = d2 − δ1·z, with
d1 = (p1 + p3)/2, d2 = (p2 + p4)/2, δ1 = (p4 − p2)/b, δ2 = (p1 − p3)/b  (3.2).
So (3.2) is exact when δ1, δ2 are read as tangents: they are the slopes of the axis, the
third column of S2 (3.7)-(3.9) is (δ2, −δ1, 1)/√(1 + δ1² + δ2²).

ᴹD = S1·S2·S3·S4 (3.15): S1 translates by (d1, d2, 0) (3.5), S2 rotates about
k ∝ (δ1, δ2, 0) by θ with tan θ = |δ| (3.6)-(3.10), S3 translates by d3 = p5 along the new
z axis (3.12), S4 rolls by δ3 = p6 (3.13). S2 is written without dividing by |δ|
(k_i·sin θ = δ_i/s, k_i·k_j·vers θ = δ_i·δ_j/(s(s+1)), s = √(1 + |δ|²)), so δ = 0 needs no
special case.

Everything here is plain-float arithmetic: these run every control period.
"""
from __future__ import annotations

import math

import numpy as np

from robot_models._jit import jit
from robot_models.errors import SensorRangeError

from .geometry import SensorGeometry

_DEFAULT = SensorGeometry()


def _floats6(p) -> list:
    vals = p.tolist() if isinstance(p, np.ndarray) else [float(v) for v in p]
    if len(vals) == 5:
        vals.append(0.0)
    if len(vals) != 6:
        raise ValueError(f"p needs 5 or 6 values, got {len(vals)}")
    return vals


def deviation_transform(p, geometry: SensorGeometry | None = None) -> np.ndarray:
    """ᴹD (4×4) of the marker frame in the sensor frame M from p (3.5)-(3.15).

    ``p``: [p1…p5 in m, p6 in rad] (5 values: p6 = 0). Exact, no small-angle assumption.
    """
    r = deviation_rows(*_floats6(p), (geometry or _DEFAULT).b)
    return np.array([r[0:4], r[4:8], r[8:12], (0.0, 0.0, 0.0, 1.0)])


@jit
def deviation_rows(p1, p2, p3, p4, p5, p6, b):
    """The top three rows of ᴹD (12 floats, row by row) from p (3.5)-(3.15); ``b``: coil distance (m)."""
    d1 = 0.5 * (p1 + p3)
    d2 = 0.5 * (p2 + p4)
    de1 = (p4 - p2) / b
    de2 = (p1 - p3) / b
    n2 = de1 * de1 + de2 * de2
    s = math.sqrt(1.0 + n2)
    c = 1.0 / s                 # cos θ (3.9)
    h = 1.0 / (s * (s + 1.0))   # vers θ / |δ|² (3.10)
    # S2 (3.7) with k_i sin θ = δ_i / s
    r00, r01, r02 = de1 * de1 * h + c, de1 * de2 * h, de2 * c
    r10, r11, r12 = r01, de2 * de2 * h + c, -de1 * c
    r20, r21, r22 = -de2 * c, de1 * c, c
    # S4 (3.13): roll about the new z axis
    cr, sr = math.cos(p6), math.sin(p6)
    # S1·S2·S3: origin on the axis at z = 0, moved p5 along the axis
    return (r00 * cr + r01 * sr, -r00 * sr + r01 * cr, r02, d1 + p5 * r02,
            r10 * cr + r11 * sr, -r10 * sr + r11 * cr, r12, d2 + p5 * r12,
            r20 * cr + r21 * sr, -r20 * sr + r21 * cr, r22, p5 * r22)


def internal_deviation(D, geometry: SensorGeometry | None = None) -> np.ndarray:
    """The exact inverse of :func:`deviation_transform`: p (6 values; m, m, m, m, m, rad) from ᴹD.

    ``D``: 4×4 pose of the marker in the sensor frame M (rotation orthonormal).
    Raises :class:`SensorRangeError` if the marker axis does not point along +z of M
    (tilted by 90° or more: no crossing of the measurement planes exists).
    """
    rows = D.tolist() if isinstance(D, np.ndarray) else [list(map(float, r)) for r in D]
    if len(rows) < 3 or any(len(r) != 4 for r in rows[:3]):
        raise ValueError("D must be a 4x4 homogeneous matrix")
    return np.array(internal_deviation_rows(rows, geometry))


def internal_deviation_rows(rows, geometry: SensorGeometry | None = None) -> list:
    """:func:`internal_deviation` from the top three rows of ᴹD as lists of 4 floats; returns a
    list of 6 floats (the engine's per-period call, no numpy)."""
    b = (geometry or _DEFAULT).b
    (m00, m01, m02, tx), (m10, m11, m12, ty), (m20, m21, m22, tz) = rows[0], rows[1], rows[2]
    if not m22 > 1e-9:
        raise SensorRangeError(
            f"marker axis tilted {math.degrees(math.acos(max(-1.0, min(1.0, m22)))):.1f} deg from the "
            "sensor axis: it does not cross the measurement planes")
    return list(deviation_of(m00, m02, m10, m12, m20, m22, tx, ty, tz, b))


@jit
def deviation_of(m00, m02, m10, m12, m20, m22, tx, ty, tz, b):
    """p (6-tuple; m, m, m, m, m, rad) (3.5)-(3.15) from the elements of ᴹD that it depends on:
    rotation m00, m02, m10, m12, m20, m22 (m22 > 0: the axis along +z), translation tx, ty, tz
    (m); coil distance ``b`` (m)."""
    de2 = m02 / m22
    de1 = -m12 / m22
    n2 = de1 * de1 + de2 * de2
    s = math.sqrt(1.0 + n2)
    p5 = tz * s
    d1 = tx - tz * de2
    d2 = ty + tz * de1
    hb = 0.5 * b
    # roll: Rz(p6) = S2ᵀ R, first column
    c = 1.0 / s
    h = 1.0 / (s * (s + 1.0))
    r00, r01 = de1 * de1 * h + c, de1 * de2 * h
    r11 = de2 * de2 * h + c
    cos6 = r00 * m00 + r01 * m10 - de2 * c * m20
    sin6 = r01 * m00 + r11 * m10 + de1 * c * m20
    return d1 + de2 * hb, d2 - de1 * hb, d1 - de2 * hb, d2 + de1 * hb, p5, math.atan2(sin6, cos6)


def deviation_vector(p, geometry: SensorGeometry | None = None) -> np.ndarray:
    """ᴹd = [d1, d2, d3 (m), δ1, δ2, δ3 (rad)] from p by (3.2) — first order in the rotation.

    Exact for the translation of the axis point at z = 0 and for the axis slopes
    (δ1, δ2 as tangents); equals the first-order expansion (2.6), (2.7) of ᴹD.
    """
    return np.array(deviation_vector_list(_floats6(p), geometry))


def deviation_vector_list(p: list, geometry: SensorGeometry | None = None) -> list:
    """:func:`deviation_vector` for p as a list of 6 floats; returns a list of 6 floats."""
    p1, p2, p3, p4, p5, p6 = p
    return list(deviation_vector_of(p1, p2, p3, p4, p5, p6, (geometry or _DEFAULT).b))


@jit
def deviation_vector_of(p1, p2, p3, p4, p5, p6, b):
    """ᴹd (6-tuple; m, m, m, rad, rad, rad) from p (3.2); ``b``: coil distance (m)."""
    return 0.5 * (p1 + p3), 0.5 * (p2 + p4), p5, (p4 - p2) / b, (p1 - p3) / b, p6


def J_pM(geometry: SensorGeometry | None = None) -> np.ndarray:
    """The constant 6×6 matrix of (3.3): ᴹd = J_pM · p."""
    b = (geometry or _DEFAULT).b
    return np.array([
        [0.5, 0.0, 0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, -1.0 / b, 0.0, 1.0 / b, 0.0, 0.0],
        [1.0 / b, 0.0, -1.0 / b, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    ])
