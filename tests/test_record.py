"""Record mode: the robot tracks the operator's tool; the recording C = T·M·ᴹD is exact while tracking lags."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trainer.config import make_config
from trainer.engine.faults import parse_fault
from trainer.record.operators import make_operator
from trainer.record.run import record_run

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def zigzag_run():
    return record_run(make_config(), make_operator("zigzag"), duration=5.0)


def test_recording_is_exact_while_tracking_lags(zigzag_run):
    r = zigzag_run.report
    assert r["stop_reason"] is None and not r["tracking_lost"]
    assert 0 < r["max_radial_deviation_m"] < 0.006          # well inside the 12 mm range (4.3)
    assert r["recording_position_error_rms_m"] <= 0.3e-3
    assert r["recording_position_error_max_m"] <= 1e-3
    # the recording is at least ten times better than the tracking (2.11)
    assert r["recording_position_error_max_m"] * 10 <= r["max_radial_deviation_m"]
    assert r["samples"] == pytest.approx(5.0 * 80, abs=2)


def test_recorded_samples_are_on_the_80_hz_grid(zigzag_run):
    t = zigzag_run.program.t
    assert np.all(np.diff(t) > 0)
    assert np.max(np.abs(t - np.round(t * 80) / 80)) <= 1e-3 + 1e-9  # within one physics step


def test_order_0_inverse_records_worse(zigzag_run):
    cheap = record_run(make_config(), make_operator("zigzag"), duration=5.0, recording_method="poly0")
    assert cheap.report["recording_position_error_rms_m"] > 2 * zigzag_run.report["recording_position_error_rms_m"]


def test_same_seed_same_run_and_other_seed_differs():
    a = record_run(make_config(["sim.seed=3"]), make_operator("circle"), duration=1.0)
    b = record_run(make_config(["sim.seed=3"]), make_operator("circle"), duration=1.0)
    c = record_run(make_config(["sim.seed=4"]), make_operator("circle"), duration=1.0)
    assert np.array_equal(a.program.position, b.program.position)
    assert not np.array_equal(a.program.position, c.program.position)


def test_marker_pulled_out_of_range_stops_within_one_control_period_and_keeps_the_recording():
    cfg = make_config()
    res = record_run(cfg, make_operator("zigzag"), duration=3.0, faults=[parse_fault("marker-jump@1.0")])
    r = res.report
    assert r["tracking_lost"] and "sensor range" in r["stop_reason"]
    assert 1.0 <= r["stop_time_s"] <= 1.0 + cfg.sim.control_period + 1e-9
    # every sample up to the stop is in the program
    assert res.program.t[-1] <= r["stop_time_s"] + 1e-9
    assert len(res.program) == pytest.approx(r["stop_time_s"] * 80, abs=2)


def test_assisted_mode_records_the_tool_fixed_to_the_robot():
    res = record_run(make_config(), make_operator("circle"), duration=2.0, mode="assisted")
    assert res.program.mode == "assisted" and res.report["stop_reason"] is None
    # C = T·E follows the robot, so it differs from the handle by the tracking deviation only
    assert res.report["recording_position_error_max_m"] <= res.report["max_radial_deviation_m"] * 1.5 + 1e-4


def test_record_command_writes_program_and_report(tmp_path):
    out, rep = tmp_path / "p.motion.json", tmp_path / "r.json"
    res = subprocess.run([sys.executable, "main.py", "record", "--operator", "circle", "--duration", "1",
                          "--out", str(out), "--report", str(rep)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    report = json.loads(rep.read_text())
    for key in ("max_radial_deviation_m", "rms_radial_deviation_m", "max_axial_deviation_m", "tracking_lost",
                "stop_reason", "recording_position_error_rms_m", "recording_position_error_max_m",
                "recording_axis_error_rms_rad", "samples", "sim_time_s", "wall_time_s", "real_time_factor",
                "max_pressure_pa", "min_pressure_pa"):
        assert key in report, key
    from trainer.files.motion_file import load_program

    prog = load_program(out)
    assert len(prog) == report["samples"]
    assert not Path(str(out) + ".journal").exists()


@pytest.mark.parametrize("args,words", [
    (["--operator", "nosuch.csv"], "nosuch.csv"),
    (["--speed", "0"], "--speed"),
    (["--preset", "7"], "preset"),
    (["--rate", "0"], "--rate"),
    (["--duration", "-1"], "--duration"),
])
def test_record_bad_input_exits_2_with_one_line(args, words):
    res = subprocess.run([sys.executable, "main.py", "record", *args], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2, res.stderr
    assert words in res.stderr and "Traceback" not in res.stderr
