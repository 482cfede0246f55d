"""Execution backends: every run goes through a ``concurrent.futures.Executor``.

- :class:`ProcessBackend` (default, ``--jobs N``): a local
  :class:`concurrent.futures.ProcessPoolExecutor` (fork on Linux, so the engine's imports
  are paid once, in the parent).
- :class:`DaskBackend` (``--scheduler tcp://host:port`` or ``--scheduler local``): a Dask
  distributed ``Client``; its ``get_executor(pure=False)`` is a ``concurrent.futures``
  executor too, so :func:`run_all` is the same code path for both. ``local`` starts a
  ``LocalCluster`` of ``jobs`` single-threaded worker processes. The workers of a remote
  scheduler must have this project installed (``pip install -e .``).

:func:`run_all` submits every payload, collects the answers in submission order and never
loses a run: an exception from the executor becomes a ``failed`` answer; a worker process
that dies (SIGKILL, a segfault) breaks a process pool — the runs it took down are retried
once, each alone in a fresh one-worker pool, so the run that kills its worker is the one
reported (``"worker process died"``) and the others finish. Dask retries a task whose
worker died by itself (``distributed.scheduler.allowed-failures``; a LocalCluster here
allows 1 retry) and then raises ``KilledWorker``, reported the same way.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys
import time
from concurrent.futures.process import BrokenProcessPool

from trainer.errors import ConfigError

#: Retries of a task whose worker died, for the Dask LocalCluster we start (1 = retry once).
DASK_ALLOWED_FAILURES = 1


#: What a worker needs to run any scenario; imported before workers fork, so they start warm.
ENGINE_MODULES = ("trainer.studies.regress.runner", "trainer.record.run", "trainer.playback.run", "trainer.playback",
                  "trainer.studies.step", "trainer.files.motion_file", "trainer.engine.faults")


def _preload() -> None:
    """Import the engine in the parent before forking, so workers start warm; with compiled
    kernels on (:mod:`robot_models._jit`), also load them (a 20 ms record run), which forked workers
    then share instead of each loading them at its first run."""
    import importlib

    for m in ENGINE_MODULES:
        importlib.import_module(m)
    from trainer.record.warmup import warm_up

    warm_up()


class ProcessBackend:
    """A local process pool of ``jobs`` workers."""

    def __init__(self, jobs: int = 1):
        if jobs < 1:
            raise ConfigError(f"jobs must be at least 1, got {jobs}", parameter="jobs")
        self.jobs = int(jobs)
        self.name = f"process pool ({self.jobs} job{'s' if self.jobs > 1 else ''})"
        self._ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")

    def __enter__(self):
        _preload()
        return self

    def __exit__(self, *exc):
        return False

    def executor(self, workers: int | None = None) -> cf.Executor:
        return cf.ProcessPoolExecutor(max_workers=workers or self.jobs, mp_context=self._ctx)

    def describe(self) -> dict:
        return {"backend": "process", "name": self.name, "jobs": self.jobs}


class DaskBackend:
    """A Dask distributed client: ``scheduler`` is ``tcp://host:port`` or ``local``."""

    def __init__(self, scheduler: str, jobs: int = 2):
        if scheduler != "local" and "://" not in scheduler:
            raise ConfigError(f"scheduler {scheduler!r}: expected tcp://host:port or 'local'", parameter="scheduler")
        if jobs < 1:
            raise ConfigError(f"jobs must be at least 1, got {jobs}", parameter="jobs")
        self.scheduler = scheduler
        self.jobs = int(jobs)
        self.name = f"dask ({'LocalCluster, ' + str(self.jobs) + ' workers' if scheduler == 'local' else scheduler})"
        self.cluster = None
        self.client = None
        self._cfg = None

    def __enter__(self):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - dask is a dependency
            raise ConfigError(f"scheduler needs dask distributed: pip install 'dask[distributed]' ({exc})",
                              parameter="scheduler") from None
        try:
            if self.scheduler == "local":
                # Workers fork from a forkserver that has imported the engine once (fast start and
                # restart after a worker died); one task at a time per single-threaded worker, so a
                # dying worker takes down (and makes suspicious) only the task that killed it.
                multiprocessing.get_context("forkserver").set_forkserver_preload(list(ENGINE_MODULES))
                self._cfg = dask.config.set({"distributed.scheduler.allowed-failures": DASK_ALLOWED_FAILURES,
                                             "distributed.scheduler.worker-saturation": 1.0,
                                             "distributed.worker.multiprocessing-method": "forkserver"})
                self._cfg.__enter__()
                self.cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                            dashboard_address=None, silence_logs=50)
                self.client = Client(self.cluster)
            else:
                self.client = Client(self.scheduler, timeout="10s")
        except OSError as exc:
            self.__exit__(None, None, None)
            raise ConfigError(f"scheduler {self.scheduler}: cannot connect ({exc})", parameter="scheduler") from None
        return self

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self._cfg is not None:
            self._cfg.__exit__(None, None, None)
        self.client = self.cluster = self._cfg = None
        return False

    def executor(self, workers: int | None = None) -> cf.Executor:
        return self.client.get_executor(pure=False)

    def describe(self) -> dict:
        return {"backend": "dask", "name": self.name, "scheduler": self.scheduler,
                "workers": len(self.client.scheduler_info().get("workers", {})) if self.client else None}


def make_backend(jobs: int = 1, scheduler: str | None = None):
    """The backend the flags ask for (a context manager)."""
    return DaskBackend(scheduler, jobs) if scheduler else ProcessBackend(jobs)


def default_jobs() -> int:
    return max(1, min(os.cpu_count() or 1, 4))


def _died(exc: BaseException) -> bool:
    if isinstance(exc, BrokenProcessPool):
        return True
    return type(exc).__name__ == "KilledWorker"


def _failed(exc: BaseException, attempts: int) -> dict:
    if _died(exc):
        msg = (f"worker process died while running it (killed by a signal or crashed), "
               f"{attempts} attempt{'s' if attempts > 1 else ''}")
    else:
        msg = f"{type(exc).__name__}: {exc}"
    return {"status": "failed", "report": {}, "program_text": None, "error": msg, "wall_s": None,
            "pid": None, "attempts": attempts}


def run_all(fn, payloads: list, backend, on_done=None) -> list[dict]:
    """Run ``fn(payload)`` for every payload on ``backend``; answers in payload order.

    ``on_done(index, answer)`` is called as each run finishes. Every answer gets ``attempts``.
    """
    n = len(payloads)
    answers: list[dict | None] = [None] * n
    interrupted: list[int] = []

    def finish(i, ans):
        answers[i] = ans
        if on_done is not None:
            on_done(i, ans)

    ex = backend.executor()
    try:
        futs = {ex.submit(fn, payloads[i]): i for i in range(n)}
        for f in cf.as_completed(futs):
            i = futs[f]
            try:
                finish(i, dict(f.result(), attempts=1))
            except BrokenProcessPool:
                interrupted.append(i)  # this run, or another in the same pool, killed a worker
            except Exception as exc:  # noqa: BLE001
                finish(i, _failed(exc, 1))
    finally:
        _shutdown(ex)
    if interrupted:
        _retry_isolated(fn, payloads, sorted(interrupted), backend, finish)
    return answers


def _shutdown(ex) -> None:
    try:
        ex.shutdown(wait=True, cancel_futures=True)
    except TypeError:  # dask's ClientExecutor has no cancel_futures
        ex.shutdown(wait=True)


def _retry_isolated(fn, payloads, idx: list[int], backend, finish) -> None:
    """Retry each interrupted run once, alone in its own one-worker pool (``jobs`` at a time)."""
    pending = list(idx)
    running: dict = {}
    while pending or running:
        while pending and len(running) < getattr(backend, "jobs", 1):
            i = pending.pop(0)
            ex = backend.executor(workers=1)
            running[ex.submit(fn, payloads[i])] = (i, ex)
        done, _ = cf.wait(list(running), return_when=cf.FIRST_COMPLETED)
        for f in done:
            i, ex = running.pop(f)
            try:
                finish(i, dict(f.result(), attempts=2))
            except Exception as exc:  # noqa: BLE001
                finish(i, _failed(exc, 2))
            ex.shutdown(wait=True)


def timed(fn):
    """``(result, seconds)`` of ``fn()``."""
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0
