"""The output policy: no command replaces an existing file without --force, nor ever one of its
inputs or another of its outputs; every refusal is exit 2 with one line naming the file, before
any work starts, and leaves every file byte for byte as it was."""
import os
from pathlib import Path

import numpy as np
import pytest

from trainer.cli import main
from trainer.files.motion_file import save_program
from trainer.files.outputs import OutputError, check_outputs
from trainer.files.program import MotionProgram


def _program(n=40):
    t = np.arange(n) / 80.0
    pos = np.column_stack([0.05 * np.sin(t), np.zeros(n), np.full(n, 1.2)])
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    return MotionProgram(t=t, position=pos, quaternion=q)


@pytest.fixture
def files(tmp_path, monkeypatch):
    """A folder with a program, an operator CSV, a note, a scenario and a journal-like file."""
    monkeypatch.chdir(tmp_path)
    save_program(_program(), tmp_path / "a.motion.json")
    (tmp_path / "op.csv").write_text("t,x,y,z\n0,0,0,1.2\n1,0.01,0,1.2\n")
    (tmp_path / "notes.txt").write_text("my own notes\n")
    (tmp_path / "sc.json").write_text('{"name": "s", "mode": "step", "duration": 0.05}\n')
    (tmp_path / "demo.motion.json").write_text("a user's file called demo.motion.json\n")
    return tmp_path


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def refused(capsys, folder, argv, *words):
    before = _snapshot(folder)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (argv, code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert _snapshot(folder) == before, f"{argv} changed a file"
    return lines[0]


@pytest.mark.parametrize("argv,words", [
    # an existing file, any file, without --force
    (["record", "--out", "notes.txt"], ["--out notes.txt", "exists", "--force"]),
    (["record", "--out", "a.motion.json"], ["--out a.motion.json", "exists"]),
    (["recover", "x.journal", "--out", "notes.txt"], ["notes.txt", "exists"]),
    (["step", "--report", "notes.txt"], ["--report notes.txt", "exists"]),
    (["analyze", "5.3", "--out", "a.png", "--report", "notes.txt"], ["--report notes.txt", "exists"]),
    (["sensor-table", "--report", "notes.txt"], ["--report notes.txt", "exists"]),
    (["reproduce", "--report", "notes.txt"], ["--report notes.txt", "exists"]),
    (["sweep-speed", "--report", "notes.txt"], ["--report notes.txt", "exists"]),
    (["regress", "sc.json", "--json", "notes.txt"], ["--json notes.txt", "exists"]),
    (["regress", "sc.json", "--junit", "notes.txt"], ["--junit notes.txt", "exists"]),
    (["demo", "--out", "demo.motion.json"], ["demo.motion.json", "exists"]),
    # an output onto an input, even with --force
    (["playback", "a.motion.json", "--out", "a.motion.json", "--force"], ["a.motion.json", "program", "input"]),
    (["playback", "a.motion.json", "--report", "a.motion.json", "--force"], ["--report a.motion.json", "program"]),
    (["playback", "a.motion.json", "--tool", "notes.txt", "--out", "notes.txt", "--force"], ["tool file"]),
    (["record", "--operator", "op.csv", "--out", "op.csv", "--force"], ["--out op.csv", "operator file"]),
    (["record", "--operator", "op.csv", "--report", "op.csv", "--force"], ["--report op.csv", "operator file"]),
    (["recover", "notes.txt", "--out", "notes.txt", "--force"], ["--out notes.txt", "journal"]),
    (["regress", "sc.json", "--json", "sc.json", "--force"], ["--json sc.json", "scenario file"]),
    (["sweep", "--scenario", "sc.json", "--grid", "duration=0.1", "--plot", "sc.json", "--force"], ["scenario"]),
    # an output onto another output, even with --force
    (["record", "--out", "b.motion.json", "--report", "b.motion.json"], ["--report b.motion.json", "also --out"]),
    (["record", "--out", "n.motion.json", "--report", "n.motion.json.journal"], ["journal"]),
    (["step", "--plot", "s.png", "--report", "s.png"], ["also --plot"]),
    (["regress", "sc.json", "--json", "r.xml", "--junit", "r.xml"], ["also --junit"]),
    # names that cannot be written
    (["record", "--out", ""], ["--out ''", "empty"]),
    (["step", "--report", ""], ["--report ''", "empty"]),
    (["record", "--out", "nofolder/x.motion.json"], ["folder nofolder does not exist"]),
    (["record", "--out", "."], ["is a folder"]),
    (["step", "--plot", "x.json"], ["--plot x.json", "not an image"]),
    (["analyze", "5.3", "--out", "x.json"], ["--out x.json", "not an image"]),
    (["demo", "--out-dir", "notes.txt"], ["--out-dir notes.txt", "not a folder"]),
    (["demo", "--out", "x.motion.json", "--out-dir", "d"], ["one of them"]),
])
def test_refused_before_any_work_and_nothing_changes(files, capsys, argv, words):
    refused(capsys, files, argv, *words)


def test_links_to_an_input_are_the_input(files, capsys):
    os.symlink("a.motion.json", files / "sym.motion.json")
    os.link(files / "a.motion.json", files / "hard.motion.json")
    for link in ("sym.motion.json", "hard.motion.json", "./sub/../a.motion.json"):
        (files / "sub").mkdir(exist_ok=True)
        refused(capsys, files, ["playback", "a.motion.json", "--out", link, "--force"], "program")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused_before_the_run(files, capsys):
    ro = files / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        refused(capsys, files, ["record", "--out", "ro/x.motion.json"], "not writable")
    finally:
        ro.chmod(0o700)


def test_force_replaces_an_existing_file_that_is_no_input(files, capsys):
    assert main(["step", "--duration", "0.05", "--report", "notes.txt", "--force"]) == 0
    assert (files / "notes.txt").read_text().startswith("{")


def test_demo_writes_into_a_fresh_folder_of_its_own(files, capsys):
    before = _snapshot(files)
    assert main(["demo", "--duration", "0.2", "--no-playback"]) == 0
    out = capsys.readouterr().out
    assert "demo-1/demo.motion.json" in out
    after = _snapshot(files)
    assert {k: v for k, v in after.items() if k in before} == before  # the user's demo.motion.json untouched
    assert set(after) - set(before) == {"demo-1/demo.motion.json"}
    refused(capsys, files, ["demo", "--out-dir", "demo-1"], "--out-dir", "exists")


def test_policy_helper_on_its_own(tmp_path):
    a = tmp_path / "a"
    a.write_text("x")
    check_outputs([("--out", tmp_path / "new")], [("program", a)])
    check_outputs([("--out", a)], [], force=True)
    check_outputs([("--out", None)], [("program", None)])
    with pytest.raises(OutputError, match="is the program"):
        check_outputs([("--out", a)], [("program", a)], force=True)
    with pytest.raises(OutputError, match="also --out"):
        check_outputs([("--out", tmp_path / "n"), ("--report", tmp_path / "n")], force=True)


def test_a_save_that_would_not_load_replaces_nothing(tmp_path, monkeypatch):
    """The loader reads the temporary file back before the rename: a file over the loader's limit
    (here made small) is refused and the good file it would have replaced stays as it was."""
    from trainer.errors import MotionFileError
    from trainer.files import motion_file as mf

    good = tmp_path / "good.motion.json"
    save_program(_program(10), good)
    before = good.read_bytes()
    monkeypatch.setattr(mf, "MAX_FILE_BYTES", len(before) + 100)
    with pytest.raises(MotionFileError, match="not saved"):
        save_program(_program(400), good)
    assert good.read_bytes() == before and os.listdir(tmp_path) == ["good.motion.json"]
    assert mf.max_recording_samples() * mf.MAX_SAMPLE_BYTES <= mf.MAX_FILE_BYTES // 2
