"""Every bad input ends as exit status 2 and one line on stderr naming what is wrong."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from millvib.cli import main

#: Config files used by the cases, by name.
CONFIGS = {
    "negative_mass.toml": "[mill]\nm1 = -7.59e4\n",
    "two_rollers.toml": "[bearing]\nrollers = 2\n",
    "angle_50.toml": "[bearing]\ncontact_angle_deg = 50.0\n",
    "wide_inner_pit.toml": "[fault]\ninner_axial_mm = 30.0\n",
    "unknown_key.toml": "[bearing]\nrollerz = 42\n",
    "unknown_section.toml": "[solver]\ndt_s = 1e-5\n",
    "malformed.toml": "[bearing\nrollers = 42\n",
}

#: (case id, arguments with {dir} for the config folder, text the message must name).
CASES = [
    ("negative mass", ["config", "check", "{dir}/negative_mass.toml"], "mill.m1"),
    ("rollers=2", ["config", "check", "{dir}/two_rollers.toml"], "bearing.rollers"),
    ("contact angle 50", ["frequencies", "--config", "{dir}/angle_50.toml"],
     "bearing.contact_angle_deg"),
    ("inner pit wider than the roller", ["config", "check", "{dir}/wide_inner_pit.toml"],
     "fault.inner_axial_mm"),
    ("unknown key", ["config", "check", "{dir}/unknown_key.toml"], "bearing.rollerz"),
    ("malformed TOML", ["config", "check", "{dir}/malformed.toml"], "malformed.toml"),
    ("missing config file", ["simulate", "--config", "{dir}/missing.toml"], "missing.toml"),
    ("--speed -5", ["frequencies", "--speed", "-5"], "--speed"),
    ("--speed abc", ["frequencies", "--speed", "abc"], "--speed"),
    ("--severity de9", ["simulate", "--severity", "de9"], "severity"),
    ("unknown option", ["frequencies", "--bogus"], "--bogus"),
    ("unknown section", ["config", "check", "{dir}/unknown_section.toml"], "[solver]"),
]

@pytest.fixture(scope="module")
def config_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("configs")
    for name, text in CONFIGS.items():
        (folder / name).write_text(text, encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def results(config_dir, millvib_cli, runs_in_subprocess):
    """Every case run once; subprocesses run side by side."""
    jobs = {cid: [a.replace("{dir}", str(config_dir)) for a in args]
            for cid, args, _ in CASES}
    workers = 4 if runs_in_subprocess else 1
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {cid: pool.submit(millvib_cli, args) for cid, args in jobs.items()}
        return {cid: f.result() for cid, f in futures.items()}


@pytest.mark.parametrize(("cid", "key"), [pytest.param(cid, key, id=cid)
                                          for cid, _, key in CASES])
def test_bad_input_exits_2_with_one_line(results, cid, key):
    r = results[cid]
    assert "Traceback" not in r.stderr
    assert r.code == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].strip(), r.stderr
    assert key in lines[0]
    assert lines[0].startswith("error: ")


def test_error_message_is_printed_verbatim(capsys):
    code = main(["frequencies", "--speed", "-5"])
    err = capsys.readouterr().err
    assert code == 2
    # The message of millvib.cli.commands.with_speed ends with the unit in brackets.
    assert err.strip().endswith("[r/min]")


def test_template_passes_check(tmp_path, millvib_cli):
    template = millvib_cli(["config", "template"])
    assert template.code == 0, template.stderr
    path = tmp_path / "template.toml"
    path.write_text(template.stdout, encoding="utf-8")
    check = millvib_cli(["config", "check", str(path)])
    assert check.code == 0, check.stderr
    assert "valid" in check.stdout
    assert check.stderr == ""


def test_table_headers_keep_their_units(capsys):
    code = main(["frequencies", "--speed", "1225"])
    out = capsys.readouterr().out
    assert code == 0
    assert "BPFO" in out
    # The resonance table's first column (millvib.cli.commands.frequencies).
    assert "speed [r/min]" in out
