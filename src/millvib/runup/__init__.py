"""Run-ups and coast-downs: the mill simulated at a roll speed that varies with time.

- :mod:`.profile`: speed profiles (a linear ramp with holds, a table of (time, speed) points
  from CSV) and their validation; each gives the model's piecewise-linear speed schedule.
- :mod:`.engine`: the time grid of a run-up and its integration with either engine.
- :mod:`.analysis`: the short-time spectrum as a speed-frequency map, the order spectrum
  (resampled to the shaft angle) and a line's amplitude tracked over speed.
- :mod:`.result`: :class:`~millvib.runup.result.RunupResult` and its xarray Dataset.
"""

from millvib.runup.engine import plan_runup, run_up
from millvib.runup.profile import SpeedProfile
from millvib.runup.result import RunupResult

__all__ = ["RunupResult", "SpeedProfile", "plan_runup", "run_up"]
