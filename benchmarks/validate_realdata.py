"""Run ``millvib analyze`` on the labelled real recordings and write docs/validation.md.

The recordings (CWRU drive end, MFPT) live outside the repository, in a ``shared/realdata``
folder beside the repository's folder (or the folder given with ``--data``); each is
analysed exactly as a user would from the command line (``--fs``, ``--speed`` as the data
set states them, ``--units g`` and the bearing config of its data set from ``examples/``).
The page is written from this run, never by hand:

    python benchmarks/validate_realdata.py            # prints the table, writes the page
    python benchmarks/validate_realdata.py --check    # exit 1 when a record breaks its rule
    python benchmarks/validate_realdata.py --speed-factor 1.041   # speeds stated 4.1 % high

The rule per record (the benchmark's grades, Smith and Randall 2015): the normal record gives
nothing; an inner or outer race fault graded Y, and every MFPT record, gives exactly its race;
a P-graded one its race or nothing; a ball fault gives ball (with or without cage) or nothing,
never a race. "Gives" is the list of components graded clear.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "realdata"
CONFIG = {"CWRU": ROOT / "examples" / "cwru-6205.toml", "MFPT": ROOT / "examples" / "mfpt.toml"}
RACE = {"inner": "BPFI", "outer": "BPFO"}


def expected(record: dict) -> tuple[str, list[list[str]]]:
    """(what the rule says, the allowed lists of clear lines) of one manifest record."""
    label = record["label"]
    grade = record.get("smith_randall_2015_grade_transcribed")
    if label == "normal":
        return "nothing", [[]]
    if label == "ball":
        return "roller (with or without cage) or nothing", [[], ["2xBSF"], ["2xBSF", "FTF"],
                                                            ["FTF"]]
    race = RACE[label]
    if record["file"].startswith("mfpt") or (grade or "").startswith("Y"):
        return f"exactly {race}", [[race]]
    return f"{race} or nothing", [[race], []]


def dataset(record: dict) -> str:
    return "MFPT" if record["file"].startswith("mfpt") else "CWRU"


def analyse(record: dict, data: Path, millvib: str, factor: float = 1.0) -> dict:
    cmd = [millvib, "analyze", str(data / record["file"]), "--fs", repr(record["fs_hz"]),
           "--speed", repr(record["shaft_speed_rpm"] * factor), "--units", "g",
           "--config", str(CONFIG[dataset(record)]), "--json"]
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        raise SystemExit(f"{record['file']}: millvib analyze failed: {r.stderr.strip()}")
    return json.loads(r.stdout)


def row(record: dict, d: dict) -> tuple[str, bool]:
    rule, allowed = expected(record)
    ok = sorted(d["detected"]) in [sorted(a) for a in allowed]
    comps = []
    for c in d["components"]:
        ev = ", ".join(f"{k}: {v:.0f}" for k, v in c["harmonics_snr_db"].items())
        part = f"{c['line']} {c['grade']}" + (f" (SNR dB {ev}" if ev else "")
        if ev:
            part += f"; {c['sidebands']} sb)" if c["line"] == "BPFI" else ")"
        comps.append(part)
    grade = record.get("smith_randall_2015_grade_transcribed") or "-"
    speed = f"{d['speed_rpm']:g} -> {d['speed_rpm_estimated']:.5g}"
    text = (f"| {record['file'].removesuffix('.npy')} | {record['label']} | {grade} | {rule} | "
            f"{', '.join(d['detected']) or 'nothing'} | {'yes' if ok else '**no**'} | {speed} | "
            f"{d['band_hz'][0]:.0f}-{d['band_hz'][1]:.0f} | {'; '.join(comps)} |")
    return text, ok


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, default=DATA)
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "validation.md")
    p.add_argument("--check", action="store_true", help="exit 1 when a record breaks its rule")
    p.add_argument("--millvib", default=str(Path(sys.executable).with_name("millvib")))
    p.add_argument("--speed-factor", type=float, default=1.0,
                   help="state every speed this many times the data set's (a speed known "
                        "badly); the page is then not written")
    a = p.parse_args()
    manifest = json.loads((a.data / "manifest.json").read_text())
    rows, good = [], 0
    for record in manifest["records"]:
        text, ok = row(record, analyse(record, a.data, a.millvib, a.speed_factor))
        rows.append(text)
        good += ok
        print(text, flush=True)
    n = len(rows)
    page = PAGE.format(good=good, n=n, rows="\n".join(rows))
    if not a.check and a.speed_factor == 1.0:
        a.out.write_text(page)
        print(f"wrote {a.out}")
    print(f"{good} of {n} records as their rule says")
    return 0 if good == n or not a.check else 1


PAGE = """# Validation on real recordings

Written by `python benchmarks/validate_realdata.py` from a run of `millvib analyze` on the
labelled recordings of two public bearing data sets; do not edit by hand. The recordings are
not part of the repository: the script and the tests look for them, with their manifest, in
a `shared/realdata` folder beside the repository's folder (the tests skip, saying so, when it
is not there; `--data DIR` points the script elsewhere).

- **CWRU** (Case Western Reserve University Bearing Data Center): drive-end accelerometer of a
  2 hp motor test rig, SKF 6205-2RS JEM deep-groove ball bearing (`examples/cwru-6205.toml`),
  seeded faults of 0.007-0.021 in on the inner race, the outer race (at 6 o'clock) or a ball;
  12 kHz (the normal record 48 kHz), loads 0-3 hp, 1721-1797 r/min as the data set states.
- **MFPT** (Society for Machinery Failure Prevention Technology fault data): a test rig with
  an 8-roller bearing (`examples/mfpt.toml`), inner- and outer-race faults at several loads,
  48828 Hz, nominal 25 Hz shaft (about 24.8 Hz measured): the stated 1500 r/min is about 1 %
  off, and millvib's speed estimate takes it from the recording.

Each record is analysed as a user would: `millvib analyze FILE --fs FS --speed RPM --units g
--config examples/<bearing>.toml --json`. The rule per record follows the grades of the
benchmark study of the CWRU data (Smith and Randall, Mech. Syst. Signal Process. 64-65, 2015,
100-131: Y clearly diagnosable, P partly, N not): the normal record gives nothing; an inner- or
outer-race fault graded Y, and every MFPT record, gives exactly its race; a P-graded one its
race or nothing; a ball fault gives ball (with or without cage) or nothing, never a race.
"Gives" is the list of components graded `clear`.

**{good} of {n} records as their rule says.**

Columns: the record; its label; its benchmark grade; the rule; what millvib grades clear;
whether the rule holds; the speed stated and the speed the lines were searched at [r/min];
the demodulation band [Hz]; each line's grade with the SNRs [dB] of the envelope harmonics
that count (sb: shaft sidebands of BPFI).

| record | label | grade | rule | clear | holds | speed | band | grades and evidence |
|---|---|---|---|---|---|---|---|---|
{rows}
"""

if __name__ == "__main__":
    raise SystemExit(main())
