"""Global options (--version, -q, -v), progress off a terminal, --json on every command that
prints results, the sweeps' severity forms in ``simulate`` and one spelling of the figure
flag."""

from __future__ import annotations

import io
import json
import re
from importlib.metadata import version
from pathlib import Path
from types import SimpleNamespace

import pytest

from millvib.cli import main
from millvib.cli.app import ProgressDisplay, err_console, progress_display

#: A short run (0.1 s steady window).
SHORT = ["--speed", "1000", "--duration", "0.12", "--settle", "0.02"]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory, millvib_cli) -> Path:
    path = tmp_path_factory.mktemp("opts") / "run.nc"
    result = millvib_cli(["simulate", *SHORT, "--out", str(path)])
    assert result.code == 0, result.stderr
    return path


def test_version_is_the_installed_distribution(millvib_cli):
    result = millvib_cli(["--version"])
    assert result.code == 0
    assert result.stdout.strip() == f"millvib {version('millvib')}"


@pytest.mark.parametrize("args", [["-q", "simulate", *SHORT], ["simulate", *SHORT, "-q"],
                                  ["simulate", "--quiet", *SHORT]])
def test_quiet_leaves_stderr_empty(millvib_cli, args):
    result = millvib_cli(args)
    assert result.code == 0, result.stderr
    assert result.stderr == ""
    assert "Work roll" in result.stdout  # the results are still printed


def test_verbose_prints_the_plan(millvib_cli):
    result = millvib_cli(["-v", "simulate", *SHORT, "--json"])
    assert result.code == 0, result.stderr
    data = json.loads(result.stdout)
    m = re.search(r"plan: (\d+) output samples every ([0-9.e+-]+) s .*, (\d+) RK4 steps",
                  result.stderr)
    assert m is not None, result.stderr
    # Samples x interval = the simulated time the summary reports; the steps are the JSON's
    # (they follow the step rule, not the accelerometer's output samples).
    samples = int(m.group(1))
    assert samples == round(data["duration_s"] / data["dt_s"])
    assert int(m.group(3)) == data["integration_steps"] > 0


def test_quiet_and_verbose_together_are_refused(millvib_cli):
    result = millvib_cli(["-q", "-v", "frequencies"])
    assert result.code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "--quiet" in lines[0] and "--verbose" in lines[0]


def test_progress_off_a_terminal_is_plain_lines(millvib_cli, runs_in_subprocess):
    if not runs_in_subprocess:
        pytest.skip("needs the console script (stderr a pipe)")
    result = millvib_cli(["simulate", *SHORT])
    assert result.code == 0, result.stderr
    assert "\x1b" not in result.stderr and "━" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines and all(re.fullmatch(r"simulating: \d+% \([0-9.]+ s\)", ln) for ln in lines)
    assert lines[-1].startswith("simulating: 100%")


def test_plain_progress_every_ten_percent(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(err_console, "_file", stream)  # undone to None: sys.stderr again
    with progress_display(terminal=False) as display:
        update = display.task("work")
        for done in range(0, 1001, 7):
            update(done, 1000)
        update(1000, 1000)
    percents = [int(m) for m in re.findall(r"^work: (\d+)%", stream.getvalue(), re.M)]
    assert percents == list(range(0, 101, 10))


def test_progress_on_a_terminal_is_a_bar():
    with progress_display(terminal=True) as display:
        assert isinstance(display, ProgressDisplay)
        assert display._bar is not None


# --------------------------------------------------------------------------- --json


def test_frequencies_json(millvib_cli):
    result = millvib_cli(["frequencies", "--speed", "1225", "--json"])
    assert result.code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["speed_rpm"] == 1225.0
    assert data["f_axis_hz"] == pytest.approx(1225 / 60)


def test_config_check_json(tmp_path, millvib_cli):
    path = tmp_path / "mill.toml"
    path.write_text("[bearing]\nrollers = 40\n[fault]\nseverity = \"de3\"\n", encoding="utf-8")
    result = millvib_cli(["config", "check", str(path), "--json"])
    assert result.code == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["valid"] is True and data["rollers"] == 40
    assert data["fault"]["label"] == "de3" and data["fault"]["outer_width_mm"] == 3.0


def test_plot_json(run_file, tmp_path, millvib_cli):
    figure = tmp_path / "run.png"
    result = millvib_cli(["plot", str(run_file), "--plot", str(figure), "--json"])
    assert result.code == 0, result.stderr
    assert json.loads(result.stdout) == {"file": str(run_file), "kind": "run",
                                         "figure": str(figure), "max_frequency_hz": 1000.0}
    assert figure.read_bytes()[:4] == b"\x89PNG"


def test_reproduce_json(tmp_path, monkeypatch, capsys):
    """The summary of a reproduction (the pipeline replaced by a stand-in)."""
    import millvib.reproduce.reproduction as pipeline

    claims = [SimpleNamespace(verdict=v) for v in ("agree", "agree", "partly", "differ")]

    def fake(out_dir, quick, backend, notify, progress, calibrate=False,
             calibration_budget=None, f2=False):
        assert (calibrate, calibration_budget, f2) == (False, None, False)
        return (SimpleNamespace(figures=[("a.png", "a")] * 3, timings={"total": 2.0},
                                claims=claims, calibration=None, f2_study=None),
                out_dir / "report.md", out_dir / "report.html")

    monkeypatch.setattr(pipeline, "reproduce", fake)
    assert main(["reproduce", "--quick", "--out", str(tmp_path / "q"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdicts"] == {"agree": 2, "partly": 1, "differ": 1}
    assert data["claims"] == 4 and data["figures"] == 3 and data["profile"] == "quick"
    assert "calibration" not in data and "f2_study" not in data


# --------------------------------------------------------------------------- --severity


@pytest.mark.parametrize(("text", "label", "outer", "a", "b"), [
    ("2/5/7", "2/5/7", 2.0, 5.0, 7.0), ("de3", "de3", 3.0, 10.0, 14.0),
    ("healthy", "healthy", 0.0, 0.0, 0.0)])
def test_simulate_severity_forms(tmp_path, millvib_cli, text, label, outer, a, b):
    path = tmp_path / "run.nc"
    result = millvib_cli(["simulate", *SHORT, "--severity", text, "--out", str(path),
                          "--json"])
    assert result.code == 0, result.stderr
    assert json.loads(result.stdout)["severity"] == label
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert float(ds.attrs["fault.outer_width_mm"]) == outer
        assert float(ds.attrs["fault.inner_axial_mm"]) == a
        assert float(ds.attrs["fault.inner_circumferential_mm"]) == b


@pytest.mark.parametrize("text", ["de1:de3", "2/5", "de9"])
def test_simulate_bad_severity_is_one_line(millvib_cli, text):
    result = millvib_cli(["simulate", *SHORT, "--severity", text])
    assert result.code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "--severity" in lines[0] and "Traceback" not in result.stderr


# --------------------------------------------------------------------------- figure flag


@pytest.mark.parametrize("command", ["simulate", "waterfall", "indicators", "design", "plot"])
def test_the_figure_flag_is_plot_everywhere(millvib_cli, command):
    result = millvib_cli([command, "--help"])
    assert result.code == 0
    assert "--plot" in result.stdout


def test_plot_keeps_out_as_a_hidden_alias(run_file, tmp_path, millvib_cli):
    help_text = millvib_cli(["plot", "--help"]).stdout
    assert "--out" not in help_text
    figure = tmp_path / "alias.png"
    result = millvib_cli(["plot", str(run_file), "--out", str(figure)])
    assert result.code == 0, result.stderr
    assert figure.exists()
    both = millvib_cli(["plot", str(run_file), "--out", str(figure), "--plot", str(figure)])
    assert both.code == 2


def test_plot_of_an_incomplete_file_is_one_line(run_file, tmp_path, millvib_cli):
    import xarray as xr

    with xr.open_dataset(run_file, engine="h5netcdf") as ds:
        damaged = ds.load()
    del damaged.attrs["bpfo_hz"]
    path = tmp_path / "incomplete.nc"
    damaged.to_netcdf(path, engine="h5netcdf")
    figure = tmp_path / "f.png"
    result = millvib_cli(["plot", str(path), "--plot", str(figure)])
    assert result.code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "incomplete.nc" in lines[0] and "Traceback" not in result.stderr
    assert not figure.exists()
