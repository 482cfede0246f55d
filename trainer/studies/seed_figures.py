"""The dissertation's figures drawn from the models, as PNG (``reproduce --figures DIR``).

Each figure is titled with its seed number; where the seed prints values they are overlaid
(markers). Figs. A4.2–A4.7: the step responses of systems 1–6 (servo 3, 10 mm), on the printed
and the identified parameter set side by side. Fig. A3.1: kq, kh, kt of (A3.15) over the lever
angle. Table A5.4 and Table A5.2/A5.1: the sensor's axial and radial calibrations, model beside
the printed values.
"""
from __future__ import annotations

import os

import numpy as np

from trainer.config import Config, make_config


#: the files :func:`write_all` writes into its folder
FIGURE_FILES = tuple([f"fig_A4_{k + 2}_system{k + 1}.png" for k in range(6)]
                     + ["fig_A4_2-7_overview.png", "fig_A3_1_coefficients.png", "table_A5_4_axial.png",
                        "table_A5_2_grid.png", "fig_9_3_mapping_9_26.png", "fig_9_4_mapping_9_28.png",
                        "fig_A5_2-4_radial_mappings.png", "fig_10_1_cr_errors.png", "fig_10_2_A5_7_ca.png",
                        "table_A5_6_rotation.png"]
                     + [f"fig_{f.replace('.', '_')}_analysis.png" for f in ("5.3", "5.4", "6.3", "6.4", "6.5",
                                                                           "8.1", "8.2", "8.3", "8.4")])


def _save(fig, outdir: str, name: str) -> str:
    """Lay out, write ``outdir/name`` (PNG) and close ``fig``; returns the path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    path = os.path.join(outdir, name)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def step_figures(outdir: str, log=None) -> list[str]:
    """Figs. A4.2–A4.7 (one PNG per system) and one overview of all six: printed | identified."""
    from trainer import parameter_sets
    from trainer.studies.step import run_step

    plt = _plt()
    sets = (("printed", []), ("identified", parameter_sets.overrides("identified")))
    res = {}
    for name, ov in sets:
        for p in "123456":
            if log:
                log(f"step of system {p} on the {name} set")
            res[name, p] = run_step(make_config(ov), servo=3, size=0.01, preset=p, duration=1.0)
    paths = []
    for k, p in enumerate("123456"):
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
        for ax, (name, _) in zip(axes, sets):
            r = res[name, p]
            f = r.figures
            ax.plot(r.t * 1e3, np.clip(r.y, -1.5, 3.0) * 10.0, lw=1.2)
            ax.axhline(10.0, color="k", lw=0.6, ls="--")
            osc = f["oscillation_rad_s"]
            rise = f["rise_time_s"]
            ax.set_title(f"{name}: rise {'—' if rise is None else f'{rise * 1e3:.0f} ms'}, "
                         f"oscillation {'—' if osc is None else f'{osc:.0f} rad/s'}", fontsize=10)
            ax.set_xlabel("time [ms]")
            ax.set_ylim(-15, 30)
            ax.grid(True, alpha=0.4)
        axes[0].set_ylabel("tool displacement along the step [mm] (clipped)")
        fig.suptitle(f"Fig. A4.{k + 2} — Step response of system {p} (Table A4.1), servo 3, 10 mm")
        path = _save(fig, outdir, f"fig_A4_{k + 2}_system{p}.png")
        paths.append(path)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    for ax, (name, _) in zip(axes, sets):
        for p in "123456":
            r = res[name, p]
            ax.plot(r.t * 1e3, np.clip(r.y, -1.5, 3.0) * 10.0, lw=1.0, label=f"system {p}")
        ax.axhline(10.0, color="k", lw=0.6, ls="--")
        ax.set_title(f"{name} parameter set", fontsize=10)
        ax.set_xlabel("time [ms]")
        ax.set_ylim(-15, 30)
        ax.grid(True, alpha=0.4)
    axes[0].set_ylabel("tool displacement [mm] (clipped)")
    for ax in axes:
        ax.legend(fontsize=8, ncol=2)
    fig.suptitle("Figs. A4.2–A4.7 — Step responses of systems 1–6, printed vs identified")
    path = _save(fig, outdir, "fig_A4_2-7_overview.png")
    return paths + [path]


def fig_a3_1(cfg: Config, outdir: str) -> str:
    """Fig. A3.1: kq, kh, kt over θ0 (normalised to their θ0 = 0 values), printed θ0 = 0 values marked."""
    from robot_models.hydraulics import CylinderServo

    plt = _plt()
    sv = CylinderServo(cfg.hydraulics.servo_params(2))
    th = np.linspace(-0.8, 0.8, 81)
    lins = [sv.linearize(float(t)) for t in th]
    fig, ax = plt.subplots(figsize=(8, 4.8))
    printed = {"kq": 2.05e9, "kh": 0.35e6, "kt": 121.0}
    for key in ("kq", "kh", "kt"):
        v = np.array([getattr(lin, key) for lin in lins])
        ax.plot(th, v / printed[key], label=f"{key}(θ0) / {printed[key]:.3g}")
    ax.plot([0, 0, 0], [sv.linearize(0.0).kq / printed["kq"], sv.linearize(0.0).kh / printed["kh"],
                        sv.linearize(0.0).kt / printed["kt"]], "ko", label="model at θ0 = 0")
    ax.plot([0], [1.0], "r+", ms=14, mew=2, label="printed (A3.15): kq 2.05e9, kh 0.35e6, kt 121")
    ax.set_xlabel("lever angle θ0 [rad]")
    ax.set_ylabel("coefficient / printed value at θ0 = 0")
    ax.set_title("Fig. A3.1 — Linearised actuator coefficients kq, kh, kt over θ0 (A3.15)")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8)
    path = _save(fig, outdir, "fig_A3_1_coefficients.png")
    return path


def table_a5_4(cfg: Config, outdir: str) -> str:
    """Table A5.4 as curves: y5 over x5 at x1 = 0 and over x1 at x5 = 10 mm, printed values marked."""
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    plt = _plt()
    x5 = list(np.linspace(0, 46, 47))
    x1 = list(np.linspace(-7, 8, 31))
    a, b = tables.table_a5_4(cfg.sensor, x5_mm=x5, x1_mm=x1)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.plot([p[0] for p in a], [p[1] for p in a], label="model (9.32)-(9.37)")
    ax1.plot([p[0] for p in ref.A5_4_X1_0], [p[1] * 1e-3 for p in ref.A5_4_X1_0], "ro", label="Table A5.4")
    ax1.set_xlabel("x5 [mm]")
    ax1.set_ylabel("y5")
    ax1.set_title("x1 = 0", fontsize=10)
    ax2.plot([p[0] for p in b], [p[1] for p in b], label="model (10.8)")
    ax2.plot([p[0] for p in ref.A5_4_X5_10], [p[1] * 1e-3 for p in ref.A5_4_X5_10], "ro", label="Table A5.4")
    ax2.set_xlabel("x1 [mm]")
    ax2.set_title("x5 = 10 mm", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=8)
    fig.suptitle("Table A5.4 / Fig. A5.6 — Axial measurement y5, model vs printed calibration")
    path = _save(fig, outdir, "table_A5_4_axial.png")
    return path


def table_a5_2(cfg: Config, outdir: str) -> str:
    """Tables A5.1/A5.2 as a grid: model y1 − measured y1 (A5.1), with the printed A5.2 values of the
    same difference written in each cell (the seed's second array with its signs restored)."""
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    plt = _plt()
    model = np.array(tables.table_a5_2(cfg.sensor), dtype=float)
    meas = np.array([[np.nan if v is None else v * 1e-3 for v in r] for r in ref.A5_1_Y1])
    printed = np.array([[np.nan if v is None else v * 1e-3 for v in r] for r in ref.A5_2_Y1])
    d = (model - meas) * 1e3
    fig, ax = plt.subplots(figsize=(7.5, 6))
    im = ax.imshow(d, origin="lower", cmap="coolwarm", vmin=-10, vmax=10)
    for j in range(8):
        for i in range(8):
            if np.isfinite(d[j, i]):
                ax.text(i, j, f"{round(d[j, i]) + 0:d}\n({round((printed[j, i] - meas[j, i]) * 1e3) + 0:d})", ha="center",
                        va="center", fontsize=7)
    ax.set_xlabel("x1 [mm]")
    ax.set_ylabel("x2 [mm]")
    fig.colorbar(im, label="(model − measured)·10³")
    ax.set_title("Table A5.2 — y1 model (9.28) − measured (A5.1), ·10³\n(in brackets: printed A5.2 − A5.1)",
                 fontsize=10)
    path = _save(fig, outdir, "table_A5_2_grid.png")
    return path


def _mapping_lines(ax, Y1, Y2, style="-", color="C0", label=None) -> None:
    """Constant-x1 lines (columns) and constant-x2 lines (rows) of grids Y1[j][i], Y2[j][i]."""
    Y1 = np.array(Y1, dtype=float)
    Y2 = np.array(Y2, dtype=float)
    for i in range(Y1.shape[1]):
        ax.plot(Y1[:, i], Y2[:, i], style, color=color, lw=0.9, label=label if i == 0 else None)
    for j in range(Y1.shape[0]):
        ax.plot(Y1[j, :], Y2[j, :], style, color=color, lw=0.9)


def _model_grid(cfg: Config, n: int = 8, **changes):
    """y1, y2 of the model over x1, x2 = 0…n−1 mm (parallel parts), sensor parameters changed."""
    from robot_models.sensor import tables

    s = tables._sensor(cfg.sensor, **changes)
    Y1 = [[0.0] * n for _ in range(n)]
    Y2 = [[0.0] * n for _ in range(n)]
    for j in range(n):
        for i in range(n):
            y = s.model_list([i * 1e-3, j * 1e-3, i * 1e-3, j * 1e-3, 0.0, 0.0])
            Y1[j][i], Y2[j][i] = y[0], y[1]
    return Y1, Y2


def radial_mappings(cfg: Config, outdir: str) -> list[str]:
    """Figs. 9.3 ((9.26): the leakage-corrected reduction), 9.4 ((9.28) with leakage 0.56, reduction
    (9.25)) and A5.2–A5.4 (measured Table A5.1; synthetic from y1 alone, y2(x1, x2) = y1(x2, x1);
    the theory (9.28) with leakage and misalignment) as constant-x1 and -x2 lines in y1–y2."""
    from robot_models.sensor import reference_tables as ref

    plt = _plt()
    paths = []
    for fname, title, changes in (
            ("fig_9_3_mapping_9_26.png", "Fig. 9.3 — Mapping (9.26): constant p1, p2 lines (x = 0…7 mm)",
             {"reduction": "9.29", "misalignment": 0.0}),
            ("fig_9_4_mapping_9_28.png", "Fig. 9.4 — Mapping (9.28), relative leakage a1/h0 = 0.56",
             {"reduction": "9.25", "misalignment": 0.0})):
        Y1, Y2 = _model_grid(cfg, **changes)
        fig, ax = plt.subplots(figsize=(6, 6))
        _mapping_lines(ax, Y1, Y2, label="model")
        ax.set_aspect("equal")
        ax.set_xlabel("y1")
        ax.set_ylabel("y2")
        ax.grid(True, alpha=0.3)
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8)
        path = _save(fig, outdir, fname)
        paths.append(path)

    def grid(T):
        return [[np.nan if v is None else v * 1e-3 for v in r] for r in T]

    m1, m2 = grid(ref.A5_1_Y1), grid(ref.A5_1_Y2)
    syn2 = np.array(m1, dtype=float).T.tolist()  # y2(x1, x2) = y1(x2, x1)
    t1, t2 = _model_grid(cfg, reduction="9.25")
    fig, axes = plt.subplots(1, 3, figsize=(15, 6.0), sharex=True, sharey=True)
    _mapping_lines(axes[0], m1, m2, color="k", label="Table A5.1 (measured)")
    axes[0].set_title("Fig. A5.2 — actual (Table A5.1)", fontsize=10)
    _mapping_lines(axes[1], m1, syn2, color="C2", label="synthetic: y2(x1,x2) = y1(x2,x1)")
    axes[1].set_title("Fig. A5.3 — synthetic, from y1 only", fontsize=10)
    _mapping_lines(axes[2], m1, syn2, color="C2", style=":", label="synthetic (A5.3)")
    _mapping_lines(axes[2], t1, t2, color="C0", label="model (9.28), leakage 0.56, α = 0.06")
    axes[2].set_title("Fig. A5.4 — theoretical (9.28) over A5.3", fontsize=10)
    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("y1")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel("y2")
    fig.suptitle("Figs. A5.2–A5.4 — Radial measurement function, x1, x2 = 0…7 mm")
    path = _save(fig, outdir, "fig_A5_2-4_radial_mappings.png")
    return paths + [path]


def inversion_error_figures(cfg: Config, outdir: str) -> list[str]:
    """Fig. 10.1: the c_r polynomials' position error |p̂ − p| over the radius (orders 0, 2, 4,
    printed maxima marked); Fig. 10.2 / A5.7: x5/y5 over y5 with the c_a polynomials of order 2, 4
    and their errors over ±20 mm."""
    from robot_models.sensor import inversion
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    plt = _plt()
    g = cfg.sensor.geometry
    radius = tables.SECTION_10_1_RADIUS
    r = np.linspace(1e-5, 0.011, 300)
    fig, ax = plt.subplots(figsize=(8, 4.8))
    K = g.a1 * g.a1 - g.a2 * g.a2
    yr = 2.0 * g.a1 * r / (K + r * r)  # the radial mapping (9.26) the polynomials invert
    for k, order in enumerate((0, 2, 4)):
        coef = inversion.radial_poly(g.a1, g.a2, radius, order)
        c = sum(cf * yr ** (2 * n) for n, cf in enumerate(coef))
        err = np.abs(c * yr - r) * 1e3
        ax.semilogy(r * 1e3, np.maximum(err, 1e-6), color=f"C{k}", label=f"c_r order {order}")
        ax.axhline(ref.POLY_MAX_ERROR_MM[order], color=f"C{k}", ls="--", lw=0.8,
                   label=f"printed max {ref.POLY_MAX_ERROR_MM[order]} mm")
    ax.axvline(radius * 1e3, color="k", lw=0.6, ls=":", label=f"fit radius {radius * 1e3:g} mm")
    ax.set_xlabel("radial deviation |p| [mm]")
    ax.set_ylabel("|p̂ − p| [mm]")
    ax.set_ylim(1e-5, 2)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Fig. 10.1 — Approximation errors of polynomial expansions of c_r (10.6)", fontsize=10)
    p1 = _save(fig, outdir, "fig_10_1_cr_errors.png")

    sa = tables._sensor(cfg.sensor, axial_limit=tables.SECTION_10_1_AXIAL_RANGE)
    x5 = np.linspace(1e-6, tables.SECTION_10_1_AXIAL_RANGE, 200)
    y5 = np.array([sa.axial.y(v) for v in x5])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.3))
    ax1.plot(y5, x5 / y5 * 1e3, "k", label="model x5/y5")
    for order in (2, 4):
        A = np.vstack([y5 ** (2 * k) for k in range(order // 2 + 1)]).T
        coef = np.linalg.lstsq(A * y5[:, None], x5, rcond=None)[0]
        ax1.plot(y5, A @ coef * 1e3, "--", label=f"c_a order {order}")
        ax2.plot(x5 * 1e3, np.abs((A @ coef) * y5 - x5) * 1e3, label=f"c_a order {order}")
        ax2.axhline(ref.AXIAL_POLY_MAX_ERROR_MM[order], ls=":", color="C1" if order == 4 else "C0",
                    label=f"printed max {ref.AXIAL_POLY_MAX_ERROR_MM[order]} mm")
    ax1.plot([p[1] * 1e-3 for p in ref.A5_4_X1_0[1:]], [p[0] / p[1] * 1e3 for p in ref.A5_4_X1_0[1:]], "ro",
             label="Table A5.4 (x1 = 0)")
    ax1.set_xlabel("y5")
    ax1.set_ylabel("x5 / y5 = c_a [mm]")
    ax1.set_title("Fig. A5.7 — x5/y5 over y5", fontsize=10)
    ax2.set_xlabel("x5 [mm]")
    ax2.set_ylabel("|x̂5 − x5| [mm]")
    ax2.set_title("Fig. 10.2 — errors of the c_a polynomials (10.7), ±20 mm", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    p2 = _save(fig, outdir, "fig_10_2_A5_7_ca.png")
    return [p1, p2]


def table_a5_6(cfg: Config, outdir: str) -> str:
    """Table A5.6 as a model-vs-measured grid: y1, y2 at δ1 = 0.1 rad over x1, x2 = 0, 2, 4, 6 mm.

    Reduction (9.25) as in the raw calibration tables; the marker is tilted about its crossing of
    measurement plane 1 (p1 = x1, p2 = x2 there; p4 − p2 = b·δ1), so plane 1's y1, y2 differ from
    Table A5.1's only by the rotational coupling (10.9) — as the measured values do."""
    from robot_models.sensor import reference_tables as ref
    from robot_models.sensor import tables

    plt = _plt()
    s = tables._sensor(cfg.sensor, reduction="9.25")
    tilt = s.geometry.b * ref.A5_6_DELTA1
    X = ref.A5_6_X
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for k, (ax, T) in enumerate(zip(axes, (ref.A5_6_Y1, ref.A5_6_Y2))):
        M = np.zeros((4, 4))
        for j, x2 in enumerate(X):
            for i, x1 in enumerate(X):
                y = s.model_list([x1 * 1e-3, x2 * 1e-3, x1 * 1e-3, x2 * 1e-3 + tilt, 0.0, 0.0])
                M[j, i] = y[k] * 1e3
        D = M - np.array(T, dtype=float)
        im = ax.imshow(D, origin="lower", cmap="coolwarm", vmin=-20, vmax=20)
        for j in range(4):
            for i in range(4):
                ax.text(i, j, f"{M[j, i]:.0f}\n({T[j][i]})", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(4), [str(x) for x in X])
        ax.set_yticks(range(4), [str(x) for x in X])
        ax.set_xlabel("x1 [mm]")
        ax.set_ylabel("x2 [mm]")
        ax.set_title(f"y{k + 1}·10³: model (measured); colour model − measured", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle("Table A5.6 — Radial measurements with rotational deviation δ1 = 0.1 rad, model vs measured")
    path = _save(fig, outdir, "table_A5_6_rotation.png")
    return path


def write_all(cfg: Config, outdir: str, log=None, done=None) -> list[str]:
    """Every figure above into ``outdir`` (created if missing); returns the paths. ``done(n)``, if
    given, is told how many figures each group wrote (a progress bar)."""
    os.makedirs(outdir, exist_ok=True)
    paths: list[str] = []
    groups = (lambda: step_figures(outdir, log), lambda: [fig_a3_1(cfg, outdir)],
              lambda: [table_a5_4(cfg, outdir)], lambda: [table_a5_2(cfg, outdir)],
              lambda: radial_mappings(cfg, outdir), lambda: inversion_error_figures(cfg, outdir),
              lambda: [table_a5_6(cfg, outdir)], lambda: analysis_figures(cfg, outdir))
    for group in groups:
        new = group()
        paths += new
        if done is not None:
            done(len(new))
    return paths


def analysis_figures(cfg: Config, outdir: str) -> list[str]:
    """The figures ``analyze`` draws (5.3, 5.4, 6.3–6.5, 8.1–8.4), each with its default preset."""
    from trainer.studies.analysis.figures import FIGURES, compute
    from trainer.studies.analysis.plot import save

    paths = []
    for f in FIGURES:
        path = os.path.join(outdir, f"fig_{f.replace('.', '_')}_analysis.png")
        save(compute(f, cfg, None), path)
        paths.append(path)
    return paths
