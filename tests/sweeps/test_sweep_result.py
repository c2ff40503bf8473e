"""The sweep result: its layout (dims, coordinates, units, provenance), its equality with
the individual run_many results, and its round trip through NetCDF and zarr."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from millvib.cli.ranges import parse_severities
from millvib.errors import MillvibError
from millvib.io import read_dataset, write_dataset
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.simulate import run_many
from millvib.sweep import (
    Axis,
    SweepSpec,
    make_spec,
    plan_sweep,
    run_sweep,
)

SPEEDS = (100.0, 200.0, 300.0)
#: Tiny resolution rule, as in conftest.TINY (module-scoped fixtures cannot take it).
TINY = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4)


@pytest.fixture(scope="module")
def spec() -> SweepSpec:
    base = Parameters().with_fault(CompoundFault.preset("de3"))
    return make_spec(base, TINY, {"speed_rpm": SPEEDS}, 500.0, kind="waterfall",
                     duration_s=0.35, settle_s=0.25)


@pytest.fixture(scope="module")
def waterfall(spec: SweepSpec) -> xr.Dataset:
    return run_sweep(spec, workers=2)


def test_layout(waterfall: xr.Dataset) -> None:
    ds = waterfall
    assert ds["amplitude"].dims == ("speed_rpm", "frequency")
    assert ds["amplitude"].shape == (3, 51)  # 0.1 s window: 10 Hz bins, 0..500 Hz
    np.testing.assert_allclose(ds["frequency"].values, np.arange(51) * 10.0, rtol=1e-9)
    np.testing.assert_array_equal(ds["speed_rpm"].values, SPEEDS)
    for name in ("x2_p2p", "x2_mean", "a2_peak", "a2_rms", "a2_crest", "a2_kurtosis", "dt_s",
                 "n_steps"):
        assert ds[name].dims == ("speed_rpm",)
    for name in [*ds.data_vars, *ds.coords]:
        attrs = ds[name].attrs
        assert attrs.get("units") and attrs.get("long_name"), name
    assert ds["amplitude"].attrs["units"] == "m"
    assert ds["a2_peak"].attrs["units"] == "m/s^2"
    assert ds["speed_rpm"].attrs["units"] == "r/min"
    assert ds["frequency"].attrs["units"] == "Hz"
    assert np.all(ds["amplitude"].values >= 0) and np.all(np.isfinite(ds["amplitude"].values))


def test_provenance(waterfall: xr.Dataset, spec: SweepSpec) -> None:
    attrs = waterfall.attrs
    assert attrs["backend"] == "reference"
    assert attrs["millvib_schema_version"] == 3
    assert attrs["sweep_kind"] == "waterfall"
    assert attrs["sweep_digest"] == spec.digest
    assert attrs["settings.duration_s"] == 0.35 and attrs["settings.settle_s"] == 0.25
    assert attrs["fault.label"] == "de3"
    # the swept parameter's base value would be stale: the coordinate gives it
    assert "operation.speed_rpm" not in attrs and "operation.preload_y0_mm" in attrs
    saved = json.loads(attrs["sweep_spec_json"])
    assert saved == spec.to_dict()
    assert saved["axes"] == [{"name": "speed_rpm", "values": list(SPEEDS)}]
    assert json.loads(attrs["parameters_json"]) == dataclasses.asdict(spec.base)


def test_points_are_exact_variants(spec: SweepSpec) -> None:
    base = spec.base
    for i, n in enumerate(SPEEDS):
        expected = dataclasses.replace(
            base, operation=dataclasses.replace(base.operation, speed_rpm=n))
        assert spec.point(i) == expected


def test_equals_individual_run_many(waterfall: xr.Dataset, spec: SweepSpec) -> None:
    # The sweep asks run_many for half a bin beyond the last kept one, so that a bin that
    # lands a rounding error above --max-frequency (here 500.0000000000001 Hz) is kept by
    # every point alike.
    plan = plan_sweep(spec)
    results = run_many(spec.points(), spec.settings, max_frequency_hz=plan.request_max_hz)
    plain = run_many(spec.points()[:1], spec.settings, max_frequency_hz=500.0)[0]
    n = plain.amplitude.size
    np.testing.assert_array_equal(waterfall["amplitude"].values[0, :n], plain.amplitude)
    for i, r in enumerate(results):
        assert r.frequency_hz.size == waterfall.sizes["frequency"]
        np.testing.assert_allclose(r.frequency_hz, waterfall["frequency"].values, rtol=1e-12)
        np.testing.assert_array_equal(waterfall["amplitude"].values[i], r.amplitude)
        assert waterfall["x2_p2p"].values[i] == r.x2_p2p_m
        assert waterfall["x2_mean"].values[i] == r.x2_mean_m
        for key, value in r.indicators.as_dict().items():
            assert waterfall[f"a2_{key}"].values[i] == value
        assert waterfall["dt_s"].values[i] == r.dt_s
        assert waterfall["n_steps"].values[i] == r.n_steps


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_round_trip(waterfall: xr.Dataset, tmp_path: Path, suffix: str) -> None:
    path = write_dataset(waterfall, tmp_path / f"w{suffix}")
    back = read_dataset(path).load()
    xr.testing.assert_identical(back, waterfall)


def test_severity_sweep_coordinates(tmp_path: Path) -> None:
    faults = parse_severities("de1, 2/2.5/3.5")
    spec = make_spec(Parameters(), TINY, {"severity": faults}, 200.0, duration_s=0.2,
                     settle_s=0.15)
    ds = run_sweep(spec, workers=1)
    assert list(ds["severity"].values) == ["de1", "2/2.5/3.5"]
    assert ds["amplitude"].dims == ("severity", "frequency")
    assert float(ds["speed_rpm"]) == 100.0 and ds["speed_rpm"].attrs["units"] == "r/min"
    np.testing.assert_allclose(ds["inner_area_mm2"].values, np.pi * np.array([8.75, 8.75]))
    np.testing.assert_array_equal(ds["outer_width_mm"].values, [1.0, 2.0])
    for suffix in (".nc", ".zarr"):
        back = read_dataset(write_dataset(ds, tmp_path / f"s{suffix}")).load()
        assert [str(v) for v in back["severity"].values] == ["de1", "2/2.5/3.5"]
        np.testing.assert_array_equal(back["amplitude"].values, ds["amplitude"].values)


def test_grid_order_is_c_order() -> None:
    spec = make_spec(Parameters(), TINY, {"rollers": [34, 40], "contact_angle_deg": [10, 12, 14]},
                     duration_s=0.2, settle_s=0.1)
    assert spec.shape == (2, 3)
    p = spec.point(4)  # rollers[1], angles[1]
    assert p.bearing.rollers == 40 and p.bearing.contact_angle_deg == 12.0
    assert spec.axes[1].values == (10.0, 12.0, 14.0)  # one spelling: floats


def test_digest_follows_everything_that_changes_results() -> None:
    def digest(**changes: object) -> str:
        args: dict[str, object] = {"base": Parameters(), "settings": TINY,
                                   "grid": {"speed_rpm": [100, 200]}, "max_frequency_hz": 500.0,
                                   "duration_s": 0.2, "settle_s": 0.1}
        args.update(changes)
        return make_spec(**args).digest  # type: ignore[arg-type]

    first = digest()
    assert digest() == first
    assert digest(grid={"speed_rpm": [100.0, 200.0]}) == first  # same values, other spelling
    assert digest(kind="waterfall") == first  # the label does not change results
    assert digest(grid={"speed_rpm": [100, 210]}) != first
    assert digest(max_frequency_hz=400.0) != first
    assert digest(duration_s=0.25) != first
    assert digest(settings=dataclasses.replace(TINY, steps_per_period=9)) != first
    assert digest(base=Parameters().with_fault(CompoundFault.preset("de2"))) != first


def test_digest_follows_the_numerics_revision(monkeypatch: pytest.MonkeyPatch) -> None:
    """Parts and result files of an earlier stepping rule are not reused: the same spec
    under another numerics revision has another digest."""
    from millvib.sweep import spec as spec_module

    def digest() -> str:
        return make_spec(Parameters(), TINY, {"speed_rpm": [100, 200]}, 500.0,
                         duration_s=0.2, settle_s=0.1).digest

    first = digest()
    monkeypatch.setattr(spec_module, "NUMERICS_REVISION", spec_module.NUMERICS_REVISION + 1)
    assert digest() != first


def test_invalid_point_names_the_parameter() -> None:
    # The library names the parameter; the command line maps it to its flag (test_sweep_cli).
    # A value outside the field's declared bounds is refused with the axis.
    with pytest.raises(MillvibError, match=r"^rollers value 2: rollers = 2: .*3"):
        Axis("rollers", (34, 2))
    # One within the bounds that does not fit the base's bearing, when the point is built.
    spec = SweepSpec(base=Parameters(), settings=dataclasses.replace(TINY, duration_s=0.2),
                     axes=(Axis("rollers", (34, 90)),))
    with pytest.raises(MillvibError, match=r"^rollers value 90: rollers = 90: .*fit"):
        plan_sweep(spec)


def test_spec_needs_a_fixed_duration() -> None:
    with pytest.raises(MillvibError, match="fixed duration_s"):
        SweepSpec(base=Parameters(), settings=TINY, axes=(Axis("speed_rpm", (100.0,)),))


def test_max_frequency_beyond_nyquist_is_refused() -> None:
    spec = make_spec(Parameters(), TINY, {"speed_rpm": [100]}, 1e6, duration_s=0.2,
                     settle_s=0.1)
    with pytest.raises(MillvibError, match=r"^max_frequency_hz = 1e\+06: above the Nyquist"):
        plan_sweep(spec)


@pytest.mark.parametrize("bad", [
    {"grid": {"speed_rpm": [100, 100]}},
    {"grid": {"speed_rpm": []}},
    {"grid": {"speed": [100]}},
    {"grid": {"rollers": [34.5]}},
    {"grid": {"speed_rpm": [float("nan")]}},
    {"max_frequency_hz": -1.0},
    {"settle_s": 0.3},  # longer than the duration
])
def test_bad_specs_are_refused(bad: dict[str, object]) -> None:
    args: dict[str, object] = {"base": Parameters(), "settings": TINY,
                               "grid": {"speed_rpm": [100]}, "duration_s": 0.2,
                               "settle_s": 0.1}
    args.update(bad)
    with pytest.raises(MillvibError):
        make_spec(**args)  # type: ignore[arg-type]


def test_severity_axis_takes_preset_names() -> None:
    axis = Axis("severity", ("de1", "in2", "2/2.5/3.5", CompoundFault.preset("healthy")))
    assert axis.coordinate() == ["de1", "in2", "2/2.5/3.5", "healthy"]
    assert axis.values[1] == CompoundFault.preset("in2")
    with pytest.raises(MillvibError, match="severity = 'de9': unknown severity"):
        Axis("severity", ("de9",))
