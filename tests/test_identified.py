"""The identified parameter set (--params identified): Table A4.1 behaves as the A4.2 experiments did."""
import math

import numpy as np
import pytest

from trainer import parameter_sets
from trainer.cli import main
from trainer.config import make_config
from trainer.engine.control import ServoController
from trainer.studies.step import run_step

IDENTIFIED = parameter_sets.overrides("identified")


def _step(preset, overrides):
    return run_step(make_config(overrides), servo=3, size=0.01, preset=preset, duration=1.0).figures


def test_every_departure_from_the_printed_constants_says_why():
    data = parameter_sets.load("identified")
    assert data["overrides"]
    for o in data["overrides"]:
        assert "=" in o["set"] and len(o["justification"]) > 40
        make_config([o["set"]])  # each names a real parameter
    assert parameter_sets.overrides("printed") == []
    assert all(data["fit"]["constraints"].values())


@pytest.fixture(scope="module")
def identified_steps():
    return {p: _step(p, IDENTIFIED) for p in ("3", "5", "6")}


@pytest.mark.parametrize("preset", ["5", "6"])
def test_presets_5_and_6_settle_with_a_mode_near_60_rad_s(identified_steps, preset):
    f = identified_steps[preset]
    assert f["settling_time_s"] is not None and f["settling_time_s"] < 0.5
    assert abs(f["final_value"] - 1.0) < 0.02
    assert 40.0 <= f["oscillation_rad_s"] <= 80.0
    assert f["rise_time_s"] < identified_steps["3"]["rise_time_s"]


def test_the_printed_set_keeps_table_a41_literal_and_chattering():
    f = _step("5", [])
    assert f["settling_time_s"] is None and f["oscillation_rad_s"] > 500.0


def test_table_servos_reread_the_pressure_between_positional_samples():
    def commands(period):
        cfg = make_config(["sim.dt=0.0005", f"control.pressure_period={period}", "control.ct_scale=0.02"])
        c = ServoController.from_preset("5", cfg.hydraulics, cfg.arm, physics_dt=5e-4, control_period=5e-3,
                                        params=cfg.control)
        c.set_error([0.0, 0.0, 0.001, 0.0, 0.0])
        th, w = [0.0] * 5, [0.0] * 5
        out = []
        for k in range(10):
            dp = 1e5 * k
            out.append(c.command_list(th, w, [[3.5e6 + dp / 2, 3.5e6 - dp / 2]] * 5)[2])
        return np.array(out)

    held, fast = commands(0.0), commands(0.0005)
    assert np.all(held == held[0])                     # literal: u held over the 5 ms
    assert np.all(np.diff(fast) < 0)                   # 0.5 ms: −ct·Δp follows the rising Δp
    assert fast[1] - fast[0] == pytest.approx(-2.8e-6 * 0.02 * 1e5, rel=1e-9)


def test_step_cli_takes_the_parameter_set(capsys):
    assert main(["step", "--preset", "6", "--params", "identified", "--duration", "0.4"]) == 0
    out = capsys.readouterr().out
    w = float(out.split("oscillation")[1].split(":")[1].split("rad/s")[0])
    assert 40.0 <= w <= 80.0
    with pytest.raises(SystemExit) as exc:
        main(["step", "--params", "identifed"])
    assert exc.value.code == 2


def test_ct_in_the_printed_units_cannot_meet_the_record():
    from trainer.studies.identify import printed_units_infeasible

    (row,) = printed_units_infeasible(betas=(1e8,))
    assert not row["constraints"]["stable"] and set(row["unstable_presets"]) >= {"5", "6"}
    assert math.isfinite(row["beta_pa"])
