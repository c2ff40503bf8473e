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

``run_up``, ``plan_runup`` and ``check_runup`` are also importable from here: the names of
:mod:`millvib.simulate` for a run along a profile.
"""

from typing import Any

from millvib.runup.profile import SpeedProfile

__all__ = ["SpeedProfile", "check_runup", "plan_runup", "run_up"]

_RUN_PATH = ("run_up", "plan_runup", "check_runup")


def __getattr__(name: str) -> Any:
    """The run path's names (:mod:`millvib.simulate`), resolved on first use: the run-up
    views sit below the run path that uses them."""
    if name in _RUN_PATH:
        from millvib.simulate import check_runup, plan_runup, run_up

        return {"run_up": run_up, "plan_runup": plan_runup, "check_runup": check_runup}[name]
    raise AttributeError(f"module 'millvib.runup' has no attribute {name!r}")
