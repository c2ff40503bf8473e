""":class:`AnalysisSettings`: how a recording is analysed, checked once.

:func:`millvib.analyze`, :func:`~millvib.diagnosis.runup.analyze_runup`,
:func:`millvib.identify` and the command line take the same object; a bad value raises a
:class:`~millvib.errors.ParameterError` whose ``key`` is the field's name.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from millvib.diagnosis.lines import DEFAULT_HARMONICS, DEFAULT_SLIP
from millvib.diagnosis.speed import DEFAULT_SPEED_TOLERANCE, MAX_SPEED_TOLERANCE
from millvib.diagnosis.verdict import COMPONENTS
from millvib.errors import ParameterError, is_int, is_real

#: Harmonics of each line searched: the rule needs the fundamental and one more.
MIN_HARMONICS = 2
MAX_HARMONICS = 50
#: Widest search window for slip [fraction of the line frequency].
MAX_SLIP = 0.1
#: Ways to separate the periodic part before the envelope ("auto": "none" for a millvib
#: simulation file, whose fault lines are strictly periodic, "cepstral" for anything else).
SEPARATIONS = ("auto", "cepstral", "none")


@dataclass(frozen=True)
class AnalysisSettings:
    """Options of a recording's analysis, checked when made.

    ``band`` = (lo, hi) [Hz] replaces the kurtogram's demodulation band (its place within
    the sampling rate is checked against the recording); ``harmonics`` is the number K of
    harmonics of each line searched (2..50); ``slip`` the half-width of each search window as
    a fraction of the line frequency, plus one bin (0..0.1); ``components`` a subset of
    "outer race", "inner race", "roller", "cage" (None: all four); ``speed_tolerance`` the
    fraction around the stated speed within which the shaft speed is estimated from the
    recording (0: take it as stated); ``separation`` "cepstral" (prewhitening before the
    envelope), "none" or "auto" ("none" for a millvib simulation file, else "cepstral").

    The run-up analysis uses ``band``, ``harmonics`` and ``slip`` (every component, the raw
    signal, the speed per sample as given); :func:`millvib.identify` uses ``band``,
    ``harmonics`` and ``slip`` (the two races, the raw signal, the speed as stated).
    """

    band: tuple[float, float] | None = None
    harmonics: int = DEFAULT_HARMONICS
    slip: float = DEFAULT_SLIP
    components: tuple[str, ...] | None = None
    speed_tolerance: float = DEFAULT_SPEED_TOLERANCE
    separation: str = "auto"

    def __post_init__(self) -> None:
        h, slip, tol = self.harmonics, self.slip, self.speed_tolerance
        if not is_int(h) or not MIN_HARMONICS <= h <= MAX_HARMONICS:
            raise ParameterError(f"harmonics = {h!r}: allowed an integer "
                                 f"{MIN_HARMONICS}..{MAX_HARMONICS}", "harmonics")
        if not is_real(slip) or not 0 <= slip <= MAX_SLIP:
            raise ParameterError(f"slip = {slip!r}: allowed 0 <= slip <= {MAX_SLIP:g} (a "
                                 "fraction)", "slip")
        if not is_real(tol) or not 0 <= tol <= MAX_SPEED_TOLERANCE:
            raise ParameterError(f"speed_tolerance = {tol!r}: allowed 0 <= tolerance <= "
                                 f"{MAX_SPEED_TOLERANCE:g} (a fraction of the speed; 0 takes "
                                 "the speed as stated)", "speed_tolerance")
        if not isinstance(self.separation, str) or self.separation not in SEPARATIONS:
            raise ParameterError(f"separation = {self.separation!r}: allowed "
                                 f"{', '.join(SEPARATIONS)}", "separation")
        comps = None if self.components is None else tuple(self.components)
        if comps is not None:
            unknown = [c for c in comps if c not in COMPONENTS]
            if unknown or not comps:
                raise ParameterError(f"components = {','.join(map(str, comps))!r}: allowed "
                                     f"one or more of {', '.join(COMPONENTS)}", "components")
        band = self.band
        if band is not None:
            if isinstance(band, str) or not hasattr(band, "__len__") or len(band) != 2 \
                    or not all(is_real(v) for v in band):
                raise ParameterError(f"band = {band!r}: give two frequencies LO HI [Hz]",
                                     "band")
            band = (float(band[0]), float(band[1]))
        object.__setattr__(self, "harmonics", int(h))
        object.__setattr__(self, "slip", float(slip))
        object.__setattr__(self, "speed_tolerance", float(tol))
        object.__setattr__(self, "components", comps)
        object.__setattr__(self, "band", band)

    @property
    def component_list(self) -> list[str]:
        """The components analysed (all four when ``components`` is None)."""
        return list(COMPONENTS) if self.components is None else list(self.components)

    def replace(self, **changes: Any) -> AnalysisSettings:
        """A copy with ``changes`` (None leaves a field as it is), checked again."""
        given = {k: v for k, v in changes.items() if v is not None}
        return dataclasses.replace(self, **given) if given else self

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        d = dataclasses.asdict(self)
        d["band"] = None if self.band is None else list(self.band)
        d["components"] = None if self.components is None else list(self.components)
        return d


def settings_from(settings: AnalysisSettings | None, **given: Any) -> AnalysisSettings:
    """``settings`` (default :class:`AnalysisSettings`) with the keyword arguments of the
    functions that take one (``harmonics=``, ``slip=``, ...) that are not None."""
    if settings is None:
        settings = AnalysisSettings()
    elif not isinstance(settings, AnalysisSettings):
        raise TypeError(f"settings: expected a millvib.AnalysisSettings (or None), got "
                        f"{type(settings).__name__}")
    return settings.replace(**given)


__all__ = ["MAX_HARMONICS", "MIN_HARMONICS", "SEPARATIONS", "AnalysisSettings",
           "settings_from"]
