"""toppra is imported without matplotlib.pyplot (trainer/playback/toppra_import.py)."""
from __future__ import annotations

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CHECK = """
import sys
import trainer.playback
assert "matplotlib.pyplot" not in sys.modules, "pyplot was imported"
import toppra.algorithm.algorithm as alg
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
assert type(plt).__name__ == "module" and plt.__name__ == "matplotlib.pyplot"
assert alg.plt.figure is plt.figure  # toppra's own plotting still reaches the real pyplot
print("ok")
"""


def test_playback_imports_toppra_without_pyplot_and_pyplot_still_works_after():
    out = subprocess.run([sys.executable, "-c", CHECK], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
