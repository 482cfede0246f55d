"""Command-line hygiene: help, bad flags and bad overrides exit 2 with one clear line."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from trainer.cli import main
from trainer.config import apply_override, make_config
from trainer.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def run(*args):
    return subprocess.run([sys.executable, "main.py", *args], cwd=ROOT, capture_output=True, text=True)


def test_help_lists_every_subcommand_module():
    import pkgutil

    import trainer.cli as cli

    import argparse
    import importlib

    res = run("--help")
    assert res.returncode == 0
    modules = [m.name for m in pkgutil.iter_modules(cli.__path__) if not m.name.startswith("_")]
    assert len(modules) > 5
    # the subcommands' rows of the listing (a name at the start of its row; not a word of any help)
    listed = {ln.split()[0] for ln in res.stdout.splitlines() if ln.startswith("    ") and ln[4] != " "}
    missing = []
    for m in modules:  # the command each module registers (its name may differ from the module's)
        scratch = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(f"trainer.cli.{m}").register(scratch)
        missing += [f"{m}: {name}" for name in scratch.choices if name not in listed]
        assert scratch.choices, f"{m} registers no command"
    assert not missing, f"subcommands missing from --help: {missing}"


def test_unknown_flag_exits_2_with_a_message():
    res = run("demo", "--no-such-flag")
    assert res.returncode == 2
    assert "--no-such-flag" in res.stderr
    assert "Traceback" not in res.stderr


@pytest.mark.parametrize("assignment,words", [
    ("arm.nope=1", "no parameter 'nope'"),
    ("arm.a2=abc", "bad value"),
    ("nosection.x=1", "no parameter 'nosection'"),
    ("arm=1", "is a section"),
    ("arm.a2", "expected path=value"),
    ("arm.a2=-1", "a2 must be positive"),
])
def test_bad_override_names_the_problem(assignment, words, capsys):
    assert main(["demo", "--duration", "0.01", "--set", assignment]) == 2
    assert words in capsys.readouterr().err


def test_override_changes_the_model():
    cfg = make_config(["arm.a2=0.9", "sim.gravity=false", "arm.theta_min=-1,-1,-1,-1,-1"])
    assert cfg.arm.a2 == 0.9 and cfg.sim.gravity is False and cfg.arm.theta_min == (-1.0,) * 5
    with pytest.raises(ConfigError):
        apply_override(cfg, "sim.dt=nan")


def test_demo_runs_and_writes_a_report(tmp_path):
    rep = tmp_path / "r.json"
    res = run("demo", "--duration", "0.5", "--out", str(tmp_path / "d.motion.json"), "--report", str(rep))
    assert res.returncode == 0, res.stderr
    data = json.loads(rep.read_text())
    assert data["record"]["samples"] == 40 and "playback" in data
    # PyBullet's import-time banner is kept out of stderr (a first matplotlib import on a fresh
    # machine may still say it builds its font cache: not ours to silence)
    assert "pybullet build time" not in res.stderr and "Traceback" not in res.stderr, res.stderr


@pytest.mark.slow
def test_readme_install_and_demo_commands_work_in_a_new_venv(tmp_path):
    # A new virtual environment (reusing the machine's wheels) running the README's first command.
    readme = (ROOT / "README.md").read_text()
    assert "python -m pip install -e . && python main.py demo" in readme
    assert 'python -m pip install -e ".[test]" && python -m pytest' in readme
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = venv / "bin" / "python"
    res = subprocess.run(f'"{py}" -m pip install -q -e . && "{py}" main.py demo --duration 0.5 --out "{tmp_path}/d.motion.json"',
                         shell=True, cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert "home pose" in res.stdout


def test_gui_without_a_display_says_so_and_exits_1():
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    res = subprocess.run([sys.executable, "main.py"], cwd=ROOT, capture_output=True, text=True, env=env, timeout=60)
    assert res.returncode == 1
    assert "no display" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("args, flag", [(["record", "--rate", "0"], "--rate"),
                                        (["record", "--duration", "1", "--fault", "nosuch@1"], "--fault"),
                                        (["record", "--duration", "0.1", "--speed", "0"], "--speed"),
                                        (["step", "--servo", "7"], "--servo")])
def test_engine_errors_speak_the_engines_names_and_the_cli_says_its_flags(args, flag):
    from trainer.engine.faults import parse_fault
    from trainer.errors import ConfigError

    with pytest.raises(ConfigError) as exc:
        parse_fault("nosuch@1")
    assert not str(exc.value).startswith("--") and exc.value.parameter == "fault"
    res = run(*args)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and flag in res.stderr


def test_playback_takes_a_csv_as_another_tool_prints_it(tmp_path):
    csv = tmp_path / "other.csv"
    csv.write_text("t, x, y, z, qx, qy, qz, qw\r\n0.0, 0.0, 0.30, 1.75, 0, 0, 0, 1\r\n"
                   "0.5, 0.05, 0.30, 1.75, 0, 0, 0, 1\r\n1.0, 0.10, 0.30, 1.75, 0, 0, 0, 1\r\n")
    res = run("playback", str(csv))
    assert res.returncode == 0, res.stderr
    assert "of program in" in res.stdout
    missing = run("playback", str(tmp_path / "typo.csv"))
    assert missing.returncode == 2 and "cannot read program" in missing.stderr


def test_no_engine_error_is_written_in_flags():
    """The engine raises in its own names (ConfigError.parameter); only trainer/cli speaks in flags."""
    import re

    engine = [p for p in (ROOT / "trainer").rglob("*.py") if "cli" not in p.relative_to(ROOT / "trainer").parts]
    pattern = re.compile(r"""Error\(f?["']--""")
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in engine for i, line in enumerate(p.read_text().splitlines(), 1)
            if pattern.search(line)]
    assert len(engine) > 50 and not hits, hits
