"""Fault sizing: fit the mill model to a recording (``millvib identify``).

Modules:

- ``features``: the feature vector (log amplitudes of the BPFO/BPFI harmonics and BPFI shaft
  sidebands in the direct and envelope spectra, plus indicators) computed alike for the
  recording and for each simulated candidate.
- ``space``: the free parameters, their physical and default bounds, the unit cube.
- ``search``: batched evaluation of candidates (local cores or dask), the Sobol design and
  the least-squares polish.
- ``uncertainty``: the recording's feature noise, ranges, identifiability and trade-offs.
- ``refine``: the best candidate simulated again (window phases, a finer step, the pit
  aspect held fixed elsewhere in its range) and its analysis.
- ``result``: :class:`IdentifyResult` with its JSON, xarray and figure views.
- ``settings``: :class:`FitSettings`, the search's options, checked once.
- ``core``: :func:`identify`, which chains the steps above.
"""

from millvib.identify.core import DEFAULT_BUDGET, identify
from millvib.identify.result import FitWarning, IdentifyResult
from millvib.identify.settings import FitSettings

__all__ = ["DEFAULT_BUDGET", "FitSettings", "FitWarning", "IdentifyResult", "identify"]
