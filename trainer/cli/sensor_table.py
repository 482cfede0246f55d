"""``sensor-table``: the sensor model's Tables A5.2, A5.4 and Section 10.1's inversion errors,
beside the dissertation's printed values.

Everything is computed from ``cfg.sensor`` (so ``--set sensor.leakage=0.3`` moves it); the
printed values come from :mod:`robot_models.sensor.reference_tables`. Report (``--report``):
JSON, y dimensionless, positions in m (names ending ``_m``), errors also in mm where the
dissertation quotes mm (``_mm``).
"""
from __future__ import annotations

import time

from trainer.cli._options import add_common, check_args_outputs, config_from_args, maybe_report


def register(sub) -> None:
    p = sub.add_parser("sensor-table", help="print the sensor model's Tables A5.2, A5.4 and the inversion "
                                            "errors of Section 10.1 beside the dissertation's")
    add_common(p)
    p.set_defaults(func=run)


def _fmt(v) -> str:
    return "    " if v is None else f"{round(v * 1000):4d}"


def run(args) -> int:
    check_args_outputs(args, [])
    cfg = config_from_args(args)
    sp = cfg.sensor
    report: dict = {"leakage": sp.leakage, "misalignment_rad": sp.misalignment}
    _table_a5_2(sp, report)
    _table_a5_4(sp, report)
    _section_10_1(sp, cfg.sim.seed, report)
    maybe_report(args, report)
    return 0


def _table_a5_2(sp, report: dict) -> None:
    """Table A5.2, the model against the printed and the measured (A5.1) values: printed, and into ``report``."""
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    model = tables.table_a5_2(sp)
    printed = [[None if v is None else v / 1000 for v in row] for row in ref.A5_2_Y1]
    measured = [[None if v is None else v / 1000 for v in row] for row in ref.A5_1_Y1]
    for j, row in enumerate(printed):
        for i, v in enumerate(row):
            if v is None:
                model[j][i] = None
    diff_p = [abs(m - v) for rm, rv in zip(model, printed) for m, v in zip(rm, rv) if v is not None]
    diff_m = [m - v for rm, rv in zip(model, measured) for m, v in zip(rm, rv) if v is not None]
    print(f"Table A5.2: y1·10³ by (9.28), reduction (9.25), leakage a1/h0 = {sp.leakage:g}, "
          f"misalignment {sp.misalignment:g} rad (rows x2 = 0..7 mm, columns x1 = 0..7 mm)")
    print("  model" + " " * 30 + "| dissertation (computed)      | model − measured (A5.1)")
    for j in range(8):
        dm = ["    " if measured[j][i] is None else f"{round((model[j][i] - measured[j][i]) * 1000):4d}"
              for i in range(8)]
        print("  " + "".join(_fmt(v) for v in model[j]) + "  |" + "".join(_fmt(v) for v in printed[j])
              + " |" + "".join(dm))
    print(f"  max |model − printed A5.2| = {max(diff_p):.4f}; max |model − measured A5.1| = "
          f"{max(abs(v) for v in diff_m):.4f} (printed second array: max 0.009)")
    report["table_a5_2"] = {"x_m": [i * 1e-3 for i in range(8)], "y1_model": model, "y1_printed": printed,
                            "y1_measured_a5_1": measured, "max_abs_diff_printed": max(diff_p),
                            "max_abs_diff_measured": max(abs(v) for v in diff_m)}


def _table_a5_4(sp, report: dict) -> None:
    """Table A5.4, the calibrated axial model against the printed values."""
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    col, row = tables.table_a5_4(sp)
    print("\nTable A5.4: y5·10³, calibrated (9.32)-(9.37) with coupling (10.8); p1 = x1 − 0.57 mm")
    print("  x1 = 0:    x5 [mm]  model  printed")
    for (x, y), (_, yp) in zip(col, ref.A5_4_X1_0):
        print(f"           {x:7g}  {y * 1000:5.0f}  {yp:5d}")
    print("  x5 = 10 mm: x1 [mm]  model  printed")
    for (x, y), (_, yp) in zip(row, ref.A5_4_X5_10):
        print(f"           {x:7g}  {y * 1000:5.0f}  {yp:5d}")
    d_col = max(abs(y - yp / 1000) for (_, y), (_, yp) in zip(col, ref.A5_4_X1_0))
    d_row = max(abs(y - yp / 1000) for (_, y), (_, yp) in zip(row, ref.A5_4_X5_10))
    print(f"  max |model − printed|: x1 = 0 column {d_col:.4f}, x5 = 10 mm row {d_row:.4f}")
    report["table_a5_4"] = {
        "x1_0": {"x5_m": [x * 1e-3 for x, _ in col], "y5_model": [y for _, y in col],
                 "y5_printed": [v / 1000 for _, v in ref.A5_4_X1_0], "max_abs_diff": d_col},
        "x5_10mm": {"x1_m": [x * 1e-3 for x, _ in row], "y5_model": [y for _, y in row],
                    "y5_printed": [v / 1000 for _, v in ref.A5_4_X5_10], "max_abs_diff": d_row}}


def _section_10_1(sp, seed: int, report: dict) -> None:
    """Section 10.1's inversion errors and the cost of the per-period chain."""
    import numpy as np

    from robot_models.sensor import DeviationSensor
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    inv = tables.inversion_errors(sp)
    rot = tables.rotational_coupling_error(sp)
    r_mm = inv["poly_radius_m"] * 1e3
    print(f"\nSection 10.1: inversion errors (radial range e < a1 − a2 = {sp.geometry.radial_limit * 1e3:g} mm)")
    for n, v in inv["newton_rel"].items():
        extra = f"   (dissertation: ~{ref.NEWTON_REL_ERROR_2IT:g})" if n == 2 else ""
        print(f"  Newton (10.5), {n} iteration{'s' if n > 1 else ' '}: max relative error {v:.2e}{extra}")
    for o, v in inv["poly_mm"].items():
        print(f"  c_r polynomial order {o} (10.6), LS over e <= {r_mm:g} mm: max {v:.4f} mm   "
              f"(dissertation: {ref.POLY_MAX_ERROR_MM[o]:g} mm)")
    for o, v in inv["axial_poly_mm"].items():
        print(f"  c_a polynomial order {o} (10.7) over ±{inv['axial_range_m'] * 1e3:g} mm: max {v:.3f} mm   "
              f"(dissertation: {ref.AXIAL_POLY_MAX_ERROR_MM[o]:g} mm)")
    print(f"  rotational coupling at δ1 = 0.1 rad: error if ignored (newton) {rot['newton'] * 100:.1f} %   "
          f"(dissertation: ~{ref.A5_6_COUPLING_ERROR * 100:.0f} %); sequential {rot['sequential'] * 100:.3f} %, "
          f"iterative {rot['iterative'] * 100:.1e} %")

    # ---- cost of the per-period chain ----
    s = DeviationSensor.from_params(sp, np.random.default_rng(seed))
    p = np.array([0.004, -0.003, 0.002, 0.005, 0.012, 0.0])
    costs = {}
    for m in sorted({sp.tracking_inverse, sp.recording_inverse}):
        n = 300
        s.invert(s.measure(p), m)       # the fits are made (and cached) on first use
        t0 = time.perf_counter()
        for _ in range(n):
            s.invert(s.measure(p), m)
        costs[m] = (time.perf_counter() - t0) / n
    print("  cost of measure + invert: " + ", ".join(f"{m} {c * 1e6:.0f} µs" for m, c in costs.items()))
    report["inversion"] = {
        "newton_max_rel_error": {str(k): v for k, v in inv["newton_rel"].items()},
        "newton_max_rel_error_printed_2it": ref.NEWTON_REL_ERROR_2IT,
        "poly_fit_radius_m": inv["poly_radius_m"],
        "poly_max_error_m": {str(k): v * 1e-3 for k, v in inv["poly_mm"].items()},
        "poly_max_error_mm": {str(k): v for k, v in inv["poly_mm"].items()},
        "poly_max_error_printed_mm": {str(k): v for k, v in ref.POLY_MAX_ERROR_MM.items()},
        "axial_poly_max_error_mm": {str(k): v for k, v in inv["axial_poly_mm"].items()},
        "axial_poly_max_error_printed_mm": {str(k): v for k, v in ref.AXIAL_POLY_MAX_ERROR_MM.items()},
        "rotational_coupling_rel_error_at_0.1rad": rot,
        "measure_invert_cost_s": costs,
    }
