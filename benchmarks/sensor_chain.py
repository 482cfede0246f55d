"""The record-mode sensor chain, Python against its compiled twin (trainer/sensor_kernel.py).

Per control period: ``SensorTracking.error`` (marker pose, FK, ᴹD, p, y = Q(p) + noise, the
tracking inverse, ᴹd, e = J⁻¹·ᴹd); per recorded sample: ``Session._record_sample`` (the same
measurement, the recording inverse, ᴹD, C = T·M·ᴹD, the recorder's bookkeeping). Both on a
zigzag record session after 0.5 s of running, at the state it reached, with the sensor-frame
cache cleared before each call as the loop has it; medians of ``--repeat`` runs of ``--calls``.

    python -m benchmarks.sensor_chain [--calls 2000] [--repeat 5]
"""
from __future__ import annotations

import argparse
import statistics
import time


def _refs(session, jit: bool):
    from trainer.record.recorder import Recorder
    from trainer.record.tracking import SensorTracking

    r, rec = session.reference, session.recorder
    ref = SensorTracking(r.operator, r.sensor, r.tracking_method, r.recording_method, S=r.S,
                         tracking_iterations=r.tracking_iterations,
                         recording_iterations=r.recording_iterations, jit=jit)
    return ref, Recorder(rec.mode, rec.rate_hz, rec.arm, rec.M, jit=jit)


def measure(calls: int, repeat: int) -> dict:
    from trainer.config import make_config
    from trainer.record.operators import make_operator
    from trainer.record.run import build_record_session

    s = build_record_session(make_config(), make_operator("zigzag"))
    s.run(0.5)
    t0 = s.t
    out = {}
    for jit in (False, True):
        ref, rec = _refs(s, jit)
        s.reference, s.recorder = ref, rec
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
        out["compiled" if jit else "python"] = (statistics.median(err), statistics.median(smp), ref.compiled)
    s.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.sensor_chain", description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    r = measure(args.calls, args.repeat)
    (pe, ps, _), (ce, cs, on) = r["python"], r["compiled"]
    print(f"{'':28s}{'python':>10s}{'compiled':>10s}{'ratio':>8s}   (us per call)")
    print(f"{'error() per control period':28s}{pe:10.1f}{ce:10.1f}{pe / ce:8.1f}")
    print(f"{'per recorded sample':28s}{ps:10.1f}{cs:10.1f}{ps / cs:8.1f}")
    print(f"per simulated ms at 200 Hz control, 80 Hz recording: python {pe * 0.2 + ps * 0.08:.1f} us, "
          f"compiled {ce * 0.2 + cs * 0.08:.1f} us" + ("" if on else "  (compiled chain NOT in use: TR400_JIT=0 "
                                                       "or no numba)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
