"""The step experiment (A4.2) on the PyBullet arm with the servo models and controllers."""
import json

import pytest

from trainer.cli import main
from trainer.config import make_config
from trainer.studies.step import run_step


@pytest.fixture(scope="module")
def steps():
    cfg = make_config()
    out = {p: run_step(cfg, servo=3, size=0.005, preset=p, duration=0.3) for p in ("fb-p", "fb-pi", "zn-p", "zn-pi")}
    out["1"] = run_step(cfg, servo=3, size=0.005, preset="1", duration=1.0)
    return out


def test_internal_feedback_is_much_faster(steps):
    rise = {p: r.figures["rise_time_s"] for p, r in steps.items()}
    for fb in ("fb-p", "fb-pi"):
        for zn in ("zn-p", "zn-pi"):
            assert rise[fb] * 2 <= rise[zn], rise
    for zn in ("zn-p", "zn-pi"):
        assert rise[zn] * 10 <= rise["1"], rise   # preset 1: P only, kp = 3.3 s⁻¹


def test_model_presets_settle_on_the_marker(steps):
    for p in ("fb-p", "fb-pi", "zn-p", "zn-pi"):
        f = steps[p].figures
        assert f["final_value"] == pytest.approx(1.0, abs=0.05), p
        assert f["settling_time_s"] is not None and f["settling_time_s"] < 0.3


@pytest.mark.parametrize("preset", ["2", "3", "4", "5", "6"])
def test_a_1_cm_step_keeps_every_chamber_off_tank_and_relief(preset):
    """No cavitation and no relief in a 1 cm step: the chambers stay strictly inside (0, ps),
    where a clamp hit would put a pressure exactly on 0 or ps."""
    r = run_step(make_config(), servo=3, size=0.01, preset=preset, duration=0.15)
    assert r.p.min() > 0.0 and r.p.max() < make_config().hydraulics.ps


def test_model_presets_keep_every_chamber_off_tank_and_relief(steps):
    ps = make_config().hydraulics.ps
    for name, r in steps.items():
        assert r.p.min() > 0.0 and r.p.max() < ps, name


def test_cli_step_report(tmp_path):
    out = tmp_path / "s.json"
    png = tmp_path / "s.png"
    assert main(["step", "--servo", "2", "--size-mm", "4", "--preset", "zn-p", "--duration", "0.2",
                 "--report", str(out), "--plot", str(png)]) == 0
    data = json.loads(out.read_text())
    for key in ("rise_time_s", "overshoot", "settling_time_s", "peak_pressure_pa", "oscillation_rad_s"):
        assert key in data
    assert png.stat().st_size > 10_000
    assert main(["step", "--size-mm", "20"]) == 2
    assert main(["step", "--preset", "7"]) == 2
