"""Diagnosis of a measured (or simulated) vibration recording of the work-roll bearing.

Modules:

- ``readers`` (and ``signals``, which re-exports them): reading recordings (CSV/TSV, WAV,
  MATLAB ``.mat``, NetCDF/zarr, ``.npy``), their units, size limit and the checks on their
  samples, time base and sampling rate.
- the fast kurtogram that chooses the demodulation band and the squared envelope spectrum
  are signal analysis on arrays: :mod:`millvib.analysis.kurtogram`,
  :mod:`millvib.analysis.envelope`.
- ``lines``: the search for fault-line harmonics and sidebands with their SNR.
- ``verdict``: the detection rule and its noise-calibrated threshold.
- ``severity``: RMS velocity in 10-1000 Hz and the ISO 10816-3 zones (a guide).
- ``result``: :class:`AnalysisResult` with its JSON, xarray and figure views.
- ``settings``: :class:`AnalysisSettings`, the options of an analysis, checked once.
- ``pipeline``: :func:`analyze`, which chains the steps above.
- ``runup``: :func:`analyze_runup` for a recording whose speed varies (a speed or tacho
  channel): speed-frequency map, order spectra with the characteristic orders, order tracks.
"""

from millvib.diagnosis.pipeline import analyze, analyze_recording
from millvib.diagnosis.result import AnalysisResult
from millvib.diagnosis.runup import RunupAnalysis, analyze_runup, speed_from_tacho
from millvib.diagnosis.settings import AnalysisSettings

__all__ = ["AnalysisResult", "AnalysisSettings", "RunupAnalysis", "analyze",
           "analyze_recording", "analyze_runup", "speed_from_tacho"]
