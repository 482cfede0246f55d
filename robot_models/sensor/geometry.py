"""Mechanical constants of the experimental deviation sensor (Dessen 1988, A5.1)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class SensorGeometry:
    """Kinematic quantities of the sensor (A5.1, Figs. 3.1-3.3, 9.5). All in m.

    The sensor axis is the z axis of the sensor frame M. The radial measurement plane
    p1-p2 lies at z = +b/2, plane p3-p4 at z = -b/2 (the signs that make (3.2) read
    δ1 = (p4 - p2)/b, δ2 = (p1 - p3)/b).
    """

    a1: float = 0.017   # m, inner radius of the outer cylinder (housing) (A5.1)
    a2: float = 0.005   # m, radius of the tool marker (A5.1)
    b: float = 0.066    # m, distance between the planes p1-p2 and p3-p4 (A5.1, Fig. 3.3)
    L: float = 0.014    # m, pole length (A5.1, Section 9.4, (9.32))
    S: float = 0.040    # m, length of each axial solenoid M9, M10 (A5.1, (9.35))

    def validate(self) -> None:
        for name in ("a1", "a2", "b", "L", "S"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if not self.a2 < self.a1:
            raise ValueError("the marker radius a2 must be below the housing radius a1")

    @property
    def radial_limit(self) -> float:
        """m, a1 - a2: the marker touches the housing at this radial deviation (4.3)."""
        return self.a1 - self.a2

    @property
    def axial_range(self) -> float:
        """m, b/2: the axial measurement is of acceptable quality within ±b/2 (4.4)."""
        return 0.5 * self.b
