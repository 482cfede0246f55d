"""Fault injection: each fault is detected and stops the robot safely, and the recording survives (Section 11)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from trainer.config import make_config
from trainer.errors import ConfigError
from trainer.engine.faults import parse_fault
from trainer.files.motion_file import load_program
from trainer.record.operators import make_operator
from trainer.record.run import record_run

ROOT = Path(__file__).resolve().parents[1]
T = 1.0  # s, when every fault strikes


def _run(spec, duration=2.0):
    return record_run(make_config(), make_operator("zigzag"), duration=duration, faults=[parse_fault(spec)])


@pytest.mark.parametrize("spec,kind,within_s", [
    ("sensor-dropout@1.0", "sensor", 0.005),
    ("marker-jump@1.0", "sensor-range", 0.005),
    ("valve-stuck@1.0:servo=3", "valve", 0.1),
    ("pressure-sensor-bias@1.0:servo=3,bias=5e6", "pressure-sensor", 0.01),
    ("supply-loss@1.0", "supply", 0.05),
    ("sensor-noise-burst@1.0:std=0.02", "sensor-range", 0.1),
])
def test_fault_is_detected_and_stops_the_robot_keeping_the_recording(spec, kind, within_s):
    res = _run(spec)
    r = res.report
    assert r["stop_kind"] == kind, r["stop_reason"]
    assert T <= r["stop_time_s"] <= T + within_s
    # every sample up to the stop survives, on the 80 Hz grid
    assert len(res.program) == pytest.approx(r["stop_time_s"] * 80, abs=2)
    assert res.program.t[-1] <= r["stop_time_s"] + 1e-9


def test_a_fault_scheduled_after_the_run_changes_nothing():
    late = _run("sensor-dropout@99").report
    clean = record_run(make_config(), make_operator("zigzag"), duration=2.0).report
    assert late["stop_reason"] is None
    assert late["max_radial_deviation_m"] == clean["max_radial_deviation_m"]


def test_plausible_pressure_bias_and_small_noise_burst_are_stated_degradations():
    # A 3 bar bias on one chamber is within the plausible range: the pressure feedback is off by
    # a little and tracking carries on; a 2 mm noise burst makes tracking jittery but it holds.
    bias = _run("pressure-sensor-bias@1.0:servo=3,bias=3e5").report
    burst = _run("sensor-noise-burst@1.0").report
    clean = record_run(make_config(), make_operator("zigzag"), duration=2.0).report
    assert bias["stop_reason"] is None and bias["max_radial_deviation_m"] < 2e-3
    assert burst["stop_reason"] is None
    assert burst["max_radial_deviation_m"] > 3 * clean["max_radial_deviation_m"]  # the degradation is visible
    assert burst["max_radial_deviation_m"] < 0.012


def test_protective_stop_holds_the_robot():
    from trainer.record.run import build_record_session

    s = build_record_session(make_config(), make_operator("zigzag"), faults=[parse_fault("marker-jump@0.5")])
    s.run(1.0)
    assert s.stop is not None
    theta_at_stop = s._theta.copy()
    s._protective_stop(s.stop)  # hold a while longer with the valves closed
    assert abs(s._theta - theta_at_stop).max() < 2e-3
    assert abs(s._dtheta).max() < 0.05
    s.close()


def test_record_command_with_a_fault_saves_the_recording_and_reports_why(tmp_path):
    out, rep = tmp_path / "p.motion.json", tmp_path / "r.json"
    res = subprocess.run([sys.executable, "main.py", "record", "--duration", "2", "--fault", "marker-jump@1.0",
                          "--out", str(out), "--report", str(rep)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 4, res.stderr  # stopped: non-zero, with the reason
    assert "PROTECTIVE STOP" in res.stdout
    r = json.loads(rep.read_text())
    assert "sensor range" in r["stop_reason"]
    assert len(load_program(out)) == r["samples"] > 70


@pytest.mark.parametrize("text,words", [
    ("bogus@1", "unknown fault"), ("marker-jump", "give the time"), ("marker-jump@x", "not a number"),
    ("valve-stuck@1", "servo=N"), ("valve-stuck@1:servo=9", "servo=N"), ("marker-jump@1:size", "key=value"),
    ("marker-jump@-1", ">= 0"),
])
def test_bad_fault_specs_name_the_problem(text, words):
    with pytest.raises(ConfigError) as info:
        parse_fault(text)
    assert words in str(info.value)
