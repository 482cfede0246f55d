"""Regression suites and parameter sweeps over the headless engine (issue 10).

- :mod:`.scenario`: scenario files (``scenarios/*.json``), their schema and validator;
- :mod:`.runner`: ``execute(payload)``, one run in a worker process (record, playback, step);
- :mod:`.backends`: the ``concurrent.futures`` executors (local process pool, Dask) and
  ``run_all``, which survives failing runs and dead workers;
- :mod:`.suite`: ``run_suite``, judging, baseline, table, JUnit XML, JSON summary;
- :mod:`.sweep`: grids and random samples over ``--set`` paths and the operator speed.
"""
