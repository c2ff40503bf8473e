"""Signal analysis on plain arrays: spectra, indicators, fault-line labelling.

Modules: ``spectrum`` (amplitude spectra, and a line's amplitude between bins),
``indicators`` (peak, RMS, crest factor, kurtosis), ``peaks`` (peak picking and labelling
with fault lines), ``resonance`` (resonance-risk speeds) and ``orders`` (short-time
spectrum over speed, resampling to the shaft angle, order spectrum and order tracking of a
run-up), ``kurtogram`` (the fast kurtogram: spectral kurtosis over the 1/3-binary band tree)
and ``envelope`` (band-pass filter and the squared envelope spectrum). The names below load
on first use, so that importing one module
(``millvib.analysis.resonance`` for ``millvib frequencies``) does not import scipy.stats.
"""

from __future__ import annotations

import sys
import types
from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from millvib.analysis.indicators import Indicators, indicators
    from millvib.analysis.peaks import Peak, fault_lines, label_frequency, labelled_peaks
    from millvib.analysis.spectrum import amplitude_spectrum, interpolated_peak, peak_amplitude

_LAZY = {
    "Indicators": "millvib.analysis.indicators",
    "indicators": "millvib.analysis.indicators",
    "Peak": "millvib.analysis.peaks",
    "fault_lines": "millvib.analysis.peaks",
    "label_frequency": "millvib.analysis.peaks",
    "labelled_peaks": "millvib.analysis.peaks",
    "amplitude_spectrum": "millvib.analysis.spectrum",
    "interpolated_peak": "millvib.analysis.spectrum",
    "peak_amplitude": "millvib.analysis.spectrum",
}

__all__ = [
    "Indicators",
    "Peak",
    "amplitude_spectrum",
    "fault_lines",
    "indicators",
    "interpolated_peak",
    "label_frequency",
    "labelled_peaks",
    "peak_amplitude",
]


class _Package(types.ModuleType):
    """Keeps ``millvib.analysis.indicators`` the function when the submodule of the same name
    is imported (the import system then sets the package attribute to the module)."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _LAZY and isinstance(value, types.ModuleType):
            value = getattr(value, name, value)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'millvib.analysis' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value
