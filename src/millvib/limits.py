"""Work and memory limits of one run, checked before any integration starts.

A run stores its whole time series: at every sample the six states, the bearing force, the
three accelerations and the time, ``BYTES_PER_SAMPLE`` = 11 * 8 bytes. Before integrating,
:func:`check_run` estimates the number of RK4 steps and that memory and refuses a run beyond
``max_steps`` or ``max_memory_mb`` (the [run] keys of a config, fields of
:class:`~millvib.parameters.SolverSettings`), naming the estimate, the limit and what to
change. The defaults allow about two minutes of the compiled engine on one core.
"""

from __future__ import annotations

from dataclasses import dataclass

from millvib.errors import MillvibError

#: Default largest number of RK4 steps of one run (about 100 s of the compiled engine).
DEFAULT_MAX_STEPS = 10_000_000
#: Default largest memory of one run's stored time series [MiB].
DEFAULT_MAX_MEMORY_MB = 2048.0
#: Stored doubles per sample: x1..x3, v1..v3, bearing force, a1..a3, time.
DOUBLES_PER_SAMPLE = 11
BYTES_PER_SAMPLE = 8 * DOUBLES_PER_SAMPLE
#: Largest values ``max_steps`` and ``max_memory_mb`` may be raised to.
MAX_STEPS_CEILING = 10**12
MAX_MEMORY_MB_CEILING = 1e8


@dataclass(frozen=True)
class RunEstimate:
    """Work and memory of one run: ``n_steps`` RK4 steps, ``memory_bytes`` of time series."""

    n_steps: int
    memory_bytes: float

    @property
    def memory_mb(self) -> float:
        return self.memory_bytes / 2**20


def estimate(n_steps: int) -> RunEstimate:
    """Estimate of a run of ``n_steps`` steps (``n_steps + 1`` stored samples)."""
    return RunEstimate(n_steps=int(n_steps), memory_bytes=float(n_steps + 1) * BYTES_PER_SAMPLE)


def format_bytes(n: float) -> str:
    """``n`` bytes in binary units: ``17.5 TiB``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{n:.0f} B"
        n /= 1024
    raise AssertionError("unreachable")  # pragma: no cover


#: Bytes a run-up holds per sample at its peak: the stored time series and what is made from
#: them (the accelerations, the shaft-angle resampling, the order spectra, the file's
#: variables and their writing), counted as four times a steady run's. Measured (peak
#: resident memory of ``millvib runup --severity de3 --from-rpm 100 --to-rpm 2300 --ramp-s
#: 30 --out F``, 4.8 M samples): 1.75 GB, about 300 bytes a sample beyond the interpreter's
#: 0.3 GB.
RUNUP_BYTES_PER_SAMPLE = 4.0 * BYTES_PER_SAMPLE
#: What the messages of :func:`check_run` advise by default (the Python arguments).
RUN_ADVICE = "choose a larger dt_s, a shorter duration_s or a lower speed_rpm, or raise"


def check_run(n_steps: int, dt_s: float, duration_s: float, max_steps: int,
              max_memory_mb: float, advice: str = RUN_ADVICE,
              bytes_per_sample: float = BYTES_PER_SAMPLE, what_run: str = "the run"
              ) -> RunEstimate:
    """Refuse a run of ``n_steps`` steps of ``dt_s`` [s] (``duration_s`` [s] in all) beyond
    ``max_steps`` or ``max_memory_mb`` [MiB]; returns the estimate otherwise. ``advice``
    (ending in "raise") names what the caller can change: the Python arguments by default,
    a command's flags in a command."""
    est = RunEstimate(n_steps=int(n_steps),
                      memory_bytes=float(n_steps + 1) * float(bytes_per_sample))
    span = (f"dt_s = {dt_s:.3g} s over duration_s = {duration_s:.3g} s" if what_run == "the run"
            else f"steps of {dt_s:.3g} s over {duration_s:.3g} s")
    what = (f"{what_run} needs {est.n_steps:.3g} RK4 steps ({span}) and about "
            f"{format_bytes(est.memory_bytes)} for its time series")
    if est.n_steps > max_steps:
        raise MillvibError(f"{what}; allowed: max_steps = {max_steps:.3g}; {advice} max_steps")
    if est.memory_mb > max_memory_mb:
        raise MillvibError(f"{what}; allowed: max_memory_mb = {max_memory_mb:g} "
                           f"({format_bytes(max_memory_mb * 2**20)}); {advice} max_memory_mb")
    return est
