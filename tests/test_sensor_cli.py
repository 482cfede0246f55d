"""``sensor-table``: prints, writes JSON, follows --set, and exits 2 on a bad --set."""
import json

from trainer.cli import main
from trainer.config import make_config


def test_sensor_table_report(tmp_path, capsys):
    rep = tmp_path / "s.json"
    assert main(["sensor-table", "--report", str(rep)]) == 0
    out = capsys.readouterr().out
    assert "Table A5.2" in out and "Table A5.4" in out and "Newton" in out
    data = json.loads(rep.read_text())
    assert data["table_a5_2"]["max_abs_diff_printed"] <= 0.001
    assert data["table_a5_4"]["x1_0"]["max_abs_diff"] <= 0.02
    assert float(data["inversion"]["newton_max_rel_error"]["2"]) <= 2e-3


def test_set_leakage_moves_the_table(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert main(["sensor-table", "--report", str(a)]) == 0
    assert main(["sensor-table", "--report", str(b), "--set", "sensor.leakage=0.3"]) == 0
    ya = json.loads(a.read_text())["table_a5_2"]["y1_model"]
    yb = json.loads(b.read_text())["table_a5_2"]["y1_model"]
    assert yb[0][7] > ya[0][7] + 0.02
    assert json.loads(b.read_text())["leakage"] == 0.3


def test_bad_set_exits_2(capsys):
    assert main(["sensor-table", "--set", "sensor.leakage=abc"]) == 2
    assert main(["sensor-table", "--set", "sensor.reduction=9.3"]) == 2
    err = capsys.readouterr().err
    assert "sensor.reduction" in err and "Traceback" not in err


def test_config_has_a_sensor_section():
    cfg = make_config(["sensor.misalignment=0.01", "sensor.geometry.a1=0.018"])
    assert cfg.sensor.misalignment == 0.01 and cfg.sensor.geometry.a1 == 0.018
