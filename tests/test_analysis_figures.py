"""Every analysis figure rendered offscreen (Agg) from the models, and its report checked."""
import json

import numpy as np
import pytest

from trainer.cli import main
from trainer.config import make_config

import control  # noqa: F401,E402  (declared dependencies: a broken install fails, it does not skip)
import matplotlib  # noqa: F401,E402

from trainer.studies.analysis.figures import FIGURES, compute  # noqa: E402
from trainer.studies.analysis.plot import save  # noqa: E402


@pytest.fixture(scope="module")
def reports():
    cfg = make_config()
    return {f: compute(f, cfg) for f in FIGURES}


def _png_ok(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 30_000, len(data)   # a drawn figure, not an empty canvas


@pytest.mark.parametrize("figure", FIGURES)
def test_every_figure_renders(figure, reports, tmp_path):
    r = reports[figure]
    assert r["figure"] == figure and r["title"].startswith(f"Fig. {figure}")
    json.dumps(r)                                       # the --report is plain JSON
    out = tmp_path / f"f{figure}.png"
    save(r, str(out))
    _png_ok(out)


def test_report_contents(reports):
    r = reports["5.3"]
    assert len(r["h_mag_db"]) == len(r["omega_rad_s"]) == len(r["h_phase_deg"])
    k = int(np.argmin(np.abs(np.asarray(r["omega_rad_s"]) - r["omega_phi_rad_s"])))
    assert r["h_phase_deg"][k] == pytest.approx(-180, abs=3)                     # ωφ is the −180° point
    assert r["h_mag_db"][k] == pytest.approx(r["kp_critical_level_db"], abs=0.5)  # |h(jωφ)| = 1/ωx
    curves = reports["5.4"]["curves"]
    assert [c["type"] for c in curves] == ["P", "PI"] and all(c["stable"] for c in curves)
    assert [round(c["low_slope_db_per_dec"]) for c in curves] == [20, 40]
    for f in ("6.3", "6.4", "6.5"):
        key = "curves" if f == "6.5" else "S"
        assert [e["name"] for e in reports[f][key]] == ["S0", "S1"]
    assert reports["6.3"]["stability_limit_s"] == pytest.approx(-1 / 30)
    assert reports["6.4"]["crossing_per_s"] == pytest.approx(-30, rel=1e-3)       # 1/h(jω0) = −ω0
    for f in ("8.1", "8.2", "8.3", "8.4"):
        r = reports[f]
        assert r["preset"] == {"8.1": "zn-p", "8.2": "zn-pi", "8.3": "fb-p", "8.4": "fb-pi"}[f]
        assert r["stable"] and len(r["configurations"]) == 2
        assert [c["q_rad"] for c in r["configurations"]] == [[0.0, 0.0], [0.6, 0.0]]
        assert len(r["configurations"][0]["locus"]) == len(r["sweep"])
    # the P figures' sweep ends at kp = ωx: the stability limit (5.7)
    assert abs(reports["8.1"]["configurations"][0]["max_real_part_max_per_s"]) < 1e-3


def test_figures_move_with_the_parameters(reports):
    cfg = make_config(["hydraulics.beta=5e8", "analysis.omega0=12"])
    assert compute("5.3", cfg)["omega_phi_rad_s"] < 0.8 * reports["5.3"]["omega_phi_rad_s"]
    s = {e["name"]: e for e in compute("6.3", cfg)["S"]}
    assert not s["S0"]["stable"] and s["S1"]["stable"]       # c0 = 15/12 > 1; 10/12 < 1


def test_cli_preset_6_is_unstable_and_says_so(tmp_path, capsys):
    png, rep = tmp_path / "f.png", tmp_path / "f.json"
    assert main(["analyze", "8.4", "--preset", "6", "--out", str(png), "--report", str(rep)]) == 0
    data = json.loads(rep.read_text())
    assert data["preset"] == "6" and not data["stable"]
    assert all(c["max_real_part_per_s"] > 0 for c in data["configurations"])
    assert "UNSTABLE" in capsys.readouterr().out
    _png_ok(png)


def test_cli_bad_input_exits_2(capsys):
    assert main(["analyze", "8.1", "--preset", "7"]) == 2
    err = capsys.readouterr().err
    assert "--preset 7" in err and "unknown" in err
    assert main(["analyze", "5.3", "--set", "analysis.servo=5"]) == 2
    with pytest.raises(SystemExit) as e:
        main(["analyze", "9.9"])
    assert e.value.code == 2


def test_command_lists_the_same_figures():
    from trainer.cli import analyze

    assert analyze.FIGURES == FIGURES
