"""The deviation sensor's printed numbers as rows of the ``reproduce`` table (registered on import).

Table A5.2 (y1 computed by (9.28), every non-empty, non-zero cell), Table A5.4 (the axial
calibration, y5), the Section 10.1 inversion errors and the A5.3 rotational coupling, each from
:mod:`robot_models.sensor.tables` on the configuration's sensor parameters. A printed y·10³
value has three digits: a cell is within tolerance at 10 % or within one printed digit (10⁻³).
"""
from __future__ import annotations

from robot_models.sensor import reference_tables as ref
from robot_models.sensor import tables

from trainer.studies.reproduce import ROWS, Row, register_rows


def _cached(ctx, key: str, fn):
    cache = ctx.__dict__.setdefault("_sensor_rows", {})
    if key not in cache:
        cache[key] = fn(ctx.cfg.sensor)
    return cache[key]


def _a5_2(ctx):
    return _cached(ctx, "a5_2", tables.table_a5_2)


def _a5_4(ctx):
    return _cached(ctx, "a5_4", tables.table_a5_4)


def _inv(ctx):
    return _cached(ctx, "inv", tables.inversion_errors)


def _poly(ctx, order: int) -> float:
    from trainer.studies.inversion_choices import poly_error

    a, g = ctx.cfg.analysis, ctx.cfg.sensor.geometry
    return poly_error(g.a1, g.a2, order, a.inv_poly_fit_radius, a.inv_poly_eval_radius, a.inv_poly_weighting)


def _newton(ctx) -> float:
    from trainer.studies.inversion_choices import newton_error

    a, g = ctx.cfg.analysis, ctx.cfg.sensor.geometry
    return newton_error(g.a1, g.a2, 2, a.inv_newton_start, a.inv_newton_range)


def _rot(ctx):
    return _cached(ctx, "rot", lambda p: tables.rotational_coupling_error(p, methods=("newton",)))


def _rows() -> list[Row]:
    rows = []
    for j, line in enumerate(ref.A5_2_Y1):
        for i, v in enumerate(line):
            if v is None or v == 0:
                continue
            rows.append(Row(f"A5.2 y1({i},{j})", "(9.28), Table A5.2", v * 1e-3, "model",
                            lambda c, i=i, j=j: _a5_2(c)[j][i], abs_tol=1e-3))
    for k, (x, v) in enumerate(ref.A5_4_X1_0):
        if v:
            rows.append(Row(f"A5.4 y5(x5={x:g})", "(9.32)-(9.37), Table A5.4", v * 1e-3, "model",
                            lambda c, k=k: _a5_4(c)[0][k][1], abs_tol=1e-3))
    for k, (x, v) in enumerate(ref.A5_4_X5_10):
        rows.append(Row(f"A5.4 y5(x1={x:g})", "(10.8), Table A5.4", v * 1e-3, "model",
                        lambda c, k=k: _a5_4(c)[1][k][1], abs_tol=1e-3))
    for order, mm in ref.POLY_MAX_ERROR_MM.items():
        rows.append(Row(f"c_r order {order}", "(10.6), Sec. 10.1", mm * 1e-3, "model",
                        lambda c, o=order: _poly(c, o),
                        note="depends on the fit range, weighting and evaluation range, which the seed does "
                             "not print (analysis.inv_poly_*); no choice reproduces all three orders within "
                             "10 % (see 'Section 10.1's unprinted choices')"))
    for order, mm in ref.AXIAL_POLY_MAX_ERROR_MM.items():
        rows.append(Row(f"c_a order {order}", "(10.7), Sec. 10.1", mm * 1e-3, "model",
                        lambda c, o=order: _inv(c)["axial_poly_mm"][o] * 1e-3,
                        note="depends on the fit range and weighting, which the seed does not print"))
    rows.append(Row("Newton 2 it.", "(10.5), Sec. 10.1", ref.NEWTON_REL_ERROR_2IT, "model",
                    lambda c: _newton(c),
                    note="depends on the starting value and range, which the seed does not print "
                         "(analysis.inv_newton_*: here c_r(0) over E = 1 cm); the printed '~10⁻³' is an "
                         "order of magnitude, reached at the range the search gives"))
    rows.append(Row("rot. coupling", "(10.9), A5.3", ref.A5_6_COUPLING_ERROR, "model",
                    lambda c: _rot(c)["newton"]))
    return rows


if not any(r.name.startswith("A5.2 y1") for r in ROWS):
    register_rows(_rows())
