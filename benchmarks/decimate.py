"""Plot update cost: our peak decimation (``trainer.app.decimate``) against pyqtgraph's own
``setDownsampling(auto=True, method='peak')`` + ``setClipToView(True)``.

    QT_QPA_PLATFORM=offscreen python -m benchmarks.decimate [--rows 12000] [--frames 40]

One 800×300 plot with 5 curves (as a panel of ui/plots.py), a full telemetry window of ``--rows``
rows (12 000: 60 s at 200 Hz). A frame is: set the data on the 5 curves and paint the widget
(``grab``). (a) ours: ``peak_decimate`` to 400 bins, then ``setData`` of ≤ 800 points; (b) the
library's: ``setData`` of all rows with downsampling and clip-to-view on, pyqtgraph decimating
at paint time. The two alternate frame by frame in this one process; medians and their ratio.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def measure(rows: int, frames: int) -> dict:
    import pyqtgraph as pg
    from pyqtgraph.Qt import QtWidgets

    from trainer.app.decimate import peak_decimate

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    rng = np.random.default_rng(0)
    t = np.arange(rows) * 5e-3
    y = np.cumsum(rng.normal(size=(rows, 5)), axis=0)
    ours, lib = pg.PlotWidget(), pg.PlotWidget()
    for w in (ours, lib):
        w.resize(800, 300)
        w.show()
    c_ours = [ours.plot(pen=pg.intColor(i)) for i in range(5)]
    c_lib = [lib.plot(pen=pg.intColor(i)) for i in range(5)]
    for c in c_lib:
        c.setDownsampling(auto=True, method="peak")
        c.setClipToView(True)
    app.processEvents()
    times = {"ours": [], "pyqtgraph": []}
    for k in range(frames + 3):
        shift = rng.normal(size=5)  # new data each frame, as the live plots get
        yk = y + shift
        t0 = time.perf_counter()
        td, yd = peak_decimate(t, yk, 400)
        for i, c in enumerate(c_ours):
            c.setData(td, yd[:, i])
        ours.grab()
        t1 = time.perf_counter()
        for i, c in enumerate(c_lib):
            c.setData(t, yk[:, i])
        lib.grab()
        t2 = time.perf_counter()
        if k >= 3:  # warm-up frames
            times["ours"].append(t1 - t0)
            times["pyqtgraph"].append(t2 - t1)
    med = {k: statistics.median(v) for k, v in times.items()}
    ratios = [b / a for a, b in zip(times["ours"], times["pyqtgraph"])]
    return {"ours_s": med["ours"], "pyqtgraph_s": med["pyqtgraph"], "ratio": statistics.median(ratios)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.decimate", description=__doc__.split("\n")[0])
    ap.add_argument("--rows", type=int, default=12000)
    ap.add_argument("--frames", type=int, default=40)
    args = ap.parse_args(argv)
    m = measure(args.rows, args.frames)
    print(f"{args.rows} rows x 5 curves, 800x300 plot, median of {args.frames} frames (set data + paint):")
    print(f"  ours (peak_decimate, 400 bins): {m['ours_s'] * 1e3:7.2f} ms")
    print(f"  pyqtgraph setDownsampling(peak) + setClipToView: {m['pyqtgraph_s'] * 1e3:7.2f} ms")
    print(f"  pyqtgraph / ours: {m['ratio']:.2f} (median per-frame ratio)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
