"""Section 6.3's figures as rows of the ``reproduce`` table (registered on import, once).

From the state-space model (6.33), (6.34) of :mod:`.coordination` with the printed S0 (6.38)
and S1 (6.37): the low-frequency slopes N'ii = lim N_ii(s)/s (s) and the steady velocities
v = E1/|N'11| (m/s), w = E2/|N'22| (rad/s) the sensor's ranges allow. Importing
:mod:`trainer.studies.analysis.reproduce_rows` adds them through
:func:`trainer.studies.reproduce.register_rows`; the ``reproduce`` command does.
"""
from __future__ import annotations

from trainer.studies.reproduce import ROWS, Row, register_rows
from trainer.studies.analysis import coordination as co


def _limits(ctx, which: str) -> dict:
    cache = ctx.__dict__.setdefault("_section_6_3", {})
    if which not in cache:
        p = ctx.cfg.analysis
        cache[which] = co.steady_limits(co.example_matrices(p)[which], p)
    return cache[which]


EQ = "(6.33)-(6.38), Sec. 6.3"
ROWS_6_3 = [
    Row("S0.v", EQ, 0.15, "model", lambda c: _limits(c, "S0")["v"]),
    Row("S0.w", EQ, 4.5, "model", lambda c: _limits(c, "S0")["w"]),
    Row("S1.v", EQ, 1.60, "model", lambda c: _limits(c, "S1")["v"]),
    Row("S1.w", EQ, 1.5, "model", lambda c: _limits(c, "S1")["w"]),
    Row("S0.N11", EQ, 1 / 15, "model", lambda c: abs(_limits(c, "S0")["slopes_s"][0, 0])),
    Row("S1.N11", EQ, 1 / 160, "model", lambda c: abs(_limits(c, "S1")["slopes_s"][0, 0])),
    Row("S1.N22", EQ, 1 / 5, "model", lambda c: abs(_limits(c, "S1")["slopes_s"][1, 1])),
]

if not any(r.name == "S0.v" for r in ROWS):
    register_rows(ROWS_6_3)
