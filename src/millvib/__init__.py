"""millvib: vertical vibration of a four-high strip mill with a compound work-roll bearing
fault (inner elliptical pit + outer rectangular pit).

The public names below load on first use, so ``import millvib`` (and the ``millvib``
command's start-up) stays cheap: the parameter objects bring pydantic, ``simulate`` brings
numpy, scipy and the integrators.
"""

from __future__ import annotations

import sys
import types
from importlib import import_module
from typing import TYPE_CHECKING, Any


def _version() -> str:
    """The installed distribution's version (from the package metadata)."""
    from millvib.version import __version__

    return __version__


#: Public name -> module that defines it.
_LAZY = {
    "BearingGeometry": "millvib.parameters",
    "CompoundFault": "millvib.parameters",
    "MillStructure": "millvib.parameters",
    "Operation": "millvib.parameters",
    "Parameters": "millvib.parameters",
    "SolverSettings": "millvib.parameters",
    "SimulationResult": "millvib.simulate",
    "plan_run": "millvib.simulate",
    "simulate": "millvib.simulate",
    "analyze": "millvib.diagnosis",
    "identify": "millvib.identify",
}

if TYPE_CHECKING:
    __version__: str

    from millvib.diagnosis import analyze
    from millvib.identify import identify
    from millvib.parameters import (
        BearingGeometry,
        CompoundFault,
        MillStructure,
        Operation,
        Parameters,
        SolverSettings,
    )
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


class _Package(types.ModuleType):
    """The package module: keeps ``millvib.simulate`` the function when the submodule of the
    same name is imported (the import system then sets the package attribute to the
    module)."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _LAZY and isinstance(value, types.ModuleType):
            value = getattr(value, name, value)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
        globals()[name] = value
        return value
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'millvib' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
