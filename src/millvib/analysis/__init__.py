"""Signal analysis on plain arrays: spectra, indicators, fault-line labelling."""

from millvib.analysis.indicators import Indicators, indicators
from millvib.analysis.peaks import Peak, fault_lines, label_frequency, labelled_peaks
from millvib.analysis.spectrum import amplitude_spectrum

__all__ = [
    "Indicators",
    "Peak",
    "amplitude_spectrum",
    "fault_lines",
    "indicators",
    "label_frequency",
    "labelled_peaks",
]
