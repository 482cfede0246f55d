"""Motion file version 2 (the trigger ``samples.spray`` and the ``process``) and the CSV ``spray`` column."""
import json

import numpy as np
import pytest

from robot_models.paint import PaintParams
from trainer.errors import MotionFileError
from trainer.files import motion_file as mf
from trainer.files.program import MotionProgram


def painted_program(n=40):
    t = np.arange(n) / 80.0
    pos = np.column_stack([0.1 * t, np.full(n, 0.4), np.full(n, 1.7)])
    spray = (np.arange(n) % 10 < 7).astype(float)
    spray[3] = 0.5
    return MotionProgram(t=t, position=pos, quaternion=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
                         spray=spray, process=PaintParams().process())


def test_trigger_and_process_round_trip_exactly_in_version_2(tmp_path):
    p = painted_program()
    path = tmp_path / "p.motion.json"
    mf.save_program(p, path)
    doc = json.loads(path.read_text())
    assert doc["version"] == 2 and len(doc["samples"]["spray"]) == len(p)
    q = mf.load_program(path)
    assert q.spray.tobytes() == p.spray.tobytes()
    assert q.process == p.process


def test_a_program_without_paint_is_still_written_and_read_as_version_1(tmp_path):
    p = painted_program()
    p.spray, p.process = None, None
    path = tmp_path / "p.motion.json"
    mf.save_program(p, path)
    assert json.loads(path.read_text())["version"] == 1
    assert mf.load_program(path).spray is None


def _doc(tmp_path, edit):
    path = tmp_path / "p.motion.json"
    mf.save_program(painted_program(), path)
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["samples"]["spray"].__setitem__(5, 1.5), r"samples\.spray\[5\]: expected a flow fraction in \[0, 1\]"),
    (lambda d: d["samples"]["spray"].__setitem__(2, "on"), r"samples\.spray\[2\]: expected a number"),
    (lambda d: d["samples"]["spray"].pop(), r"samples\.spray: 39 samples, but samples\.t has 40"),
    (lambda d: d["process"].__setitem__("transfer_efficiency", 2.0), r"process\.transfer_efficiency: must be at most 1"),
    (lambda d: d["process"].__setitem__("flow_m3_s", -1), r"process\.flow_m3_s: must be positive"),
    (lambda d: d.__setitem__("process", [1]), r"process: expected an object"),
    (lambda d: d.__setitem__("version", 1), r"process: unknown key in a version 1 file"),
    (lambda d: (d.__setitem__("version", 1), d.pop("process")), r"samples\.spray: unknown key in a version 1 file"),
])
def test_bad_paint_fields_are_named(tmp_path, edit, message):
    with pytest.raises(MotionFileError, match=message):
        mf.load_program(_doc(tmp_path, edit))


def test_csv_spray_column_round_trips_and_imports(tmp_path):
    p = painted_program()
    path = tmp_path / "p.csv"
    mf.export_csv(p, path)
    text = path.read_text()
    assert text.splitlines()[0] == "t,x,y,z,qx,qy,qz,qw,spray"
    q = mf.import_csv(path)
    assert q.spray.tobytes() == p.spray.tobytes()
    # as another tool prints it: spaces after the commas, few digits, CRLF
    other = "t, x, y, z, qx, qy, qz, qw, spray\r\n" + "".join(
        f"{k / 80:.4f}, 0.1, 0.4, 1.7, 0, 0, 0, 1, {1 if k % 3 else 0}\r\n" for k in range(10))
    (tmp_path / "o.csv").write_text(other)
    r = mf.import_csv(tmp_path / "o.csv")
    assert r.spray.tolist() == [0.0 if k % 3 == 0 else 1.0 for k in range(10)]


def test_csv_without_spray_has_no_trigger_and_a_bad_spray_names_its_line(tmp_path):
    p = painted_program()
    p.spray = None
    mf.export_csv(p, tmp_path / "a.csv")
    assert mf.import_csv(tmp_path / "a.csv").spray is None
    (tmp_path / "b.csv").write_text("t,x,y,z,qx,qy,qz,qw,spray\n0,0,0,0,0,0,0,1,1\n0.1,0,0,0,0,0,0,1,7\n")
    with pytest.raises(MotionFileError, match=r"samples\.spray\[1\].*\(line 3\)"):
        mf.import_csv(tmp_path / "b.csv")
    (tmp_path / "c.csv").write_text("t,x,y,z,qx,qy,qz,qw,spray\n0,0,0,0,0,0,0,1,x\n")
    with pytest.raises(MotionFileError, match=r"line 2 \(sample 0\): column spray: not a number"):
        mf.import_csv(tmp_path / "c.csv")


def test_the_file_checks_every_gun_parameter_the_paint_model_reads():
    from robot_models.paint import PROCESS_FIELDS
    from trainer.files import motion_file

    assert motion_file._PROCESS_NUMBERS == tuple(key for key, _ in PROCESS_FIELDS)
