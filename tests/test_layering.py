"""The layering ui -> trainer -> robot_models holds (import-linter contracts in pyproject.toml), and
every function of the three reads in one screen."""
import ast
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


#: lines from ``def`` to a function's last line that still read in one screen
MAX_FUNCTION_LINES = 60


def _functions(tree: ast.AST, prefix: str = ""):
    """(qualified name, node) of every function in ``tree``, methods and nested ones too."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield prefix + node.name, node
            yield from _functions(node, f"{prefix}{node.name}.")
        elif isinstance(node, ast.ClassDef):
            yield from _functions(node, f"{prefix}{node.name}.")
        else:
            yield from _functions(node, prefix)


def function_lengths(root=ROOT, packages=("trainer", "ui", "robot_models")) -> list[tuple[str, str, int, int]]:
    """(path, qualified name, line of ``def``, lines from ``def`` to the last line) of every
    function under ``root``/``packages``."""
    found = []
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
            rel = path.relative_to(root).as_posix()
            found += [(rel, name, node.lineno, node.end_lineno - node.lineno + 1) for name, node in _functions(tree)]
    return found


def too_long(lengths: list, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """``path:line name (N lines)`` of every function over ``limit`` lines."""
    return [f"{path}:{line} {name} ({n} lines)" for path, name, line, n in lengths if n > limit]


def test_every_function_reads_in_one_screen():
    long = too_long(function_lengths())
    assert not long, (f"over {MAX_FUNCTION_LINES} lines (split them at the seams they have):\n"
                      + "\n".join(long))


def test_the_length_check_names_the_function_one_line_too_long(tmp_path):
    def body(indent):
        return "".join(f"{indent}x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES - 1))

    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "m.py").write_text(f"def fits():\n{body('    ')}\n\nclass C:\n    @property\n"
                                           f"    def too_long(self):\n{body(' ' * 8)}        pass\n", encoding="utf-8")
    n = MAX_FUNCTION_LINES
    assert too_long(function_lengths(tmp_path, ("pkg",))) == [f"pkg/m.py:{n + 5} C.too_long ({n + 1} lines)"]
