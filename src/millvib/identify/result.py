"""The result of :func:`millvib.identify`: estimate with ranges, every candidate, views."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from millvib.diagnosis import AnalysisResult

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

Array = NDArray[np.float64]


class FitWarning(UserWarning):
    """The recording does not support the fit as asked (lines not where expected, misfit
    far above the noise, noise not measurable)."""


@dataclass(frozen=True, eq=False)
class IdentifyResult:
    """Estimated free parameters of one recording.

    ``estimate[KEY]`` = {"value", "low", "high"} in the key's units; ``misfit`` is the best
    candidate's S (sum of squared noise-weighted feature residuals) and ``misfit_per_feature``
    S/n; ``candidates`` (n_eval, p) the values of every simulation, ``misfits`` their S,
    ``stages`` which step made each (sobol, refine, polish, jacobian, phase, fine step),
    ``accepted`` those within the noise; ``misfit_limit`` the misfit the recording's noise alone
    exceeds with probability :data:`~millvib.identify.uncertainty.POOR_FIT_PFA` (above it the
    fit misses the recording). ``recording`` is
    the analysis of the whole recording; ``best_fit`` that of the
    best candidate's simulated window, with ``recording_window`` the analysis of the
    recording's first window of the same length.
    """

    keys: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    estimate: dict[str, dict[str, float]]
    identifiable: dict[str, bool]
    statements: tuple[str, ...]
    misfit: float
    threshold: float
    evaluations: int
    budget: int
    feature_names: tuple[str, ...]
    target: Array
    sigma: Array
    best_features: Array
    candidates: Array
    misfits: Array
    stages: tuple[str, ...]
    accepted: NDArray[np.bool_]
    correlation: Array
    windows: int
    window_s: float
    noise_std: float
    recording: AnalysisResult
    recording_window: AnalysisResult | None = None
    best_fit: AnalysisResult | None = None
    base_parameters: dict[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    misfit_limit: float = float("inf")

    @property
    def misfit_per_feature(self) -> float:
        return self.misfit / max(len(self.target), 1)

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={v['value']:.4g} [{v['low']:.4g}, {v['high']:.4g}]"
                          for k, v in self.estimate.items())
        return f"IdentifyResult({parts}; misfit {self.misfit:.3g}, {self.evaluations} runs)"

    #: The kind of its file (``millvib_kind``; :data:`millvib.io.KINDS`).
    kind: ClassVar[str] = "identification"

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``millvib identify --json``."""
        return {
            "speed_rpm": self.recording.speed_rpm,
            "fs_hz": self.recording.fs_hz,
            "duration_s": self.recording.duration_s,
            "quantity": self.recording.quantity,
            "source": self.recording.source,
            "estimate": self.estimate,
            "identifiable": self.identifiable,
            "statements": list(self.statements),
            "misfit": self.misfit,
            "misfit_per_feature": self.misfit_per_feature,
            "misfit_threshold": self.threshold,
            "misfit_limit": self.misfit_limit,
            "evaluations": self.evaluations,
            "budget": self.budget,
            "accepted": int(np.sum(self.accepted)),
            "bounds": {k: list(b) for k, b in zip(self.keys, self.bounds, strict=True)},
            "features": len(self.feature_names),
            "windows": self.windows,
            "window_s": self.window_s,
            "noise_std": self.noise_std,
            # the band the fit compares (drawn in the figure), and the kurtogram's band of the
            # whole recording it came from (its top kept below the acquisition's filter)
            "band_hz": list((self.recording_window or self.recording).band_hz),
            "recording_band_hz": list(self.recording.band_hz),
            "detected": self.recording.detected,
            "warnings": list(self.warnings),
        }

    def to_xarray(self) -> xr.Dataset:
        """Every candidate (values, misfit, stage, accepted) and the features of the
        recording and of the best fit."""
        import xarray as xr

        from millvib.io import KIND_ATTR, SCHEMA_VERSION
        from millvib.version import __version__

        data: dict[str, Any] = {
            k: ("candidate", self.candidates[:, i], {"long_name": k})
            for i, k in enumerate(self.keys)}
        data.update({
            "misfit": ("candidate", self.misfits, {
                "long_name": "sum of squared noise-weighted feature residuals"}),
            "stage": ("candidate", np.array(self.stages, dtype=object)),
            "accepted": ("candidate", self.accepted.astype(np.int8), {
                "long_name": "misfit within the noise of the best (1) or not (0)"}),
            "recording_feature": ("feature", self.target),
            "feature_sigma": ("feature", self.sigma),
            "best_feature": ("feature", self.best_features),
        })
        ds = xr.Dataset(data, coords={
            "candidate": np.arange(self.candidates.shape[0]),
            "feature": np.array(self.feature_names, dtype=object)})
        ds.attrs.update({
            "millvib_schema_version": SCHEMA_VERSION, "millvib_version": __version__,
            "kind": "identification", KIND_ATTR: self.kind,
            "summary_json": json.dumps(self.to_dict(), default=float),
            "parameters_json": json.dumps(self.base_parameters, default=float),
        })
        return ds

    def plot(self, path: str | None = None) -> Figure:
        """Recording and best-fit spectra overlaid; misfit over the two main parameters."""
        from millvib.plotting.identify import plot_identify

        fig = plot_identify(self)
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig
