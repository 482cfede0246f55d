"""``film``: figures and PNG of a program's coat, an executed coat against it, outputs kept safe."""
import json

import numpy as np
import pytest

from trainer.cli import main
from trainer.config import make_config
from trainer.files.motion_file import export_csv, load_program, save_program
from trainer.files.program import MotionProgram
from trainer.paint.coat import film_figures, program_coat
from trainer.paint.report import gun_for
from trainer.playback.frames import frame_from_flag
from trainer.record.operators import make_operator


def _zigzag(tmp_path, name="z.motion.json", rate=40.0):
    op = make_operator("zigzag", 2.0)
    t = np.arange(0.0, op.duration, 1.0 / rate)
    prog = MotionProgram.from_poses(t, np.array([op.pose(x) for x in t]))
    prog.spray = np.array([op.spray(x) for x in t])
    path = tmp_path / name
    save_program(prog, path)
    return path, prog


def test_film_measures_a_coat_and_draws_its_map(tmp_path, capsys):
    path, prog = _zigzag(tmp_path)
    png, rep = tmp_path / "map.png", tmp_path / "f.json"
    assert main(["film", str(path), "--png", str(png), "--report", str(rep)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = json.loads(rep.read_text())
    # the figures of the program's coat with its gun (the film model itself: tests/test_paint.py)
    want = film_figures(program_coat(prog, gun_for(prog, make_config().paint)))
    assert want["film_mean_m"] > 0
    for k in ("film_mean_m", "film_std_m", "film_coverage", "spray_on_s", "deposited_volume_m3"):
        assert r[k] == pytest.approx(want[k], rel=1e-12), k
    assert r["deposited_volume_m3"] == pytest.approx(r["spray_flow_m3_s"] * r["transfer_efficiency"] * r["spray_on_s"],
                                                     rel=0.02)
    assert "film: mean" in capsys.readouterr().out


def test_film_of_an_executed_program_in_a_moved_frame_compares_cell_by_cell(tmp_path):
    path, prog = _zigzag(tmp_path)
    B = frame_from_flag("0.05,0.02,0,0,0,5")
    moved = MotionProgram.from_poses(prog.t, np.einsum("ij,njk->nik", B, prog.poses()))
    moved.spray = prog.spray
    exe = tmp_path / "moved.motion.json"
    save_program(moved, exe)
    rep = tmp_path / "d.json"
    # the samples are in base coordinates; the panel moved with B
    assert main(["film", str(path), "--executed", str(exe), "--frame", "0.05,0.02,0,0,0,5",
                 "--report", str(rep), "--png", str(tmp_path / "d.png")]) == 0
    assert json.loads(rep.read_text())["film_diff_rms_rel"] < 1e-6
    # without --frame the panel stayed put: the moved strokes miss their cells
    assert main(["film", str(path), "--executed", str(exe), "--report", str(rep), "--force"]) == 0
    assert json.loads(rep.read_text())["film_diff_rms_rel"] > 0.1


def test_film_refuses_to_replace_outputs_without_force_and_never_an_input(tmp_path, capsys):
    path, _ = _zigzag(tmp_path)
    png = tmp_path / "map.png"
    png.write_bytes(b"keep")
    assert main(["film", str(path), "--png", str(png)]) == 2
    assert png.read_bytes() == b"keep"
    assert "exists; not overwritten (use --force" in capsys.readouterr().err
    assert main(["film", str(path), "--report", str(path), "--force"]) == 2
    assert load_program(path).spray is not None  # the input untouched
    assert main(["film", str(path), "--png", str(png), "--force"]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_film_of_a_csv_without_trigger_says_the_gun_was_assumed_on(tmp_path, capsys):
    _, prog = _zigzag(tmp_path)
    prog.spray = None
    csv = tmp_path / "z.csv"
    export_csv(prog, csv)
    rep = tmp_path / "f.json"
    assert main(["film", str(csv), "--report", str(rep)]) == 0
    assert json.loads(rep.read_text())["spray_assumed"] is True
    assert "assumed on" in capsys.readouterr().out


def test_film_refuses_a_frame_without_an_executed_program_and_a_bad_frame(tmp_path, capsys):
    path, _ = _zigzag(tmp_path)
    assert main(["film", str(path), "--frame", "0.05,0,0,0,0,5"]) == 2
    assert "--frame: only with --executed" in capsys.readouterr().err
    # the flags are checked before any file is read or coat computed
    assert main(["film", str(tmp_path / "not_yet.motion.json"), "--frame", "0.05,0,0,0,0,5"]) == 2
    assert "--frame: only with --executed" in capsys.readouterr().err
    assert main(["film", str(path), "--executed", str(path), "--frame", "0.05,0,0"]) == 2
    assert "--frame" in capsys.readouterr().err


def test_film_names_a_missing_file(tmp_path, capsys):
    assert main(["film", str(tmp_path / "nope.motion.json")]) == 2
    assert "nope.motion.json" in capsys.readouterr().err
