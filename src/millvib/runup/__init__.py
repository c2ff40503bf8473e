"""Run-ups and coast-downs: the mill simulated at a roll speed that varies with time.

A run-up is ``millvib.simulate(params, settings, speed=profile)``: the one run path, with
the time grid of :func:`millvib.simulate.plan_runup` and either engine; its result is a
:class:`~millvib.simulate.SimulationResult` with the run-up views of :mod:`.result`.

- :mod:`.profile`: speed profiles (a linear ramp with holds, a table of (time, speed) points
  from CSV) and their validation; each gives the model's piecewise-linear speed schedule.
- :mod:`.analysis`: the short-time spectrum as a speed-frequency map, the order spectrum
  (resampled to the shaft angle) and a line's amplitude tracked over speed.
- :mod:`.result`: the run-up views of a result (:class:`~millvib.runup.result.RunupViews`),
  their order analysis and the run-up's xarray Dataset.
"""

from millvib.runup.profile import SpeedProfile

__all__ = ["SpeedProfile"]
