"""millvib: vertical vibration of a four-high strip mill with a compound work-roll bearing
fault (inner elliptical pit + outer rectangular pit)."""

__version__ = "0.1.0"

from millvib.parameters import (
    BearingGeometry,
    CompoundFault,
    MillStructure,
    Operation,
    Parameters,
    SolverSettings,
)
from millvib.diagnosis import analyze
from millvib.identify import identify
from millvib.simulate import SimulationResult, plan_run, simulate

__all__ = [
    "BearingGeometry",
    "CompoundFault",
    "MillStructure",
    "Operation",
    "Parameters",
    "SimulationResult",
    "SolverSettings",
    "__version__",
    "analyze",
    "identify",
    "plan_run",
    "simulate",
]
