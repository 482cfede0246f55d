"""CLI fuzz: hypothesis-generated argument lists over every subcommand — flags, hostile numbers,
paths to hostile files, outputs onto inputs and onto each other, with and without --force.

For every case: no traceback, no internal error, never exit 1, every refusal one line on
stderr, no temporary file left, and no input file changed (no existing file at all without
--force). The default run keeps a few hundred cases; ``FUZZ_FULL=1`` runs 10 000 (slow).

Commands whose valid runs take seconds (analyze, reproduce, sensor-table, sweep, sweep-speed,
regress) are always given one hostile element, so that they test their refusals; record, step,
demo, playback and recover run for real with tiny durations as often as the draw allows.
"""
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from trainer.cli import main
from trainer.files.journal import JournalWriter
from trainer.files.motion_file import dumps_program, export_csv, load_program
from trainer.record.operators import make_operator
from trainer.record.run import record_run
from trainer.config import make_config

FULL = os.environ.get("FUZZ_FULL") == "1"
N_CASES = 10_000 if FULL else int(os.environ.get("FUZZ_CASES", "200"))

INPUTS = ["prog.motion.json", "op.csv", "notes.txt", "garbage.motion.json", "rec.motion.json.journal",
          "sc.json", "missing.motion.json", "sub", "", "sub/../prog.motion.json", "link.motion.json"]
OUTPUTS = INPUTS + ["new.json", "new.motion.json", "nofolder/x.json", "out.png", "sub/new.png", "."]
NUMBERS = ["0", "-1", "nan", "inf", "1e308", "-1e-300", "0.02", "abc", "", " 3", "1e-9", "2"]
SETS = ["hydraulics.beta=5e8", "hydraulics.beta=1e308", "sim.dt=0", "sim.seed=-1", "arm.home=3,3,3,3,3",
        "nope.x=1", "sensor.leakage=abc", "control.preset=1", "sim.dt=nan", "arm.a2=-1", "sim.dt=1e-9",
        "sim.control_period=0.0047", "sensor.noise_std=0"]
FAULTS = ["sensor-dropout@0.01", "valve-stuck@0.01:servo=2", "pressure-sensor-bias@0:servo=2,bias=nan",
          "supply-loss@-1", "nope@1", "marker-jump@x", "valve-stuck@0:servo=9"]
PRESETS = ["1", "fb-pi", "zn-p", "9", ""]
HEAVY = {"analyze", "reproduce", "sensor-table", "sweep", "sweep-speed", "regress", "identify"}


_SEED: dict = {}


def seed_files() -> dict:
    """Bytes of the files every case starts from (made once)."""
    if _SEED:
        return _SEED
    res = record_run(make_config(), make_operator("hold"), duration=0.15)
    prog = res.program
    tmp = Path(tempfile.mkdtemp())
    try:
        export_csv(prog, tmp / "op.csv")
        w = JournalWriter(tmp / "rec.motion.json", {"sample_rate_hz": 80.0}, background=False)
        for k in range(len(prog)):
            w.append(prog.t[k], prog.position[k], prog.quaternion[k])
        w.close(final=False)
        files = {"prog.motion.json": dumps_program(prog).encode(), "op.csv": (tmp / "op.csv").read_bytes(),
                 "rec.motion.json.journal": (tmp / "rec.motion.json.journal").read_bytes()}
    finally:
        shutil.rmtree(tmp)
    files["notes.txt"] = b"my own notes\n"
    files["garbage.motion.json"] = b"\x00\xff{not json"
    files["sc.json"] = b'{"name": "s", "mode": "step", "duration": 0.02}\n'
    _SEED.update(files)
    return files


def _opt(flag, values):
    return st.tuples(st.just(flag), st.sampled_from(values))


def _flag(flag):
    return st.just((flag,))


def _num(flag, valid):
    return st.tuples(st.just(flag), st.sampled_from(valid + NUMBERS))


COMMON = [st.tuples(st.just("--set"), st.sampled_from(SETS)), _opt("--report", OUTPUTS), _flag("--force"),
          _opt("--seed", ["0", "-1", "x", "3"])]
COMMANDS = {
    "record": [_opt("--operator", ["hold", "zigzag", "nope"] + INPUTS), _num("--speed", ["1"]),
               _opt("--preset", PRESETS), _opt("--mode", ["assisted", "hand-operated", "x"]),
               _num("--rate", ["80", "200"]), _opt("--fault", FAULTS), _opt("--out", OUTPUTS)],
    "playback": [_opt("--frame", ["0,0,0,0,0,0", "0.01,0,0,0,5,0", "1,2", "nan,0,0,0,0,0", "abc"]),
                 _opt("--tool", INPUTS + ["0,0,0.1", "x"]), _opt("--timing", ["optimal", "recorded", "scaled", "x"]),
                 _num("--velocity-scale", ["0.5"]), _num("--time-factor", ["1", "2"]), _opt("--preset", PRESETS),
                 _opt("--fault", FAULTS), _opt("--out", OUTPUTS)],
    "recover": [_opt("--out", OUTPUTS), _flag("--keep-journal"), _flag("--allow-gaps"), _flag("--force")],
    "step": [_num("--servo", ["3", "9"]), _num("--size-mm", ["5"]), _opt("--preset", PRESETS),
             _opt("--plot", OUTPUTS)],
    "demo": [_opt("--out", OUTPUTS), _opt("--out-dir", OUTPUTS + ["newdir"])],
    "analyze": [_opt("--out", OUTPUTS), _opt("--preset", PRESETS)],
    "reproduce": [],
    "identify": [_opt("--out", OUTPUTS), _num("--maxfev", ["1"])],
    "export": [_opt("--format", ["ros2-bag", "joint-trajectory-yaml", "csv-joints", "x"]), _opt("--out", OUTPUTS),
               _opt("--timing", ["optimal", "recorded", "x"])],
    "import": [_opt("--topic", ["/tr400/joint_trajectory", "/nope"]), _opt("--out", OUTPUTS)],
    "urdf": [_opt("--out", OUTPUTS), _opt("--scene", OUTPUTS)],
    "mcap-info": [_flag("--json")],
    "completion": [],
    "film": [_opt("--executed", INPUTS), _opt("--frame", ["0,0,0,0,0,0", "abc", "nan,0,0,0,0,0"]), _opt("--png", OUTPUTS)],
    "sensor-table": [],
    "sweep-speed": [_opt("--operator", ["line", "nope"] + INPUTS), _num("--tol", ["0.5"]), _opt("--preset", PRESETS)],
    "sweep": [_opt("--grid", ["duration=0.02", "hydraulics.beta=5e8,1e9", "x=1", "nope"]),
              _opt("--scenario", INPUTS), _opt("--out", OUTPUTS), _opt("--plot", OUTPUTS),
              _opt("--range", ["hydraulics.beta=1:2", "x"]), _flag("--force")],
    "regress": [_opt("--junit", OUTPUTS), _opt("--json", OUTPUTS), _opt("--out-dir", OUTPUTS),
                _opt("--only", ["s", "x"]), _opt("--tag", ["fast", "x"])],
}
POSITIONAL = {"playback": INPUTS, "recover": INPUTS, "export": INPUTS, "import": INPUTS, "mcap-info": INPUTS, "film": INPUTS, "analyze": ["5.3", "8.4", "9.9", ""], "regress": INPUTS,
              "completion": ["bash", "zsh", "fish", ""]}
DURATION = {"record", "step", "demo", "sweep-speed", "sweep"}
# what a command reads: positional and these flags
INPUT_FLAGS = {"--operator", "--tool", "--scenario", "--executed"}


@st.composite
def invocations(draw):
    cmd = draw(st.sampled_from(sorted(COMMANDS)))
    argv = [cmd]
    if cmd in POSITIONAL:
        argv.append(draw(st.sampled_from(POSITIONAL[cmd])))
    if cmd in DURATION:  # tiny when valid: real runs stay short
        argv += ["--duration", draw(st.sampled_from(["0.02", "0.03"] + NUMBERS))]
    if cmd == "demo":
        argv.append("--no-playback")
    for part in draw(st.lists(st.one_of(COMMANDS[cmd] + COMMON), max_size=5)):
        argv += list(part)
    if cmd in HEAVY and not _hostile(argv):
        argv = [a for a in argv if a != "--force"] + ["--report" if cmd != "regress" else "--json", "notes.txt"]
    return argv


def _hostile(argv) -> bool:
    """True if argv surely fails before any work (an existing output without --force)."""
    outs = {"--report", "--out", "--plot", "--json", "--junit"}
    last = {a: b for a, b in zip(argv, argv[1:]) if a in outs}  # argparse: the last one counts
    return "--force" not in argv and any(b in ("notes.txt", "prog.motion.json") for b in last.values())


def _inputs_of(argv) -> set:
    named = {b for a, b in zip(argv, argv[1:]) if a in INPUT_FLAGS}
    if argv[0] in ("playback", "recover", "regress") and len(argv) > 1:
        named.add(argv[1])
    return {os.path.normpath(p) for p in named if p and p.strip()}


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@settings(max_examples=N_CASES, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(argv=invocations())
def test_cli_never_crashes_nor_changes_an_input(argv):
    folder = Path(tempfile.mkdtemp(prefix="tr400fuzz"))
    cwd = os.getcwd()
    try:
        for name, data in seed_files().items():
            (folder / name).write_bytes(data)
        (folder / "sub").mkdir()
        os.symlink("prog.motion.json", folder / "link.motion.json")
        before = _snapshot(folder)
        os.chdir(folder)
        import contextlib
        import io

        out, err = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse
                code = exc.code
        wall = time.perf_counter() - t0
        os.chdir(cwd)
        event(f"{argv[0]} exit {code}")
        err = err.getvalue()
        assert "Traceback" not in err and "internal error" not in err, (argv, err)
        assert code in (0, 2, 3, 4, 5), (argv, code, err)
        if code in (2, 3) and not err.startswith("usage"):
            lines = [ln for ln in err.strip().splitlines() if not ln.startswith("(see ")]
            assert len(lines) == 1, (argv, err)
        after = _snapshot(folder)
        assert not [p for p in after if ".tr400-" in p and p.endswith(".tmp")], (argv, sorted(after))
        inputs = _inputs_of(argv)
        if inputs & {"link.motion.json", "prog.motion.json"}:
            inputs |= {"link.motion.json", "prog.motion.json"}  # one file, two names
        for name, data in before.items():
            if argv[0] == "recover" and code == 0 and os.path.normpath(argv[1]) == name:
                continue  # recover removes the journal it saved (its job)
            if name in inputs or "--force" not in argv:
                assert after.get(name) == data, (argv, name, code, err)
        if argv[0] in HEAVY:
            assert wall < 30, (argv, wall)  # refused before any work
        writes_programs = argv[0] in ("record", "playback", "recover", "import", "demo")  # urdf, export: not programs
        programs = {os.path.normpath(b) for a, b in zip(argv, argv[1:]) if a == "--out" and writes_programs}
        for name in after:
            written = name in programs or name.startswith("demo-")
            if written and name.endswith(".motion.json") and name not in before and code in (0, 4, 5):
                load_program(folder / name)  # a program written loads
    finally:
        os.chdir(cwd)
        shutil.rmtree(folder, ignore_errors=True)


def test_fuzz_draws_cover_every_command():
    """The strategy reaches every subcommand (so the property above is about all of them)."""
    from trainer.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    mine = set(sub.choices)
    assert mine <= set(COMMANDS), mine - set(COMMANDS)
    assert np.all([c in COMMANDS for c in HEAVY])
