"""``millvib reproduce``: run everything the paper's figures need, draw them, judge each claim.

Every sweep goes to ``DIR/data/<name>.nc`` through :func:`millvib.sweep.run_to_file`, so an
interrupted reproduction resumes: a finished file whose sweep digest matches is reused, and a
half-finished sweep resumes from its parts folder.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from millvib.analysis.resonance import resonance_speeds
from millvib.files import FolderManifest
from millvib.io import read_dataset, save_figure
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.plotting.design import plot_design
from millvib.plotting.indicators import plot_indicators
from millvib.plotting.preload import plot_preload
from millvib.plotting.release import plot_release
from millvib.plotting.waterfall import plot_waterfall
from millvib.reproduce.release import release_curve
from millvib.reproduce.results import (
    FULL,
    QUICK,
    SPEED_RANGE,
    WATERFALL_MAX_HZ,
    Profile,
    Reproduction,
    settle_for,
)
from millvib.simulate import SimulationResult, natural_frequencies, simulate
from millvib.sweep import SweepProgress, SweepSpec, make_spec, reference_lines, run_to_file

__all__ = ["FULL", "QUICK", "Profile", "Reproducer", "Reproduction"]

def crossing_speeds(params: Parameters) -> list[float]:
    """Speeds in the paper's range where BPFO or BPFI (1x) meets f1 or f2, where 5x and 6x
    f_axis meet f1, and where 10x-18x f_axis meet f2, rounded to 1 r/min."""
    fn = natural_frequencies(params)
    keep = []
    for r in resonance_speeds(params.bearing, fn, SPEED_RANGE, harmonics=18):
        if (r.source != "f_axis" and r.harmonic == 1) or (
            r.source == "f_axis" and ((r.mode == "f1" and r.harmonic in (5, 6))
                                      or (r.mode == "f2" and 10 <= r.harmonic <= 18))):
            keep.append(float(round(r.speed_rpm)))
    return keep


def waterfall_speeds(params: Parameters, profile: Profile) -> list[float]:
    lo, hi = SPEED_RANGE
    grid = list(np.arange(lo, hi + 0.5 * profile.speed_step_rpm, profile.speed_step_rpm))
    if profile.add_crossings:
        grid += crossing_speeds(params)
    return sorted({float(round(s, 6)) for s in grid if lo <= s <= hi})


Notify = Callable[[str], None]
ProgressFactory = Callable[[str], Callable[["SweepProgress"], None]]


#: The report files a reproduction writes at the top of its folder.
REPORT_FILES = ("report.md", "report.html")
#: First line of the report millvib writes (how a folder an earlier version filled without a
#: manifest is recognised).
REPORT_TITLE = "millvib reproduction of Hou et al. (2022)"


def reproduction_manifest(out_dir: Path) -> FolderManifest:
    """The list of files millvib wrote in a reproduction folder: a file there that millvib
    did not write (a user's ``report.md``, a figure of theirs in ``figures/``) is refused
    before any work, never overwritten. A folder an earlier millvib filled without the list
    is recognised by its ``report.md``'s title."""
    report = out_dir / "report.md"

    def earlier_millvib(_: Path) -> bool:
        try:
            with open(report, encoding="utf-8") as fh:
                return fh.readline().strip() == f"# {REPORT_TITLE}"
        except (OSError, UnicodeDecodeError):
            return False

    return FolderManifest(out_dir, "--out", adopt_if=earlier_millvib)


class Reproducer:
    """Runs the reproduction step by step; see :func:`reproduce`."""

    def __init__(self, out_dir: Path, profile: Profile, backend: str = "fast",
                 notify: Notify | None = None, progress: ProgressFactory | None = None,
                 base: Parameters | None = None, settings: SolverSettings | None = None,
                 draw: bool = True) -> None:
        self.out = Path(out_dir)
        self.profile = profile
        self.notify = notify or (lambda message: None)
        self.progress = progress
        #: whether the steps draw and save their figures (the f2 study runs them without)
        self.draw = draw
        base = Parameters() if base is None else base
        if settings is None:
            settings = SolverSettings(backend=backend)  # type: ignore[arg-type]
        self.r = Reproduction(out_dir=self.out, profile=profile, base=base, settings=settings)
        self.manifest = reproduction_manifest(self.out)
        figures = self.out / "figures"
        self.manifest.check([*REPORT_FILES, *(sorted(figures.iterdir()) if figures.is_dir()
                                              else [])])
        (self.out / "data").mkdir(parents=True, exist_ok=True)
        figures.mkdir(parents=True, exist_ok=True)

    # -- helpers ----------------------------------------------------------------------

    def _save(self, make: Callable[[], Any], name: str, caption: str) -> None:
        if not self.draw:
            return
        self.manifest.check([f"figures/{name}"])
        self.manifest.record(f"figures/{name}")
        save_figure(make(), self.out / "figures" / name)
        self.r.figures.append((f"figures/{name}", caption))

    def _run(self, key: str, params: Parameters) -> SimulationResult:
        start = time.perf_counter()
        result = simulate(params, self.r.settings)
        self.r.timings[key] = time.perf_counter() - start
        self.r.runs[key] = result
        return result

    def _sweep(self, key: str, spec: SweepSpec) -> xr.Dataset:
        """Run (or reuse) one sweep stored as ``data/<key>.nc``."""
        path = self.out / "data" / f"{key}.nc"
        start = time.perf_counter()
        if path.exists():
            try:
                old = read_dataset(path)
                if old.attrs.get("sweep_digest") == spec.digest:
                    ds = old.load()
                    old.close()
                    self.notify(f"{key}: reusing {path}")
                    self.r.sweeps[key] = ds
                    self.r.timings[key] = 0.0
                    return ds
                old.close()
            except Exception:  # an unreadable or foreign file is simply recomputed
                pass
        callback = None if self.progress is None else self.progress(key)
        ds, _ = run_to_file(spec, path, progress=callback, notify=self.notify)
        self.r.timings[key] = time.perf_counter() - start
        self.r.sweeps[key] = ds
        return ds

    def _spec(self, base: Parameters, grid: dict[str, Any], kind: str,
              max_frequency_hz: float = WATERFALL_MAX_HZ) -> SweepSpec:
        p = self.profile
        settle = settle_for(base, p.settle_s)
        return make_spec(base, self.r.settings, grid, max_frequency_hz, kind=kind,
                         duration_s=settle + p.window_s, settle_s=settle)

    # -- the steps --------------------------------------------------------------------

    def fig02(self) -> None:
        c = release_curve(self.r.base.bearing, width_mm=2.0, speed_rpm=3.0)
        self._save(lambda: plot_release(c.time_s, c.release_mm, c.sine_mm, c.width_mm,
                                        c.speed_rpm), "fig02_release.png",
                   "Fig. 2: deformation release over the outer pit (b = 2 mm, n = 3 r/min)")

    def single_runs(self) -> None:
        cases = [
            ("fig05", "de1", 100.0, "Fig. 5: de1 at 100 r/min (S = 8.75 pi mm^2)"),
            ("fig06", "in5", 1225.0, "Fig. 6: S = 560 pi mm^2, b = 2 mm at 1225 r/min"),
            ("fig07", "in5", 1470.0, "Fig. 7: S = 560 pi mm^2, b = 2 mm at 1470 r/min"),
        ]
        for key, preset, speed, caption in cases:
            self.notify(f"{key}: {preset} at {speed:g} r/min")
            params = self.r.base.with_fault(CompoundFault.preset(preset)).with_speed(speed)
            result = self._run(key, params)
            self._save(lambda: result.plot(max_frequency_hz=1000.0),  # noqa: B023 (called now)
                       f"{key}_{preset}_{speed:g}rpm.png", caption)

    def waterfalls(self) -> None:
        lines = reference_lines(self.r.base)
        series = [(f"fig{8 + i:02d}", f"in{i + 1}") for i in range(6)]
        series += [(f"fig{14 + i:02d}", f"de{i + 1}") for i in range(6)]
        for key, preset in series:
            fault = CompoundFault.preset(preset)
            base = self.r.base.with_fault(fault)
            speeds = waterfall_speeds(base, self.profile)
            self.notify(f"{key}: waterfall {preset}, {len(speeds)} speeds")
            ds = self._sweep(f"waterfall_{preset}", self._spec(
                base, {"speed_rpm": speeds}, kind="waterfall"))
            caption = (f"Fig. {int(key[3:])}: waterfall, {preset} (outer {fault.outer_width_mm:g}"
                       f" mm, S = {fault.inner_area_mm2 / np.pi:g} pi mm^2)")
            self._save(lambda: plot_waterfall(ds, lines["slopes_hz_per_rpm"],  # noqa: B023
                                              lines["natural_frequencies_hz"]),
                       f"{key}_waterfall_{preset}.png", caption)

    def indicators(self) -> None:
        faults = [CompoundFault.preset(f"de{i}") for i in range(1, 7)]
        base = self.r.base.with_speed(100.0)
        ds = self._sweep("indicators", self._indicator_spec(base, faults))
        self._save(lambda: plot_indicators(ds), "fig20_indicators.png",
                   "Fig. 20: acceleration indicators against severity (100 r/min, steady "
                   "window 1.2 s after the settling time, as `millvib simulate` and "
                   "`millvib indicators` at 100 r/min)")

    def _indicator_spec(self, base: Parameters, faults: list[CompoundFault]) -> SweepSpec:
        # The paper's 100 r/min statistics: the single-run default window (2 revolutions).
        settle = settle_for(base, 0.3)
        return make_spec(base, self.r.settings, {"severity": faults}, WATERFALL_MAX_HZ,
                         kind="indicators", duration_s=settle + 1.2, settle_s=settle)

    def design(self) -> None:
        p = self.profile
        base = self.r.base.with_speed(100.0).with_fault(CompoundFault.preset("de1"))
        # as the Fig. 20 series: 0.3 s, or longer where the base's y0 gives a static load
        settle = settle_for(base, 0.3)
        spec = make_spec(base, self.r.settings,
                         {"rollers": list(p.design_rollers),
                          "contact_angle_deg": list(p.design_angles_deg)},
                         WATERFALL_MAX_HZ, kind="design", duration_s=settle + 1.2,
                         settle_s=settle)
        ds = self._sweep("design", spec)
        self._save(lambda: plot_design(ds), "fig21_design.png",
                   "Fig. 21: x2 peak-to-peak over roller count and contact angle (de1, 100 r/min)")

    def preloads(self) -> None:
        """Sensitivity to the unknown preloads: the Fig. 5 run and the Fig. 20 series for each
        (y0, z0) of the profile, and the de3 resonance crossings."""
        faults = [CompoundFault.preset(f"de{i}") for i in range(1, 7)]
        for y0, z0 in self.profile.preloads:
            tag = f"y{y0:g}_z{z0:g}"
            op = dataclasses.replace(self.r.base.operation, preload_y0_mm=y0, preload_z0_mm=z0)
            base = dataclasses.replace(self.r.base, operation=op)
            self._sweep(f"preload_{tag}_indicators",
                        self._indicator_spec(base.with_speed(100.0), faults))
            de3 = base.with_fault(CompoundFault.preset("de3"))
            self._sweep(f"preload_{tag}_de3", self._spec(
                de3, {"speed_rpm": crossing_speeds(de3)}, kind="waterfall"))
        self._save(lambda: plot_preload(self.preload_table()), "preload_sensitivity.png",
                   "Preload sensitivity: Fig. 20 indicators for several (y0, z0)")

    def preload_table(self) -> list[tuple[float, float, xr.Dataset]]:
        rows = [(0.0, 0.02, self.r.sweeps["indicators"])]
        for y0, z0 in self.profile.preloads:
            key = f"preload_y{y0:g}_z{z0:g}_indicators"
            if key in self.r.sweeps and (y0, z0) != (0.0, 0.02):
                rows.append((y0, z0, self.r.sweeps[key]))
        return sorted(rows)
