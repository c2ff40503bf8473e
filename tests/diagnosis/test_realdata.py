"""The diagnosis on real recordings with their labels (CWRU drive end, MFPT).

One case per labelled record of ``../shared/realdata`` (skipped with the reason when the folder
is not beside this clone). The rule follows the benchmark grades of the CWRU data (Smith and
Randall 2015; transcribed in the manifest): the normal record gives nothing (not even a
probable component); an inner or outer race fault graded Y, and every MFPT record, gives
exactly its race; a P-graded one its race or nothing; a ball fault gives ball (with or without
cage) or nothing, and never a race, not even as probable. "Gives" is the list of components
graded clear. The speed is the one the data set states: for MFPT the nominal 25 Hz, about
1 % above the shaft's true 24.8 Hz.
"""

from __future__ import annotations

import math

import pytest
from realdata import bearing, needs_realdata, record, records, samples

import millvib
from millvib.bearing.kinematics import characteristic_frequencies

pytestmark = needs_realdata
RACE = {"inner": "BPFI", "outer": "BPFO"}
NAMES = [r["file"].removesuffix(".npy") for r in records()] or ["none"]


def _analyse(rec, speed_factor=1.0):
    return millvib.analyze(samples(rec), rec["fs_hz"], rec["shaft_speed_rpm"] * speed_factor,
                           bearing=bearing(rec))


@pytest.mark.parametrize("name", NAMES)
def test_each_labelled_record_gets_what_its_label_and_grade_allow(name):
    rec = record(name)
    r = _analyse(rec)
    label = rec["label"]
    grade = rec.get("smith_randall_2015_grade_transcribed") or ""
    races = {"BPFO", "BPFI"}
    if label == "normal":
        assert r.detected == [] and r.probable == [], r
    elif label == "ball":
        assert set(r.detected) <= {"2xBSF", "FTF"}, r
        assert not races & set(r.detected + r.probable), r
    elif name.startswith("mfpt") or grade.startswith("Y"):
        assert r.detected == [RACE[label]], r
    else:
        assert r.detected in ([RACE[label]], []), r


@needs_realdata
def test_the_bearings_give_the_data_sets_published_multiples():
    """BPFO, BPFI, 2xBSF and FTF per shaft frequency from the geometry (millvib's kinematics)
    against the multiples the data sets publish."""
    for name in ("cwru_105", "mfpt_InnerRaceFault_vload_1"):
        rec = record(name)
        fr = characteristic_frequencies(bearing(rec), 60.0)  # 1 Hz shaft
        pub = rec["bearing_geometry"]["fault_multiples_of_shaft_freq"]
        for ours, key in ((fr.bpfo, "BPFO"), (fr.bpfi, "BPFI"), (2 * fr.bsf, "two_BSF"),
                          (fr.ftf, "FTF")):
            assert ours == pytest.approx(pub[key], rel=2e-4), key


@pytest.mark.parametrize("factor", [1.017, 1 / 1.017])
@pytest.mark.parametrize("name", ["cwru_130_outer", "cwru_105_inner", "cwru_234_outer"])
def test_a_stated_speed_1_7_percent_off_gives_the_same_race_and_says_so(name, factor):
    rec = record(name)
    r = _analyse(rec, factor)
    assert r.detected == [RACE[rec["label"]]], r
    assert r.speed_source == "shaft harmonics"
    assert r.speed_rpm_estimated == pytest.approx(rec["shaft_speed_rpm"], rel=2e-3)
    assert any("off the" in n and "searched at" in n for n in r.notes), r.notes


def test_the_mfpt_speed_is_taken_from_the_recording():
    """The MFPT shaft turns at about 24.82 Hz (the manifest's own estimate from the raw
    spectrum), not the stated 25 Hz; the speed used is that one, and the note says the stated
    speed is off."""
    rec = record("mfpt_OuterRaceFault_vload_1")
    r = _analyse(rec)
    truth = 60.0 * rec["verification"]["shaft_hz_estimated_from_spectrum"]
    assert r.speed_rpm_estimated == pytest.approx(truth, rel=2e-3)
    assert any("stated speed 1500" in n for n in r.notes), r.notes


def test_a_speed_tolerance_of_zero_takes_the_speed_as_stated():
    """--speed-tolerance 0: the lines at the stated speed exactly."""
    rec = record("cwru_130_outer")
    r = millvib.analyze(samples(rec), rec["fs_hz"], rec["shaft_speed_rpm"],
                        bearing=bearing(rec), speed_tolerance=0)
    assert r.speed_source == "stated" and r.speed_rpm_estimated == rec["shaft_speed_rpm"]
    assert math.isclose(r.frequencies.f_axis, rec["shaft_speed_rpm"] / 60.0)


def test_a_search_window_without_a_peak_prints_no_peak_rather_than_minus_infinity(
        millvib_main):
    """The FTF fundamental of record 130 lies in a squared-envelope window of a few bins that
    holds no local maximum (amplitude 0 in --json): the text table says so."""
    import json
    from pathlib import Path

    from realdata import DATA

    rec = record("cwru_130_outer")
    config = Path(__file__).resolve().parents[2] / "examples" / "cwru-6205.toml"
    args = ["analyze", str(DATA / rec["file"]), "--fs", str(rec["fs_hz"]), "--speed",
            str(rec["shaft_speed_rpm"]), "--units", "g", "--config", str(config)]
    d = json.loads(millvib_main([*args, "--json"]).stdout)
    ftf = [ln for ln in d["lines"] if (ln["name"], ln["harmonic"], ln["spectrum"])
           == ("FTF", 1, "envelope")]
    assert len(ftf) == 1 and ftf[0]["amplitude"] == 0, ftf
    r = millvib_main(args)
    assert r.code == 0, r.stderr
    rows = [ln for ln in r.stdout.splitlines()
            if [c.strip() for c in ln.split("│")[1:4]] == ["FTF", "1", "envelope"]]
    assert len(rows) == 1, r.stdout
    assert "no peak" in rows[0] and "inf" not in rows[0], rows[0]
