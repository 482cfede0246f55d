"""The layering ui -> trainer -> robot_models holds (import-linter contracts in pyproject.toml)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_import_linter_contracts_hold():
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.fail("import-linter is part of the test extra; install it with pip install -e '.[test]'")
    res = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def test_engine_runs_with_qt_unimportable(tmp_path):
    # A PySide6 that raises on import: the engine and its CLI must not notice.
    fake = tmp_path / "PySide6"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('Qt is not allowed in the engine')\n")
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{ROOT}")
    code = "import trainer.cli, trainer.engine.sim, trainer.config, robot_models.tr400, robot_models.urdf; " \
           "import trainer.cli as c, pkgutil, importlib; " \
           "[importlib.import_module('trainer.cli.' + m.name) for m in pkgutil.iter_modules(c.__path__)]"
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_no_import_cycle_at_module_level_or_inside_functions():
    """grimp (import-linter's graph) sees every import, in functions too: no module reaches itself."""
    import grimp

    g = grimp.build_graph("trainer", "robot_models")
    cycles = [(m, path) for m in sorted(g.modules) for n in g.find_modules_directly_imported_by(m)
              if (path := g.find_shortest_chain(importer=n, imported=m)) is not None]
    assert not cycles, cycles[:3]
