"""Benchmark of the film integration: the coat of a 60 s program sampled at 80 Hz.

``python -m benchmarks.paint [--repeat N] [--json FILE]``: the synthetic 60 s zigzag
(``trainer.playback.synthetic``, 0.3 m/s, gun on throughout) on the panel's 2 mm grid, with
the deposition compiled (when Numba is on) and, as the baseline of the same run, the same
source run by numpy (``robot_models.paint.deposit_boxes``, its ``py_func``). Best of
``--repeat`` (the machine is shared). Target: the coat in ≤ 0.5 s.
"""
from __future__ import annotations

import argparse
import time

from robot_models import paint
from trainer.files.atomic import write_json
from trainer.paint import coat as coat_mod
from trainer.playback.synthetic import zigzag_program


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.paint", description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs, best kept (default 3)")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    args = ap.parse_args(argv)
    prog = zigzag_program(60.0, 80.0, speed=0.3)
    params = paint.PaintParams()
    coat_mod.program_coat(prog, params)  # load the compiled deposition once
    engine_s = _best(lambda: coat_mod.program_coat(prog, params), args.repeat)
    saved = paint.deposit_boxes
    compiled = hasattr(saved, "py_func")
    paint.deposit_boxes = getattr(saved, "py_func", saved)
    try:
        numpy_s = _best(lambda: coat_mod.program_coat(prog, params), args.repeat)
    finally:
        paint.deposit_boxes = saved
    row = {"samples": len(prog), "coat_s": engine_s, "numpy_coat_s": numpy_s, "ratio": engine_s / numpy_s,
           "compiled": compiled, "target_s": 0.5}
    print(f"coat of a 60 s / 80 Hz program ({len(prog)} samples, 2 mm grid): {engine_s:.3f} s "
          f"({'compiled' if compiled else 'numpy'}); the same source run by numpy {numpy_s:.3f} s "
          f"(ratio {row['ratio']:.2f}); target ≤ 0.5 s: {'met' if engine_s <= 0.5 else 'NOT met'}")
    if args.json:
        write_json(args.json, row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
