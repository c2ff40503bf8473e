"""An output never replaces an input, and a folder's files that millvib did not write are
never overwritten: every command with an input file and ``--out``/``--plot`` refuses an
output that is that input by name, by another spelling of its path, by a symlink or by a
hard link; ``reproduce --out DIR`` refuses a folder holding a report or figure of the
user's. Each refusal is one line naming the flag, exit status 2, and the input unchanged."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from millvib.cli import main
from millvib.errors import MillvibError
from millvib.files import MANIFEST_NAME, FolderManifest, refuse_input_as_output, same_file
from millvib.reproduce.pipeline import reproduction_manifest
from progress_lines import error_lines

CSV = "time,a2\n" + "".join(f"{i / 51200.0!r},{(-1) ** i * 0.01}\n" for i in range(64))


def _aliases(tmp_path: Path, original: Path, suffix: str) -> list[Path]:
    """The same file as ``original`` under other names: another spelling of the path, a
    symlink and a hard link, each ending in ``suffix``."""
    link = tmp_path / f"link{suffix}"
    link.symlink_to(original)
    hard = tmp_path / f"hard{suffix}"
    os.link(original, hard)
    spelled = tmp_path / "sub" / ".." / original.name
    (tmp_path / "sub").mkdir(exist_ok=True)
    return [original, spelled, link, hard]


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str], flag: str) -> str:
    assert main(argv) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1, err
    assert err[0].startswith(f"error: {flag} = ") and "the same file as" in err[0], err
    return err[0]


@pytest.mark.parametrize("command", ["analyze", "identify"])
def test_recording_is_never_the_output(command: str, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    # a .nc "recording" (what simulate --out writes is allowed as an --out target in
    # general, so only the input check can protect it) and a CSV for --plot aliases
    rec = tmp_path / "rec.nc"
    rec.write_bytes(b"\x89HDF\r\n\x1a\n recording bytes")
    before = rec.read_bytes()
    for alias in _aliases(tmp_path, rec, ".nc"):
        line = _refused([command, str(rec), "--speed", "1225", "--out", str(alias)], capsys,
                        "--out")
        assert "the recording" in line
    assert rec.read_bytes() == before
    fig = tmp_path / "shot.png"
    fig.write_bytes(b"not really a png")
    fig_before = fig.read_bytes()
    _refused([command, str(fig), "--speed", "1225", "--plot", str(fig)], capsys, "--plot")
    assert fig.read_bytes() == fig_before


def test_plot_never_replaces_its_result_file(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    res = tmp_path / "run.nc"
    res.write_bytes(b"result bytes")
    link = tmp_path / "run.png"
    link.symlink_to(res)
    _refused(["plot", str(res), "--plot", str(link)], capsys, "--plot")
    assert res.read_bytes() == b"result bytes"


def test_runup_never_replaces_its_speed_table_or_config(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    table = tmp_path / "speeds.csv"
    table.write_text("time_s,speed_rpm\n0,300\n1,300\n1.5,400\n")
    for alias in _aliases(tmp_path, table, ".nc")[2:]:
        line = _refused(["runup", "--speed-table", str(table), "--out", str(alias)], capsys,
                        "--out")
        assert "--speed-table" in line
    cfg = tmp_path / "mill.toml"
    cfg.write_text("")
    link = tmp_path / "cfg.png"
    link.symlink_to(cfg)
    _refused(["simulate", "--config", str(cfg), "--plot", str(link)], capsys, "--plot")
    assert table.read_text().startswith("time_s")


@pytest.mark.parametrize("command", [["waterfall", "--speeds", "100"],
                                     ["indicators", "--severities", "de1"],
                                     ["design", "--rollers", "40", "--angles", "12"]])
def test_sweeps_never_replace_their_config(command: list[str], tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "mill.toml"
    cfg.write_text("# my mill\n")
    link = tmp_path / "fig.png"
    link.symlink_to(cfg)
    line = _refused([*command, "--config", str(cfg), "--out", str(tmp_path / "s.nc"),
                     "--plot", str(link)], capsys, "--plot")
    assert "--config" in line
    assert cfg.read_text() == "# my mill\n"


def test_plot_and_out_may_not_be_one_file(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    rec = tmp_path / "rec.csv"
    rec.write_text(CSV)
    target = tmp_path / "both.nc"
    target.write_bytes(b"x")
    link = tmp_path / "both.png"
    link.symlink_to(target)
    line = _refused(["analyze", str(rec), "--speed", "1225", "--out", str(tmp_path / "o.nc"),
                     "--plot", str(tmp_path / "o.nc")], capsys, "--plot")
    assert "--out" in line


def test_same_file_by_inode_and_by_path(tmp_path: Path) -> None:
    a = tmp_path / "a.nc"
    a.write_text("a")
    b = tmp_path / "b.nc"
    b.write_text("b")
    os.link(a, tmp_path / "h.nc")
    assert same_file(a, tmp_path / "h.nc")
    assert not same_file(a, b)
    # a target that does not exist yet is compared by its resolved path
    assert same_file(tmp_path / "new.nc", tmp_path / "x" / ".." / "new.nc")
    assert not same_file(tmp_path / "new.nc", a)
    with pytest.raises(MillvibError, match=r"--out = .*the same file as --config"):
        refuse_input_as_output(tmp_path / "h.nc", "--out", {"--config": a, "x": None})
    refuse_input_as_output(b, "--out", {"--config": a, "x": None})


# ----------------------------------------------------------------- reproduce --out DIR


@pytest.mark.parametrize("user_file", ["report.md", "report.html",
                                       "figures/fig05_de1_100rpm.png", "figures/mine.png"])
def test_reproduce_refuses_a_folder_with_the_users_files(user_file: str, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    out = tmp_path / "paper"
    target = out / user_file
    target.parent.mkdir(parents=True)
    target.write_text("the user's own notes")
    assert main(["reproduce", "--quick", "--out", str(out)]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and user_file in err[0] and "millvib did not write" in err[0], err
    assert target.read_text() == "the user's own notes"
    assert not (out / "data").exists()  # refused before any work


def test_manifest_allows_what_millvib_wrote_and_nothing_else(tmp_path: Path) -> None:
    m = FolderManifest(tmp_path)
    (tmp_path / "report.md").write_text("user")
    assert not m.owns("report.md")
    assert m.owns("absent.md")
    m.record("figures/a.png")
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "a.png").write_text("millvib's")
    again = FolderManifest(tmp_path)  # read back from the folder's list
    assert (tmp_path / MANIFEST_NAME).is_file()
    assert again.owns("figures/a.png") and again.owns(tmp_path / "figures" / "a.png")
    assert not again.owns("report.md")
    with pytest.raises(MillvibError, match=r"report\.md' exists and millvib did not write it"):
        again.check(["figures/a.png", "report.md"])
    # a listed name that became a symlink (to a file of the user's elsewhere) is refused
    (tmp_path / "figures" / "a.png").unlink()
    (tmp_path / "figures" / "a.png").symlink_to(tmp_path / "report.md")
    assert not FolderManifest(tmp_path).owns("figures/a.png")


def test_a_folder_an_earlier_millvib_filled_is_recognised(tmp_path: Path) -> None:
    (tmp_path / "report.md").write_text("# millvib reproduction of Hou et al. (2022)\n\nx\n")
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "fig20_indicators.png").write_bytes(b"png")
    m = reproduction_manifest(tmp_path)
    m.check(["report.md", "figures/fig20_indicators.png"])
    (tmp_path / "report.md").write_text("# My notes\n")
    with pytest.raises(MillvibError, match="millvib did not write"):
        reproduction_manifest(tmp_path).check(["report.md"])
