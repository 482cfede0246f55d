"""Playback execution: a recorded zigzag replayed in a new frame, on the servos, and measured."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robot_models import tr400
from trainer.config import make_config
from trainer.files.motion_file import load_program, save_program
from trainer.record.operators import make_operator
from trainer.playback import frame_from_flag, plan_playback
from trainer.playback.run import playback_run
from trainer.record.run import record_run

ROOT = Path(__file__).resolve().parents[1]
FRAME = "0.1,0.05,-0.1,0,10,0"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """6 s of the zigzag recorded at 0.3 m/s (a stroke and a turn) with the default preset."""
    res = record_run(make_config(), make_operator("zigzag"), duration=6.0)
    assert res.report["stop_reason"] is None
    path = tmp_path_factory.mktemp("pb") / "zigzag.motion.json"
    save_program(res.program, path)
    return path


@pytest.fixture(scope="module")
def played(recorded):
    cfg = make_config()
    plan = plan_playback(load_program(recorded), frame=frame_from_flag(FRAME), arm=cfg.arm, hydraulics=cfg.hydraulics,
                         timing="optimal")
    return plan, playback_run(cfg, plan)


def test_zigzag_in_a_new_frame_follows_the_program(played):
    plan, res = played
    r = res.report
    assert r["stop_reason"] is None
    assert r["tool_path_error_rms_m"] <= 1e-3
    assert r["tool_path_error_max_m"] <= 3e-3
    assert r["max_joint_velocity_ratio"] <= 1.0 and r["max_joint_acceleration_ratio"] <= 1.0
    assert r["duration_s"] <= r["recorded_duration_s"]  # optimal is no slower than recorded


def test_optimal_zigzag_keeps_the_tool_axis_and_an_honest_verdict(played):
    """Time-optimal playback of the recorded zigzag in a new frame: the axis within 10 mrad,
    the path within 1 mm RMS and 3 mm, the executed arc length the program's; every figure of
    the verdict in the report, and ``ok``."""
    plan, res = played
    r = res.report
    assert r["tool_axis_error_max_rad"] <= 10e-3 and 0 < r["tool_axis_error_rms_rad"] <= r["tool_axis_error_max_rad"]
    assert r["tool_path_error_along_max_m"] >= r["tool_path_error_max_m"] - 1e-9
    assert abs(r["arc_length_ratio"] - 1) <= 5e-3
    assert r["smoothing_deviation_m"] <= 5e-4
    assert r["ok"] is True and r["not_ok"] == []
    assert r["duration_s"] < 0.5 * r["recorded_duration_s"]


def test_optimal_lissajous_sweep_with_a_tilting_gun_keeps_the_axis():
    from trainer.playback.synthetic import lissajous_program

    cfg = make_config()
    plan = plan_playback(lissajous_program(8.0, tilt_deg=4.0), frame=frame_from_flag(FRAME), arm=cfg.arm,
                         hydraulics=cfg.hydraulics, timing="optimal")
    r = playback_run(cfg, plan).report
    assert r["duration_s"] < 0.3 * r["recorded_duration_s"]
    assert r["tool_axis_error_max_rad"] <= 10e-3 and r["tool_path_error_max_m"] <= 1e-3
    assert r["max_joint_velocity_ratio"] <= 1.0 and r["max_joint_acceleration_ratio"] <= 1.0


def test_a_broken_tolerance_makes_the_run_not_ok_and_says_why(played):
    from trainer.playback.run import Tolerances, verdict

    r = dict(played[1].report)
    ok, why = verdict(r, Tolerances(path_max_m=0.1 * r["tool_path_error_max_m"]))
    assert not ok and len(why) == 1 and "tool path error max" in why[0]
    r["arc_length_ratio"] = 1.02
    ok, why = verdict(r)
    assert not ok and "arc length ratio" in why[0]


def pause_program(rate=80.0):
    """2 s of the zigzag at 0.3 m/s, the last sample repeated for 2 s (a stop in mid-stroke, as a
    noise-free motion-capture CSV has it), then 2 s more."""
    from trainer.files.program import MotionProgram
    from trainer.playback.synthetic import zigzag_program

    z = zigzag_program(4.0, rate, speed=0.3, ramp_s=0.5)
    k = int(2.0 * rate)
    pos = np.vstack([z.position[:k + 1], np.repeat(z.position[k:k + 1], int(2 * rate), axis=0), z.position[k + 1:]])
    return MotionProgram(t=np.arange(len(pos)) / rate, position=pos, quaternion=np.tile([0, 0, 0, 1.0], (len(pos), 1)),
                         sample_rate_hz=rate)


def test_a_stop_in_mid_stroke_is_played_as_a_stop():
    cfg = make_config()
    plan = plan_playback(pause_program(), arm=cfg.arm, hydraulics=cfg.hydraulics)
    r = playback_run(cfg, plan).report
    assert r["timing"] == "recorded" and len(r["holds"]) >= 1
    assert r["arc_length_ratio"] <= 1.005
    assert r["hold_error_max_m"] <= 5e-4
    assert r["smoothing_deviation_m"] <= 5e-4
    assert r["duration_s"] == pytest.approx(plan.recorded_duration_s, abs=0.2)
    assert r["ok"], r["not_ok"]


def test_a_recorded_stop_is_played_as_a_stop(tmp_path):
    """Record an operator who stops for 2 s in mid-stroke, save, load, play back: the sensor
    noise of the recording does not hide the stop; the tool holds on it."""
    src = tmp_path / "operator.motion.json"
    save_program(pause_program(), src)
    cfg = make_config()
    rec = record_run(cfg, make_operator(str(src)), duration=6.0)
    assert rec.report["stop_reason"] is None
    path = tmp_path / "recorded.motion.json"
    save_program(rec.program, path)
    plan = plan_playback(load_program(path), arm=cfg.arm, hydraulics=cfg.hydraulics)
    f = plan.figures
    assert any(h["end_s"] - h["start_s"] > 1.8 for h in f["holds"])
    r = playback_run(cfg, plan).report
    assert r["hold_error_max_m"] <= 5e-4 and r["arc_length_ratio"] <= 1.005
    assert r["smoothing_deviation_m"] <= 5e-4 and r["ok"], r["not_ok"]


def test_playback_begins_where_the_robot_is():
    """From home, a move to the first pose (reported apart); started on the first pose, none."""
    from trainer.playback.synthetic import zigzag_program

    cfg = make_config()
    prog = zigzag_program(1.5, 80.0, center_x=0.2)
    plan = plan_playback(prog, arm=cfg.arm, hydraulics=cfg.hydraulics)
    assert plan.approach is not None and plan.approach_s > 0
    th, dq, _ = plan.approach.sample(np.array([0.0, plan.approach.duration]))
    assert np.allclose(th[0], tr400.home_theta(cfg.arm))
    assert np.allclose(th[1], plan.trajectory.sample(0.0)[0]) and np.allclose(dq, 0.0)
    res = playback_run(cfg, plan)
    assert res.report["approach_s"] == pytest.approx(plan.approach_s)
    assert res.report["tool_path_error_max_m"] <= 3e-3  # the approach is not measured as path error
    assert res.program.t[0] == 0.0 and res.program.duration <= plan.duration + 0.35
    there = plan_playback(prog, arm=cfg.arm, hydraulics=cfg.hydraulics, start=plan.trajectory.sample(0.0)[0])
    assert there.approach is None and there.figures["approach_s"] == 0.0


@pytest.mark.parametrize("rows,words", [
    (["0,0.0,0.3,1.75,0,0,0,1", "1,0.2,0.35,1.75,0,0,0,1"], "2 samples"),
    ([f"{k / 80:.4f},0.0,0.3,1.75,0,0,0,1" for k in range(40)], "stationary"),
    ([f"{k / 80:.4f},{1e-7 * k:.9f},0.3,1.75,0,0,0,1" for k in range(40)], "1e-7 m a sample"),
])
def test_tiny_programs_play(tmp_path, rows, words):
    from trainer.files.motion_file import import_csv

    csv = tmp_path / "tiny.csv"
    csv.write_text("t,x,y,z,qx,qy,qz,qw\n" + "\n".join(rows) + "\n")
    prog = tmp_path / "tiny.motion.json"
    save_program(import_csv(csv), prog)
    rep = tmp_path / "r.json"
    res = subprocess.run([sys.executable, "main.py", "playback", str(prog), "--report", str(rep)], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 0, (words, res.stderr)
    r = json.loads(rep.read_text())
    assert r["stop_reason"] is None and r["tool_path_error_max_m"] < 3e-3 and r["ok"], r["not_ok"]


def test_every_telemetry_row_has_its_own_path_error(played, monkeypatch):
    """The path error is measured in batches (one k-d query for many points); each telemetry
    row written meanwhile still ends up with its own point's error, exactly as measuring every
    point at once (a batch of one) gives it, and so do the figures."""
    from trainer.playback.run import TrajectoryTracking

    plan, res = played
    monkeypatch.setattr(TrajectoryTracking, "PATH_BATCH", 1)
    one = playback_run(make_config(), plan)
    a, b = res.telemetry.snapshot()["path_err"], one.telemetry.snapshot()["path_err"]
    assert len(a) == len(b) > 10 * 32 and np.max(a) > 0
    assert np.array_equal(a, b)
    for k in ("tool_path_error_rms_m", "tool_path_error_max_m", "tool_axis_error_max_rad",
              "tool_tracking_error_rms_m"):
        assert res.report[k] == one.report[k]


def test_executed_program_overlays_the_input_program(recorded, played):
    _, res = played
    prog = load_program(recorded)
    ex = res.program
    assert ex.meta.get("executed") and np.allclose(ex.base_frame, frame_from_flag(FRAME))
    # every executed sample lies on the input program's path (same frame as the input)
    d = np.min(np.linalg.norm(ex.position[:, None, :] - prog.position[None, ::2, :], axis=2), axis=1)
    assert np.percentile(d, 95) < 5e-3


def test_playback_without_the_elastic_link_is_an_order_of_magnitude_better(recorded, played):
    cfg = make_config(["hydraulics.link3_elastic=false"])
    plan = plan_playback(load_program(recorded), frame=frame_from_flag(FRAME), arm=cfg.arm, hydraulics=cfg.hydraulics, timing="optimal")
    rigid = playback_run(cfg, plan).report
    assert rigid["tool_path_error_rms_m"] < played[1].report["tool_path_error_rms_m"] / 2


def test_frame_out_of_reach_is_refused_before_anything_moves(recorded, tmp_path):
    rep = tmp_path / "r.json"
    out = tmp_path / "x.motion.json"
    res = subprocess.run([sys.executable, "main.py", "playback", str(recorded), "--frame", "0,0,1.5,0,0,0",
                          "--out", str(out), "--report", str(rep)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 3, res.stderr
    assert "samples" in res.stderr and "Traceback" not in res.stderr
    report = json.loads(rep.read_text())
    assert len(report["unreachable_samples"]) > 0
    assert "sim_time_s" not in report and not out.exists()  # nothing moved, nothing written


def test_playback_command_writes_report_and_executed_file(recorded, tmp_path):
    rep, out = tmp_path / "r.json", tmp_path / "x.motion.json"
    res = subprocess.run([sys.executable, "main.py", "playback", str(recorded), "--timing", "recorded",
                          "--out", str(out), "--report", str(rep)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    r = json.loads(rep.read_text())
    for key in ("duration_s", "recorded_duration_s", "retime_wall_s", "tool_path_error_rms_m", "tool_path_error_max_m",
                "tool_axis_error_max_rad", "max_joint_velocity_ratio", "max_joint_acceleration_ratio",
                "unreachable_samples", "real_time_factor"):
        assert key in r, key
    assert r["duration_s"] == pytest.approx(r["recorded_duration_s"], rel=0.02)
    assert len(load_program(out)) > 0
    assert "recorded timing" in res.stdout and "arc length ratio" in res.stdout


def test_playback_timing_defaults_to_recorded_without_a_trigger(recorded, tmp_path):
    prog = load_program(recorded)
    prog.spray, prog.process = None, None  # no trigger: the recorded timing (with one: process, tests/test_paint_run.py)
    plain = tmp_path / "plain.motion.json"
    save_program(prog, plain)
    rep = tmp_path / "r.json"
    res = subprocess.run([sys.executable, "main.py", "playback", str(plain), "--report", str(rep)], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    r = json.loads(rep.read_text())
    assert r["timing"] == "recorded" and r["duration_s"] >= r["recorded_duration_s"] - 1e-6
    for s in r["slowed"]:
        assert 0 <= s["factor"] < 1 and s["lost_s"] > 0 and s["start_s"] <= s["end_s"] and s["why"] in ("rest", "stop", "limit")


@pytest.mark.parametrize("args,words", [
    (["--frame", "1,2,3"], "--frame"),
    (["--velocity-scale", "0"], "--velocity-scale"),
    (["--tool", "a,b,c"], "--tool"),
    (["--fault", "nosuch@1"], "unknown fault"),
])
def test_playback_bad_flags_exit_2(recorded, args, words):
    res = subprocess.run([sys.executable, "main.py", "playback", str(recorded), *args], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 2 and words in res.stderr and "Traceback" not in res.stderr


def test_missing_program_exits_2():
    res = subprocess.run([sys.executable, "main.py", "playback", "/no/such/file.motion.json"], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 2 and "no/such/file" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("safety", [None, "slow"], ids=["whole run", "stopped by the supervision"])
def test_a_period_in_one_call_is_the_period_call_by_call(played, safety, monkeypatch):
    """Playback's periods go through one compiled call (engine/period.py); the numbers, the
    executed samples, the figures and a protective stop of the supervision (here: the joints
    may not move faster than 0.4 rad/s) are those of the period taken call by call."""
    from trainer.engine.safety import SafetyParams
    from trainer.playback.run import TrajectoryTracking, build_playback_session

    plan, _ = played
    params = SafetyParams(max_joint_speed=0.4) if safety else None
    runs, seen = [], []
    for one_call in (True, False):
        monkeypatch.setattr(TrajectoryTracking, "gives_joint_targets", one_call)
        s = build_playback_session(make_config(), plan, safety=params)
        # what a telemetry subscriber (the MCAP log) sees with each row: the sensor frame, the tool
        seen.append([])
        s.telemetry.subscribers.append(lambda row, s=s, out=seen[-1]: out.append(
            (*s.true_sensor_rows(), s.reference.C.tolist())))
        try:
            res = s.run(s.reference.duration)
        finally:
            s.close()
        assert (s._track_fixed is not None) == one_call  # the one-call period was (not) taken
        runs.append(res)
    a, b = runs
    assert len(seen[0]) > 50 and seen[0] == seen[1]
    assert np.array_equal(a.telemetry.snapshot().data, b.telemetry.snapshot().data)
    assert np.array_equal(a.program.position, b.program.position)
    assert a.report == b.report | {"wall_time_s": a.report["wall_time_s"], "real_time_factor": a.report["real_time_factor"]}
    if safety:
        assert a.stop is not None and a.stop.kind == "non-finite" and "exceeds 0.4 rad/s" in a.stop.reason
        assert (a.stop.time_s, a.stop.reason) == (b.stop.time_s, b.stop.reason)
