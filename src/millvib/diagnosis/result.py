"""The result of :func:`millvib.analyze`: lines, verdicts, spectra, and their views
(JSON-ready dict, xarray Dataset, figure)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from millvib.analysis.indicators import Indicators
from millvib.analysis.kurtogram import Kurtogram
from millvib.analysis.spectrum import PEAK_AMPLITUDE_METHOD
from millvib.bearing.kinematics import CharacteristicFrequencies
from millvib.diagnosis.lines import LineResult
from millvib.diagnosis.severity import Severity
from millvib.diagnosis.verdict import GRADE_RULE, ComponentVerdict, Grade

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

    from millvib.plotting.diagnosis import AnalysisFigure

Array = NDArray[np.float64]

UNITS = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}


@dataclass(frozen=True, eq=False)
class AnalysisResult:
    """Everything :func:`millvib.analyze` found in one recording.

    ``lines`` holds every harmonic looked for (both spectra), ``sidebands`` the sidebands of
    BPFI (shaft) and BSF/2xBSF (cage), ``verdicts`` one entry per component and ``detected``
    the line names of the components found. Spectra are (frequency [Hz], amplitude [unit]):
    ``spectrum`` of the signal, ``envelope`` of its squared envelope in ``band_hz`` [unit^2].
    """

    speed_rpm: float
    fs_hz: float
    quantity: str
    source: str
    signal: Array
    frequencies: CharacteristicFrequencies
    spectrum: tuple[Array, Array]
    envelope: tuple[Array, Array]
    band_hz: tuple[float, float]
    band_source: str  #: "kurtogram" or "given"
    kurtogram: Kurtogram | None
    lines: list[LineResult]
    sidebands: list[LineResult]
    verdicts: list[ComponentVerdict]
    indicators: Indicators
    severity: Severity
    natural_frequencies_hz: tuple[float, ...]
    resonance: dict[str, Any]
    harmonics: int
    slip: float
    parameters: dict[str, Any] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    #: Each component's grade and its evidence (same order as ``verdicts``).
    grades: list[Grade] = field(default_factory=list)
    #: Shaft speed the lines were searched at [r/min] (see :mod:`millvib.diagnosis.speed`).
    speed_rpm_estimated: float | None = None
    #: How it was found: "shaft harmonics", "<line> family" or "stated".
    speed_source: str = "stated"
    #: Separation of the periodic part before the envelope: "cepstral" or "none".
    separation: str = "cepstral"
    #: The kind of its file (``millvib_kind``; :data:`millvib.io.KINDS`).
    kind: ClassVar[str] = "analysis"

    @property
    def duration_s(self) -> float:
        return self.signal.size / self.fs_hz

    @property
    def units(self) -> str:
        return UNITS[self.quantity]

    @property
    def detected(self) -> list[str]:
        """Line names (BPFO, BPFI, 2xBSF, FTF) of the components detected."""
        return [v.line for v in self.verdicts if v.detected]

    @property
    def probable(self) -> list[str]:
        """Line names of the components graded probable."""
        return [v.line for v in self.verdicts if v.grade == "probable"]

    def __repr__(self) -> str:
        found = ", ".join(self.detected) or "nothing"
        lo, hi = self.band_hz
        return (f"AnalysisResult({self.speed_rpm:g} r/min, fs {self.fs_hz:g} Hz, "
                f"{self.duration_s:.3g} s of {self.quantity}; band {lo:.0f}-{hi:.0f} Hz; "
                f"detected: {found})")

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``millvib analyze --json``."""
        fr = self.frequencies
        return {
            "source": self.source,
            "speed_rpm": self.speed_rpm,
            "speed_rpm_estimated": self.speed_rpm_estimated,
            "speed_source": self.speed_source,
            "separation": self.separation,
            "fs_hz": self.fs_hz,
            "duration_s": self.duration_s,
            "quantity": self.quantity,
            "units": self.units,
            "band_hz": list(self.band_hz),
            "band_source": self.band_source,
            "band_kurtosis": (None if self.kurtogram is None
                              else self.kurtogram.best.kurtosis),
            "line_frequencies_hz": {"f_axis": fr.f_axis, "FTF": fr.ftf, "BPFO": fr.bpfo,
                                    "BPFI": fr.bpfi, "BSF": fr.bsf, "2xBSF": 2 * fr.bsf},
            "indicators": self.indicators.as_dict(),
            "detected": self.detected,
            "probable": self.probable,
            "components": [{**v.as_dict(), **g.as_dict()}
                           for v, g in zip(self.verdicts, self.grades, strict=True)],
            "rule": GRADE_RULE,
            "amplitude_method": PEAK_AMPLITUDE_METHOD,
            "harmonics": self.harmonics,
            "slip": self.slip,
            "lines": [ln.as_dict() for ln in self.lines],
            "sidebands": [s.as_dict() for s in self.sidebands],
            "severity": self.severity.as_dict(),
            "resonance": self.resonance,
            "notes": list(self.notes),
        }

    def to_xarray(self) -> xr.Dataset:
        """Spectra, envelope spectrum, kurtogram, every line and the parameters."""
        import xarray as xr

        from millvib.io import KIND_ATTR, SCHEMA_VERSION
        from millvib.version import __version__

        f, a = self.spectrum
        fe, ae = self.envelope
        rows = self.lines + self.sidebands
        u = self.units
        data: dict[str, Any] = {
            "amplitude": ("frequency", a, {"units": u, "long_name": (
                f"{self.quantity} amplitude spectrum (Hann, single-sided peak)")}),
            "envelope_amplitude": ("envelope_frequency", ae, {"units": f"({u})^2", "long_name": (
                "amplitude spectrum of the squared envelope in band_hz")}),
            "line_name": ("line", np.array([r.name for r in rows], dtype=object)),
            "line_harmonic": ("line", np.array([r.harmonic for r in rows])),
            "line_sideband": ("line", np.array([r.order for r in rows]),
                              {"long_name": "sideband order (0: the harmonic itself)"}),
            "line_spectrum": ("line", np.array([r.spectrum for r in rows], dtype=object)),
            "line_expected_hz": ("line", np.array([r.expected_hz for r in rows]), {"units": "Hz"}),
            "line_frequency_hz": ("line", np.array([r.frequency_hz for r in rows]),
                                  {"units": "Hz"}),
            "line_amplitude": ("line", np.array([r.amplitude for r in rows])),
            "line_snr_db": ("line", np.array([r.snr_db for r in rows]), {"units": "dB"}),
            "line_threshold_db": ("line", np.array([r.threshold_db for r in rows]),
                                  {"units": "dB"}),
            "line_detected": ("line", np.array([int(r.detected) for r in rows])),
        }
        coords: dict[str, Any] = {
            "frequency": ("frequency", f, {"units": "Hz"}),
            "envelope_frequency": ("envelope_frequency", fe, {"units": "Hz"}),
        }
        if self.kurtogram is not None:
            kf, img = self.kurtogram.image()
            data["kurtosis"] = (("level", "kurtogram_frequency"), img, {
                "long_name": "spectral kurtosis of the complex envelope (fast kurtogram)"})
            coords["level"] = ("level", np.array(self.kurtogram.levels))
            coords["kurtogram_frequency"] = ("kurtogram_frequency", kf, {"units": "Hz"})
        ds = xr.Dataset(data, coords=coords)
        summary = self.to_dict()
        ds.attrs.update({
            "millvib_schema_version": SCHEMA_VERSION, "millvib_version": __version__,
            "kind": "analysis", KIND_ATTR: self.kind, "source": self.source,
            "speed_rpm": self.speed_rpm, "fs_hz": self.fs_hz, "duration_s": self.duration_s,
            "quantity": self.quantity, "band_hz": np.array(self.band_hz),
            "band_source": self.band_source, "detected": ",".join(self.detected),
            "probable": ",".join(self.probable), "separation": self.separation,
            "speed_rpm_estimated": (self.speed_rpm if self.speed_rpm_estimated is None
                                    else self.speed_rpm_estimated),
            "speed_source": self.speed_source,
            "rule": GRADE_RULE, "harmonics": self.harmonics, "slip": self.slip,
            "natural_frequencies_hz": np.array(self.natural_frequencies_hz),
            "summary_json": json.dumps({k: summary[k] for k in (
                "indicators", "components", "severity", "resonance", "line_frequencies_hz")},
                default=float),
            "parameters_json": json.dumps(self.parameters),
        })
        return ds

    def figure_data(self) -> AnalysisFigure:
        """What :meth:`plot` draws, as the plotting module takes it."""
        from millvib.plotting.diagnosis import AnalysisFigure, KurtogramImage

        kurtogram = None
        kg = self.kurtogram
        if kg is not None:
            kf, img = kg.image()
            kurtogram = KurtogramImage(img, tuple(kg.levels),
                                       np.linspace(0, kg.fs_hz / 2, kf.size + 1),
                                       kg.best.level, kg.best.lo_hz, kg.best.width_hz,
                                       kg.best.kurtosis)
        return AnalysisFigure(
            self.source, self.speed_rpm, self.speed_source, self.speed_rpm_estimated,
            self.fs_hz, self.duration_s, self.quantity, self.units, self.detected,
            self.signal, self.spectrum, self.envelope, self.band_hz, self.lines,
            frozenset((g.line, k) for g in self.grades for k in g.excluded), kurtogram)

    def plot(self, path: str | None = None, max_frequency_hz: float | None = None) -> Figure:
        """Signal, spectrum, envelope spectrum with the fault lines labelled, kurtogram."""
        from millvib.plotting.diagnosis import plot_analysis

        fig = plot_analysis(self.figure_data(), max_frequency_hz=max_frequency_hz)
        if path is not None:
            from millvib.io import save_figure

            save_figure(fig, path)
        return fig
