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

All of it is written once, as functions over the packed parameters (:mod:`.packed`):
:func:`range_status`, :func:`model_packed`, :func:`measure_packed` (compiled or Python, as
:mod:`robot_models._jit` decides); :class:`DeviationSensor` packs its parameters when it is built
(they are fixed from then on), calls them and raises the errors they report.
"""
from __future__ import annotations

import math

import numpy as np

from robot_models import _jit
from robot_models._jit import jit
from robot_models.errors import SensorRangeError

from .axial import AxialModel, axial_y_dy
from .geometry import SensorGeometry
from .kinematics import _floats6
from .packed import (AX_E0, AX_HW, AX_KAPPA, AX_LIMIT, AX_R, AX_S, AX_W, AX_ZC, G_A1, G_A2, G_B, GAIN0, GAINS_ON,
                     LEAKAGE, LEAKY, MIS_C, MIS_S, NEED_NOISE, NOISE_ON, OK, RAD_LIMIT2, RANGE, ROLL, ROT_K,
                     measurement_constants)
from .params import REDUCTIONS, SensorParams, parse_method
from .radial import radial_measurement  # noqa: F401  (Q's radial part; also imported from here)


class DeviationSensor:
    """The simulated 5-measurement (optionally 6) positional deviation sensor.

    Lengths in m, angles in rad; y is dimensionless. ``rng`` is a numpy Generator
    (injected; if ``None`` and noise is on, ``default_rng(0)`` — never global state).
    ``axial_limit`` (m, default b/2 (4.4)): |p5| beyond it raises :class:`SensorRangeError`;
    pass ``math.inf`` to measure the saturating range too. The parameters are packed when the
    sensor is built (``packed``, :mod:`.packed`) and fixed from then on.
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
        self._inverse = None
        self._noise, self._noise_src, self._noise_k = None, None, 0
        self._parsed: dict = {}
        #: the measurement constants of :func:`measure_packed` (:func:`.packed.measurement_constants`)
        self.packed = measurement_constants(self)
        self._y = _jit.vector([0.0] * 6)
        self._no_noise = _jit.block(np.zeros((1, 6)))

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
        """Q(p) as a list of plain floats (see :meth:`model`; :func:`model_packed`)."""
        pl = p if isinstance(p, list) and len(p) == 6 else _floats6(p)
        n = model_packed(self.packed, _jit.vector(pl), self._y)
        return _jit.floats(self._y, 0, n)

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
        broken = range_status(self.packed, p1, p2, p3, p4, p5)
        lim = self.geometry.radial_limit
        if broken in (1, 2):
            plane = broken
            e = math.hypot(p1, p2) if plane == 1 else math.hypot(p3, p4)
            where = "+b/2" if plane == 1 else "-b/2"
            _raise(f"marker touches the housing in measurement plane {plane} (z = {where}): radial "
                   f"deviation {e * 1e3:.2f} mm >= a1 - a2 = {lim * 1e3:.2f} mm by "
                   f"{(e - lim) * 1e3:.2f} mm (4.3)", plane, e, lim)
        if broken == 3:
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
        """:meth:`measure` returning a list of floats (:func:`measure_packed`)."""
        pl = p if type(p) is list and len(p) == 6 else _floats6(p)
        pv = _jit.vector(pl)
        buf, k = self.noise_row()
        st = measure_packed(self.packed, pv, buf, k, self._y)
        if st == NEED_NOISE:
            buf, k = self.draw_noise()
            st = measure_packed(self.packed, pv, buf, k, self._y)
        if st == RANGE:
            self.check_range(pl)      # raises, with the plane and the excess
        if k >= 0:
            self.take_noise_row()
        return _jit.floats(self._y, 0, self.n_outputs)

    def noise_row(self) -> tuple:
        """(noise block, row) whose row the next measurement adds; row −1 when a new block is due
        first (:meth:`draw_noise`; :func:`measure_packed` reports NEED_NOISE once the range is
        checked) or the sensor adds no noise."""
        buf, k = self._noise, self._noise_k
        if (self.noise_std <= 0.0 or buf is None or k >= len(buf) or self._noise_src is not self.rng
                or len(buf[0]) != self.n_outputs):
            return self._no_noise, -1
        return buf, k

    def draw_noise(self) -> tuple:
        """Draw the next noise block from ``rng`` (:data:`NOISE_BLOCK` rows, std ``noise_std``);
        returns (block, 0)."""
        self._noise = _jit.block(self.rng.normal(0.0, self.noise_std, (self.NOISE_BLOCK, self.n_outputs)))
        self._noise_src = self.rng
        self._noise_k = 0
        return self._noise, 0

    def take_noise_row(self) -> None:
        """The row of :meth:`noise_row` has been added (by :meth:`measure_list` or a chain that
        measured on this sensor's behalf)."""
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
def range_status(c, p1, p2, p3, p4, p5):
    """Which range p breaks, on the measurement constants ``c`` (:mod:`.packed`): 0 none; 1 or 2 the
    radial limit (4.3) in measurement plane 1 (z = +b/2) or 2, |(p_i, p_i+1)|² ≥ (a1 − a2)²
    (squares: the same decision compiled and interpreted); 3 the axial limit (4.4). NaN breaks."""
    lim2 = c[RAD_LIMIT2]
    if not p1 * p1 + p2 * p2 < lim2:
        return 1
    if not p3 * p3 + p4 * p4 < lim2:
        return 2
    if not abs(p5) <= c[AX_LIMIT]:
        return 3
    return 0


@jit
def model_packed(c, p, y):
    """Q(p) (10.10) on the measurement constants ``c`` into ``y``: radial (9.26)/(9.28) with the
    misalignment and the rotational coupling (10.9) (:func:`radial_measurement`), axial
    (9.32)-(9.37) × (1 + κ·d²) (10.8), y6 = p6 with the roll measured. Returns the number of
    values (5 or 6); no range check."""
    p1, p2, p3, p4, p5 = p[0], p[1], p[2], p[3], p[4]
    y[0], y[1], y[2], y[3] = radial_measurement(p1, p2, p3, p4, c[MIS_C], c[MIS_S], c[G_A1], c[G_A2],
                                                c[LEAKY] != 0.0, c[LEAKAGE], c[ROT_K], c[G_B])
    d1, d2 = 0.5 * (p1 + p3), 0.5 * (p2 + p4)
    y5 = axial_y_dy(p5, c[AX_ZC], c[AX_S], c[AX_W], c[AX_HW], c[AX_R], c[AX_E0])[0]
    y[4] = y5 * (1.0 + c[AX_KAPPA] * (d1 * d1 + d2 * d2))
    if c[ROLL] != 0.0:
        y[5] = p[5]
        return 6
    return 5


@jit
def measure_packed(c, p, nz, k, y):
    """The measurement y of p (6 values, m/rad) into ``y``: range (4.3), (4.4) (:func:`range_status`),
    Q(p) (:func:`model_packed`), gain errors, then row ``k`` of the noise block ``nz``. Returns
    OK; RANGE (p out of range, nothing measured); NEED_NOISE when noise is on and ``k`` is −1
    (the caller draws a block and calls again)."""
    if range_status(c, p[0], p[1], p[2], p[3], p[4]) != 0:
        return RANGE
    if c[NOISE_ON] != 0.0 and k < 0:
        return NEED_NOISE
    n = model_packed(c, p, y)
    if c[GAINS_ON] != 0.0:
        for i in range(n):
            y[i] = y[i] * (1.0 + c[GAIN0 + i])
    if c[NOISE_ON] != 0.0:
        row = nz[k]
        for i in range(n):
            y[i] = y[i] + row[i]
    return OK
