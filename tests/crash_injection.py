"""Crashes injected into scenario runs, for the tests of the executors: a worker killed by a
signal, a run that raises. The shipped scenario schema has no such field (a scenario file with
one is an unknown-field error); the tests hand :func:`crashing_execute` to the executors in
place of :func:`trainer.studies.regress.runner.execute`, and it crashes the runs named here.

Named at module level so that every worker sees the same table: forked ones copy it, spawned
ones (Dask) import this module by name.
"""
from __future__ import annotations

import os
import signal

from trainer.studies.regress.runner import execute

#: scenario name -> what its run does instead of running
CRASHES = {"b-killed": "sigkill", "p1-killed": "sigkill", "d-rec": "raise", "b-raises": "raise"}


def crashing_execute(payload: dict) -> dict:
    """:func:`execute`, except for the scenarios of :data:`CRASHES`."""
    name = payload["spec"].get("name")
    crash = CRASHES.get(name)
    if crash == "sigkill":
        os.kill(os.getpid(), signal.SIGKILL)
    if crash == "raise":
        raise RuntimeError(f"scenario {name!r}: deliberate crash for the tests")
    return execute(payload)
