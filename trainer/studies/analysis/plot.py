"""Draw a report of :mod:`.figures` with matplotlib (imported inside the functions; Agg canvas).

:func:`draw` fills a given ``matplotlib.figure.Figure`` (the GUI passes its canvas' figure);
:func:`save` makes one on an Agg canvas and writes a PNG. No pyplot, no global state.
"""
from __future__ import annotations

import math

import numpy as np

C11, C22 = "tab:blue", "tab:orange"
S_STYLE = {"S0": ("tab:red", "x"), "S1": ("tab:green", "+")}


def save(report: dict, path: str, dpi: int = 110) -> str:
    """Draw ``report`` to the PNG ``path``; returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    wide = report["figure"] in ("6.3", "6.4", "6.5") or report["figure"].startswith("8")
    fig = Figure(figsize=(12, 6.2) if wide else (9, 6.2), layout="constrained")
    FigureCanvasAgg(fig)
    draw(report, fig)
    fig.savefig(path, dpi=dpi)
    return path


def draw(report: dict, fig, compact: bool = False) -> None:
    """Draw ``report`` (one figure's numbers) onto the matplotlib figure ``fig`` (cleared first).

    ``compact``: a narrow figure (the GUI's side panel): panels stacked, legends below them.
    """
    import textwrap
    import warnings

    fig.clear()
    f = report["figure"]
    fn = {"5.3": _draw_5_3, "5.4": _draw_5_4, "6.3": _draw_6_3, "6.4": _draw_6_4, "6.5": _draw_6_5}.get(f, _draw_8)
    with warnings.catch_warnings():
        # a very small canvas makes constrained layout give up, with a warning; the drawing stays valid
        warnings.filterwarnings("ignore", message="constrained_layout not applied", category=UserWarning)
        fn(report, fig, compact)
    title = textwrap.fill(report["title"], 48) if compact else report["title"]
    fig.suptitle(title, fontsize=10 if compact else 12)


def _preset_line(r: dict) -> str:
    g = r["parameters"]["gains"]
    kp = ", ".join(f"{v:.3g}" for v in g["kp_per_s"])
    ti = "P" if g["Ti_s"][0] is None else "Ti = [" + ", ".join(f"{1e3 * t:.3g}" for t in g["Ti_s"]) + "] ms"
    sc = r["parameters"].get("kp_scale", 1.0)
    scale = "" if sc == 1.0 else f" (preset's × {sc:g})"
    return f"preset {r['preset']} — {r['structure']}\nkp = [{kp}] 1/s{scale} (servos 2, 3), {ti}"


def _draw_5_3(r: dict, fig, compact: bool = False) -> None:
    w = np.asarray(r["omega_rad_s"])
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    wx, wphi, alpha = r["omega_x_per_s"], r["omega_phi_rad_s"], r["alpha"]
    kp = r["kp_preset_per_s"]
    ax1.semilogx(w, r["h_mag_db"], color="k", lw=2, label="|h(jω)|, h = g(s)/s (model)")
    ax1.axhline(r["kp_critical_level_db"], color="tab:red", ls="--",
                label=f"1/ωx: the 0 dB line under kp = ωx = {wx:.1f} 1/s (5.7)")
    ax1.axhline(20 * math.log10(1 / kp), color="tab:blue", ls=":", label=f"1/kp of the preset, kp = {kp:.3g} 1/s")
    for ax in (ax1, ax2):
        ax.axvline(wphi, color="tab:gray", ls="-.", lw=1)
        ax.grid(True, which="both", alpha=0.3)
    ax1.plot([wphi], [r["kp_critical_level_db"]], "o", color="tab:red",
             label=f"ωφ = {wphi:.1f} rad/s (−180°), α = ωx/ωφ = {alpha:.3f} (5.8)")
    ax1.set_ylabel("|h(jω)|  [dB re 1 s]")
    _side_legend(ax1, fig, compact, _preset_line(r) + f", servo {r['parameters']['servo']}", loc="lower left")
    ax2.semilogx(w, r["h_phase_deg"], color="k", lw=2)
    ax2.axhline(-180, color="tab:red", ls="--", lw=1)
    ax2.set_ylabel("arg h(jω)  [deg]")
    ax2.set_xlabel("ω  [rad/s]")
    lo = min(-270.0, float(np.min(r["h_phase_deg"])) - 10)
    ax2.set_ylim(lo, 0)


def _draw_5_4(r: dict, fig, compact: bool = False) -> None:
    w = np.asarray(r["omega_rad_s"])
    ax = fig.subplots()
    colors = ["tab:blue", "tab:orange", "tab:green"]
    lows = []
    for c, col in zip(r["curves"], colors):
        kp, Ti = c["kp_per_s"], c["Ti_s"]
        if c["type"] == "P":
            perf = f"v_P = {c['v_P_mps']:.3g} m/s"
            asym = 20 * np.log10(w / kp)
            atext = "s/kp (+20 dB/dec)"
        else:
            perf = f"a_PI = {c['a_PI_mps2']:.3g} m/s²"
            asym = 20 * np.log10(w**2 * Ti / kp)
            atext = "s²Ti/kp (+40 dB/dec)"
        ti = "" if Ti is None else f", Ti = {1e3 * Ti:.3g} ms"
        st = "" if c["stable"] else " — UNSTABLE"
        ax.semilogx(w, c["mag_db"], color=col, lw=2, label=f"{c['label']}: kp = {kp:.3g} 1/s{ti}; {perf}{st}")
        ax.semilogx(w, asym, color=col, ls=":", lw=1, label=f"   asymptote {atext}")
        lows.append(float(np.min(c["mag_db"])))
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylim(max(-120.0, min(lows) - 5), 20)
    ax.set_xlabel("ω  [rad/s]")
    ax.set_ylabel("|N(jω)| = |e/q0|  [dB]")
    ax.grid(True, which="both", alpha=0.3)
    p = r["parameters"]
    _side_legend(ax, fig, compact, loc="lower right",
                 title=(f"servo {p['servo']}, {r['structure']} (preset {r['preset']}); E = {100 * p['E_m']:.3g} cm\n"
                        f"ωx = {r['omega_x_per_s']:.1f} 1/s, ωφ = {r['omega_phi_rad_s']:.1f} rad/s, "
                        f"α = {r['alpha']:.3f}; lower is better; |q0| < E/|N|"))


def _s_legend(e: dict) -> str:
    S = e["S_per_s"]
    return (f"{e['name']} = [[{S[0][0]:g}, {S[0][1]:g}], [{S[1][0]:g}, {S[1][1]:g}]] 1/s "
            f"\n(c0 = {e['c0']:.3g}, c1 = {e['c1']:.3g} (6.36))")


def _side_legend(ax, fig, compact: bool, title: str, loc: str | None = None) -> None:
    """Legend of ``ax``: below the figure when compact, else at ``loc`` (None: right of the axes)."""
    if compact:
        fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize=6.5, title=title,
                   title_fontsize=6.5)
    elif loc is None:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, title_fontsize=8, title=title)
    else:
        ax.legend(loc=loc, fontsize=8, title_fontsize=8, title=title)


def _draw_6_3(r: dict, fig, compact: bool = False) -> None:
    from matplotlib.ticker import MaxNLocator

    ax = fig.subplots()
    re, im = np.asarray(r["h_re"]), np.asarray(r["h_im"])
    ax.plot(re, im, color="k", lw=2, label="h(jω), ω > 0 (6.31)")
    ax.plot(re, -im, color="k", lw=1, ls="--", label="h(jω), ω < 0")
    lim = r["stability_limit_s"]
    ax.plot([lim], [0], "o", mfc="none", color="k", ms=8, label=f"crossing −1/ω0 = {lim:.4g} s (stability limit)")
    far = [abs(lim)]
    for e in r["S"]:
        col, mk = S_STYLE.get(e["name"], ("tab:purple", "*"))
        pts = np.asarray(e["critical_points_s"])
        far += [float(np.max(np.abs(pts[:, 0])))]
        ok = "stable" if e["stable"] else "UNSTABLE"
        ax.plot(pts[:, 0], pts[:, 1], mk, color=col, ms=12, mew=2.5,
                label=f"−ϱ_i of {_s_legend(e)}: {ok}")
    R = 1.3 * max(far)
    ax.set_xlim(-R, 0.3 * R)
    ax.set_ylim(-0.6 * R, 0.6 * R)
    ax.axhline(0, color="gray", lw=0.8)
    ax.axvline(0, color="gray", lw=0.8)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("Re h(jω)  [s]")
    ax.set_ylabel("Im h(jω)  [s]")
    ax.grid(True, alpha=0.3)
    ax.xaxis.set_major_locator(MaxNLocator(6))
    _side_legend(ax, fig, compact, f"ω0 = {r['parameters']['omega0_rad_s']:g} rad/s, 2Z = I\n"
                 "stable if every −ϱ_i lies left of the curve")


def _draw_6_4(r: dict, fig, compact: bool = False) -> None:
    ax = fig.subplots()
    w0 = r["parameters"]["omega0_rad_s"]
    ax.fill(r["region_re"], r["region_im"], color="tab:green", alpha=0.15,
            label="region of stability for the eigenvalues of −S")
    ax.plot(r["inv_h_re"], r["inv_h_im"], color="k", lw=2, label="1/h(jω), ω > 0")
    ax.plot(r["inv_h_re"], -np.asarray(r["inv_h_im"]), color="k", lw=1, ls="--", label="1/h(jω), ω < 0")
    ax.axvline(0, color="tab:gray", lw=1.5, ls="-.", label="imaginary axis: the boundary if h(s) = 1/s")
    ax.plot([r["crossing_per_s"]], [0], "o", mfc="none", color="k", ms=8,
            label=f"crossing at −ω0 = {r['crossing_per_s']:.4g} 1/s")
    for e in r["S"]:
        col, mk = S_STYLE.get(e["name"], ("tab:purple", "*"))
        pts = np.asarray(e["minus_eig_S_per_s"])
        ok = "stable" if e["stable"] else "UNSTABLE"
        ax.plot(pts[:, 0], pts[:, 1], mk, color=col, ms=12, mew=2.5, label=f"−σ_i of {_s_legend(e)}: {ok}")
    far = max([w0] + [abs(a) for e in r["S"] for a, _ in e["minus_eig_S_per_s"]])
    ax.set_xlim(-1.5 * far, 0.5 * far)
    ax.set_ylim(-0.9 * far, 0.9 * far)
    ax.axhline(0, color="gray", lw=0.8)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("Re  [1/s]")
    ax.set_ylabel("Im  [1/s]")
    ax.grid(True, alpha=0.3)
    _side_legend(ax, fig, compact, f"ω0 = {w0:g} rad/s (6.31)\nstable if every −σ_i lies in the shaded region")


def _draw_6_5(r: dict, fig, compact: bool = False) -> None:
    w = np.asarray(r["omega_rad_s"])
    axes = fig.subplots(2, 2, sharex=True)
    names = [["e1/y10", "e1/y20"], ["e2/y10", "e2/y20"]]
    lows = [[0.0, 0.0], [0.0, 0.0]]
    for e in r["curves"]:
        col, _ = S_STYLE.get(e["name"], ("tab:purple", "*"))
        sl = e["slopes_s"]
        for i in range(2):
            for j in range(2):
                lab = e["name"]
                mag = np.asarray(e["mag_db"][i][j])
                if np.max(mag) < -200:      # structurally zero (S0 decouples the two errors)
                    axes[i][j].plot([], [], color=col, lw=2, label=f"{lab}: ≡ 0 (no coupling)")
                    continue
                if i == j:
                    lab += f": ≈ s·{sl[i][i]:.4g} s at low ω (1/{1 / abs(sl[i][i]):.3g})"
                axes[i][j].semilogx(w, mag, color=col, lw=2, label=lab)
                lows[i][j] = min(lows[i][j], float(np.min(mag)))
    for i in range(2):
        for j in range(2):
            ax = axes[i][j]
            ax.set_ylim(max(-120.0, lows[i][j] - 5), None)
            ax.set_title(f"{names[i][j]}  [{r['units'][i][j]}]", fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
            ax.set_ylabel("|N_ij(jω)|  [dB]")
            ax.legend(fontsize=8, loc="lower right")
            if i == 1:
                ax.set_xlabel("ω  [rad/s]")
    p = r["parameters"]
    txt = "; ".join(f"{e['name']}: v = {100 * e['v_mps']:.3g} cm/s, w = {e['w_rad_s']:.3g} rad/s"
                    for e in r["curves"])
    axes[0][0].text(0.02, 0.97, f"E1 = {100 * p['E1_m']:g} cm, E2 = {p['E2_rad']:g} rad\n{txt}\n"
                    f"a3 = {p['a3_m']:g} m, a4 = {p['a4_m']:g} m, ω0 = {p['omega0_rad_s']:g} rad/s",
                    transform=axes[0][0].transAxes, fontsize=7.5, va="top",
                    bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})


def _view(points: np.ndarray) -> tuple[float, float, float, float, np.ndarray]:
    """(xmin, xmax, ymax, cut, off): a view that holds the poles/zeros up to 8× the median magnitude."""
    mags = np.abs(points[:, 0] + 1j * points[:, 1])
    nz = mags[mags > 0]
    cut = 8 * float(np.median(nz)) if nz.size else 1.0
    inside = points[mags <= cut]
    off = points[mags > cut]
    xmin = float(np.min(inside[:, 0])) if inside.size else -1.0
    xmax = float(np.max(inside[:, 0])) if inside.size else 0.0
    ymax = float(np.max(np.abs(inside[:, 1]))) if inside.size else 1.0
    span = max(abs(xmin), abs(xmax), ymax, 1e-6)
    return 1.1 * min(xmin, -0.05 * span), max(0.1 * span, 1.2 * xmax), 1.15 * max(ymax, 0.1 * span), cut, off


def _limit_word(c: dict) -> str:
    m = c["max_real_part_max_per_s"]
    scale = max(abs(a) + abs(b) for a, b in c["poles_max"]) or 1.0
    if abs(m) <= 1e-6 * scale:
        return "on the stability limit"
    return "stable" if m < 0 else "unstable"


def _draw_8(r: dict, fig, compact: bool = False) -> None:
    cfgs = r["configurations"]
    axes = np.atleast_1d(fig.subplots(len(cfgs), 1) if compact else fig.subplots(1, len(cfgs)))
    sweep = r["sweep"]
    for ax, c in zip(axes, cfgs):
        pts = [np.asarray(c[k]) for k in ("poles_open", "poles", "poles_max")]
        pts += [np.asarray(c[h]["zeros"]) for h in ("h11", "h22") if c[h]["zeros"]]
        allp = np.vstack([p for p in pts if p.size])
        xmin, xmax, ymax, cut, off = _view(allp)
        loc = np.vstack([np.asarray(p) for p in c["locus"]])
        ax.plot(loc[:, 0], loc[:, 1], ".", color="0.7", ms=2.5,
                label=f"closed-loop poles, kp from 0 to {sweep[-1]:g} × the preset's")
        po = np.asarray(c["poles_open"])
        ax.plot(po[:, 0], po[:, 1], "s", color="k", mfc="none", ms=6, label="kp = 0 (positional loops open)")
        pm = np.asarray(c["poles_max"])
        ax.plot(pm[:, 0], pm[:, 1], "^", color="0.35", mfc="none", ms=7,
                label=f"kp × {sweep[-1]:g}: {_limit_word(c)}")
        for h, col, mk in (("h11", C11, "x"), ("h22", C22, "+")):
            pp = np.asarray(c[h]["poles"])
            if pp.size:
                ax.plot(pp[:, 0], pp[:, 1], mk, color=col, ms=12, mew=2.2, label=f"poles of {h}, the preset's kp")
            zz = np.asarray(c[h]["zeros"])
            if zz.size:
                ax.plot(zz[:, 0], zz[:, 1], "o", mfc="none", color=col, ms=9 if h == "h11" else 12, mew=1.8,
                        label=f"zeros of {h}")
        ax.axvspan(0, max(xmax, 1e-9), color="tab:red", alpha=0.07)
        ax.axvline(0, color="k", lw=1)
        ax.axhline(0, color="gray", lw=0.6)
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(-ymax, ymax)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("Re s  [1/s]")
        ax.set_ylabel("Im s  [rad/s]")
        q = c["q_rad"]
        ax.set_title(f"q = [{q[0]:g}, {q[1]:g}] rad (φ = {c['phi_rad']:g} rad)", fontsize=10)
        word, col = ("STABLE", "tab:green") if c["stable"] else ("UNSTABLE", "tab:red")
        note = f"{word}: max Re p = {c['max_real_part_per_s']:.3g} 1/s"
        if off.size:
            uniq = list(dict.fromkeys(f"{a:.3g}{b:+.3g}j".replace("+0j", "") for a, b in off))
            note += "\noff scale: " + ", ".join(uniq[:4])
        ax.text(0.02, 0.02, note, transform=ax.transAxes, color=col, fontsize=7 if compact else 9, fontweight="bold",
                va="bottom",
                bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": col})
    handles, labels = {}, []
    for ax in axes:
        for hd, lb in zip(*ax.get_legend_handles_labels()):
            if lb not in handles:
                handles[lb] = hd
                labels.append(lb)
    fig.legend([handles[lb] for lb in labels], labels, loc="outside lower center", ncol=1 if compact else 3,
               fontsize=6.5 if compact else 8, title=_preset_line(r) if compact else _preset_line(r).replace("\n", "; "),
               title_fontsize=6.5 if compact else 8)
