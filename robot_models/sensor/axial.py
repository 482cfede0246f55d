"""Axial measurement y5(p5) (Dessen 1988, Section 9.4, (9.32)-(9.37), Table A5.4).

(9.32)-(9.37) as printed: the flux Ψ(z) carried by the marker is flat between the poles
and falls off linearly over the pole length L; M9 and M10 (length S, N windings, wound on
the marker and centred at z = ±b/2) integrate it over windows that move with p5, so
ε9 ∝ S/2 − p5, ε10 ∝ S/2 + p5 and y5 = (ε10 − ε9)/(ε10 + ε9) = 2·p5/S for
|p5| ≤ (S − L)/2.

That idealisation gives a slope of 0.050/mm and full saturation (y5 = 1) at 40 mm; the
calibration (Table A5.4) shows 0.046/mm and a soft saturation towards 0.93. As Section
9.4 says, the approximation "may be adjusted by calibration". The model here keeps the
structure — windows of length S at ±b/2 integrating a flux profile, reduction (9.37) —
with two calibrated changes (assumptions, fitted once by least squares to Table A5.4,
x1 = 0, 0-46 mm; max deviation 0.002):

- the profile's ramps are smooth fringing edges instead of straight ones:
  Ψ(z)/Φ = ½[erf((z + B)/w) − erf((z − B)/w)], half-width B, fringe width w;
- a constant leakage emf ε0 = r·ε(0) in each solenoid (the axial analogue of H0 in
  (9.28)): y5 = (ε10 − ε9)/(ε10 + ε9 + 2·ε0).

The profile's antiderivative is closed-form (∫erf), so one evaluation is 8 erf + 8 exp.
y5 rises monotonically to a maximum of 0.933 at p5 ≈ 49 mm (beyond the ±b/2 range (4.4)).
"""
from __future__ import annotations

import math

from robot_models._jit import jit

_SQRT_PI = math.sqrt(math.pi)


class AxialModel:
    """y5(p5) and dy5/dp5 of the calibrated (9.32)-(9.37). All lengths in m.

    ``centre``: z of the solenoid centres (b/2); ``length``: solenoid length S (A5.1);
    ``half_width``, ``fringe``: B and w of the flux profile; ``leakage``: r = ε0/ε(0).
    """

    __slots__ = ("zc", "S", "B", "w", "r", "_e0")

    def __init__(self, centre: float, length: float, half_width: float, fringe: float, leakage: float):
        self.zc, self.S, self.B, self.w, self.r = centre, length, half_width, fringe, leakage
        self._e0 = self._window(0.0)

    def _window(self, p5: float) -> float:
        """Flux integral over the window centred at +zc, moved by p5 (∝ ε9, (9.34))."""
        h = 0.5 * self.S
        return flux_profile(self.zc + h + p5, self.w, self.B)[0] - flux_profile(self.zc - h + p5, self.w, self.B)[0]

    def y(self, p5: float) -> float:
        """y5 (9.37) at axial displacement p5 (m), no radial coupling (:func:`axial_y_dy`)."""
        return axial_y_dy(float(p5), self.zc, self.S, self.w, self.B, self.r, self._e0)[0]

    def y_dy(self, p5: float) -> tuple[float, float]:
        """(y5, dy5/dp5 in 1/m) at p5 (m), for Newton steps on the model (:func:`axial_y_dy`)."""
        return axial_y_dy(float(p5), self.zc, self.S, self.w, self.B, self.r, self._e0)

    def dy(self, p5: float) -> float:
        """dy5/dp5 (1/m)."""
        return self.y_dy(p5)[1]


@jit
def flux_profile(z: float, w: float, B: float) -> tuple[float, float]:
    """(∫₀ᶻ Ψ/Φ dz in m, Ψ/Φ) at z (m) of the profile ½[erf((z + B)/w) − erf((z − B)/w)]: one erf
    per edge shared by both (the integral gives :meth:`AxialModel._window`, both :func:`axial_y_dy`)."""
    k = w / _SQRT_PI
    a, b = z + B, z - B
    ua, ub = a / w, b / w
    ea, eb = math.erf(ua), math.erf(ub)
    return (0.5 * ((a * ea + k * math.exp(-ua * ua)) - (b * eb + k * math.exp(-ub * ub))),
            0.5 * (ea - eb))


@jit
def axial_y_dy(p5: float, zc: float, S: float, w: float, B: float, r: float, e0: float) -> tuple[float, float]:
    """(y5, dy5/dp5 in 1/m) of the calibrated (9.32)-(9.37) at p5 (m): windows of length ``S``
    centred at ±``zc`` over the profile (``w``, ``B``, :func:`flux_profile`), leakage emf
    ``r``·``e0`` (9.37); no radial coupling."""
    h = 0.5 * S
    zo, zi = zc + h, zc - h
    Fa, pa = flux_profile(zo + p5, w, B)
    Fb, pb = flux_profile(zi + p5, w, B)
    Fc, pc = flux_profile(zo - p5, w, B)
    Fd, pd = flux_profile(zi - p5, w, B)
    e9 = Fa - Fb
    e10 = Fc - Fd
    d9 = pa - pb
    d10 = pd - pc
    num = e10 - e9
    den = e10 + e9 + 2.0 * r * e0
    return num / den, ((d10 - d9) * den - num * (d10 + d9)) / (den * den)
