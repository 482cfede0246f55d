"""Film figures for the record and playback reports (issue 19, DESIGN.md 7).

Record: the figures of the painter's coat (the true tool path), and how far the program's coat
is from it (``film_recording_diff_rms_rel``). Playback: the figures of the robot's coat (the
executed tool, the panel moved with the frame B) over the program coat's painted area, and its
cell-by-cell difference to the program's coat (``film_program_mean_m``, ``film_diff_*_rel``).
The gun of a program is its ``process`` (else the configuration's ``paint`` section); the
grid cell and sub-step always come from the configuration.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from robot_models.paint import PaintParams
from trainer.paint.coat import (film_difference, film_figures, operator_coat, painted_threshold,
                                program_coat, program_params)


def gun_for(program, cfg_paint: PaintParams) -> PaintParams:
    """The program's gun (its ``process``) on the configuration's grid."""
    if program.process is None:
        return cfg_paint
    p = program_params(program, None)
    return dataclasses.replace(p, cell=cfg_paint.cell, substep=cfg_paint.substep)


def record_film_report(program, operator, params: PaintParams) -> dict:
    """Film keys of a record report: the painter's coat, and the program's against it."""
    if program is None or len(program) < 2:
        return {}
    # the recorder read the operator's trigger at the sample times: the painter's trigger there
    painter = operator_coat(operator, program.t, params, spray=program.spray)
    threshold = painted_threshold(painter)  # the painted area of both figures: one median
    rep = film_figures(painter, threshold=threshold)
    rep["spray_assumed"] = bool(getattr(operator, "spray_assumed", False))
    diff = film_difference(program_coat(program, params), painter, threshold)
    rep["film_recording_diff_rms_rel"] = diff["film_diff_rms_rel"]
    rep["film_recording_diff_max_rel"] = diff["film_diff_max_rel"]
    return rep


def paint_record(res, operator, cfg_paint: PaintParams) -> None:
    """Give the program of a record run ``res`` with a trigger its ``process`` (the configuration's
    gun) and add the film keys to its report (nothing for a program without a trigger)."""
    if res.program is None or res.program.spray is None:
        return
    res.program.process = cfg_paint.process()
    res.report.update(record_film_report(res.program, operator, cfg_paint))


def executed_spray(plan, program, t, rate_hz: float | None = None) -> np.ndarray | None:
    """The trigger during playback at times t (s) of the executed program: the program's trigger
    at the path position the plan is at (the path parameter is the recorded time,
    ``trainer.playback.prepare``). The executed program's time starts at its first sample after
    the approach (``trainer.playback.run.executed_program``; samples at k/rate_hz)."""
    t = np.asarray(t, dtype=float)
    approach = float(getattr(plan, "approach_s", 0.0) or 0.0)
    if approach > 0 and rate_hz:
        t = t + (math.ceil((approach - 1e-9) * rate_hz) / rate_hz - approach)
    # the program ends with its trajectory: the gun is off while the robot settles after it
    # (a program cut off mid-stroke, or one without a trigger, would keep spraying its last point)
    done = t > float(plan.trajectory.duration) + 1e-9
    if program.spray is None:  # no trigger: the gun is taken as on while the program plays
        return np.where(done, 0.0, 1.0)
    s = plan.trajectory.path_state(t)[0]
    tp = plan.prepared.t0 + np.asarray(s, dtype=float)
    i = np.clip(np.searchsorted(program.t, tp + 1e-9, side="right") - 1, 0, len(program.t) - 1)
    return np.where(done, 0.0, np.asarray(program.spray, dtype=float)[i])


def playback_film_report(program, executed, params: PaintParams) -> dict:
    """Film keys of a playback report: the executed coat against the program's (both on the
    panel in its own frame; ``executed`` referred back to the program's frame, base_frame B)."""
    if executed is None or len(executed) < 2:
        return {}
    ref = program_coat(program, params)
    exe = program_coat(executed, params)
    threshold = painted_threshold(ref)
    rep = film_figures(exe, ref, threshold)
    rep["spray_assumed"] = ref.spray_assumed
    rep.update(film_difference(exe, ref, threshold))
    return rep


def paint_playback(plan, program, res, cfg_paint: PaintParams) -> dict:
    """Give the executed program of a playback run ``res`` its trigger and process, and return
    the film keys of its report (empty when nothing was executed)."""
    exe = res.program
    if exe is None or len(exe) < 2:
        return {}
    give_trigger(plan, program, exe)
    return playback_film_report(program, exe, gun_for(program, cfg_paint))


def give_trigger(plan, program, exe) -> None:
    """The executed program ``exe`` of a playback of ``program`` gets its trigger
    (:func:`executed_spray`) and the program's process, so that its coat is the robot's."""
    exe.spray = executed_spray(plan, program, exe.t, exe.sample_rate_hz)
    exe.process = program.process


def film_line(r: dict) -> str:
    """One line of a report's film figures for the console (µm)."""
    um = lambda k: "-" if r.get(k) is None else f"{r[k] * 1e6:.1f}"  # noqa: E731
    line = (f"  film: mean {um('film_mean_m')} µm (std {um('film_std_m')}, min {um('film_min_m')}, "
            f"max {um('film_max_m')}), coverage {r.get('film_coverage', 0) * 100:.0f} % of the panel, "
            f"{r.get('spray_on_s', 0):.1f} s sprayed, {(r.get('deposited_volume_m3') or 0) * 1e6:.1f} ml on the panel")
    if r.get("film_diff_rms_rel") is not None:
        line += (f"\n  film vs the program's ({um('film_program_mean_m')} µm): difference rms "
                 f"{r['film_diff_rms_rel'] * 100:.1f} %, max {r['film_diff_max_rel'] * 100:.1f} %")
    if r.get("spray_assumed"):
        line += "\n  (the program has no trigger: the gun was assumed on throughout)"
    return line
