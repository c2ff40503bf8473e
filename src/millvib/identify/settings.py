""":class:`FitSettings`: the options of the fit's search, checked once.

:func:`millvib.identify` and ``millvib identify`` take the same object; a bad value raises a
:class:`~millvib.errors.ParameterError` (a TypeError for a wrong type) naming the field.
The free parameters' names and bounds are checked against the parameters they apply to
when the fit starts (:func:`millvib.identify.space.make_space`), the window against the
recording.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from millvib.errors import ParameterError, as_int, is_real

DEFAULT_BUDGET = 300
MIN_BUDGET = 8
MAX_BUDGET = 100_000
#: Default most simulations a fit may run (``max_budget``, ``--max-budget``): a few minutes
#: on a small machine; a larger ``budget`` needs ``max_budget`` raised as well.
DEFAULT_MAX_BUDGET = 2000


@dataclass(frozen=True)
class FitSettings:
    """What the fit searches and how much it may spend.

    ``free`` names the parameters fitted (a list, or one comma-separated string; None: the
    default ``outer_width_mm``, ``inner_area_mm2``), ``bounds`` maps a free key to (lo, hi)
    in its units; ``budget`` caps the number of simulations (8..100000) and ``max_budget``
    the largest ``budget`` allowed (its work is estimated first); ``window_s`` [s] is the fit
    window (None: the shortest the analysis accepts, with a margin); ``seed`` seeds the
    Sobol designs and the candidates' noise.
    """

    free: tuple[str, ...] | str | None = None
    bounds: Mapping[str, tuple[float, float]] | None = None
    budget: int = DEFAULT_BUDGET
    max_budget: int = DEFAULT_MAX_BUDGET
    window_s: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        free, bounds = self.free, self.bounds
        if free is not None and not isinstance(free, str) and not (
                isinstance(free, Sequence) and all(isinstance(k, str) for k in free)):
            raise TypeError(f"free: expected parameter names (a list of str, or one "
                            f"comma-separated str), got {type(free).__name__}")
        if bounds is not None and not isinstance(bounds, Mapping):
            raise TypeError(f"bounds: expected a mapping {{key: (lo, hi)}}, got "
                            f"{type(bounds).__name__}")
        budget = as_int(self.budget, "budget")
        max_budget = as_int(self.max_budget, "max_budget")
        for key, value in (("budget", budget), ("max_budget", max_budget)):
            if not MIN_BUDGET <= value <= MAX_BUDGET:
                raise ParameterError(f"{key} = {value!r}: allowed an integer "
                                     f"{MIN_BUDGET}..{MAX_BUDGET} (simulations)", key)
        w = self.window_s  # its range depends on the recording: checked with it
        object.__setattr__(self, "free", free if free is None or isinstance(free, str)
                           else tuple(free))
        object.__setattr__(self, "bounds", None if bounds is None else dict(bounds))
        object.__setattr__(self, "budget", budget)
        object.__setattr__(self, "max_budget", max_budget)
        object.__setattr__(self, "window_s", float(w) if is_real(w) else w)  # type: ignore[arg-type]
        object.__setattr__(self, "seed", as_int(self.seed, "seed"))

    def replace(self, **changes: Any) -> FitSettings:
        """A copy with ``changes`` (None leaves a field as it is), checked again."""
        import dataclasses

        given = {k: v for k, v in changes.items() if v is not None}
        return dataclasses.replace(self, **given) if given else self


__all__ = ["DEFAULT_BUDGET", "DEFAULT_MAX_BUDGET", "MAX_BUDGET", "MIN_BUDGET", "FitSettings"]
