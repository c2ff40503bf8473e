"""millvib's NetCDF writer (:func:`millvib.io.write_netcdf`) against xarray's own.

The writer encodes millvib's numpy variables itself so that writing a file imports neither
dask nor dask.distributed; the file must be the one ``Dataset.to_netcdf(engine="h5netcdf")``
writes, byte for byte, and the Datasets millvib builds must be those xarray's converting
constructor builds from the same arrays.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from xarray.conventions import encode_dataset_coordinates

from millvib.io import result_to_dataset, write_dataset, write_netcdf
from millvib.io.netcdf import _plain_variables
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.simulate import simulate
from millvib.sweep import Axis, make_spec, run_sweep

#: Tiny reference-backend runs (the sweeps' test settings): the tests compare files, not
#: physics.
TINY = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4,
                      duration_s=0.06, settle_s=0.02)


@pytest.fixture(scope="module")
def made() -> dict[str, xr.Dataset]:
    """A run and one sweep of each kind, as millvib builds them."""
    base = Parameters().with_fault(CompoundFault.preset("de3")).with_speed(300.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the windows are far too short for fault lines
        run = result_to_dataset(simulate(base, TINY))
        return {
            "run": run,
            "waterfall": run_sweep(make_spec(base, TINY, [Axis("speed_rpm", (300.0, 320.0))],
                                             500.0, kind="waterfall")),
            "indicators": run_sweep(make_spec(
                base, TINY, [Axis("severity", (CompoundFault.preset("de1"),
                                               CompoundFault.preset("de2")))],
                500.0, kind="indicators")),
            "design": run_sweep(make_spec(base, TINY, [Axis("rollers", (14, 16)),
                                                       Axis("contact_angle_deg", (10.0,))],
                                          500.0, kind="design")),
        }


@pytest.mark.parametrize("kind", ["run", "waterfall", "indicators", "design"])
def test_millvib_files_are_those_of_to_netcdf(made: dict[str, xr.Dataset], kind: str,
                                              tmp_path: Path) -> None:
    ds = made[kind]
    variables, _ = encode_dataset_coordinates(ds)
    assert _plain_variables(variables), "millvib's own variables take the plain path"
    ours, theirs = tmp_path / "ours.nc", tmp_path / "theirs.nc"
    write_netcdf(ds, ours)
    ds.to_netcdf(theirs, engine="h5netcdf")
    assert ours.read_bytes() == theirs.read_bytes()
    with xr.open_dataset(ours, engine="h5netcdf") as back:
        assert back.load().identical(ds)


@pytest.mark.parametrize("kind", ["run", "waterfall", "indicators", "design"])
def test_datasets_are_those_of_the_converting_constructor(made: dict[str, xr.Dataset],
                                                          kind: str) -> None:
    """Variables made straight from numpy arrays equal those xarray converts (dtypes,
    values, attributes, coordinates, indexes)."""
    ds = made[kind]
    rebuilt = xr.Dataset(
        {n: (v.dims, np.array(v.values), dict(v.attrs)) for n, v in ds.data_vars.items()},
        coords={n: (v.dims, np.array(v.values), dict(v.attrs)) for n, v in ds.coords.items()},
        attrs=ds.attrs)
    assert rebuilt.identical(ds)
    for name, var in ds.variables.items():
        assert var.dtype == rebuilt[name].dtype, name
    assert list(ds.xindexes) == list(rebuilt.xindexes)


def test_other_variables_go_through_xarrays_encoders(made: dict[str, xr.Dataset],
                                                     tmp_path: Path) -> None:
    """A file read back (its variables carry encodings), booleans, missing strings,
    float32, unlimited dimensions and an empty Dataset: still to_netcdf's bytes."""
    read = tmp_path / "read.nc"
    made["run"].to_netcdf(read, engine="h5netcdf")
    unlimited = xr.Dataset({"f": ("x", np.arange(3.0))})
    unlimited.encoding["unlimited_dims"] = {"x"}
    with xr.open_dataset(read, engine="h5netcdf") as back:
        cases = {
            "read back": back.load(),
            "bool": xr.Dataset({"b": ("x", np.array([True, False]))}),
            "missing string": xr.Dataset({"s": ("x", np.array(["a", None], dtype=object))}),
            "float32 and labels": xr.Dataset(
                {"f": ("x", np.arange(3, dtype=np.float32))},
                coords={"x": [1, 2, 3], "lab": ("x", np.array(["p", "q", "r"], dtype=object))},
                attrs={"list": [1, 2], "array": np.arange(3.0), "text": "t"}),
            "unlimited": unlimited,
            "empty": xr.Dataset(attrs={"a": 1}),
        }
        for name, ds in cases.items():
            ours, theirs = tmp_path / "ours.nc", tmp_path / "theirs.nc"
            write_netcdf(ds, ours)
            ds.to_netcdf(theirs, engine="h5netcdf")
            assert ours.read_bytes() == theirs.read_bytes(), name
            ours.unlink()
            theirs.unlink()


def test_what_netcdf_cannot_store_is_refused(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match=r"attribute 'bad' of the Dataset = None"):
        write_netcdf(xr.Dataset(attrs={"bad": None}), tmp_path / "a.nc")
    with pytest.raises(TypeError, match=r"attribute '' of variable 'v'"):
        write_netcdf(xr.Dataset({"v": ("x", np.zeros(2), {"": 1})}), tmp_path / "b.nc")


def test_write_dataset_still_reads_back(made: dict[str, xr.Dataset], tmp_path: Path) -> None:
    from millvib.io import read_dataset

    path = write_dataset(made["indicators"], tmp_path / "ind.nc")
    back = read_dataset(path)
    assert back.identical(made["indicators"])


@pytest.mark.parametrize("frequency_hz", [5.0, 120.0, 388.0, 499.0])
def test_largest_near_is_the_largest_amplitude_in_the_band(made: dict[str, xr.Dataset],
                                                           frequency_hz: float) -> None:
    """Against a search with xarray's own selection, over every point of the band."""
    from millvib.sweep import largest_near

    ds = made["waterfall"]
    f = ds["frequency"].values
    half = max(0.05 * frequency_hz, float(f[1] - f[0]))
    band = ds["amplitude"].sel(frequency=slice(frequency_hz - half, frequency_hz + half))
    best = band.where(band == band.max(), drop=True)
    hit = largest_near(ds, frequency_hz)
    assert hit == {"amplitude_m": float(best.values.ravel()[0]),
                   "speed_rpm": float(best["speed_rpm"].values[0]),
                   "frequency_hz": float(best["frequency"].values[0])}
