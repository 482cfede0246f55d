"""The numbers of the dissertation's control-analysis figures, from this project's models.

:func:`compute` gives a JSON-ready report for one figure (``FIGURES``); :mod:`.plot` draws it.
Frequencies rad/s, magnitudes in dB, poles/zeros 1/s as [re, im] pairs. Every figure reads the
configuration (``hydraulics``, ``arm``, ``control.E``, ``analysis``) and a controller preset,
so a ``--set`` or a preset change moves it.

- **5.3** |h(jω)| and arg h(jω) of the 1-DOF servo h(s) = g(s)/s (5.6) — servo
  ``analysis.servo`` of the Fig. 7.3 model with the preset's infimal controller, the other
  positional loop open — with the −180° frequency ωφ and the level 1/ωx where the controller
  kp = ωx puts the 0 dB line (5.7), (5.8).
- **5.4** |N(jω)| = |1/(1 + h0(jω))| (5.13) for Ziegler–Nichols P (5.9) and PI (5.19) on that
  h, with their low-frequency asymptotes s/kp, s² Ti/kp and v_P, a_PI (5.17), (5.21); for a
  Table A4.1 preset also the preset's own positional gains (A4.3), (A4.4).
- **6.3** Nyquist plot of h(jω) of the example (6.31) with the critical points −ϱ_i = −1/σ_i of
  S0 and S1 (Section 6.2's corollary). The dissertation says h is "taken from Fig. 5.3"; its
  Fig. 5.3 is a typical servo and the S of Section 6.3 is designed for (6.31), so (6.31) with
  ``analysis.omega0`` is drawn here (the project's own servo h is Fig. 5.3).
- **6.4** The reciprocal plane: 1/h(jω) bounding the region of stability for the eigenvalues
  of −S (the left half plane if h were 1/s), with −σ_i of S0 and S1.
- **6.5** |N_ij(jω)| of (6.34) for S0 (6.38) and S1 (6.37), with v, w of Section 6.3.
- **8.1–8.4** Poles and zeros of h11 = q1/q10, h22 = q2/q20 of the Fig. 7.3 model at the two
  configurations ``analysis.q_first``, ``q_second``: 8.1 ``zn-p`` (input scaling (8.2), P),
  8.2 ``zn-pi``, 8.3 ``fb-p`` (internal feedback (8.4), (8.5)), 8.4 ``fb-pi`` — or any preset
  given. ``analysis.kp_scale`` multiplies the preset's positional gains (5.3, 5.4, 8.x).
  The closed-loop poles are traced for positional gains from 0 to ``analysis.gain_sweep``
  × the preset's (2 × = kp = ωx for the P presets, the dissertation's "kp = ωx" plot).
"""
from __future__ import annotations

import math

import numpy as np

from trainer.config import Config
from trainer.studies.analysis import coordination as co
from trainer.studies.analysis.servo import (AnalysisError, ServoPair, critical, frequency_grid, is_stable, loop_gains, magnitude,
                    siso_error_transfer, siso_poles, tracking_limits)

FIGURES = ("5.3", "5.4", "6.3", "6.4", "6.5", "8.1", "8.2", "8.3", "8.4")
#: The preset each figure draws unless told otherwise (8.x: the dissertation's structure).
DEFAULT_PRESET = {"8.1": "zn-p", "8.2": "zn-pi", "8.3": "fb-p", "8.4": "fb-pi"}
#: Figures that use a controller preset at all.
USES_PRESET = ("5.3", "5.4", "8.1", "8.2", "8.3", "8.4")
KIND_TEXT = {"scaled": "input scaling (8.2)", "fb": "internal feedback (8.4), (8.5)",
             "table": "Table A4.1 (A4.1), continuous equivalent"}


def _db(x) -> list:
    return (20 * np.log10(np.maximum(np.asarray(x, dtype=float), 1e-300))).tolist()


def _pairs(z) -> list:
    return [[float(v.real), float(v.imag)] for v in np.asarray(z, dtype=complex)]


def preset_for(figure: str, cfg: Config, preset: str | None) -> str:
    """The preset a figure draws: the one given, else the figure's own (8.x), else ``control.preset``."""
    if preset is not None:
        return str(preset)
    return DEFAULT_PRESET.get(figure, cfg.control.preset)


def compute(figure: str, cfg: Config, preset: str | None = None) -> dict:
    """The report of ``figure`` (one of :data:`FIGURES`) for this configuration and preset."""
    if figure not in FIGURES:
        raise AnalysisError(f"unknown figure {figure!r} (known: {', '.join(FIGURES)})")
    fn = {"5.3": _fig_5_3, "5.4": _fig_5_4, "6.3": _fig_6_3, "6.4": _fig_6_4, "6.5": _fig_6_5}.get(figure, _fig_8)
    rep = fn(figure, cfg, preset_for(figure, cfg, preset))
    rep["figure"] = figure
    return rep


# ---------------------------------------------------------------- Section 5.2
def _gains(cfg: Config, preset: str):
    """The preset's continuous-equivalent gains, positional gains × ``analysis.kp_scale``."""
    return loop_gains(preset, cfg.hydraulics, cfg.arm, cfg.control.ct_scale).scaled(cfg.analysis.kp_scale)


def _servo_h(cfg: Config, preset: str):
    gains = _gains(cfg, preset)
    sp = ServoPair(gains, cfg.hydraulics, cfg.arm, q=cfg.analysis.q_first)
    s = cfg.analysis.servo
    h = sp.h(s)
    crit = critical(h, cfg.analysis.w_min, 100 * cfg.analysis.w_max)
    return gains, sp, h, crit


def _params_5(cfg: Config, gains, sp) -> dict:
    return {"servo": cfg.analysis.servo, "q_rad": list(sp.q), "E_m": cfg.control.E, "gains": gains.as_dict(),
            "kp_scale": cfg.analysis.kp_scale,
            "beta_pa": cfg.hydraulics.beta, "link3_elastic": cfg.hydraulics.link3_elastic}


def _fig_5_3(figure: str, cfg: Config, preset: str) -> dict:
    gains, sp, h, crit = _servo_h(cfg, preset)
    w = frequency_grid(cfg.analysis.w_min, cfg.analysis.w_max)
    resp = np.squeeze(np.asarray(h(1j * w)))
    phase = np.degrees(np.unwrap(np.angle(resp)))
    i = cfg.analysis.servo - 2
    return {
        "title": f"Fig. 5.3 — |h(jω)| of servo {cfg.analysis.servo}, h = g(s)/s (5.6)",
        "preset": preset, "structure": KIND_TEXT[gains.kind], "parameters": _params_5(cfg, gains, sp),
        "omega_rad_s": w.tolist(), "h_mag_db": _db(np.abs(resp)), "h_phase_deg": phase.tolist(),
        "omega_x_per_s": crit.omega_x, "omega_phi_rad_s": crit.omega_phi, "alpha": crit.alpha,
        "kp_preset_per_s": float(gains.kp[i]), "kp_critical_level_db": 20 * math.log10(1.0 / crit.omega_x),
    }


def _fig_5_4(figure: str, cfg: Config, preset: str) -> dict:
    gains, sp, h, crit = _servo_h(cfg, preset)
    w = frequency_grid(cfg.analysis.w_min, cfg.analysis.w_max)
    E = cfg.control.E
    i = cfg.analysis.servo - 2
    designs = [("P, Ziegler–Nichols (5.9)", *crit.p_gains()), ("PI, Ziegler–Nichols (5.19)", *crit.pi_gains())]
    own = (float(gains.kp[i]), float(gains.Ti[i]))
    same = [abs(own[0] - kp) <= 0.02 * kp and (math.isinf(own[1]) == math.isinf(Ti)) for _, kp, Ti in designs]
    if not any(same):
        designs.append((f"preset {preset}'s own gains", *own))
    curves = []
    for (label, kp, Ti), is_own in zip(designs, same + [True]):
        N = siso_error_transfer(h, kp, Ti)
        lim = tracking_limits(N, E, w_low=min(1e-3, 1e-2 * cfg.analysis.w_min))
        pi = math.isfinite(Ti)
        curves.append({
            "label": label + (f" = preset {preset}" if is_own and "own" not in label else ""),
            "kp_per_s": kp, "Ti_s": Ti if pi else None, "type": "PI" if pi else "P",
            "mag_db": _db(magnitude(N, w)), "stable": is_stable(siso_poles(N)),
            "low_slope_db_per_dec": lim["low_slope_db_per_dec"],
            "v_P_mps": None if pi else lim["v_P"], "a_PI_mps2": lim["a_PI"] if pi else None,
            # the formulas (5.17), (5.21) from ωx, ωφ, α
            "v_P_formula_mps": 0.5 * E * crit.omega_x if not pi else None,
            "a_PI_formula_mps2": 0.09 * E * crit.alpha * crit.omega_phi**2 if pi else None,
        })
    return {
        "title": f"Fig. 5.4 — |N(jω)| = |1/(1 + h0(jω))| of servo {cfg.analysis.servo} (5.13)",
        "preset": preset, "structure": KIND_TEXT[gains.kind], "parameters": _params_5(cfg, gains, sp),
        "omega_rad_s": w.tolist(), "curves": curves,
        "omega_x_per_s": crit.omega_x, "omega_phi_rad_s": crit.omega_phi, "alpha": crit.alpha,
    }


# ---------------------------------------------------------------- Section 6.3
def _params_6(cfg: Config) -> dict:
    p = cfg.analysis
    return {"omega0_rad_s": p.omega0, "a3_m": p.a3, "a4_m": p.a4, "b_m": p.b, "k_per_m2": p.k,
            "E1_m": p.E1, "E2_rad": p.E2, "S0_per_s": list(p.S0), "S1_per_s": list(p.S1)}


def _s_entries(cfg: Config) -> list[dict]:
    p = cfg.analysis
    out = []
    for name, S in co.example_matrices(p).items():
        lim = co.steady_limits(S, p)
        c0, c1 = co.c_from_s(S, p) if S[0, 0] else (float("nan"), float("nan"))
        out.append({"name": name, "S_per_s": S.tolist(), "c0": float(c0), "c1": float(c1),
                    "eig_S_per_s": _pairs(np.linalg.eigvals(S)), "critical_points_s": _pairs(co.critical_points(S)),
                    "stable": lim["stable"], "v_mps": lim["v"], "w_rad_s": lim["w"],
                    "slopes_s": lim["slopes_s"].tolist()})
    return out


def _nyquist_grid(cfg: Config) -> np.ndarray:
    w0 = cfg.analysis.omega0
    return np.logspace(math.log10(w0) - 2.5, math.log10(w0) + 2.5, 1500)


def _fig_6_3(figure: str, cfg: Config, preset: str) -> dict:
    p = cfg.analysis
    w = _nyquist_grid(cfg)
    h = np.squeeze(np.asarray(co.h_example(p)(1j * w)))
    return {"title": "Fig. 6.3 — Nyquist plot of h(jω) (6.31) and the critical points −ϱ_i of S",
            "parameters": _params_6(cfg), "omega_rad_s": w.tolist(), "h_re": h.real.tolist(), "h_im": h.imag.tolist(),
            "stability_limit_s": co.stability_limit(p), "S": _s_entries(cfg)}


def _fig_6_4(figure: str, cfg: Config, preset: str) -> dict:
    p = cfg.analysis
    hsys = co.h_example(p)
    crit = critical(hsys, p.omega0 * 1e-3, p.omega0 * 1e3)
    w = np.linspace(0.0, crit.omega_phi, 400)[1:]
    g = 1.0 / np.squeeze(np.asarray(hsys(1j * w)))
    wf = _nyquist_grid(cfg)
    gf = 1.0 / np.squeeze(np.asarray(hsys(1j * wf)))
    # the boundary of the region: 1/h(jω) for −ωφ ≤ ω ≤ ωφ, closed at ω = 0 and ω = ±ωφ
    region = np.concatenate([[0.0], g, np.conj(g[::-1])])
    return {"title": "Fig. 6.4 — reciprocal plane: 1/h(jω) and the eigenvalues of −S",
            "parameters": _params_6(cfg), "omega_rad_s": wf.tolist(), "inv_h_re": gf.real.tolist(),
            "inv_h_im": gf.imag.tolist(), "region_re": region.real.tolist(), "region_im": region.imag.tolist(),
            "crossing_per_s": -crit.omega_x, "omega_phi_rad_s": crit.omega_phi, "S": [
                {**e, "minus_eig_S_per_s": [[-a, -b] for a, b in e["eig_S_per_s"]]} for e in _s_entries(cfg)]}


def _fig_6_5(figure: str, cfg: Config, preset: str) -> dict:
    p = cfg.analysis
    w = frequency_grid(max(1e-2, p.w_min), min(p.w_max, 1e3))
    curves = []
    for e, (name, S) in zip(_s_entries(cfg), co.example_matrices(p).items()):
        mag = magnitude(co.error_system(S, p), w)   # (2, 2, n)
        curves.append({**e, "mag_db": [[_db(mag[i, j]) for j in range(2)] for i in range(2)]})
    return {"title": "Fig. 6.5 — |N_ij(jω)| of the coordinated example (6.34)", "parameters": _params_6(cfg),
            "omega_rad_s": w.tolist(), "curves": curves,
            "units": [["m/m", "m/rad"], ["rad/m", "rad/rad"]]}


# ---------------------------------------------------------------- Section 8
def _fig_8(figure: str, cfg: Config, preset: str) -> dict:
    gains = _gains(cfg, preset)
    sweep = np.linspace(0.0, cfg.analysis.gain_sweep, 41)
    configs = []
    for q in (cfg.analysis.q_first, cfg.analysis.q_second):
        sp = ServoPair(gains, cfg.hydraulics, cfg.arm, q=q)
        locus = [sp.poles(f) for f in sweep]
        ch = sp.channels(1.0)
        poles = sp.poles(1.0)
        configs.append({
            "q_rad": list(sp.q), "phi_rad": sp.phi,
            "poles_open": _pairs(locus[0]), "poles": _pairs(poles), "poles_max": _pairs(locus[-1]),
            "locus": [_pairs(p) for p in locus],
            "h11": {"poles": _pairs(ch["h11"]["poles"]), "zeros": _pairs(ch["h11"]["zeros"])},
            "h22": {"poles": _pairs(ch["h22"]["poles"]), "zeros": _pairs(ch["h22"]["zeros"])},
            "stable": is_stable(poles), "max_real_part_per_s": float(np.max(poles.real)),
            "stable_max": is_stable(locus[-1]), "max_real_part_max_per_s": float(np.max(locus[-1].real)),
        })
    pi = gains.is_pi
    return {"title": f"Fig. {figure} — poles and zeros of h11, h22, {'PI' if pi else 'P'} servos, "
                     f"{KIND_TEXT[gains.kind]}",
            "preset": preset, "structure": KIND_TEXT[gains.kind], "type": "PI" if pi else "P",
            "parameters": {"gains": gains.as_dict(), "gain_sweep": cfg.analysis.gain_sweep,
                           "kp_scale": cfg.analysis.kp_scale,
                           "beta_pa": cfg.hydraulics.beta, "link3_elastic": cfg.hydraulics.link3_elastic},
            "sweep": sweep.tolist(), "configurations": configs,
            "stable": all(c["stable"] for c in configs)}


def verdict(report: dict) -> tuple[bool, str]:
    """(stable, one line in words) for a report: what the figure says about stability."""
    f = report["figure"]
    if f == "5.3":
        kp, wx = report["kp_preset_per_s"], report["omega_x_per_s"]
        ok = kp < wx
        return ok, (f"{'stable' if ok else 'unstable'} by (5.7): kp = {kp:.3g} 1/s "
                    f"{'<' if ok else '≥'} ωx = {wx:.3g} 1/s")
    if f == "5.4":
        bad = [c["label"] for c in report["curves"] if not c["stable"]]
        return not bad, "all loops stable" if not bad else "unstable: " + "; ".join(bad)
    if f.startswith("6"):
        key = "curves" if f == "6.5" else "S"
        parts = [f"{e['name']} {'stable' if e['stable'] else 'UNSTABLE'}" for e in report[key]]
        return all(e["stable"] for e in report[key]), ", ".join(parts)
    parts = [f"q = [{c['q_rad'][0]:g}, {c['q_rad'][1]:g}]: {'stable' if c['stable'] else 'UNSTABLE'} "
             f"(max Re p = {c['max_real_part_per_s']:.3g} 1/s)" for c in report["configurations"]]
    return report["stable"], "; ".join(parts)
