"""Parameters of the simulated deviation sensor: the ``sensor`` section of the run config.

Defaults are the dissertation's values (A5.1, A5.3, (10.8)); the rest are marked
"assumption". ``--set sensor.leakage=0.3`` edits these.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .geometry import SensorGeometry

REDUCTIONS = ("9.25", "9.29")
METHODS = ("poly0", "poly2", "poly4", "newton", "sequential", "iterative")


def parse_method(method: str, iterations: int | None = None) -> tuple[str, int | None]:
    """Split a method name: ``"newton3"`` -> ("newton", 3); ``"poly2"`` stays. ValueError if unknown."""
    m = str(method).strip().lower()
    if m.startswith("newton") and m[6:].isdigit():
        return "newton", int(m[6:])
    if m not in METHODS:
        raise ValueError(f"unknown inversion method {method!r} (known: {', '.join(METHODS)}, newtonN)")
    return m, iterations


@dataclass
class SensorParams:
    """Everything that defines one simulated sensor (see :class:`DeviationSensor`)."""

    geometry: SensorGeometry = field(default_factory=SensorGeometry)  # A5.1
    leakage: float = 0.56          # -, relative leakage a1/h0 of (9.28), (9.31) (A5.3)
    misalignment: float = 0.06     # rad, angle α between x1 and p1 axes of the solenoids (A5.3)
    reduction: str = "9.29"        # radial reduction: "9.29" (leakage-corrected, used in the experiments) or "9.25"
    noise_std: float = 5e-4        # -, std of additive noise on each y (≈ 4 µm radial, 11 µm axial) (assumption)
    gain_error: tuple = (0.0, 0.0, 0.0, 0.0, 0.0)  # -, relative gain error of y1…y5 (uncalibrated; assumption: 0)
    rotational_coupling: float = 2.0   # rad⁻², k in y1,2 ∝ 1 ∓ k(δ1² − δ2²) (10.9), reconstructed: ≈ 3 % position error at 0.1 rad (A5.3); see measurement.py
    axial_coupling: float = 930.0  # m⁻², 0.93·10⁻³ mm⁻² in y5 ∝ 1 + κ·d² (10.8), Fig. A5.6
    axial_half_width: float = 0.01941  # m, B of the flux profile (9.32) (assumption: fitted to Table A5.4)
    axial_fringe: float = 0.02835  # m, fringe width w of the profile's edges (assumption: fitted to Table A5.4)
    axial_leakage: float = 0.054   # -, leakage emf ε0/ε(0) in M9, M10 (assumption: fitted to Table A5.4)
    axial_limit: float = 0.033     # m, |p5| beyond this is a range fault; b/2 (4.4)
    roll: bool = False             # the optional 6th measurement y6 of the roll p6 (Section 3.1)
    poly_fit_radius: float = 0.010   # m, radius of the disc over which c_r (10.6) is fitted: E = 1 cm, the range of Sections 5, 8 (assumption)
    axial_order: int = 6           # -, order of the c_a(y5) polynomial (10.7) (assumption)
    tracking_inverse: str = "poly2"    # inverse for the coordinating loop (cheap; Section 2.2)
    tracking_iterations: int = 2   # -, iterations if the tracking inverse is "newton"
    recording_inverse: str = "iterative"  # inverse for recording C = T·M·ᴹD (accurate; Section 2.2)
    recording_iterations: int = 4  # -, iterations of (10.19) (or of Newton) for recording

    def validate(self) -> None:
        self.geometry.validate()
        if self.reduction not in REDUCTIONS:
            raise ValueError(f"reduction must be one of {', '.join(REDUCTIONS)}")
        for name in ("leakage", "noise_std", "rotational_coupling", "axial_coupling", "axial_leakage"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0")
        for name in ("axial_half_width", "axial_fringe", "axial_limit", "poly_fit_radius"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if not self.poly_fit_radius < self.geometry.radial_limit:
            raise ValueError("poly_fit_radius must be below a1 - a2")
        if abs(self.misalignment) >= 0.5:
            raise ValueError("misalignment must be below 0.5 rad")
        if len(self.gain_error) not in (5, 6) or any(not abs(g) < 0.5 for g in self.gain_error):
            raise ValueError("gain_error needs 5 (or 6) relative errors, each below 0.5")
        if self.axial_order not in (0, 2, 4, 6, 8):
            raise ValueError("axial_order must be 0, 2, 4, 6 or 8")
        for name in ("tracking_inverse", "recording_inverse"):
            parse_method(getattr(self, name))
        for name in ("tracking_iterations", "recording_iterations"):
            if not 1 <= getattr(self, name) <= 20:
                raise ValueError(f"{name} must be 1..20")
