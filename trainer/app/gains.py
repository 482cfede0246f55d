"""The gain editor's side of the engine: a preset's editable gains, and edited gains applied to
a session's controller through ``ServoController.set_gains`` (``trainer.engine.control``)."""
from __future__ import annotations

import dataclasses
import math

from trainer.config import Config
from trainer.errors import ConfigError

#: The editable gains of each controller kind (``trainer.engine.control.ServoGains``), with units.
GAIN_FIELDS = {
    "table": (("cp", "1/rad"), ("cd", "1/rad"), ("ct", "1/Pa"), ("ci", "1/rad")),
    "scaled": (("kp", "1/s"), ("Ti", "s")),
    "fb": (("kp", "1/s"), ("Ti", "s"), ("g_tau", "1/(N m)"), ("g_v", "s/rad")),
}


def preset_gain_table(cfg: Config, preset: str) -> list[dict]:
    """The five servos' editable gains of ``preset`` for the configuration's models.

    One dict per servo: ``kind`` and the fields of :data:`GAIN_FIELDS` (Ti = inf for P).
    """
    from trainer.engine.control import preset_gains

    rows = []
    for g in preset_gains(str(preset), cfg.hydraulics, cfg.arm):
        row = {"kind": g.kind}
        for name, _unit in GAIN_FIELDS[g.kind]:
            row[name] = float(getattr(g, name))
        rows.append(row)
    return rows


def apply_gains(session, gains) -> None:
    """Edited gains onto a session's controller: ``gains`` is a list of 5 dicts (see
    :func:`preset_gain_table`) or a dict ``{servo index: {field: value}}``."""
    items = enumerate(gains) if isinstance(gains, (list, tuple)) else gains.items()
    ctrl = session.ctrl
    for j, changes in items:
        g = ctrl.gains[int(j)]
        allowed = {n for n, _ in GAIN_FIELDS[g.kind]}
        upd = {}
        for k, v in changes.items():
            if k == "kind":
                continue
            if k not in allowed:
                raise ConfigError(f"servo {int(j) + 1}: gain {k!r} does not apply to a {g.kind!r} controller")
            v = float(v)
            if not (v >= 0) or (k != "Ti" and not math.isfinite(v)) or (k == "Ti" and v <= 0):
                raise ConfigError(f"servo {int(j) + 1}: gain {k} = {v:g} must be non-negative and finite "
                                  f"(Ti positive, inf for P)")
            upd[k] = v
        ctrl.set_gains(int(j), dataclasses.replace(g, **upd))
