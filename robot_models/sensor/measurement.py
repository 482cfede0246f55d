"""The measurement model of the deviation sensor: y = Q(p) (10.10) plus range, gain and noise.

``DeviationSensor.model(p)`` is the noise-free, coupled measurement function Q:

1. Radial, per plane (Section 9.3): the solenoids of each plane are misaligned by α
   against the p axes (A5.3): q = R(α)·(p_i, p_i+1); then (9.26) for reduction (9.29)
   or (9.28) for reduction (9.25) (see :mod:`.radial`).
2. Rotational coupling (10.9)/(10.16): y1, y3 × (1 − γ), y2, y4 × (1 + γ) with
   γ = k·(δ1² − δ2²), δ from (3.2). Reconstructed: (10.9) prints k = 1 (1 % at 0.1 rad)
   and calls itself "an indication"; A5.3 reports "approximately 3 %" error at
   δ1 = 0.1 rad, and Table A5.6 against A5.1 shows y1 −2.0 % on average (−3.4 % at most),
   y2 +0.8 % (+2.6 %). k is a parameter, default 2 rad⁻²: y1, y2 change by ∓2 %, which the
   curvature of (10.1) turns into a ≈ 3 % position error when ignored (tables.py,
   ``rotational_coupling_error``).
3. Axial (Section 9.4): y5 = y5(p5)·(1 + κ·d²), the calibrated (9.32)-(9.37) of
   :mod:`.axial` times the radial coupling (10.8), κ = 0.93·10⁻³ mm⁻², d² = d1² + d2² (3.2).
   (Table A5.4's x5 = 10 mm row: 0.430 → 0.452 at x1 = 8 mm, reproduced within 0.003.)
4. Optional roll measurement y6 = p6 (a resolver, Section 3.1).

``measure(p)`` adds the range checks (4.3), (4.4), the uncalibrated gain errors and the
seeded noise (plain floats; 8 erf for the axial channel). The costs of all of these are measured
by ``python -m benchmarks.sensor_chain``, not stated here.
"""
from __future__ import annotations

import math

import numpy as np

from robot_models._jit import jit
from robot_models.errors import SensorRangeError

from .axial import AxialModel
from .geometry import SensorGeometry
from .kinematics import _floats6
from .params import REDUCTIONS, SensorParams, parse_method
from .radial import radial_ideal, radial_leaky


class DeviationSensor:
    """The simulated 5-measurement (optionally 6) positional deviation sensor.

    Lengths in m, angles in rad; y is dimensionless. ``rng`` is a numpy Generator
    (injected; if ``None`` and noise is on, ``default_rng(0)`` — never global state).
    ``axial_limit`` (m, default b/2 (4.4)): |p5| beyond it raises :class:`SensorRangeError`;
    pass ``math.inf`` to measure the saturating range too.
    """

    def __init__(self, geometry: SensorGeometry | None = None, leakage: float = 0.56,
                 misalignment: float = 0.06, reduction: str = "9.29", noise_std: float = 0.0,
                 rng: np.random.Generator | None = None, *, gain_error=(0.0,) * 5,
                 rotational_coupling: float = 2.0, axial_coupling: float = 930.0,
                 axial_half_width: float = 0.01941, axial_fringe: float = 0.02835,
                 axial_leakage: float = 0.054, axial_limit: float | None = None, roll: bool = False,
                 poly_fit_radius: float = 0.010, axial_order: int = 6):
        self.geometry = g = geometry or SensorGeometry()
        g.validate()
        if reduction not in REDUCTIONS:
            raise ValueError(f"reduction must be one of {REDUCTIONS}, got {reduction!r}")
        self.leakage = float(leakage)
        self.misalignment = float(misalignment)
        self.reduction = reduction
        self.noise_std = float(noise_std)
        if self.noise_std > 0 and rng is None:
            rng = np.random.default_rng(0)
        self.rng = rng
        self.roll = bool(roll)
        gains = [float(v) for v in gain_error] + [0.0] * 6
        self.gain_error = tuple(gains[:6 if self.roll else 5])
        self.rotational_coupling = float(rotational_coupling)
        self.axial_coupling = float(axial_coupling)
        self.axial_limit = 0.5 * g.b if axial_limit is None else float(axial_limit)
        self.poly_fit_radius = float(poly_fit_radius)
        self.axial_order = int(axial_order)
        self.axial = AxialModel(0.5 * g.b, g.S, axial_half_width, axial_fringe, axial_leakage)
        self._ca, self._sa = math.cos(self.misalignment), math.sin(self.misalignment)
        self._gains = any(v != 0.0 for v in self.gain_error)
        self._inverse = None
        self._noise, self._noise_src, self._noise_k = None, None, 0
        self._parsed: dict = {}

    @classmethod
    def from_params(cls, params: SensorParams | None = None, rng: np.random.Generator | None = None):
        """The sensor a :class:`SensorParams` (the config's ``sensor`` section) describes."""
        p = params or SensorParams()
        p.validate()
        return cls(p.geometry, p.leakage, p.misalignment, p.reduction, p.noise_std, rng,
                   gain_error=p.gain_error, rotational_coupling=p.rotational_coupling,
                   axial_coupling=p.axial_coupling, axial_half_width=p.axial_half_width,
                   axial_fringe=p.axial_fringe, axial_leakage=p.axial_leakage,
                   axial_limit=p.axial_limit, roll=p.roll, poly_fit_radius=p.poly_fit_radius,
                   axial_order=p.axial_order)

    @property
    def n_outputs(self) -> int:
        return 6 if self.roll else 5

    # ---- Q(p) (10.10) ----
    def radial_list(self, p1: float, p2: float, p3: float, p4: float) -> list:
        """[y1, y2, y3, y4] of Q: they depend on p1…p4 only (the partitioning of (10.11))."""
        g = self.geometry
        return list(radial_measurement(float(p1), float(p2), float(p3), float(p4), self._ca, self._sa, g.a1, g.a2,
                                       self.reduction != "9.29", self.leakage, float(self.rotational_coupling), g.b))

    def model_list(self, p) -> list:
        """Q(p) as a list of plain floats (see :meth:`model`)."""
        p1, p2, p3, p4, p5, p6 = p if isinstance(p, list) and len(p) == 6 else _floats6(p)
        y = self.radial_list(p1, p2, p3, p4)
        d1, d2 = 0.5 * (p1 + p3), 0.5 * (p2 + p4)
        y.append(self.axial.y(p5) * (1.0 + self.axial_coupling * (d1 * d1 + d2 * d2)))
        if self.roll:
            y.append(p6)
        return y

    def model(self, p) -> np.ndarray:
        """The noise-free coupled measurement function y = Q(p) (10.10), no range check.

        ``p``: 5 or 6 values (m; p6 rad). Returns 5 values (6 with ``roll``).
        """
        return np.array(self.model_list(p))

    # ---- the measurement ----
    def check_range(self, p) -> None:
        """Raise :class:`SensorRangeError` if p breaks (4.3) (radial) or the axial limit (4.4).

        The error carries ``plane`` (1: z = +b/2, 2: z = −b/2, or "axial"), ``value_m``,
        ``limit_m`` and ``excess_m``.
        """
        p1, p2, p3, p4, p5, _ = p if isinstance(p, list) and len(p) == 6 else _floats6(p)
        lim = self.geometry.radial_limit
        for plane, (u, v) in ((1, (p1, p2)), (2, (p3, p4))):
            e = math.hypot(u, v)
            if not e < lim:   # also catches NaN
                where = "+b/2" if plane == 1 else "-b/2"
                _raise(f"marker touches the housing in measurement plane {plane} (z = {where}): radial "
                       f"deviation {e * 1e3:.2f} mm >= a1 - a2 = {lim * 1e3:.2f} mm by "
                       f"{(e - lim) * 1e3:.2f} mm (4.3)", plane, e, lim)
        if not abs(p5) <= self.axial_limit:
            _raise(f"axial deviation p5 = {p5 * 1e3:.2f} mm is beyond the +/-{self.axial_limit * 1e3:.2f} mm "
                   f"range (4.4) by {(abs(p5) - self.axial_limit) * 1e3:.2f} mm", "axial", abs(p5),
                   self.axial_limit)

    def measure(self, p) -> np.ndarray:
        """y (5 values, 6 with ``roll``) for the true internal deviation p (5 or 6 values, m/rad).

        Range check (4.3), (4.4) → Q(p) → gain errors → additive noise (std ``noise_std``).
        """
        return np.array(self.measure_list(p))

    #: how many measurements' noise is drawn from ``rng`` at once (the same sequence as one
    #: draw per measurement, as long as nothing else draws from this generator)
    NOISE_BLOCK = 256

    def measure_list(self, p) -> list:
        """:meth:`measure` returning a list of floats: the engine's per-period call."""
        pl = p if type(p) is list and len(p) == 6 else _floats6(p)
        self.check_range(pl)
        y = self.model_list(pl)
        if self._gains:
            y = [v * (1.0 + gi) for v, gi in zip(y, self.gain_error)]
        if self.noise_std > 0.0:
            n = len(y)
            buf = self._noise
            if buf is None or self._noise_k >= len(buf) or self._noise_src is not self.rng or len(buf[0]) != n:
                self._noise = buf = self.rng.normal(0.0, self.noise_std, (self.NOISE_BLOCK, n)).tolist()
                self._noise_src = self.rng
                self._noise_k = 0
            w = buf[self._noise_k]
            self._noise_k += 1
            y = [v + w[i] for i, v in enumerate(y)]
        return y

    def pending_noise(self):
        """(noise block, row) that the next :meth:`measure_list` adds, or None when it would draw
        a new block first (or adds no noise): for a compiled chain that measures on its behalf."""
        buf, k = self._noise, self._noise_k
        if (self.noise_std <= 0.0 or buf is None or k >= len(buf) or self._noise_src is not self.rng
                or len(buf[0]) != self.n_outputs):
            return None
        return buf, k

    def take_noise_row(self) -> None:
        """The row of :meth:`pending_noise` has been used (by a chain that measured on this sensor's behalf)."""
        self._noise_k += 1

    # ---- inversion (see inversion.py) ----
    def invert(self, y, method: str = "newton", iterations: int | None = None) -> np.ndarray:
        """p̂ (6 values: m, m, m, m, m, rad; p6 = 0 unless measured) from y.

        ``method``: "poly0", "poly2", "poly4", "newton" (or "newtonN"), "sequential",
        "iterative" — see :mod:`robot_models.sensor.inversion` for cost and accuracy.
        """
        if self._inverse is None:
            from .inversion import SensorInverse
            self._inverse = SensorInverse(self)
        name, n = parse_method(method, iterations)
        return self._inverse.invert(y, name, n)

    def invert_list(self, y, method: str = "newton", iterations: int | None = None) -> list:
        """:meth:`invert` returning a list of 6 floats (the engine's per-period call)."""
        key = (method, iterations)
        parsed = self._parsed.get(key)
        if parsed is None:
            if self._inverse is None:
                from .inversion import SensorInverse
                self._inverse = SensorInverse(self)
            parsed = self._parsed[key] = parse_method(method, iterations)
        return self._inverse.invert_list(y, *parsed)


def _raise(message: str, plane, value: float, limit: float):
    exc = SensorRangeError(message)
    exc.plane, exc.value_m, exc.limit_m, exc.excess_m = plane, value, limit, value - limit
    raise exc


@jit
def radial_measurement(p1, p2, p3, p4, ca, sa, a1, a2, leaky, leakage, k_rot, b):
    """(y1, y2, y3, y4) of Q (10.10) from p1…p4 (m): the misalignment α (cos ``ca``, sin ``sa``)
    (A5.3), per plane (9.26) (:func:`radial_ideal`) or, ``leaky``, (9.28) with λ = ``leakage``
    (:func:`radial_leaky`); the rotational coupling (10.9) with k = ``k_rot`` (rad⁻²), ``b`` m."""
    q1, q2 = ca * p1 - sa * p2, sa * p1 + ca * p2
    q3, q4 = ca * p3 - sa * p4, sa * p3 + ca * p4
    if leaky:
        y1, y2 = radial_leaky(q1, q2, a1, a2, leakage)
        y3, y4 = radial_leaky(q3, q4, a1, a2, leakage)
    else:
        y1, y2 = radial_ideal(q1, q2, a1, a2)
        y3, y4 = radial_ideal(q3, q4, a1, a2)
    if k_rot != 0.0:
        de1, de2 = (p4 - p2) / b, (p1 - p3) / b
        gam = k_rot * (de1 * de1 - de2 * de2)
        y1, y3 = y1 * (1.0 - gam), y3 * (1.0 - gam)
        y2, y4 = y2 * (1.0 + gam), y4 * (1.0 + gam)
    return y1, y2, y3, y4
