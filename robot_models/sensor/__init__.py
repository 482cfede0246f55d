"""The positional deviation sensor (Dessen 1988, Sections 3, 4.2, 9, 10, Appendix A5).

- :mod:`.geometry`     :class:`SensorGeometry`, the constants of A5.1
- :mod:`.kinematics`   p ↔ ᴹD (3.5)-(3.15), ᴹd = J_pM·p (3.2), (3.3)
- :mod:`.radial`, :mod:`.axial`  the measurement functions (9.24)-(9.37)
- :mod:`.measurement`  :class:`DeviationSensor`: y = Q(p) with coupling, range, gain, noise
- :mod:`.inversion`    p̂ from y (10.1)-(10.22)
- :mod:`.params`       :class:`SensorParams`, the ``sensor`` section of the run config
- :mod:`.reference_tables`  the dissertation's printed tables, for tests and reports only

The engine's chain every control period::

    p = internal_deviation(D_true); y = sensor.measure(p)
    p_hat = sensor.invert(y, method); d = deviation_vector(p_hat)
"""
from .geometry import SensorGeometry
from .kinematics import (J_pM, deviation_transform, deviation_vector, deviation_vector_list, internal_deviation,
                         internal_deviation_rows)
from .measurement import DeviationSensor
from .params import METHODS, SensorParams

__all__ = ["SensorGeometry", "J_pM", "deviation_transform", "deviation_vector", "deviation_vector_list",
           "internal_deviation", "internal_deviation_rows",
           "DeviationSensor", "SensorParams", "METHODS"]
