"""millvib's NetCDF-4 writer: the file ``Dataset.to_netcdf(path, engine="h5netcdf")``
writes, byte for byte, without importing dask (:func:`write_netcdf`)."""

from __future__ import annotations

import os
from numbers import Number
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr


class _ArrayWriter:
    """Writes each variable's values as xarray's writer does for numpy data (``target[...] =
    source``), without asking whether they are dask arrays (which imports dask)."""

    def add(self, source: Any, target: Any, region: Any = None) -> None:
        target[region if region else ...] = source

    def sync(self) -> None:
        pass


#: Attribute values NetCDF can store (what ``to_netcdf`` accepts; bool is a Number).
_ATTR_TYPES = (str, Number, np.ndarray, np.number, list, tuple, bytes)


def _check_netcdf_names(ds: xr.Dataset) -> None:
    """Refuse, as ``to_netcdf`` does, variable and attribute names that are not non-empty
    strings and attribute values NetCDF cannot store (a programming error, not the user's)."""
    owners = [("the Dataset", ds.attrs)]
    for name, var in ds.variables.items():
        if not isinstance(name, str) or not name:
            raise TypeError(f"variable name {name!r}: NetCDF needs a non-empty string")
        owners.append((f"variable {name!r}", var.attrs))
    for owner, attrs in owners:
        for key, value in attrs.items():
            if not isinstance(key, str) or not key:
                raise TypeError(f"attribute {key!r} of {owner}: NetCDF needs a non-empty "
                                "string name")
            if not isinstance(value, _ATTR_TYPES):
                raise TypeError(f"attribute {key!r} of {owner} = {value!r}: NetCDF stores "
                                "numbers, strings, bytes, arrays and lists of them")


def _plain_variables(variables: Any) -> list[tuple[str, Any, Any, Any, dict[str, Any], Any]]:
    """Each variable as ``(name, dims, dtype, fill value, attributes, values)`` the way
    ``to_netcdf`` encodes it, for numpy variables of the kinds millvib makes: floats (NaN as
    ``_FillValue``, xarray's default), integers, and ``dtype=object`` arrays of strings
    (variable-length UTF-8). An empty list when any variable needs more of xarray's encoders
    (an encoding of its own, a fill value or missing value of its own, times, booleans,
    fixed-width strings, missing strings, another byte order)."""
    import h5py

    out: list[tuple[str, Any, Any, Any, dict[str, Any], Any]] = []
    for name, var in variables.items():
        attrs = dict(var.attrs)
        if var.encoding or "_FillValue" in attrs or "missing_value" in attrs:
            return []
        data = np.asarray(var.values)
        kind = data.dtype.kind
        if kind in "fiu" and data.dtype.isnative:
            fill = data.dtype.type(np.nan) if kind == "f" else None
            out.append((str(name), var.dims, data.dtype, fill, attrs, data))
        elif kind == "O" and data.size and all(type(v) is str for v in data.flat):
            out.append((str(name), var.dims, h5py.string_dtype(), None, attrs, data))
        else:
            return []
    return out


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str]) -> None:
    """Write ``ds`` to the NetCDF-4 file ``path``, byte for byte the file
    ``ds.to_netcdf(path, engine="h5netcdf")`` writes, without importing dask.array or
    dask.distributed (0.4-0.6 s of a command's start), which ``to_netcdf`` does for numpy
    data too: it asks dask which scheduler is active to pick a lock (that imports both), and
    its encoders make variables the way that imports dask.array.

    Variables of the kinds millvib makes (see :func:`_plain_variables`) are encoded as
    ``to_netcdf`` encodes them (xarray's ``coordinates`` attributes, NaN as the fill value of
    floats, strings of variable length) and written with h5netcdf in the order xarray writes
    them; ``tests/unit/test_io_netcdf.py`` holds the two byte-identical. Anything else goes
    through xarray's h5netcdf store (its encoders, HDF5's lock, no scheduler query), a
    Dataset of dask arrays through ``to_netcdf``."""
    if any(v.chunks is not None for v in ds.variables.values()):
        ds.to_netcdf(path, engine="h5netcdf")
        return
    _check_netcdf_names(ds)
    from xarray.conventions import encode_dataset_coordinates

    unlimited = ds.encoding.get("unlimited_dims")
    unlimited = [unlimited] if isinstance(unlimited, str) else list(unlimited or ())
    variables, attrs = encode_dataset_coordinates(ds)
    plain = [] if unlimited else _plain_variables(variables)
    if not plain and variables:
        from xarray.backends import H5NetCDFStore
        from xarray.backends.locks import HDF5_LOCK

        # The lock to_netcdf takes without dask: HDF5's library-wide one (its per-file
        # lock only matters to parallel writers of one file).
        store = H5NetCDFStore.open(os.fspath(path), mode="w", lock=HDF5_LOCK)
        try:
            store.store(variables, attrs, frozenset(), _ArrayWriter(), unlimited_dims=unlimited)
        finally:
            store.close()
        return
    import h5netcdf

    with h5netcdf.File(os.fspath(path), "w") as fh:
        for key, value in attrs.items():
            fh.attrs[key] = value
        sizes: dict[Any, int] = {}
        for var in variables.values():
            sizes.update(var.sizes)
        for dim, length in sizes.items():
            fh.dimensions[dim] = length
        for name, dims, dtype, fill, var_attrs, data in plain:
            nc_var = fh.create_variable(name, dimensions=dims, dtype=dtype, fillvalue=fill)
            for key, value in var_attrs.items():
                nc_var.attrs[key] = value
            nc_var[...] = data
