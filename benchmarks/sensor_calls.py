"""Cost of single sensor-model calls: measure + invert (cheap vs accurate) and the chain ᴹD → p.

Moved here from the unit tests (speed targets live in benchmarks, not timed tests). Targets on an
idle machine: measure + poly2 ≤ 30 µs, measure + iterative ≤ 200 µs, internal_deviation ≤ 50 µs.
The accurate/cheap ratio is measured in the same run, so it holds on a loaded machine too.

    python -m benchmarks.sensor_calls [--repeat 5]
"""
from __future__ import annotations

import argparse
import timeit

import numpy as np


def measure(repeat: int) -> dict:
    from robot_models.sensor import DeviationSensor, SensorParams
    from robot_models.sensor.kinematics import deviation_transform, internal_deviation

    s = DeviationSensor.from_params(SensorParams(), np.random.default_rng(0))
    p = [0.004, -0.003, 0.002, 0.005, 0.012, 0.0]
    s.invert(s.measure(p), "iterative")  # warm-up: the fits
    cheap = min(timeit.repeat(lambda: s.invert(s.measure(p), "poly2"), number=200, repeat=repeat)) / 200
    accurate = min(timeit.repeat(lambda: s.invert(s.measure(p), "iterative"), number=50, repeat=repeat)) / 50
    D = deviation_transform(np.array([0.004, -0.003, 0.002, 0.005, 0.01, 0.2]))
    chain = min(timeit.repeat(lambda: internal_deviation(D), number=200, repeat=repeat)) / 200
    return {"measure_poly2_us": cheap * 1e6, "measure_iterative_us": accurate * 1e6,
            "internal_deviation_us": chain * 1e6, "accurate_over_cheap": accurate / cheap}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.sensor_calls", description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    r = measure(ap.parse_args(argv).repeat)
    print(f"measure + poly2 (tracking)      {r['measure_poly2_us']:8.1f} us   (target <= 30 on an idle machine)")
    print(f"measure + iterative (recording) {r['measure_iterative_us']:8.1f} us   (target <= 200)")
    print(f"internal_deviation (D -> p)     {r['internal_deviation_us']:8.1f} us   (target <= 50)")
    print(f"accurate / cheap                {r['accurate_over_cheap']:8.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
