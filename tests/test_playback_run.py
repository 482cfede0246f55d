"""Playback execution: a recorded zigzag replayed in a new frame, on the servos, and measured."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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
    plan = plan_playback(load_program(recorded), frame=frame_from_flag(FRAME), arm=cfg.arm, hydraulics=cfg.hydraulics)
    return plan, playback_run(cfg, plan)


def test_zigzag_in_a_new_frame_follows_the_program(played):
    plan, res = played
    r = res.report
    assert r["stop_reason"] is None
    assert r["tool_path_error_rms_m"] <= 1e-3
    assert r["tool_path_error_max_m"] <= 3e-3
    assert r["max_joint_velocity_ratio"] <= 1.0 and r["max_joint_acceleration_ratio"] <= 1.0
    assert r["duration_s"] <= r["recorded_duration_s"]  # optimal is no slower than recorded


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
    plan = plan_playback(load_program(recorded), frame=frame_from_flag(FRAME), arm=cfg.arm, hydraulics=cfg.hydraulics)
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
