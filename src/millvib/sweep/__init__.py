"""Parameter sweeps: a spec, its execution with resume, and the result as an xarray Dataset.

A :class:`SweepSpec` is a base :class:`~millvib.parameters.Parameters`, one
:class:`~millvib.parameters.SolverSettings` and a grid over any of ``speed_rpm``,
``severity``, ``rollers``, ``contact_angle_deg``, ``preload_y0_mm`` and ``preload_z0_mm``.
:func:`run_sweep` runs it (locally or on a dask cluster), keeping each finished run durably
in a parts folder so that a sweep killed at any moment resumes where it stopped and gives
bit-identical arrays.

Modules, one job each:

* :mod:`~millvib.sweep.spec` -- the swept parameters (:data:`AXES`, :class:`Axis`), the
  :class:`SweepSpec` and its digest, :func:`make_spec`; errors name the parameter.
* :mod:`~millvib.sweep.plan` -- every point's time grid, the shared frequency grid, and the
  documented work bounds (points, steps, memory) checked before anything runs.
* :mod:`~millvib.sweep.store` -- the part store: one verified ``.npz`` per finished run.
* :mod:`~millvib.sweep.executors` -- in-process batches, a local process pool with a
  watchdog, or dask (with a timeout when the last worker dies); divergence names the point.
* :mod:`~millvib.sweep.run` -- :func:`run_sweep` and :func:`run_to_file`: plan, resume,
  execute, assemble, write.
* :mod:`~millvib.sweep.assemble` -- the result Dataset, the reference lines of a waterfall,
  :func:`largest_near` and the JSON-ready :func:`summarise`.
* :mod:`~millvib.sweep.result` -- :class:`SweepResult`, the Dataset with the protocol of
  every result (``kind``, ``to_xarray()``, ``to_dict()``, ``plot()``).

Parsing of ``START:STOP:STEP`` text belongs to the command line
(:mod:`millvib.cli.ranges`). Files are written through :mod:`millvib.files`.
"""

from millvib.sweep.assemble import assemble, largest_near, reference_lines, summarise
from millvib.sweep.executors import (
    DASK_CONNECT_TIMEOUT_S,
    DASK_IDLE_TIMEOUT_S,
    SweepDivergedError,
    SweepInterrupted,
    SweepProgress,
    connect_dask,
    default_chunk_size,
)
from millvib.sweep.plan import (
    MAX_MEMORY_BYTES,
    MAX_POINTS,
    MAX_TOTAL_STEPS,
    SweepPlan,
    WorkEstimate,
    estimate_work,
    plan_sweep,
)
from millvib.sweep.result import SweepResult
from millvib.sweep.run import run_sweep, run_to_file
from millvib.sweep.spec import (
    AXES,
    DEFAULT_MAX_FREQUENCY_HZ,
    DEFAULT_WINDOW_S,
    MAX_AXIS_VALUES,
    PARTS_VERSION,
    Axis,
    AxisInfo,
    AxisName,
    AxisValue,
    SweepSpec,
    SweepValueError,
    fault_label,
    grid_settling_time,
    make_spec,
    parse_fault,
    sweep_settings,
)
from millvib.sweep.store import PartStore, parts_folder

__all__ = [
    "AXES",
    "DASK_CONNECT_TIMEOUT_S",
    "DASK_IDLE_TIMEOUT_S",
    "DEFAULT_MAX_FREQUENCY_HZ",
    "DEFAULT_WINDOW_S",
    "MAX_AXIS_VALUES",
    "MAX_MEMORY_BYTES",
    "MAX_POINTS",
    "MAX_TOTAL_STEPS",
    "PARTS_VERSION",
    "Axis",
    "AxisInfo",
    "AxisName",
    "AxisValue",
    "PartStore",
    "SweepDivergedError",
    "SweepInterrupted",
    "SweepPlan",
    "SweepProgress",
    "SweepResult",
    "SweepSpec",
    "SweepValueError",
    "WorkEstimate",
    "assemble",
    "connect_dask",
    "default_chunk_size",
    "estimate_work",
    "fault_label",
    "grid_settling_time",
    "largest_near",
    "make_spec",
    "parse_fault",
    "parts_folder",
    "plan_sweep",
    "reference_lines",
    "run_sweep",
    "run_to_file",
    "summarise",
    "sweep_settings",
]
