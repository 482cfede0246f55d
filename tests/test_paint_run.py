"""The coat through record and playback: the trigger is recorded, the executed coat matches the
program's in a moved frame when the recorded speed is kept, and thins when the timing is optimal."""
import copy

import pytest

from trainer.config import make_config
from trainer.playback import frame_from_flag, plan_playback
from trainer.playback.run import playback_run
from trainer.paint.report import paint_playback
from trainer.record.operators import Zigzag
from trainer.record.run import record_run

FILM_KEYS = ("spray_on_s", "spray_flow_m3_s", "transfer_efficiency", "deposited_volume_m3", "film_mean_m",
             "film_std_m", "film_min_m", "film_max_m", "film_coverage")


@pytest.fixture(scope="module")
def recording():
    cfg = make_config()
    res = record_run(cfg, Zigzag(width=0.6, height=0.3, strokes=4))
    return cfg, res


def test_the_recorder_records_the_trigger_and_the_report_the_painters_coat(recording):
    cfg, res = recording
    prog = res.program
    assert prog.spray is not None and len(prog.spray) == len(prog)
    assert 0 < prog.spray.mean() < 1  # off in the turns and the ramps
    assert prog.process["flow_m3_s"] == cfg.paint.flow
    rep = res.report
    for k in FILM_KEYS:
        assert rep[k] is not None, k
    assert rep["deposited_volume_m3"] == pytest.approx(cfg.paint.flow * cfg.paint.efficiency * rep["spray_on_s"], rel=0.02)
    assert rep["film_recording_diff_rms_rel"] < 0.01  # the recording is exact to a fraction of a mm


@pytest.mark.slow
def test_played_back_in_a_new_frame_by_default_the_coat_matches_faster_and_optimal_thins_it(recording):
    cfg, res = recording
    prog = res.program
    B = frame_from_flag("0.05,0.05,0,0,0,5")
    out, plans = {}, {}
    for timing in (None, "optimal"):  # None: the default, process timing for a program with a trigger
        plan = plans[timing] = plan_playback(prog, frame=B, timing=timing, arm=cfg.arm, hydraulics=cfg.hydraulics)
        pb = playback_run(cfg, plan)
        out[timing] = paint_playback(plan, prog, pb, cfg.paint)
        assert pb.program.spray is not None
    assert plans[None].figures["timing"] == "process"
    assert out[None]["film_diff_rms_rel"] <= 0.05
    assert plans[None].duration < 0.95 * prog.duration  # the turns and the ramps, gun off, run faster
    assert out["optimal"]["film_mean_m"] < 0.5 * out[None]["film_program_mean_m"]


def test_a_program_without_trigger_plays_at_its_recorded_timing_by_default(recording):
    cfg, res = recording
    prog = copy.copy(res.program)
    prog.spray = None
    plan = plan_playback(prog, arm=cfg.arm, hydraulics=cfg.hydraulics)
    assert plan.figures["timing"] == "recorded"


@pytest.mark.slow
def test_a_program_cut_off_mid_stroke_stops_spraying_when_it_ends():
    # Found by hand: a recording stopped while the gun sprays; the robot settles at the program's end
    # after its trajectory, and the gun must not keep painting that point (the coat was 37 % off).
    cfg = make_config()
    res = record_run(cfg, Zigzag(), duration=2.0)
    assert res.program.spray[-1] > 0  # it ends spraying
    plan = plan_playback(res.program, frame=frame_from_flag("0.05,0.05,0,0,0,5"), arm=cfg.arm,
                         hydraulics=cfg.hydraulics)
    run = playback_run(cfg, plan)
    rep = paint_playback(plan, res.program, run, cfg.paint)
    assert rep["spray_on_s"] == pytest.approx(res.report["spray_on_s"], rel=0.05)
    assert rep["film_diff_rms_rel"] < 0.05


@pytest.mark.slow
def test_a_program_without_a_trigger_paints_only_while_it_plays(tmp_path):
    # The gun is assumed on for a program without a trigger — while the program plays, not while
    # the robot settles at its end (a CSV from another tool has no trigger: its coat was 39 % off).
    cfg = make_config()
    res = record_run(cfg, Zigzag(), duration=2.0)
    prog = copy.deepcopy(res.program)
    prog.spray = None
    plan = plan_playback(prog, arm=cfg.arm, hydraulics=cfg.hydraulics)
    run = playback_run(cfg, plan)
    rep = paint_playback(plan, prog, run, cfg.paint)
    assert rep["spray_assumed"]
    assert rep["spray_on_s"] == pytest.approx(prog.duration, abs=0.05)
    assert rep["film_diff_rms_rel"] < 0.05
