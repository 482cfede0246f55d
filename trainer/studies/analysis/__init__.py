"""Control analysis: the dissertation's linear models, drawn from this project's own models.

No Qt. Modules (import them directly; this package imports nothing heavy on its own, so that
the configuration can use :mod:`.params` without loading python-control):

- :mod:`.params`: :class:`AnalysisParams`, the ``analysis`` section of the configuration;
- :mod:`.servo`: the 6-state servo 2–3 model of Fig. 7.3 with any preset's controller
  (continuous equivalents), the 1-DOF h(s) = g(s)/s (5.5), (5.6) with ωx, ωφ, α (5.7), (5.8),
  N(s) = 1/(1 + h0(s)) (5.13), v_P, a_PI (5.17), (5.21), poles and zeros (Figs. 8.1–8.4);
- :mod:`.coordination`: the coordinated 2-DOF example of Section 6.3, (6.30)–(6.38);
- :mod:`.figures`: the figures' numbers (JSON-ready reports) for 5.3 5.4 6.3 6.4 6.5 8.1–8.4;
- :mod:`.plot`: draws a report with matplotlib (imported inside the functions, Agg);
- :mod:`.reproduce_rows`: the Section 6.3 rows of ``reproduce``.

python-control (``control``) does the LTI algebra, frequency responses and poles/zeros.
"""
