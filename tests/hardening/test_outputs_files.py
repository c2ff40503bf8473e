"""Result files as a hostile user meets them: foreign targets never replaced, atomic zarr
swaps under a kill, the suffix and the format agreeing, damaged files refused, a full disk,
and output paths checked before anything is computed."""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from millvib.cli import main
from millvib.errors import MillvibError
from millvib.io import SCHEMA_VERSION, read_dataset, write_dataset
from progress_lines import error_lines

#: A short simulate command (fast backend, a few hundredths of a second simulated).
SIMULATE = ["simulate", "--speed", "1000", "--duration", "0.05", "--settle", "0.02"]


def _dataset(value: float) -> xr.Dataset:
    """A small result-like Dataset, built here (not by millvib), holding ``value``."""
    return xr.Dataset(
        {"amplitude": (("frequency",), np.full(64, value)),
         "x2": (("time",), np.linspace(0.0, value, 200))},
        coords={"frequency": np.arange(64.0), "time": np.arange(200) * 1e-3},
        attrs={"millvib_schema_version": SCHEMA_VERSION, "note": "test"})


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


# --------------------------------------------------------------------------- 1. foreign targets


@pytest.mark.parametrize("kind", ["folder.zarr", "file.nc", "folder.nc", "file.zarr"])
def test_foreign_output_is_never_replaced(kind: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / f"precious-{kind}"
    if kind.startswith("folder"):
        target.mkdir()
        (target / "notes.txt").write_text("x")
    else:
        target.write_text("my own data")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    for argv in ([*SIMULATE, "--out", str(target)],
                 ["waterfall", "--speeds", "100", "--duration", "0.2", "--settle", "0.1",
                  "--out", str(target)]):
        assert main(argv) == 2
        line = _one_line(capsys)
        assert line.startswith(f"error: --out = {str(target)!r}: an existing ")
        assert "not a" in line and "millvib wrote" in line and "left untouched" in line
    with pytest.raises(MillvibError, match="left untouched"):
        write_dataset(_dataset(1.0), target)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    if kind.startswith("folder"):
        assert (target / "notes.txt").read_text() == "x"
    else:
        assert target.read_text() == "my own data"


@pytest.mark.parametrize("name", ["mine.nc", "mine.zarr"])
def test_own_output_is_replaced(name: str, tmp_path: Path) -> None:
    target = tmp_path / name
    write_dataset(_dataset(1.0), target)
    write_dataset(_dataset(2.0), target)
    assert float(read_dataset(target)["amplitude"].values[0]) == 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no temporaries left


# --------------------------------------------------------------------------- 2. atomic zarr swap

KILL_AT = """
import os, sys
import numpy as np, xarray as xr
import millvib.files as files
from millvib.io import SCHEMA_VERSION, write_dataset

def ds(v):
    return xr.Dataset({"amplitude": (("frequency",), np.full(64, v))},
                      coords={"frequency": np.arange(64.0)},
                      attrs={"millvib_schema_version": SCHEMA_VERSION})

target, step = sys.argv[1], int(sys.argv[2])
write_dataset(ds(1.0), target)  # the old store
calls = {"replace": 0}
real_replace, real_rmtree = files.os.replace, files.shutil.rmtree
name = os.path.basename(target)
def replace(a, b, **kw):
    if name in (os.path.basename(a), os.path.basename(b)):  # the swap's renames only
        if calls["replace"] == step:
            os._exit(9)  # a kill: no clean-up runs
        calls["replace"] += 1
    real_replace(a, b, **kw)
def rmtree(p, *args, **kwargs):
    if step == 2 and str(p).endswith(".old"):
        os._exit(9)  # killed after both renames, before the old store is removed
    real_rmtree(p, *args, **kwargs)
if step == -1:  # killed in the middle of writing the new store
    real_to_zarr = xr.Dataset.to_zarr
    def half(self, store, **kw):
        real_to_zarr(self, store, **kw)
        os.remove(os.path.join(store, "amplitude", "c", "0"))
        os._exit(9)
    xr.Dataset.to_zarr = half
files.os.replace, files.shutil.rmtree = replace, rmtree
write_dataset(ds(2.0), target)
"""


@pytest.mark.parametrize("step", [-1, 0, 1, 2])
def test_a_kill_during_a_zarr_swap_leaves_one_store_whole(step: int, tmp_path: Path) -> None:
    script = tmp_path / "kill.py"
    script.write_text(KILL_AT)
    target = tmp_path / "run.zarr"
    proc = subprocess.run([sys.executable, str(script), str(target), str(step)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 9, proc.stderr
    if step == 1:  # killed between the renames: only the old store, set aside, exists
        assert not target.exists() and any(p.name.endswith(".old") for p in tmp_path.iterdir())
    value = float(read_dataset(target)["amplitude"].values[0])  # verifies the whole store
    # Killed before the new store was renamed in: the old one; after: the new one.
    assert value == (2.0 if step == 2 else 1.0)
    write_dataset(_dataset(3.0), target)  # the next write cleans up and succeeds
    assert float(read_dataset(target)["amplitude"].values[0]) == 3.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kill.py", "run.zarr"]


# --------------------------------------------------------------------------- 3. suffix = format


def test_unknown_suffix_is_refused_naming_path_and_suffixes(tmp_path: Path) -> None:
    for name in ("x.txt", "x", "x.nc4", "x.zarr.bak"):
        with pytest.raises(MillvibError) as info:
            write_dataset(_dataset(1.0), tmp_path / name)
        message = str(info.value)
        assert repr(str(tmp_path / name)) in message
        assert ".nc" in message and ".zarr" in message
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["run.ZARR", "run.Zarr", "run.NC", "run.nc"])
def test_suffix_decides_the_format_in_any_case(name: str, tmp_path: Path) -> None:
    target = tmp_path / name
    assert main([*SIMULATE, "--out", str(target)]) == 0
    if name.lower().endswith(".zarr"):
        assert target.is_dir() and (target / "zarr.json").is_file()
    else:
        assert target.is_file() and target.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"
    assert read_dataset(target)["x2"].size > 0


# --------------------------------------------------------------------------- 4. damaged files


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("good")
    files = {"nc": folder / "run.nc", "zarr": folder / "run.zarr"}
    for path in files.values():
        assert main([*SIMULATE, "--out", str(path)]) == 0
    return files


def _damage(how: str, good: dict[str, Path], tmp_path: Path) -> Path:
    if how == "missing zarr chunk":
        path = tmp_path / "run.zarr"
        shutil.copytree(good["zarr"], path)
        chunks = sorted((path / "amplitude" / "c").rglob("*"))
        next(p for p in chunks if p.is_file()).unlink()
        return path
    path = tmp_path / "run.nc"
    shutil.copy(good["nc"], path)
    data = bytearray(path.read_bytes())
    if how == "flipped byte":
        # A byte inside the stored x2 samples (located by their bytes, not by a library).
        x2 = xr.open_dataset(good["nc"], engine="h5netcdf")["x2"].values
        at = bytes(data).find(x2[len(x2) // 2 : len(x2) // 2 + 4].tobytes())
        assert at > 0
        data[at + 3] ^= 0x10
        path.write_bytes(bytes(data))
    elif how == "truncated":
        path.write_bytes(bytes(data[: len(data) // 2]))
    elif how == "missing variable":
        with xr.open_dataset(good["nc"], engine="h5netcdf") as ds:
            kept = ds.load()
        path.unlink()
        kept.drop_vars("a2").to_netcdf(path, engine="h5netcdf")  # attributes kept
    return path


@pytest.mark.parametrize("how", ["missing zarr chunk", "flipped byte", "truncated",
                                 "missing variable"])
def test_damaged_file_is_refused_naming_it(how: str, good: dict[str, Path], tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    path = _damage(how, good, tmp_path)
    with pytest.raises(MillvibError, match="damaged or incomplete") as info:
        read_dataset(path)
    assert repr(str(path)) in str(info.value)
    figure = tmp_path / "f.png"
    assert main(["plot", str(path), "--out", str(figure)]) == 2
    line = _one_line(capsys)
    assert line.startswith(f"error: {str(path)!r}: damaged or incomplete result file")
    assert not figure.exists()


# --------------------------------------------------------------------------- 5. full disk


@pytest.mark.parametrize("name", ["run.nc", "run.zarr"])
def test_too_little_free_space_is_refused_before_writing(
        name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / name
    write_dataset(_dataset(1.0), target)
    monkeypatch.setattr("millvib.io.store.shutil.disk_usage",
                        lambda _p: shutil._ntuple_diskusage(10**9, 10**9 - 4096, 4096))
    with pytest.raises(MillvibError, match=r"MiB needed but .* MiB free"):
        write_dataset(_dataset(2.0), target)
    assert main([*SIMULATE, "--out", str(target)]) == 2
    assert f"cannot write {str(target)!r}" in _one_line(capsys)
    assert float(read_dataset(target)["amplitude"].values[0]) == 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


@pytest.mark.parametrize("name", ["run.nc", "run.zarr"])
def test_enospc_while_writing_keeps_the_old_file(name: str, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / name
    write_dataset(_dataset(1.0), target)

    def full(self: xr.Dataset, path: object, *args: object, **kwargs: object) -> None:
        p = Path(str(path))
        (p / "partial" if p.is_dir() else p).write_bytes(b"half")  # something written first
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    if name.endswith(".nc"):
        monkeypatch.setattr("millvib.io.netcdf.write_netcdf", full)
    else:
        monkeypatch.setattr(xr.Dataset, "to_zarr", full)
    with pytest.raises(MillvibError, match=rf"^cannot write {str(target)!r}: No space left"):
        write_dataset(_dataset(2.0), target)
    assert main([*SIMULATE, "--out", str(target)]) == 2
    line = _one_line(capsys)
    assert line == (f"error: cannot write {str(target)!r}: No space left on device; "
                    "nothing was changed there")
    assert float(read_dataset(target)["amplitude"].values[0]) == 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # temporaries removed


# --------------------------------------------------------------------------- 7. paths up front


def _paths(case: str, tmp_path: Path) -> Path:
    if case == "existing folder":
        (tmp_path / "out.nc").mkdir()
        return tmp_path / "out.nc"
    if case == "missing folder":
        return tmp_path / "gone" / "out.nc"
    if case == "name too long for .parts":
        return tmp_path / ("w" * 247 + ".nc")  # 250 bytes; with ".parts" 256 > 255
    raise AssertionError(case)


@pytest.mark.parametrize("case", ["existing folder", "missing folder",
                                  "name too long for .parts"])
def test_sweep_output_path_is_checked_before_computing(
        case: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    out = _paths(case, tmp_path)

    def no_runs(*args: object, **kwargs: object) -> None:
        raise AssertionError("a run started before the output path was checked")

    monkeypatch.setattr("millvib.sweep.executors.run_many", no_runs)
    assert main(["waterfall", "--speeds", "100,200", "--duration", "0.2", "--settle", "0.1",
                 "--out", str(out)]) == 2
    line = _one_line(capsys)
    assert line.startswith(f"error: --out = {str(out)!r}: ")
    assert ".tmp" not in line
    assert {"existing folder": "existing folder", "missing folder": "does not exist",
            "name too long for .parts": "'.parts' suffix"}[case] in line
    assert sorted(p.name for p in tmp_path.iterdir()) == (["out.nc"] if case == "existing folder"
                                                          else [])


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into any folder")
def test_unwritable_folder_is_refused(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main([*SIMULATE, "--out", str(locked / "run.nc")]) == 2
        assert "is not writable" in _one_line(capsys)
    finally:
        locked.chmod(0o700)


# --------------------------------------------------------------------------- versions, CF


def test_previous_schema_version_is_refused_with_how_to_regenerate(tmp_path: Path) -> None:
    old = tmp_path / "old.nc"
    ds = _dataset(1.0)
    ds.attrs["millvib_schema_version"] = 1
    ds.to_netcdf(old, engine="h5netcdf")  # as millvib 1 wrote it: no marker, no checksum
    with pytest.raises(MillvibError, match=r"schema version 1 .* write it again"):
        read_dataset(old)
    write_dataset(_dataset(2.0), old)  # a millvib file of version 1 may be replaced
    assert float(read_dataset(old)["amplitude"].values[0]) == 2.0


@pytest.mark.parametrize(("kind", "command"), [
    (None, "millvib simulate ... --out"), ("waterfall", "millvib waterfall ... --out"),
    ("indicators", "millvib indicators ... --out"), ("design", "millvib design ... --out"),
    ("runup", "millvib runup ... --out")])
def test_version_2_file_is_refused_naming_the_command_to_write_it_again(
        tmp_path: Path, kind: str | None, command: str) -> None:
    old = tmp_path / "v2.nc"
    ds = xr.Dataset({"p2p": (("speed_rpm",), np.ones(3))},  # the version-2 sweep names
                    coords={"speed_rpm": [100.0, 200.0, 300.0]},
                    attrs={"millvib_schema_version": 2, "millvib_file": "millvib result file"})
    if kind == "runup":
        ds.attrs["millvib_kind"] = kind
    elif kind is not None:
        ds.attrs["sweep_kind"] = kind
    ds.to_netcdf(old, engine="h5netcdf")
    with pytest.raises(MillvibError) as err:
        read_dataset(old)
    text = str(err.value)
    assert "schema version 2" in text and "expects 3" in text and "write it again" in text
    assert command in text and str(old) in text


def test_files_carry_cf_global_attributes(good: dict[str, Path]) -> None:
    from millvib import __version__

    with xr.open_dataset(good["nc"], engine="h5netcdf") as ds:  # read without millvib
        assert ds.attrs["Conventions"].startswith("CF-")
        assert ds.attrs["source"] == f"millvib {__version__}"
        assert __version__ in ds.attrs["history"] and ds.attrs["title"]
        assert ds.attrs["millvib_file"] == "millvib result file"
        assert ds["x2"].attrs["units"] == "m"
