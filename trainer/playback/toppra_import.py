"""Import toppra without importing ``matplotlib.pyplot`` (≈ 0.4 s) on the way.

toppra's ``algorithm`` and ``parametrizer`` modules import pyplot at the top, for their plotting
helpers only; the engine never calls those. While toppra is imported, ``matplotlib.pyplot``
stands in ``sys.modules`` as a lazy module that imports the real pyplot the first time one of its
attributes is used; afterwards the stand-in is taken out again, so that any later
``import matplotlib.pyplot`` (the analysis figures, ``--plot``) gets the real module as usual.
Importing this module does it; ``trainer.playback`` imports it before anything else.
"""
from __future__ import annotations

import importlib
import sys
import types


class _LazyPyplot(types.ModuleType):
    """``matplotlib.pyplot``, imported at the first attribute asked of it."""

    def __getattr__(self, name):
        real = sys.modules.get("matplotlib.pyplot")
        if real is None or real is self:
            sys.modules.pop("matplotlib.pyplot", None)
            real = importlib.import_module("matplotlib.pyplot")
        return getattr(real, name)


def import_toppra():
    """The ``toppra`` module, imported (if it was not yet) with pyplot deferred."""
    if "toppra" in sys.modules:
        return sys.modules["toppra"]
    stand_in = None
    if "matplotlib.pyplot" not in sys.modules:
        stand_in = sys.modules["matplotlib.pyplot"] = _LazyPyplot("matplotlib.pyplot")
    try:
        import toppra
        import toppra.algorithm  # noqa: F401  (the other module that asks for pyplot)
    finally:
        if stand_in is not None and sys.modules.get("matplotlib.pyplot") is stand_in:
            del sys.modules["matplotlib.pyplot"]
    return toppra


import_toppra()
