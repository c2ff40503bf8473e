"""Property-based checks of input validation: every invalid value is refused with one line
naming the key and exit status 2; every valid config is accepted."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given
from hypothesis import settings as _settings
from hypothesis import strategies as st

from millvib.cli import main
from millvib.config import parse_config

POSITIVE_KEYS = {
    "mill": ["m1", "m2", "m3", "k0", "k1", "k2", "k3"],
    "bearing": ["outer_diameter_mm", "bore_diameter_mm", "outer_race_diameter_mm",
                "roller_diameter_mm", "roller_length_mm", "stiffness_coefficient"],
    "run": ["speed_rpm"],
}
NON_NEGATIVE_KEYS = {"mill": ["c1", "c2", "c3"], "fault": ["outer_width_mm"]}

non_positive = st.one_of(
    st.floats(max_value=0.0, allow_nan=False, allow_infinity=False),
    st.just(float("inf")), st.just(float("-inf")), st.just(float("nan")),
)
negative = st.one_of(
    st.floats(max_value=-1e-12, allow_nan=False, allow_infinity=False),
    st.just(float("inf")), st.just(float("nan")),
)

def settings(max_examples: int) -> _settings:
    """Hypothesis settings of this module: capsys is drained before each example, so the
    function-scoped fixture is safe to share between examples."""
    return _settings(max_examples=max_examples, deadline=None,
                     suppress_health_check=[HealthCheck.function_scoped_fixture])


wrong_type = st.one_of(
    st.text(st.characters(categories=("L", "N", "P", "Zs")), max_size=5),
    st.booleans(),
    st.lists(st.integers(), max_size=2),
)


def _toml_literal(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a valid TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_toml_literal(v) for v in value) + "]"
    return str(value)


def _check_refused(tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str],
                   section: str, key: str, value: object) -> None:
    path = tmp_path_factory.mktemp("cfg") / "bad.toml"
    path.write_text(f"[{section}]\n{key} = {_toml_literal(value)}\n")
    capsys.readouterr()
    code = main(["config", "check", str(path)])
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, (section, key, value, captured)
    assert len(lines) == 1, lines
    assert key in lines[0], lines[0]
    assert "Traceback" not in captured.err


@settings(max_examples=60)
@given(data=st.data())
def test_non_positive_values_refused(data: st.DataObject,
                                     tmp_path_factory: pytest.TempPathFactory,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    section = data.draw(st.sampled_from(sorted(POSITIVE_KEYS)))
    key = data.draw(st.sampled_from(POSITIVE_KEYS[section]))
    _check_refused(tmp_path_factory, capsys, section, key, data.draw(non_positive))


@settings(max_examples=30)
@given(data=st.data())
def test_negative_values_refused(data: st.DataObject, tmp_path_factory: pytest.TempPathFactory,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    section = data.draw(st.sampled_from(sorted(NON_NEGATIVE_KEYS)))
    key = data.draw(st.sampled_from(NON_NEGATIVE_KEYS[section]))
    _check_refused(tmp_path_factory, capsys, section, key, data.draw(negative))


@settings(max_examples=30)
@given(rollers=st.one_of(st.integers(max_value=2), st.floats(allow_nan=True)))
def test_bad_roller_counts_refused(rollers: float, tmp_path_factory: pytest.TempPathFactory,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    _check_refused(tmp_path_factory, capsys, "bearing", "rollers", rollers)


@settings(max_examples=30)
@given(angle=st.one_of(st.floats(max_value=-1e-9), st.floats(min_value=45.0),
                       st.just(float("nan"))))
def test_bad_contact_angles_refused(angle: float, tmp_path_factory: pytest.TempPathFactory,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    _check_refused(tmp_path_factory, capsys, "bearing", "contact_angle_deg", angle)


@settings(max_examples=40)
@given(data=st.data())
def test_wrong_types_refused(data: st.DataObject, tmp_path_factory: pytest.TempPathFactory,
                             capsys: pytest.CaptureFixture[str]) -> None:
    section = data.draw(st.sampled_from(sorted(POSITIVE_KEYS)))
    key = data.draw(st.sampled_from(POSITIVE_KEYS[section]))
    _check_refused(tmp_path_factory, capsys, section, key, data.draw(wrong_type))


@settings(max_examples=30)
@given(key=st.from_regex(r"[a-z][a-z_]{0,12}", fullmatch=True),
       section=st.sampled_from(["mill", "bearing", "fault", "run"]))
def test_unknown_keys_refused(key: str, section: str, tmp_path_factory: pytest.TempPathFactory,
                              capsys: pytest.CaptureFixture[str]) -> None:
    from millvib.config import KEY_DOCS

    if key in KEY_DOCS[section]:
        return
    _check_refused(tmp_path_factory, capsys, section, key, 1.0)


@settings(max_examples=60)
@given(
    rollers=st.integers(min_value=3, max_value=50),  # 50 rollers of 49.8 mm fill dm = 805 mm
    angle=st.floats(min_value=0.0, max_value=44.9),
    outer=st.floats(min_value=0.0, max_value=10.0),
    axial=st.floats(min_value=0.0, max_value=26.82),
    circ=st.floats(min_value=0.0, max_value=40.0),
    speed=st.floats(min_value=1.0, max_value=5000.0),
)
def test_valid_configs_accepted(rollers: int, angle: float, outer: float, axial: float,
                                circ: float, speed: float) -> None:
    params, _ = parse_config({
        "bearing": {"rollers": rollers, "contact_angle_deg": angle},
        "fault": {"outer_width_mm": outer, "inner_axial_mm": axial,
                  "inner_circumferential_mm": circ},
        "run": {"speed_rpm": speed},
    })
    assert params.bearing.rollers == rollers
    assert params.fault.inner_axial_mm == axial
