"""Named parameter sets: ``--params printed`` (the dissertation's constants, the default) or
``--params identified`` (fitted to the experiments of Appendix A4 by :mod:`trainer.studies.identify`).

A set is a JSON file beside this module, ``NAME.json``, holding ``overrides``: ``path=value``
assignments (the ``--set`` syntax) applied to the default :class:`trainer.config.Config` before a
command's own ``--set``. Each override carries the seed statement that justifies it
(``justification``). The printed set has none: the dataclass defaults *are* the printed constants.
"""
from __future__ import annotations

import json
import os

from trainer.errors import ConfigError

HERE = os.path.dirname(os.path.abspath(__file__))
NAMES = ("printed", "identified")


def path_of(name: str) -> str:
    """The JSON file of parameter set ``name``."""
    return os.path.join(HERE, f"{name}.json")


def load(name: str) -> dict:
    """The parameter set ``name`` as a dict (``overrides``: list of ``{"set", "justification"}``)."""
    if name not in NAMES:
        raise ConfigError(f"params {name}: unknown parameter set (known: {', '.join(NAMES)})", parameter="params")
    try:
        with open(path_of(name), encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"params {name}: cannot read {path_of(name)}: {exc}", parameter="params") from None
    if not isinstance(data.get("overrides"), list):
        raise ConfigError(f"params {name}: {path_of(name)} has no 'overrides' list", parameter="params")
    return data


def overrides(name: str | None) -> list[str]:
    """The ``path=value`` assignments of parameter set ``name`` (none for ``printed`` or None)."""
    if name in (None, "printed"):
        return []
    return [str(o["set"]) for o in load(name)["overrides"]]
