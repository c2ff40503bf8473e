"""millvib: vertical vibration of a four-high strip mill with a compound work-roll bearing
fault (inner elliptical pit + outer rectangular pit).

The public names below load on first use, so ``import millvib`` (and the ``millvib``
command's start-up) stays cheap: the parameter objects bring pydantic, ``simulate`` brings
numpy, scipy and the integrators.
"""

from __future__ import annotations

import sys as _sys
import types as _types
import typing as _typing
from importlib import import_module as _import_module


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
    "AnalysisSettings": "millvib.diagnosis",
    "FitSettings": "millvib.identify",
    "ParameterError": "millvib.errors",
    "identify": "millvib.identify",
}

if _typing.TYPE_CHECKING:
    __version__: str

    from millvib.diagnosis import AnalysisSettings, analyze
    from millvib.errors import ParameterError
    from millvib.identify import FitSettings, identify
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
    "AnalysisSettings",
    "BearingGeometry",
    "CompoundFault",
    "FitSettings",
    "MillStructure",
    "Operation",
    "ParameterError",
    "Parameters",
    "SimulationResult",
    "SolverSettings",
    "__version__",
    "analyze",
    "identify",
    "plan_run",
    "simulate",
]


class _Package(_types.ModuleType):
    """The package module: keeps ``millvib.simulate`` the function when the submodule of the
    same name is imported (the import system then sets the package attribute to the
    module)."""

    def __setattr__(self, name: str, value: _typing.Any) -> None:
        if name in _LAZY and isinstance(value, _types.ModuleType):
            value = getattr(value, name, value)
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> _typing.Any:
    if name == "__version__":
        value: _typing.Any = _version()
        globals()[name] = value
        return value
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'millvib' has no attribute {name!r}")
    value = getattr(_import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names, the module's dunder attributes and the subpackages imported so
    far; not the helpers this file uses (``_sys``, ``_typing``, ``annotations``, ...)."""
    mine = {name for name, value in globals().items() if name.startswith("__")
            or (isinstance(value, _types.ModuleType)
                and value.__name__.startswith(f"{__name__}."))}
    return sorted(mine | set(__all__))
