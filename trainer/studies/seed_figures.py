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
                        "table_A5_2_grid.png"])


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
        fig.tight_layout()
        path = os.path.join(outdir, f"fig_A4_{k + 2}_system{p}.png")
        fig.savefig(path, dpi=100)
        plt.close(fig)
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
    fig.tight_layout()
    path = os.path.join(outdir, "fig_A4_2-7_overview.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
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
    fig.tight_layout()
    path = os.path.join(outdir, "fig_A3_1_coefficients.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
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
    fig.tight_layout()
    path = os.path.join(outdir, "table_A5_4_axial.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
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
    fig.tight_layout()
    path = os.path.join(outdir, "table_A5_2_grid.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_all(cfg: Config, outdir: str, log=None) -> list[str]:
    """Every figure above into ``outdir`` (created if missing); returns the paths."""
    os.makedirs(outdir, exist_ok=True)
    paths = step_figures(outdir, log)
    paths.append(fig_a3_1(cfg, outdir))
    paths.append(table_a5_4(cfg, outdir))
    paths.append(table_a5_2(cfg, outdir))
    return paths
