"""millvib.identify on recordings of known faults (small budget: the full grid is in
test_identify_grid.py under the ``slow`` marker)."""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import numpy as np
import pytest
from identify_recordings import DAQ_HZ, recording
from matplotlib.figure import Figure
from scipy.stats import chi2, qmc

import millvib
from millvib.errors import MillvibError
from millvib.identify import FitWarning, IdentifyResult
from millvib.identify.features import noise_std
from millvib.identify.search import global_search
from millvib.identify.space import Space, make_space
from millvib.identify.uncertainty import poor_fit_limit
from millvib.parameters import Parameters

OUTER, AREA, RPM = 3.0, 300.0, 300.0


@pytest.fixture(scope="module")
def rec() -> np.ndarray:
    return recording(OUTER, AREA, RPM, duration_s=2.4)


@pytest.fixture(scope="module")
def fit(rec: np.ndarray) -> IdentifyResult:
    return millvib.identify(rec, DAQ_HZ, RPM, budget=64)


def test_sizes_within_tolerance_and_truth_in_range(fit: IdentifyResult) -> None:
    e = fit.estimate
    assert abs(e["outer_width_mm"]["value"] / OUTER - 1) < 0.15
    assert 1 / 1.5 < e["inner_area_mm2"]["value"] / AREA < 1.5
    assert e["outer_width_mm"]["low"] <= OUTER <= e["outer_width_mm"]["high"]
    assert e["inner_area_mm2"]["low"] <= AREA <= e["inner_area_mm2"]["high"]
    assert fit.identifiable == {"outer_width_mm": True, "inner_area_mm2": True}
    assert fit.evaluations <= 64
    assert fit.warnings == ()


def test_views(fit: IdentifyResult) -> None:
    d = fit.to_dict()
    assert set(d["estimate"]["outer_width_mm"]) == {"value", "low", "high"}
    assert d["evaluations"] == fit.evaluations and math.isfinite(d["misfit"])
    ds = fit.to_xarray()
    assert ds.sizes["candidate"] == fit.evaluations
    best = int(np.argmin(ds["misfit"].values))
    assert ds["outer_width_mm"].values[best] == pytest.approx(
        fit.estimate["outer_width_mm"]["value"])
    assert isinstance(fit.plot(), Figure)


def test_fit_that_cannot_reach_the_truth_is_flagged(rec: np.ndarray) -> None:
    # bounds that leave out the true 300 mm^2: the best fit sits in another basin of the
    # misfit, and must say that it misses the recording
    with pytest.warns(FitWarning, match="the best fit misses the recording"):
        res = millvib.identify(rec, DAQ_HZ, RPM, budget=24,
                               bounds={"inner_area_mm2": (1000.0, 2700.0)})
    assert res.misfit > res.misfit_limit
    assert res.to_dict()["misfit_limit"] == res.misfit_limit


class _Cube:
    dim = 2


class _AnalyticEvaluator:
    """What :func:`global_search` uses of an Evaluator, on an analytic misfit."""

    def __init__(self, misfit: Callable[[np.ndarray], float], budget: int) -> None:
        self.misfit, self.budget, self.space = misfit, budget, _Cube()
        self.units: list[np.ndarray] = []

    @property
    def count(self) -> int:
        return len(self.units)

    def costs(self) -> np.ndarray:
        return np.array([self.misfit(u) for u in self.units])

    def run(self, units: np.ndarray, stage: str) -> None:
        self.units.extend(np.atleast_2d(units)[: self.budget - self.count])


def _narrow_basin(u: np.ndarray) -> float:
    """A sharp valley in u0 at 0.375; in u1 a wide bowl about 0.42 (misfit 30) and, beside
    it, a narrow well at 0.333 (half-width 0.025) down to 0.5."""
    return float(((u[0] - 0.375) / 0.05) ** 2 + 30.0 + 20.0 * ((u[1] - 0.42) / 0.1) ** 2
                 - 44.6 * math.exp(-(((u[1] - 0.333) / 0.025) ** 2)))


@pytest.mark.parametrize("seed", range(8))
def test_refined_stage_finds_a_narrow_basin(seed: int) -> None:
    ev = _AnalyticEvaluator(_narrow_basin, 180)
    global_search(ev, 180, seed)  # type: ignore[arg-type]
    assert ev.count == 180
    assert float(np.min(ev.costs())) < 3.0


def test_one_sobol_design_straddles_that_basin() -> None:
    # the premise of the test above: a single design, of more points, mostly misses the well
    hits = [min(_narrow_basin(u) for u in qmc.Sobol(d=2, scramble=True, seed=seed)
                .random_base2(8)) < 3.0 for seed in range(8)]
    assert sum(hits) <= 2


def test_poor_fit_limit_is_the_chi_square_quantile_at_unit_noise() -> None:
    assert poor_fit_limit(np.full(40, 0.25), np.full(40, 0.5), 37, 1e-3) == pytest.approx(
        chi2.isf(1e-3, 37))


def test_poor_fit_limit_is_exceeded_by_noise_at_its_rate() -> None:
    # residual variances from 0.02 to 1 of sigma^2: the misfit of pure noise exceeds the
    # limit about as often as asked. The scaled chi-square matches the sum's mean and
    # variance; the sum itself is more skewed (sum lam^3 * sum lam >= (sum lam^2)^2), so its
    # tail is a little heavier: for these weights P(S > limit) = 0.0109 (Imhof's integral),
    # and 400k draws give it to a standard deviation of 0.00016 (this seed: 0.0109).
    lam = np.linspace(0.02, 1.0, 40)
    limit = poor_fit_limit(lam, np.ones(40), 40, 0.01)
    z = np.random.default_rng(3).standard_normal((400_000, 40))
    rate = float(np.mean(np.sum(lam * z * z, axis=1) > limit))
    assert 0.0095 < rate < 0.012


def test_healthy_recording_gives_the_lower_bound() -> None:
    """White noise only: every range starts at no pit and stays below the smallest fault the
    paper shows (de1); the point estimate is below the sizes the fit's step resolves (lines
    of such a pit are noise-sized, so where in 0 .. high it falls is the noise's choice)."""
    from millvib.identify.core import RESOLVED_AREA_MM2, RESOLVED_OUTER_MM

    x = recording(0.0, 0.0, RPM, duration_s=2.4)
    with pytest.warns(FitWarning, match="not found where expected"):
        res = millvib.identify(x, DAQ_HZ, RPM, budget=16)
    for key, resolved in (("outer_width_mm", RESOLVED_OUTER_MM),
                          ("inner_area_mm2", RESOLVED_AREA_MM2)):
        e = res.estimate[key]
        assert e["low"] == 0.0
        assert e["low"] <= e["value"] <= e["high"]
        assert e["value"] < resolved
    # and the range excludes a fault of the smallest size the paper shows (de1)
    assert res.estimate["outer_width_mm"]["high"] < 1.0
    assert res.estimate["inner_area_mm2"]["high"] < 8.75 * math.pi


def test_wrong_speed_warns_that_lines_are_missing(rec: np.ndarray) -> None:
    with pytest.warns(FitWarning) as caught:
        millvib.identify(rec, DAQ_HZ, 0.8 * RPM, budget=12)
    texts = [str(w.message) for w in caught]
    found = [re.search(r"line up best at ([0-9.]+) r/min", t) for t in texts
             if "fault lines were not found where expected at 240 r/min" in t]
    speeds = [float(m.group(1)) for m in found if m]
    # the recording's true speed is RPM; the scan steps by 1 % of the given speed
    assert speeds and abs(speeds[0] - RPM) <= 0.03 * RPM, texts


def test_white_noise_level() -> None:
    x = 0.3 * np.random.default_rng(5).standard_normal(2 ** 16)
    assert noise_std(x) == pytest.approx(0.3, rel=0.03)


def test_space_maps_area_in_its_square_root() -> None:
    sp = Space(("outer_width_mm", "inner_area_mm2"), (1.0, 0.0), (5.0, 400.0))
    theta = sp.from_unit(np.array([[0.5, 0.5]]))
    assert theta[0].tolist() == pytest.approx([3.0, 100.0])  # (0 + 20 * 0.5)^2
    assert sp.to_unit(theta)[0].tolist() == pytest.approx([0.5, 0.5])


@pytest.mark.parametrize(("free", "bounds", "match"), [
    ("outer_width_mm,foo", None, r"free = 'outer_width_mm,foo': allowed"),
    (None, {"outer_width_mm": (0.0, 60.0)}, r"bounds outer_width_mm=0:60: allowed 0 <= LO "
                                            r"< HI < 49.8 mm"),
    (None, {"outer_width_mm": (3.0, 1.0)}, r"allowed 0 <= LO < HI"),
    (None, {"preload_z0_mm": (0.0, 0.1)}, r"bounds preload_z0_mm: not a free parameter"),
    ("preload_z0_mm", {"preload_z0_mm": (-2.0, 0.1)}, r"allowed -1 <= LO < HI <= 1 mm"),
])
def test_bad_free_or_bounds(free: str | None, bounds: dict[str, tuple[float, float]] | None,
                            match: str) -> None:
    with pytest.raises(MillvibError, match=match):
        make_space(Parameters(), free, bounds)


def test_bad_budget() -> None:
    with pytest.raises(MillvibError, match=r"budget = 3: allowed an integer 8\.\.100000"):
        millvib.identify(np.zeros(1000), DAQ_HZ, RPM, budget=3)


def test_a_point_evaluated_before_costs_no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """A polish that starts at a design point gets its features from the candidates kept:
    no second simulation and no budget unit; new points still stop at the budget."""
    from millvib.identify import search

    simulated: list[np.ndarray] = []

    def fake(problem, thetas, threads):  # type: ignore[no-untyped-def]
        simulated.extend(thetas)
        return [np.array([float(t[0])]) for t in thetas]

    monkeypatch.setattr(search, "evaluate_points", fake)
    sp = Space(("outer_width_mm", "inner_area_mm2"), (1.0, 0.0), (5.0, 400.0))
    ev = search.Evaluator(problem=None, space=sp, target=np.zeros(1),  # type: ignore[arg-type]
                          sigma=np.ones(1), budget=3)
    a, b, c = np.array([0.5, 0.5]), np.array([0.25, 0.75]), np.array([1.0, 0.0])
    assert [f[0] for f in ev.run(np.array([a, b]), "sobol")] == [3.0, 2.0]
    assert [f[0] for f in ev.run(a[None, :], "polish")] == [3.0]  # known: taken, not run
    assert len(simulated) == 2 and ev.count == 2 and ev.left == 1
    # two new points with one unit left: the rows up to the budget are answered
    out = ev.run(np.array([b, c, np.array([0.0, 1.0])]), "jacobian")
    assert [f[0] for f in out] == [2.0, 5.0] and ev.left == 0 and len(simulated) == 3
    assert [f[0] for f in ev.run(a[None, :], "polish")] == [3.0]  # still free at budget 0
    with pytest.raises(search.BudgetSpentError):
        ev.run(np.array([[0.1, 0.1]]), "polish")
    # another realisation of a point kept beside it (a window phase) does not answer for it
    ev.units.append(a)
    ev.thetas.append(sp.from_unit(a[None, :])[0])
    ev.feats.append(np.array([-1.0]))
    ev.stages.append("phase")
    assert [f[0] for f in ev.run(a[None, :], "polish")] == [3.0] and len(simulated) == 3
