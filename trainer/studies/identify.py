"""Identify the parameter set under which Table A4.1 behaves as the experiments of Appendix A4.2 did.

On the printed constants, presets 3–6 of Table A4.1 chatter (DESIGN.md 4.4). The experiments'
qualitative record (A4.2, Figs. A4.2–A4.7, Section 8.3) is the target:

- ``stable``: all six presets settle, no valve chatter (5 and 6: "noise rather than instability");
- ``mode_60``: "an oscillatoric mode at approximately 60 rad/sec" in the step responses
  (presets 3–6, where the model's response oscillates measurably), 40–80 rad/s;
- ``fastest_5_6``: "the bandwidth is greatly improved" with 5, 6: their rise times below 1–4's;
- ``best_6``: "by far the best tracking system": the smallest ramp-tracking error (10 cm/s,
  the Section 5.2 example) of the six;
- ``ranking``: Table A4.1's order, ramp-tracking error falling from 1 to 6 (3 and 4 may tie:
  "the integrator was of little use in this case").

Fixed departures (hardware facts of A4.1, not fitted): the pressures and the control action are
cycled at 0.5 ms (``sim.dt``, ``control.pressure_period``) while e, cd, ci keep the effective 5 ms;
the valve dynamics of (A3.22) at ωv ≈ 10³ rad/s (Section 8.2) are on. Fitted (scipy.optimize,
Nelder–Mead on the logarithms): ``control.ct_scale`` (the unit in which ct acts, (A4.5); the
experimental gτ is ≈ 26× the theoretical, Section 8.3) and ``hydraulics.beta`` (effective bulk
modulus with entrained air: "may be a decade away from the true values", Section 8.3).

:func:`printed_units_infeasible` shows why ct in the printed units (ct_scale = 1) cannot meet the
record for any β in [10⁷, 10⁹] Pa: the pressure loop (gain ku·ct/(A·a) per second, 40–57 per 5 ms
sample) stays unstable and the torque-source mode (A·a/ct)·cp/J sits near 10 rad/s, not 60.
"""
from __future__ import annotations

import json
import math

import numpy as np

from trainer.config import make_config

PRESETS = ("1", "2", "3", "4", "5", "6")
STEP_DURATION = 1.0   # s
RAMP_SPEED = 0.1      # m/s, the Section 5.2 example (10 cm/s)
RAMP_DURATION = 0.6   # s
MODE_TARGET = 60.0    # rad/s (A4.2)
MODE_BAND = (40.0, 80.0)  # rad/s
SAT_LIMIT = 0.05      # -, largest fraction of steps with the valve saturated that still counts as no chatter

#: hardware facts of A4.1 / A3.22, fixed in the fit
FIXED = [
    ("sim.dt=0.0005", "A4.1: \"the setting of the control action vector u, and sampling of the hydraulic "
     "pressure of servos 1,2 and 3 can be carried out simultaneously. Here, a cycle time of 0.5 ms is easily "
     "obtained.\" The physics and servo step run at that cycle."),
    ("control.pressure_period=0.0005", "A4.1: pressures sampled and u set every 0.5 ms; e(k), the cd "
     "difference and the integrator keep \"an effective sample time of 5 ms\" (A4.3, A4.4, A4.6)."),
    ("hydraulics.valve_dynamics=true", "A3.22 and Section 8.2: \"Spool valve dynamics: ωv ≈ 10³ rad/s\" — "
     "neglected in the model of Section 7, present on the robot."),
]
#: fitted parameters: (path, start, lower, upper, justification)
FREE = [
    ("control.ct_scale", 0.03, 1e-3, 1.0, "(A4.5) gτ = ct/(A·a·cos θ0) ties ct to the model's units; Section "
     "8.3: \"the experimentally obtained torque feedback is far stronger than its theoretical counterpart\" "
     "(16.5·10⁻³ vs 634·10⁻⁶, 26×) and may be \"the result of insufficient noise protection\": the effective "
     "pressure feedback per printed Pa⁻¹ is identified."),
    ("hydraulics.beta", 6e8, 1e8, 1e9, "Section 8.3: β, \"oil bulk modulus ... may be a decade away from "
     "the true values\": the effective modulus with entrained air is identified (never above the printed 1 GPa)."),
]


def evaluate(overrides: list[str]) -> dict:
    """Step (servo 3, 10 mm) and ramp (10 cm/s) of the six presets under ``overrides``: the figures
    per preset and each constraint of the record met or not, with the fit's penalty."""
    from trainer.studies.step import run_ramp, run_step

    per = {}
    for p in PRESETS:
        cfg = make_config(overrides)
        r = run_step(cfg, servo=3, size=0.01, preset=p, duration=STEP_DURATION)
        f = r.figures
        sat = float(np.mean(np.abs(r.u[:, 2]) >= 1.0)) if len(r.u) else 1.0
        ramp = run_ramp(make_config(overrides), servo=3, speed=RAMP_SPEED, preset=p, duration=RAMP_DURATION)
        bounded = bool(len(r.y) and np.all(np.isfinite(r.y)) and np.max(np.abs(r.y)) < 3.0)
        final_ok = f["final_value"] is not None and abs(f["final_value"] - 1.0) < 0.05
        per[p] = {"rise_time_s": f["rise_time_s"], "overshoot": f["overshoot"],
                  "settling_time_s": f["settling_time_s"], "oscillation_rad_s": f["oscillation_rad_s"],
                  "final_value": f["final_value"], "valve_saturated_fraction": sat,
                  "ramp_rms_error_m": ramp["rms_error_m"],
                  # 2's oscillation "continues for 2 more seconds" (Fig. A4.3): bounded, no chatter suffices
                  "stable": bool(bounded and sat < SAT_LIMIT and r.stopped is None
                                 and (p in ("1", "2") or (final_ok and f["settling_time_s"] is not None)))}
    return score(per)


def score(per: dict) -> dict:
    """The record's constraints on the per-preset figures, and the fit's penalty: 10 per constraint
    not met, plus the distance of the 3–6 modes from 60 rad/s (squared log ratio; 1 for no mode)."""
    big = 1e3
    stable = all(per[p]["stable"] for p in PRESETS)
    modes = {p: per[p]["oscillation_rad_s"] for p in ("3", "4", "5", "6")}
    mode_ok = all(w is not None and MODE_BAND[0] <= w <= MODE_BAND[1] for w in modes.values())
    rise = {p: (per[p]["rise_time_s"] if per[p]["rise_time_s"] is not None else big) for p in PRESETS}
    fast_ok = (per["5"]["stable"] and per["6"]["stable"]
               and max(rise["5"], rise["6"]) < min(rise[p] for p in ("1", "2", "3", "4")))
    err = {p: (per[p]["ramp_rms_error_m"] if per[p]["ramp_rms_error_m"] is not None else big) for p in PRESETS}
    best_ok = per["6"]["stable"] and all(err["6"] < err[p] for p in PRESETS if p != "6")
    order = [err[p] for p in PRESETS]
    # falling from 1 to 6; 4 may tie 3 (within 10 %)
    rank_ok = all(order[i + 1] <= order[i] * (1.1 if i == 2 else 1.0) for i in range(5))
    met = {"stable": stable, "mode_60": mode_ok, "fastest_5_6": fast_ok, "best_6": best_ok, "ranking": rank_ok}
    pen = 10.0 * sum(not v for v in met.values())
    pen += sum(1.0 if w is None else math.log(w / MODE_TARGET) ** 2 for w in modes.values())
    pen += 10.0 * sum(not per[p]["stable"] for p in PRESETS)
    return {"presets": per, "penalty": pen, "constraints": met}


def _overrides(x) -> list[str]:
    return [s for s, _ in FIXED] + [f"{path}={10.0 ** v:.4g}" for (path, *_), v in zip(FREE, x)]


def fit(maxfev: int = 40, log=print) -> dict:
    """Fit :data:`FREE` to the record (Nelder–Mead on log10 of each, from the start values, inside
    the bounds); returns the best point's overrides and its :func:`evaluate` result."""
    from scipy.optimize import minimize

    lo = np.log10([f[2] for f in FREE])
    hi = np.log10([f[3] for f in FREE])
    cache = {}

    def obj(x):
        x = np.clip(x, lo, hi)
        key = tuple(np.round(x, 4))
        if key not in cache:
            ev = evaluate(_overrides(x))
            cache[key] = ev
            log(f"  {' '.join(_overrides(x)[len(FIXED):])}: penalty {ev['penalty']:.3f} "
                f"{'+'.join(k for k, v in ev['constraints'].items() if v) or '-'}")
        return cache[key]["penalty"]

    x0 = np.log10([f[1] for f in FREE])
    steps = ([0.3, -0.2] + [0.3] * len(FREE))[: len(FREE)]  # decades: ct_scale up, β down, the rest up
    simplex = np.array([x0] + [x0 + np.eye(len(FREE))[i] * steps[i] for i in range(len(FREE))])
    res = minimize(obj, x0, method="Nelder-Mead",
                   options={"maxfev": maxfev, "xatol": 0.01, "fatol": 1e-3, "initial_simplex": simplex})
    x = np.clip(res.x, lo, hi)
    ov = _overrides(x)
    return {"overrides": ov, "values": {f[0]: float(10.0 ** v) for f, v in zip(FREE, x)},
            "evaluation": evaluate(ov), "evaluations": len(cache)}


def printed_units_infeasible(betas=(1e9, 3e8, 1e8, 4e7, 1e7)) -> list[dict]:
    """With ct in the printed units (ct_scale = 1) and the fixed hardware timing: the record's
    constraints at each β — which cannot be met."""
    out = []
    for b in betas:
        ev = evaluate([s for s, _ in FIXED] + [f"hydraulics.beta={b:g}"])
        out.append({"beta_pa": b, "constraints": ev["constraints"],
                    "unstable_presets": [p for p in PRESETS if not ev["presets"][p]["stable"]],
                    "oscillation_rad_s": {p: ev["presets"][p]["oscillation_rad_s"] for p in PRESETS}})
    return out


def parameter_set(result: dict, infeasible: list[dict]) -> dict:
    """The ``identified`` parameter-set file (see :mod:`trainer.parameter_sets`) from a fit."""
    just = {s.split("=")[0]: f"fixed (hardware): {why}" for s, why in FIXED}
    for path, _, lo, hi, why in FREE:
        just[path] = f"fitted in [{lo:g}, {hi:g}]: {why}"
    ovs = [{"set": s, "justification": just[s.split("=")[0]]} for s in result["overrides"]]

    def _clean(d):
        return json.loads(json.dumps(d, default=float))

    return {"name": "identified",
            "description": "Fitted by `python main.py identify` (trainer/studies/identify.py) to the qualitative "
                           "record of Appendix A4.2 and Section 8.3. The printed set stays the default.",
            "overrides": ovs,
            "fit": _clean({"values": result["values"], "constraints": result["evaluation"]["constraints"],
                           "penalty": result["evaluation"]["penalty"], "evaluations": result["evaluations"],
                           "presets": result["evaluation"]["presets"]}),
            "printed_units": _clean(infeasible)}
