"""Reproduction of the paper's figures and claims from the model (``millvib reproduce``).

Modules, from the bottom up (each imports only those above it):

- ``paper_values``: the table of the paper's claims as data: figure, quantity, paper value and
  unit, the measurement that gives millvib's value, the verdict rule and why.
- ``measures``: the measurement functions on waterfalls and run summaries (line amplitudes,
  resonances, turning points, growth); ``tests/paper`` uses the same functions.
- ``release``: the Fig. 2 release curve of the outer pit.
- ``report``: the report's rows (:class:`~millvib.reproduce.report.Claim`) written as
  Markdown and HTML.
- ``results``: the profile (how finely to reproduce) and the
  :class:`~millvib.reproduce.results.Reproduction` that holds what a run made.
- ``verdicts``: what the verdict rules share: the ratio rule (:func:`judge`), the context a
  rule measures on, and the builder of a report row from a table row.
- ``study_rules``: the verdict rules of Figs. 20-21 and of the preload study.
- ``claims``: the rules of the single runs and waterfalls (Figs. 2-19, the conclusions), and
  :func:`~millvib.reproduce.claims.evaluate_claims`, which iterates over the table of claims,
  measures each on a reproduction and judges it.
- ``pipeline``: :class:`~millvib.reproduce.pipeline.Reproducer` runs the simulations and
  sweeps and draws the figures.
- ``f2_study`` (on demand, ``reproduce --f2-study``): one input or reading of the plotted
  spectrum changed at a time, against the paper's f2/f1 resonance ratios of Figs. 11-19, and
  the claims that then agree; ``f2_report`` writes its section of the report.
- ``reproduction``: :func:`~millvib.reproduce.reproduction.reproduce`, the whole job: the
  runs, the claims, the optional calibration and f2 study, and the report.
"""
