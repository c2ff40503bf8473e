"""Order analysis of a run-up (simulated or measured): arrays in, arrays out.

- :func:`spectrogram`: short-time amplitude spectrum (``scipy.signal.ShortTimeFFT``, periodic
  Hann window, zero-padded), each frame tagged with the speed at its centre: the
  speed-frequency map.
- :func:`resample_to_angle`: the signal at equal steps of shaft angle (low-pass first, so
  nothing aliases), the basis of order analysis.
- :func:`order_spectrum`: amplitude against order (multiples of the shaft frequency f_axis)
  of a stretch of revolutions; a bearing line keeps its order at every speed.
- :func:`track_order`: the amplitude of one order in a sliding window of whole revolutions,
  against time and speed.

Amplitudes are single-sided peak amplitudes (a sine of amplitude A reads A), as in
:func:`millvib.analysis.spectrum.amplitude_spectrum`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.ndimage
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from millvib.bearing.kinematics import characteristic_frequencies
from millvib.errors import MillvibError
from millvib.parameters import BearingGeometry

Array = NDArray[np.float64]


def line_orders(bearing: BearingGeometry) -> dict[str, float]:
    """Orders (line frequency / f_axis) of f_axis, FTF, BPFO, BPFI and 2*BSF; constant over
    speed since every line is proportional to it."""
    fr = characteristic_frequencies(bearing, 60.0)  # f_axis = 1 Hz
    return {"f_axis": 1.0, "FTF": fr.ftf, "BPFO": fr.bpfo, "BPFI": fr.bpfi, "2BSF": 2 * fr.bsf}


@dataclass(frozen=True)
class Spectrogram:
    """Short-time amplitude spectrum: ``amplitude[i, j]`` at frame centre ``time_s[i]`` (roll
    speed ``speed_rpm[i]``) and frequency ``frequency_hz[j]``. [s, r/min, Hz, signal units]"""

    time_s: Array
    speed_rpm: Array
    frequency_hz: Array
    amplitude: Array
    window_s: float


def spectrogram(x: ArrayLike, dt: float, speed_rpm: ArrayLike, window_s: float = 0.5,
                hop_s: float | None = None, max_frequency_hz: float | None = 1000.0,
                zero_pad: int = 4) -> Spectrogram:
    """Short-time spectrum of ``x`` sampled every ``dt`` [s], with ``speed_rpm`` the roll
    speed at each sample. Frames of ``window_s`` (periodic Hann), every ``hop_s`` (default a
    quarter window), FFT of ``zero_pad`` times the window length, each frame's mean removed;
    only frames wholly inside the signal. Frequencies up to ``max_frequency_hz``; where the
    sampling rate is over 9 times that, the signal is first low-passed (zero-phase, 8-pole
    Butterworth at 1.5 x max_frequency_hz: below 0.2 % loss in the map) and decimated."""
    sig = np.asarray(x, dtype=float)
    speed = np.asarray(speed_rpm, dtype=float)
    if speed.shape != sig.shape:
        raise MillvibError(f"spectrogram: {sig.size} samples but {speed.size} speeds")
    q = 1 if max_frequency_hz is None else int(1.0 / dt // (4.5 * max_frequency_hz))
    if q >= 2 and max_frequency_hz is not None:
        sos = scipy.signal.butter(8, 1.5 * max_frequency_hz, fs=1.0 / dt, output="sos")
        sig = scipy.signal.sosfiltfilt(sos, sig)[::q]
        speed = speed[::q]
        dt = dt * q
    n = round(window_s / dt)
    if n < 4 or n > sig.size:
        raise MillvibError(f"window_s = {window_s:g}: must span 4 samples to the whole signal "
                           f"({sig.size * dt:g} s)")
    hop = max(1, round((window_s / 4 if hop_s is None else hop_s) / dt))
    win = scipy.signal.windows.hann(n, sym=False)
    mfft = int(2 ** np.ceil(np.log2(n * max(1, zero_pad))))
    sft = scipy.signal.ShortTimeFFT(win, hop, fs=1.0 / dt, mfft=mfft, fft_mode="onesided")
    f = sft.f
    keep = f <= (np.inf if max_frequency_hz is None else max_frequency_hz)
    p0 = sft.lower_border_end[1]
    p1 = sft.upper_border_begin(sig.size)[1]
    if p1 <= p0:
        raise MillvibError(f"window_s = {window_s:g}: no whole frame fits in the signal")
    scale = 2.0 / win.sum()
    rows = []
    block = max(1, int(2e7 // mfft))  # frames per block: bounds the memory of one stft call
    for q0 in range(p0, p1, block):
        q1 = min(q0 + block, p1)
        s = sft.stft_detrend(sig, "constant", p0=q0, p1=q1)
        rows.append((np.abs(s[keep]) * scale).T)
    amp = np.vstack(rows)
    amp[:, 0] *= 0.5  # DC is not doubled
    times = sft.t(sig.size, p0=p0, p1=p1)
    idx = np.clip(np.round(times / dt).astype(int), 0, sig.size - 1)
    return Spectrogram(time_s=times, speed_rpm=speed[idx], frequency_hz=f[keep],
                       amplitude=amp, window_s=n * dt)


@dataclass(frozen=True)
class AngleSignal:
    """A signal at equal steps of shaft angle: ``x[i]`` at revolution ``revolution[i]``
    (from the first sample's angle), reached at time ``time_s[i]``."""

    revolution: Array
    time_s: Array
    x: Array
    samples_per_rev: int


def resample_to_angle(x: ArrayLike, t: ArrayLike, roll_angle: ArrayLike, max_order: float,
                      samples_per_rev: int | None = None) -> AngleSignal:
    """``x`` (at equally spaced times ``t`` [s], roll angle ``roll_angle`` [rad],
    increasing) at equal angle steps. Orders up to ``max_order`` are kept: first a
    zero-phase low-pass (8-pole Butterworth) at 1.2*max_order times the highest shaft
    frequency, then cubic B-spline interpolation onto ``samples_per_rev`` points per
    revolution (default: the smallest power of two that puts the lowest speed's angle-domain
    Nyquist above that cut-off). Linear interpolation would lose amplitude: 3 % for a line
    of 10 samples per period; the cubic spline keeps it within 0.1 % down to 8 samples per
    period (0.2 % at 6)."""
    sig = np.asarray(x, dtype=float)
    tt = np.asarray(t, dtype=float)
    ang = np.asarray(roll_angle, dtype=float)
    if not (sig.shape == tt.shape == ang.shape) or sig.size < 4:
        raise MillvibError("resample_to_angle: x, t and roll_angle must be 1-d of one length")
    if np.any(np.diff(ang) <= 0.0):
        raise MillvibError("resample_to_angle: the roll angle must increase (speed > 0)")
    rev = (ang - ang[0]) / (2 * np.pi)
    dt = float(tt[1] - tt[0])
    if not (dt > 0 and np.allclose(np.diff(tt), dt, rtol=1e-6, atol=0.0)):
        raise MillvibError("resample_to_angle: t must be equally spaced and increasing")
    f_rev = np.gradient(rev, tt)
    f_hi, f_lo = float(f_rev.max()), float(f_rev.min())
    cutoff = 1.2 * max_order * f_hi
    if samples_per_rev is None:
        samples_per_rev = int(2 ** np.ceil(np.log2(2.5 * cutoff / f_lo)))
    if cutoff < 0.45 / dt:
        sos = scipy.signal.butter(8, cutoff, fs=1.0 / dt, output="sos")
        sig = scipy.signal.sosfiltfilt(sos, sig)
    grid = np.arange(int(np.floor(rev[-1] * samples_per_rev)) + 1) / samples_per_rev
    t_grid = np.interp(grid, rev, tt)
    # Cubic B-spline through the (equally spaced) samples, read at each grid time.
    x_grid = scipy.ndimage.map_coordinates(sig, [(t_grid - tt[0]) / dt], order=3,
                                           mode="mirror")
    return AngleSignal(revolution=grid, time_s=t_grid, x=np.asarray(x_grid, dtype=np.float64),
                       samples_per_rev=samples_per_rev)


def order_spectrum(sig: AngleSignal, start_rev: float = 0.0, stop_rev: float | None = None,
                   max_order: float | None = None, n_fft: int | None = None
                   ) -> tuple[Array, Array]:
    """Amplitude spectrum against order of the revolutions [start_rev, stop_rev) of an
    angle-domain signal: mean removed, periodic Hann window, FFT of ``n_fft`` points
    (default: the stretch's length; more zero-pads), single-sided peak amplitude. Returns
    (order, amplitude); orders are k * samples_per_rev / n_fft."""
    stop = sig.revolution[-1] if stop_rev is None else stop_rev
    sel = (sig.revolution >= start_rev) & (sig.revolution < stop)
    seg = sig.x[sel]
    if seg.size < 8:
        raise MillvibError(f"order_spectrum: revolutions {start_rev:g}..{stop:g} hold too few "
                           "samples")
    n = seg.size if n_fft is None else max(int(n_fft), seg.size)
    win = scipy.signal.windows.hann(seg.size, sym=False)
    spec = np.abs(np.fft.rfft((seg - seg.mean()) * win, n)) * (2.0 / win.sum())
    spec[0] *= 0.5
    orders = np.fft.rfftfreq(n, 1.0 / sig.samples_per_rev)
    if max_order is not None:
        keep = orders <= max_order
        orders, spec = orders[keep], spec[keep]
    return np.asarray(orders, dtype=np.float64), spec


@dataclass(frozen=True)
class Track:
    """Amplitude of one order over a run-up, per window of whole revolutions centred at
    ``time_s`` (speed ``speed_rpm``). [s, r/min, signal units]"""

    order: float
    time_s: Array
    speed_rpm: Array
    amplitude: Array
    revolutions: float


def track_order(sig: AngleSignal, order: float,
                speed_of_time: tuple[ArrayLike, ArrayLike] | None = None,
                revolutions: float = 6.0, step_revolutions: float = 0.5) -> Track:
    """Amplitude of ``order`` in Hann windows of ``revolutions`` revolutions every
    ``step_revolutions``: 2*|sum w (x - mean) exp(-2*pi*i*order*r)| / sum w over each
    window (the order-spectrum value at that exact order, so a line between FFT bins is not
    attenuated). ``speed_of_time`` = (times [s], speeds [r/min]) tags each window's centre
    with its speed (default: from the angle signal itself)."""
    spr = sig.samples_per_rev
    n = round(revolutions * spr)
    hop = max(1, round(step_revolutions * spr))
    if n < 8 or n > sig.x.size:
        raise MillvibError(f"revolutions = {revolutions:g}: the window must fit in the "
                           f"{sig.revolution[-1]:.4g} revolutions of the signal")
    win = scipy.signal.windows.hann(n, sym=False)
    kernel = win * np.exp(-2j * np.pi * order * np.arange(n) / spr)
    frames = np.lib.stride_tricks.sliding_window_view(sig.x, n)[::hop]
    means = frames @ win / win.sum()
    amp = np.abs(frames @ kernel - means * kernel.sum()) * (2.0 / win.sum())
    centre = np.arange(frames.shape[0]) * hop + n // 2
    t_c = sig.time_s[centre]
    if speed_of_time is not None:
        speed = np.interp(t_c, np.asarray(speed_of_time[0], dtype=float),
                          np.asarray(speed_of_time[1], dtype=float))
    else:
        speed = 60.0 / np.gradient(sig.time_s, sig.revolution)[centre]
    return Track(order=order, time_s=t_c, speed_rpm=speed, amplitude=amp,
                 revolutions=n / spr)


@dataclass(frozen=True)
class OrderAnalysis:
    """The order analysis of a run-up, simulated or measured: the order spectrum of the whole
    angle-domain signal and of each half of its revolutions (all on one FFT length, the power
    of two at or above the signal's length), and chosen lines tracked over the run."""

    order: Array
    amplitude: Array  #: whole run
    halves: tuple[Array, Array]  #: first and second half of the revolutions
    tracks: dict[str, Track]
    n_fft: int


def analyse_orders(sig: AngleSignal, lines: dict[str, float], max_order: float,
                   split_revolution: float, track_revolutions: float,
                   speed_of_time: tuple[ArrayLike, ArrayLike] | None = None) -> OrderAnalysis:
    """Order spectra of ``sig`` up to ``max_order``, whole and split at
    ``split_revolution``, and each line of ``lines`` (name: order) tracked in windows of
    ``track_revolutions`` (:func:`track_order`, tagged with ``speed_of_time``)."""
    n_fft = int(2 ** np.ceil(np.log2(sig.x.size)))
    order, whole = order_spectrum(sig, max_order=max_order, n_fft=n_fft)
    _, first = order_spectrum(sig, 0.0, split_revolution, max_order, n_fft)
    _, second = order_spectrum(sig, split_revolution, None, max_order, n_fft)
    tracks = {name: track_order(sig, o, speed_of_time, track_revolutions)
              for name, o in lines.items()}
    return OrderAnalysis(order=order, amplitude=whole, halves=(first, second), tracks=tracks,
                         n_fft=n_fft)
