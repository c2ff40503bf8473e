"""Errors name what the user typed: the flag for a value given as a flag, the config key
for a value from the config file."""

from __future__ import annotations

import pytest

from millvib.cli.app import _typed_flags, name_flags

#: (arguments, what the message must name, config keys it must not name).
CASES = [
    (["--settle", "5", "--duration", "1"], ["--settle", "--duration"],
     ["settle_s", "duration_s"]),
    (["--dt", "-1"], ["--dt"], ["dt_s"]),
    (["--dt", "0"], ["--dt"], ["dt_s"]),
    (["--inner-axes", "30", "4"], ["--inner-axes"], ["inner_axial_mm"]),
    (["--inner-axes", "3", "-4"], ["--inner-axes"], ["inner_circumferential_mm"]),
    (["--outer-width", "400"], ["--outer-width"], ["outer_width_mm"]),
    (["--duration", "-2"], ["--duration"], ["duration_s"]),
    (["--backend", "gpu"], ["--backend"], ["run.backend"]),
]


@pytest.mark.parametrize(("args", "named", "hidden"), CASES,
                         ids=[" ".join(c[0]) for c in CASES])
def test_error_names_the_flag(millvib_cli, args, named, hidden):
    result = millvib_cli(["simulate", *args])
    assert result.code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for flag in named:
        assert flag in lines[0]
    for key in hidden:
        assert key not in lines[0]


def test_value_from_the_config_keeps_its_key(tmp_path, millvib_cli):
    path = tmp_path / "wide.toml"
    path.write_text("[fault]\ninner_axial_mm = 30.0\n", encoding="utf-8")
    result = millvib_cli(["simulate", "--config", str(path), "--speed", "100"])
    assert result.code == 2
    assert "fault.inner_axial_mm" in result.stderr and "--inner-axes" not in result.stderr


def test_config_value_with_another_flag_keeps_its_key(tmp_path, millvib_cli):
    """The settling time from the file, the duration from a flag: each named as given."""
    path = tmp_path / "settle.toml"
    path.write_text("[run]\nsettle_s = 5.0\n", encoding="utf-8")
    result = millvib_cli(["simulate", "--config", str(path), "--duration", "1"])
    assert result.code == 2
    assert "settle_s" in result.stderr and "--duration" in result.stderr


def test_name_flags_rewrites_whole_keys_only():
    _typed_flags.clear()
    _typed_flags.update({"settle_s": "--settle", "dt_s": "--dt"})
    try:
        text = "run.settle_s = 5 and settings.dt_s = 1; settle_sx, min_dt_s stay"
        assert name_flags(text) == "--settle = 5 and --dt = 1; settle_sx, min_dt_s stay"
    finally:
        _typed_flags.clear()
