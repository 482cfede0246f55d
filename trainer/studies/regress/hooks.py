"""Hooks the application fills in: the engine never imports ``ui``, but ``main.py`` may hand it
a GUI runner for ``regress --gui-offscreen``.

``register_gui_runner(fn)``: ``fn(scenarios, out_dir, overrides=(), seed=None, reports=None)
-> list[str]`` runs each scenario through the application's window offscreen (``reports``: the
headless reports by scenario name, to compare with) and returns the PNG paths.
"""
from __future__ import annotations

_GUI_RUNNER = None


def register_gui_runner(fn) -> None:
    global _GUI_RUNNER
    _GUI_RUNNER = fn


def gui_runner():
    """The registered GUI runner, or None (the engine alone, without the application)."""
    return _GUI_RUNNER
