"""Regression suites: scenario validation, expectations, the shipped fast subset, a worse setting,
JUnit XML, the baseline, dependent playbacks and a worker that kills itself.

The full shipped suite runs with ``REGRESS_FULL=1`` (about a minute on 2 cores).
"""
import json
import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from trainer.cli import main as cli
from trainer.errors import ConfigError
from trainer.studies.regress.scenario import discover, parse_expectation, validate_scenario

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "scenarios"


def _junit_counts(path):
    root = ET.parse(path).getroot()  # raises on invalid XML
    ts = root.find("testsuite")
    cases = ts.findall("testcase")
    return {"tests": int(ts.get("tests")), "failures": int(ts.get("failures")), "errors": int(ts.get("errors")),
            "cases": len(cases), "failure_elems": sum(c.find("failure") is not None for c in cases),
            "error_elems": sum(c.find("error") is not None for c in cases)}


def _step(name, **kw):
    obj = {"name": name, "mode": "step", "preset": "fb-pi", "duration": 0.15, "step": {"servo": 3, "size_mm": 5},
           "expect": ["stop_reason == null", "rise_time_s <= 0.05"], "track": ["overshoot"]}
    obj.update(kw)
    return obj


def _write_suite(folder: Path, scenarios) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for s in scenarios:
        (folder / f"{s['name']}.json").write_text(json.dumps(s))
    return folder


# ---- schema and expectations (no runs) ----

def test_shipped_suite_is_valid_and_covers_the_claims():
    scs = discover([SUITE])
    names = {s.name for s in scs}
    assert len(scs) >= 10
    assert {"p-control-loses-0.1mps", "fbpi-holds-0.3mps", "recording-exact-zigzag", "playback-new-frame",
            "marker-jump-stop-keeps-recording"} <= names
    assert {s.mode for s in scs} == {"record", "playback", "step"}
    assert all(s.expect and s.claim for s in scs)
    fast = [s for s in scs if "fast" in s.tags]
    assert 3 <= len(fast) <= 5


@pytest.mark.parametrize("obj, field", [
    ({"mode": "replay"}, "mode"),
    ({"mode": "record", "colour": 1}, "colour"),
    ({"mode": "record", "set": ["hydraulics.nope=1"]}, "set[0]"),
    ({"mode": "record", "preset": "7"}, "preset"),
    ({"mode": "record", "faults": ["meteor@1"]}, "faults[0]"),
    ({"mode": "record", "record": {"speed": -1}}, "record.speed"),
    ({"mode": "record", "step": {"servo": 3}}, "step"),
    ({"mode": "step", "step": {"servo": 9}}, "step.servo"),
    ({"mode": "playback", "playback": {"program": {"tape": "x"}}}, "playback.program"),
    ({"mode": "record", "expect": ["max_radial_deviation_m <= small"]}, "expect[0]"),
    ({"mode": "record", "expect": ["stop_reason is null"]}, "expect[0]"),
    ({"mode": "record", "expect": ["overshoot ~= 0.1"]}, "expect[0]"),
    ({"mode": "record", "duration": "long"}, "duration"),
    ({"mode": "step", "_crash": "sigkill"}, "unknown field(s) _crash"),   # the tests' crashes are not in the schema
])
def test_validator_names_file_and_field(obj, field):
    with pytest.raises(ConfigError) as ei:
        validate_scenario(obj, "suite/bad.json")
    msg = str(ei.value)
    assert msg.startswith("suite/bad.json") and field in msg, msg


def test_bad_json_and_missing_reference(tmp_path):
    (tmp_path / "broken.json").write_text("{mode: record")
    with pytest.raises(ConfigError, match="broken.json: not valid JSON"):
        discover([tmp_path])
    (tmp_path / "broken.json").unlink()
    _write_suite(tmp_path, [{"name": "pb", "mode": "playback", "playback": {"program": {"scenario": "rec"}}}])
    with pytest.raises(ConfigError, match="pb.json: playback.program.scenario: no scenario 'rec'"):
        discover([tmp_path])


def test_cli_bad_scenario_exits_2_with_one_line(tmp_path, capsys):
    _write_suite(tmp_path, [_step("s", expect=["rise_time_s <= fast"])])
    assert cli(["regress", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "s.json: expect[0]" in err


@pytest.mark.parametrize("text, got, ok", [
    ("stop_reason == null", None, True),
    ("stop_reason == null", "marker left", False),
    ("stop_reason != null", "marker left", True),
    ("tracking_lost == true", True, True),
    ("tracking_lost == true", 1, False),
    ("samples == 240", 240, True),
    ("max_radial_deviation_m <= 0.006", 0.0059, True),
    ("max_radial_deviation_m <= 0.006", 0.0061, False),
    ("max_radial_deviation_m <= 0.006", None, False),
    ("rise_time_s > 0.3", 0.3, False),
    ("stop_time_s ~= 1.5 ± 0.01", 1.509, True),
    ("stop_time_s ~= 1.5 +- 0.01", 1.52, False),
    ('stop_kind == "sensor-range"', "sensor-range", True),
])
def test_expectations(text, got, ok):
    assert parse_expectation(text, "t").check(got) is ok


# ---- runs ----

def test_fast_subset_passes_and_worse_setting_fails(tmp_path, capsys):
    junit, summ = tmp_path / "ok.xml", tmp_path / "ok.json"
    rc = cli(["regress", str(SUITE), "--tag", "fast", "-j", "2", "--junit", str(junit), "--json", str(summ)])
    out = capsys.readouterr().out
    assert rc == 0, out
    c = _junit_counts(junit)
    n = len([s for s in discover([SUITE]) if "fast" in s.tags])
    assert c == {"tests": n, "failures": 0, "errors": 0, "cases": n, "failure_elems": 0, "error_elems": 0}
    s = json.loads(summ.read_text())
    assert s["passed"] and s["counts"]["passed"] == n
    assert all(ch["change"] != "new" for sc in s["scenarios"] for ch in sc["checks"])  # all in the baseline

    junit2 = tmp_path / "worse.xml"
    rc = cli(["regress", str(SUITE), "--tag", "fast", "-j", "2", "--set", "control.preset=1",
              "--junit", str(junit2)])
    out = capsys.readouterr().out
    assert rc == 1
    assert "FAILED fbpi-holds-0.3mps: " in out and "max_radial_deviation_m = " in out and "expected <= 0.001" in out
    assert "FAILED step-fbpi-fast: rise_time_s = " in out
    assert "p-control-loses-0.1mps" in out and "FAILED p-control-loses" not in out  # preset 1 is its own setting
    c = _junit_counts(junit2)
    assert c["tests"] == n and c["failures"] == c["failure_elems"] == n - 1 and c["errors"] == 0


def test_baseline_update_then_unchanged(tmp_path, capsys):
    suite = _write_suite(tmp_path / "suite", [_step("tiny")])
    assert cli(["regress", str(suite), "-j", "1"]) == 0
    assert " new" in capsys.readouterr().out
    assert cli(["regress", str(suite), "-j", "1", "--update-baseline"]) == 0
    capsys.readouterr()
    base = json.loads((suite / "baseline.json").read_text())
    assert set(base["scenarios"]["tiny"]) == {"stop_reason", "rise_time_s", "overshoot"}
    summ = tmp_path / "s.json"
    assert cli(["regress", str(suite), "-j", "2", "--json", str(summ)]) == 0  # deterministic: nothing moved
    assert {c["change"] for c in json.loads(summ.read_text())["scenarios"][0]["checks"]} == {"="}
    assert cli(["regress", str(suite), "-j", "1", "--json", str(summ), "--force", "--set", "hydraulics.beta=5e8"]) in (0, 1)
    rows = {c["metric"]: c for c in json.loads(summ.read_text())["scenarios"][0]["checks"]}
    assert rows["stop_reason"]["change"] == "="
    assert rows["rise_time_s"]["change"].endswith("%") and rows["rise_time_s"]["change"] != "="


def test_killed_worker_and_failed_producer(tmp_path, monkeypatch, capsys):
    from trainer.studies.regress import suite as suite_mod

    from crash_injection import crashing_execute

    monkeypatch.setattr(suite_mod, "execute", crashing_execute)   # b-killed and d-rec crash (forked workers)
    suite = _write_suite(tmp_path / "suite", [
        _step("a-ok"), _step("b-killed"), _step("c-ok"),
        {"name": "d-rec", "mode": "record", "duration": 0.2, "record": {"operator": "hold"}},
        {"name": "e-play", "mode": "playback", "playback": {"program": {"scenario": "d-rec"}}},
    ])
    junit = tmp_path / "j.xml"
    rc = cli(["regress", str(suite), "-j", "2", "--junit", str(junit)])
    out = capsys.readouterr().out
    assert rc == 1
    assert "ERROR  b-killed: worker process died" in out
    assert "ERROR  d-rec: RuntimeError: scenario 'd-rec': deliberate crash" in out
    assert "ERROR  e-play: not run: its program's scenario 'd-rec' failed" in out
    c = _junit_counts(junit)
    assert c["tests"] == 5 and c["errors"] == c["error_elems"] == 3 and c["failures"] == 0
    root = ET.parse(junit).getroot()
    ok = [tc.get("name") for tc in root.iter("testcase") if not list(tc.iterfind("error"))]
    assert ok == ["a-ok", "c-ok"]


@pytest.mark.skipif(not os.environ.get("REGRESS_FULL"), reason="the full shipped suite: set REGRESS_FULL=1")
def test_full_shipped_suite_passes(tmp_path, capsys):
    junit = tmp_path / "full.xml"
    rc = cli(["regress", str(SUITE), "-j", "2", "--junit", str(junit)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert _junit_counts(junit)["failures"] == 0


def test_playback_of_a_recording_in_a_new_frame(tmp_path, capsys):
    """A record scenario's program goes through a motion file into a dependent playback."""
    src = json.loads((SUITE / "playback-new-frame.json").read_text())
    rec = {"name": "rec", "mode": "record", "duration": 0.6, "record": {"operator": "zigzag"},
           "expect": ["samples == 48"]}
    pb = dict(src, name="pb", playback=dict(src["playback"], program={"scenario": "rec"}),
              expect=["stop_reason == null", "program_samples == 48", "tool_path_error_max_m <= 0.005"])
    suite = _write_suite(tmp_path / "s", [rec, pb])
    out_dir = tmp_path / "out"
    rc = cli(["regress", str(suite), "-j", "2", "--out-dir", str(out_dir)])
    assert rc == 0, capsys.readouterr().out
    assert (out_dir / "rec.motion.json").exists() and (out_dir / "pb.report.json").exists()
    shutil.rmtree(out_dir)


@pytest.mark.gui
def test_gui_offscreen_saves_window_and_plots(tmp_path, capsys, monkeypatch):
    """``python main.py regress --gui-offscreen``: main.py hands the engine ui/regress_gui.py."""
    import main
    from trainer.studies.regress import hooks

    monkeypatch.setattr(hooks, "_GUI_RUNNER", None)  # restored afterwards

    suite = _write_suite(tmp_path / "s", [
        {"name": "rec", "mode": "record", "duration": 0.4, "record": {"operator": "zigzag"},
         "expect": ["stop_reason == null"]}, _step("st")])
    out = tmp_path / "out"
    assert main.main(["regress", str(suite), "-j", "1", "--gui-offscreen", "--out-dir", str(out)]) == 0
    text = capsys.readouterr().out
    assert "gui rec: finished" in text and "equal to the headless run" in text and "gui st: skipped" in text
    assert (out / "rec.window.png").stat().st_size > 10_000 and (out / "rec.plots.png").stat().st_size > 5_000


def test_gui_offscreen_without_the_application_is_a_clear_error(tmp_path, capsys, monkeypatch):
    from trainer.studies.regress import hooks

    monkeypatch.setattr(hooks, "_GUI_RUNNER", None)
    suite = _write_suite(tmp_path / "s", [_step("st")])
    assert cli(["regress", str(suite), "--gui-offscreen", "--out-dir", str(tmp_path / "o")]) == 2
    assert "needs the desktop application" in capsys.readouterr().err


def test_a_scenario_names_its_parameter_set(tmp_path):
    from trainer import parameter_sets
    from trainer.errors import ConfigError
    from trainer.studies.regress.scenario import load_scenario

    f = tmp_path / "s.json"
    f.write_text('{"mode": "step", "params": "identified", "set": ["hydraulics.beta=7e8"]}')
    spec = load_scenario(str(f)).spec
    assert spec["set"] == parameter_sets.overrides("identified") + ["hydraulics.beta=7e8"]
    f.write_text('{"mode": "step", "params": "fitted"}')
    with pytest.raises(ConfigError, match="params"):
        load_scenario(str(f))
