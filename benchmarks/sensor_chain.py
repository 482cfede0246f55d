"""The record-mode sensor chain, interpreted (``TR400_JIT=0``) against compiled, each in its own process.

Per control period: ``SensorTracking.error`` (marker pose, FK, ᴹD, p, y = Q(p) + noise, the
tracking inverse, ᴹd, e = J⁻¹·ᴹd); per recorded sample: ``Session._record_sample`` (the same
measurement, the recording inverse, ᴹD, C = T·M·ᴹD, the recorder's bookkeeping). Both on a
zigzag record session after 0.5 s of running, at the state it reached, with the sensor-frame
cache cleared before each call as the loop has it; medians of ``--repeat`` runs of ``--calls``.

    python -m benchmarks.sensor_chain [--calls 2000] [--repeat 5]
"""
from __future__ import annotations

import argparse
import json
import statistics
import time


def measure(calls: int, repeat: int) -> dict:
    """(µs per error() call, µs per recorded sample, compiled?) in this process's mode."""
    from robot_models import _jit
    from trainer.config import make_config
    from trainer.record.operators import make_operator
    from trainer.record.run import build_record_session

    s = build_record_session(make_config(), make_operator("zigzag"))
    s.run(0.5)
    t0 = s.t
    ref = s.reference
    theta = s.measured_theta()
    ref.error(s.context, t0, theta)        # warm-up (fits, compile or cache load)
    s._record_sample()
    err, smp = [], []
    for _ in range(repeat):
        w = time.perf_counter()
        for i in range(calls):
            s._sensor_rows = None
            ref.error(s.context, t0 + (i % 5) * 1e-3, theta)
        err.append((time.perf_counter() - w) / calls * 1e6)
        w = time.perf_counter()
        for i in range(calls):
            s._sensor_rows = None
            s._record_sample()
        smp.append((time.perf_counter() - w) / calls * 1e6)
    s.close()
    return {"error_us": statistics.median(err), "sample_us": statistics.median(smp), "compiled": _jit.enabled()}


def _in_process(calls: int, repeat: int, env_jit: str | None) -> dict:
    """:func:`measure` in a fresh process (compiled or not is decided once per process)."""
    from robot_models import _jit

    code = ("import json, sys; from benchmarks.sensor_chain import measure; "
            f"print(json.dumps(measure({int(calls)}, {int(repeat)})))")
    out = _jit.run_child(["-c", code], jit=env_jit)
    out.check_returncode()
    return json.loads(out.stdout.splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.sensor_chain", description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    py, co = (_in_process(args.calls, args.repeat, env) for env in ("0", None))
    pe, ps, ce, cs, on = py["error_us"], py["sample_us"], co["error_us"], co["sample_us"], co["compiled"]
    print(f"{'':28s}{'python':>10s}{'compiled':>10s}{'ratio':>8s}   (us per call)")
    print(f"{'error() per control period':28s}{pe:10.1f}{ce:10.1f}{pe / ce:8.1f}")
    print(f"{'per recorded sample':28s}{ps:10.1f}{cs:10.1f}{ps / cs:8.1f}")
    print(f"per simulated ms at 200 Hz control, 80 Hz recording: python {pe * 0.2 + ps * 0.08:.1f} us, "
          f"compiled {ce * 0.2 + cs * 0.08:.1f} us" + ("" if on else "  (compiled chain NOT in use: TR400_JIT=0 "
                                                       "or no numba)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
