"""Tests on an estimate's residual that say when its answer may be wrong.

:func:`shaketable.estimate` runs these after every fit and puts what they find in the
result's ``warnings``; each is cheap beside the fit (one pass over the record, one FFT of
at most :data:`SPECTRUM_SAMPLES` samples).

* :func:`f0_offset`: the Gauss-Newton step in f0 from the fitted model. A given f0 that is
  not the record's fundamental leaves the residual correlated with the model's derivative
  in f0 (the phase drifts through the record); the step is significant and moves the
  phase materially over the record, so the estimate is wrong (amplitude and phase).
* :func:`beyond_n`: harmonics above N in the residual's spectrum. Harmonic orders are
  orthogonal over the record, so the harmonics above N are left whole in the residual; when
  their RSS exceeds that of harmonics 2..N, the THD over N harmonics understates the
  waveform's distortion.
* :func:`drift`: the slope of the residual. A linear drift (a sensor's, a table creeping) that
  the model has no trend for is partly taken for harmonics (a ramp is not orthogonal to a sine,
  even over whole periods); when its slope is significant and its RMS over the record is more
  than 1 % of the fundamental's, ``--detrend`` is wanted.
* The missing fundamental is a property of the estimate itself
  (``HarmonicEstimate.fundamental_missing``): THD is then undefined.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

from .diagnostics import Diagnostic, WarningCode
from .frequency import find_f0
from .harmonics import f0_derivative, linearised_step, regressor
from .robust import robust_sigma

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .harmonics import HarmonicEstimate
    from .io.stream import RecordStream

    # A record in memory, or one read on demand (only the spans a check asks for).
    Record: TypeAlias = ArrayLike | RecordStream

__all__ = ["f0_offset", "f0_check", "beyond_n", "beyond_n_check", "drift", "drift_check", "model_residual"]

# f0 counts as off when its Gauss-Newton step is this many standard deviations from 0 ...
F0_SIGNIFICANCE = 6.0
# ... and turns the fundamental's phase by more than this over the record (the phase error
# of the estimate is about half of it, its amplitude error about (drift)^2 / 24).
F0_DRIFT = 0.01  # rad
# The spectrum of at most this many residual samples (the middle of a longer record).
SPECTRUM_SAMPLES = 1 << 16
# A harmonic above N counts when its power stands this far above the noise's expectation
# for one Hann-windowed bin (an exponential variable: exceeded by chance with p = e^-25).
LINE_SIGNIFICANCE = 25.0
# Distortion above N below this fraction of A1 is not worth a warning (quantisation, rounding).
BEYOND_FLOOR = 1e-3
# A drift is worth a warning when it is this many standard deviations from 0 and its RMS over
# the record is this fraction of the fundamental's RMS.
DRIFT_SIGNIFICANCE = 6.0
DRIFT_FRACTION = 0.01
# The N suggested holds this fraction of the distortion's RSS.
HOLD_FRACTION = 0.99
# A tracker's error holds every harmonic above N: above this fraction of A1 (the 1 % total vector error a
# tracker converges to) they keep its estimates rippling, so ``track`` says so even where a batch estimate,
# which they do not bias, is silent.
TRACKING_FLOOR = 0.01
_CHUNK = 1 << 16
# Beyond this many samples the f0 step is taken from F0_BLOCKS blocks through the record.
F0_SAMPLES = 1 << 18
F0_BLOCKS = 64


def _samples(signal: Record) -> Any:
    """The record as the checks index it.

    An array, or a record read on demand (:class:`~shaketable.io.stream.
    RecordStream`, which reads only the spans asked for).
    """
    return signal if hasattr(signal, "read") else np.asarray(signal, dtype=np.float64)


def _blocks(n: int) -> list[tuple[int, int]]:
    """F0_BLOCKS spans of F0_SAMPLES / F0_BLOCKS contiguous samples, evenly spread over ``n`` samples."""
    size = F0_SAMPLES // F0_BLOCKS
    return [(int(s), int(s) + size) for s in np.linspace(0, n - size, F0_BLOCKS).round()]


def _chunks(n: int) -> Iterator[tuple[int, int]]:
    for start in range(0, n, _CHUNK):
        yield start, min(start + _CHUNK, n)


def model_residual(signal: Record, est: HarmonicEstimate, start: int = 0, stop: int | None = None) -> np.ndarray:
    """``a(k) - a_hat(k)`` over samples ``start:stop`` of the record ``est`` was fitted to.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    start, stop : int, optional
        The samples (default: the whole record).

    Returns
    -------
    numpy.ndarray
        The residual there.
    """
    a = _samples(signal)
    stop = a.size if stop is None else stop
    t = np.arange(start, stop) / est.fs
    return a[start:stop] - est.reconstruct(t)


def f0_offset(signal: Record, est: HarmonicEstimate, *, design: np.ndarray | None = None,
              residual: np.ndarray | None = None, gram: np.ndarray | None = None) -> tuple[float, float]:
    """``(step, std)``: the Gauss-Newton step in f0 [Hz] from ``est`` and its standard deviation.

    Solves the linearised joint fit of the linear terms and f0 around ``est`` (IEEE 1057's
    four-parameter step, N harmonics): ``[X, j] [dx; df] = r`` with ``X`` the regressor
    (offset and trend included), ``j`` the model's derivative in f0 and ``r`` the residual,
    accumulated over the record in chunks (memory independent of its length); beyond
    :data:`F0_SAMPLES` samples, over :data:`F0_BLOCKS` blocks of contiguous samples spread evenly
    through the record (the phase drift is seen across the whole record, at a fixed cost; whole
    blocks at the full rate, so no harmonic aliases onto another). ``design`` (the estimator's
    regressor, harmonic columns first) and ``residual`` save building them again when the
    caller has them.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    design : numpy.ndarray, optional
        The estimator's regressor.
    residual : numpy.ndarray, optional
        The fit's residual, when the caller has it.
    gram : numpy.ndarray, optional
        ``design' design``, when the fit built it.

    Returns
    -------
    step, std : float
        [Hz].
    """
    a = _samples(signal)
    n, m = a.size, 2 * est.harmonics
    w = est.weights
    if design is not None and residual is not None:
        j = f0_derivative(design, w, np.arange(n) / est.fs)
        p = design.shape[1] + 1
        normal, rhs = np.empty((p, p)), np.empty(p)
        normal[:-1, :-1] = design.T @ design if gram is None else gram
        normal[:-1, -1] = normal[-1, :-1] = design.T @ j
        normal[-1, -1] = j @ j
        rhs[:-1], rhs[-1] = design.T @ residual, j @ residual
        rss = float(residual @ residual)
    else:
        detrend = bool(est.trend)
        p = m + 2 + int(detrend)  # weights, offset, [trend], f0
        normal, rhs, rss = np.zeros((p, p)), np.zeros(p), 0.0
        t_mid = (n - 1) / (2.0 * est.fs)
        spans = list(_chunks(n)) if n <= F0_SAMPLES else _blocks(n)
        n = sum(stop - start for start, stop in spans)  # the samples the step is taken from
        for start, stop in spans:
            t = np.arange(start, stop) / est.fs
            h = regressor(t, est.f0, est.harmonics)
            r = a[start:stop] - (h @ w + est.offset + (est.trend * (t - t_mid) if detrend else 0.0))
            columns = [h, np.ones((t.size, 1))] + ([(t - t_mid)[:, None]] if detrend else [])
            x = np.hstack(columns + [f0_derivative(h, w, t)[:, None]])
            normal += x.T @ x
            rhs += x.T @ r
            rss += float(r @ r)
    return linearised_step(normal, rhs, rss, n)


def f0_check(signal: Record, est: HarmonicEstimate, *, seed: int | None = None, design: np.ndarray | None = None,
             residual: np.ndarray | None = None, gram: np.ndarray | None = None,
             step: tuple[float, float] | None = None) -> Diagnostic | None:
    """The F0_OFF warning when the given f0 is not the record's fundamental, else None.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    seed : int, optional
        The seed of the f0 search that names the record's fundamental.
    design, residual, gram : numpy.ndarray, optional
        As :func:`f0_offset` takes them.
    step : (float, float), optional
        ``(step, std)`` when the caller has it (a long record's, from its block moments).

    Returns
    -------
    Diagnostic or None
        The warning.
    """
    if est.f0_source != "given" or est.fundamental_missing:
        return None
    off, std = f0_offset(signal, est, design=design, residual=residual, gram=gram) if step is None else step
    drift = 2.0 * math.pi * abs(off) * est.duration
    if not (math.isfinite(off) and abs(off) > F0_SIGNIFICANCE * std and drift > F0_DRIFT):
        return None
    found = est.f0 + off
    samples = _samples(signal)
    if samples.size <= F0_SAMPLES:  # a better value than one linearised step, when the search finds one
        if hasattr(samples, "read"):  # a record read on demand: short enough to search whole
            samples = samples.read(0, samples.size)
        try:  # (beyond F0_SAMPLES the search would build the whole regressor: the step is said instead)
            found = find_f0(samples, est.fs, nominal=est.f0, harmonics=est.harmonics, offset=True,
                            detrend=bool(est.trend), seed=seed).f0
        except ValueError:
            pass
    return Diagnostic(
        WarningCode.F0_OFF,
        f"the fundamental looks like {found:.6g} Hz, not {est.f0:g} Hz (the phase drifts "
        f"{math.degrees(drift):.3g} deg through the record): the amplitudes and phases are wrong; "
        "use --refine (refine=True) to find it",
    )


def drift(signal: Record, est: HarmonicEstimate, *, residual: np.ndarray | None = None) -> tuple[float, float]:
    """``(slope, std)``: the residual's linear slope [signal units / s] and its standard deviation.

    From the whole residual when given, else from at most SPECTRUM_SAMPLES samples taken evenly
    through the record (the model evaluated only there: memory and time independent of n).

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    residual : numpy.ndarray, optional
        The fit's residual, when the caller has it.

    Returns
    -------
    slope, std : float
        [signal units / s].
    """
    a = _samples(signal)
    n = a.size
    if residual is not None and residual.size == n:
        k, r = np.arange(n), residual
    else:
        if isinstance(a, np.ndarray):
            k = np.arange(0, n, max(1, -(-n // SPECTRUM_SAMPLES)))
        else:  # a record read on demand: F0_BLOCKS contiguous spans (a read each), not samples one by one
            size = SPECTRUM_SAMPLES // F0_BLOCKS
            k = np.unique(np.concatenate([np.arange(a0, min(a0 + size, n)) for a0, _ in _blocks(max(n, size))]))
        r = a[k] - est.reconstruct(k / est.fs)
    u = (k - (n - 1) / 2.0) / est.fs  # centred times [s]
    uu = float(u @ u)
    if k.size < 4 or uu <= 0:
        return 0.0, math.inf
    slope = float(u @ r) / uu
    left = r - r.mean() - slope * u
    return slope, math.sqrt(float(left @ left) / (k.size - 2) / uu)


def drift_check(signal: Record, est: HarmonicEstimate, *, residual: np.ndarray | None = None,
                slope: tuple[float, float] | None = None) -> Diagnostic | None:
    """The DRIFT warning when the residual drifts materially and the model has no trend, else None.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    residual : numpy.ndarray, optional
        The fit's residual, when the caller has it.
    slope : (float, float), optional
        ``(slope, std)`` when the caller has it (a long record's, from its block moments).

    Returns
    -------
    Diagnostic or None
        The warning.
    """
    if est.trend or est.fundamental_missing:
        return None  # a trend was fitted (detrend): there is nothing left to say
    rate, std = drift(signal, est, residual=residual) if slope is None else slope
    rms = abs(rate) * est.duration / math.sqrt(12.0)  # of a ramp over the record
    fundamental = est.amplitudes[0] / math.sqrt(2.0)
    if not (abs(rate) > DRIFT_SIGNIFICANCE * std and rms > DRIFT_FRACTION * fundamental):
        return None
    unit = f" {est.unit}" if est.unit else ""
    return Diagnostic(
        WarningCode.DRIFT,
        f"the record drifts by {rate:.3g}{unit}/s ({100 * rms / fundamental:.3g} % of the fundamental's RMS over the "
        "record), which the model without a trend partly takes for harmonics: use --detrend (detrend=True)",
    )


def _padded_spectrum(x: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """(|X|, FFT size, window) of ``x`` less its mean, Hann-windowed and zero-padded to at least twice its length."""
    n = x.size
    window = _hann(n)
    size = 1 << int(math.ceil(math.log2(2 * n)))
    return np.abs(np.fft.rfft((x - x.mean()) * window, size)), size, window


def _peaks_at(spectrum: np.ndarray, size: int, fs: float, frequencies: np.ndarray) -> np.ndarray:
    """The largest of the bins nearest each frequency and their neighbours.

    2x padding puts a bin within a quarter of the record's resolution of each: Hann's scalloping there is
    under 0.5 dB.
    """
    bins = np.rint(np.asarray(frequencies) * size / fs).astype(np.int64)
    bins = np.minimum(np.maximum(bins, 1), spectrum.size - 2)  # the neighbours stay inside the spectrum
    return np.maximum(np.maximum(spectrum[bins - 1], spectrum[bins]), spectrum[bins + 1])


def _line_amplitudes(residual: np.ndarray, fs: float, f0: float, orders: np.ndarray) -> tuple[np.ndarray, float]:
    """Peak amplitudes of ``residual`` at ``orders * f0`` and the noise's expectation.

    Peak amplitudes of ``residual`` at ``orders * f0`` (Hann window, 2x zero padding) and the
    expected squared amplitude of one order from white noise of the residual's power.
    """
    n = residual.size
    spectrum, size, window = _padded_spectrum(residual)
    amplitudes = 2.0 * _peaks_at(spectrum, size, fs, orders * f0) / window.sum()
    # E|X|^2 = sigma^2 sum w^2 for white noise: E[A^2] = 4 sigma^2 sum w^2 / (sum w)^2
    centred = residual - residual.mean()
    noise = 4.0 * float(centred @ centred) / n * float(window @ window) / window.sum() ** 2
    return amplitudes, noise


@functools.lru_cache(maxsize=8)
def _hann(n: int) -> np.ndarray:
    window = np.hanning(n)
    window.setflags(write=False)
    return window


def beyond_n(signal: Record, est: HarmonicEstimate, *,
             residual: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(orders, amplitudes)`` of the harmonics above N that stand out of the residual's noise.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    residual : numpy.ndarray, optional
        The fit's residual, when the caller has it.

    Returns
    -------
    orders, amplitudes : numpy.ndarray
        The harmonics' orders and peak amplitudes.
    """
    a = _samples(signal)
    top = int(math.floor(0.98 * est.fs / 2.0 / est.f0))  # clear of Nyquist
    orders = np.arange(est.harmonics + 1, top + 1)
    if orders.size == 0 or a.size < 16 or est.duration * est.f0 < 3:
        return orders[:0], np.zeros(0)  # too short to tell harmonic lines apart
    start = max(0, (a.size - SPECTRUM_SAMPLES) // 2)
    if residual is None or residual.size > SPECTRUM_SAMPLES:
        residual = model_residual(a, est, start, min(a.size, start + SPECTRUM_SAMPLES))
    amplitudes, noise = _line_amplitudes(residual, est.fs, est.f0, orders)
    strong = amplitudes**2 > LINE_SIGNIFICANCE * noise
    if strong.any():
        # The residual's power includes the lines themselves: once more with the noise left when they are out.
        power = float(np.var(residual))
        left = max(power - float(np.sum(amplitudes[strong] ** 2)) / 2.0, 0.01 * power)
        noise *= left / power if power > 0 else 1.0
        strong = amplitudes**2 > LINE_SIGNIFICANCE * noise
    return orders[strong], amplitudes[strong]


def _holding(power: np.ndarray) -> tuple[int, float]:
    """The harmonic count that holds HOLD_FRACTION of the distortion, and the distortion's RSS.

    (the harmonic count whose harmonics 2..k hold HOLD_FRACTION of the distortion, the RSS of harmonics
    2..M) from ``power`` = A_n^2, n = 1..M.
    """
    rss = np.sqrt(np.cumsum(power[1:]))  # RSS of harmonics 2..k, k = 2, 3, ...
    return int(np.argmax(rss >= HOLD_FRACTION * rss[-1])) + 2, float(rss[-1])


def tracking_beyond_n_check(signal: Record, est: HarmonicEstimate) -> Diagnostic | None:
    """For a tracker: HARMONICS_BEYOND_N when harmonics above N hold the distortion, else None.

    HARMONICS_BEYOND_N when harmonics 2..N hold less than HOLD_FRACTION of the distortion
    (RSS) and those above N exceed TRACKING_FLOOR of A1: they stay in its error and keep its estimates
    rippling. Every harmonic up to 0.98 Nyquist is measured once from the spectrum of the record itself (its
    central SPECTRUM_SAMPLES), each line's noise expectation (from the bins between the harmonics) taken off,
    so the count it names, the one that holds HOLD_FRACTION, is the same whatever N was given (and there the
    check is silent); its cost is an FFT whatever the sampling rate.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record the tracker ran over.
    est : HarmonicEstimate
        The tracker's final estimate.

    Returns
    -------
    Diagnostic or None
        The warning.
    """
    if est.fundamental_missing or est.duration * est.f0 < 3:
        return None
    a = np.asarray(signal, dtype=np.float64)
    top = int(math.floor(0.98 * est.fs / 2.0 / est.f0))
    if top <= est.harmonics:
        return None
    start = max(0, (a.size - SPECTRUM_SAMPLES) // 2)
    spectrum, size, window = _padded_spectrum(a[start: start + SPECTRUM_SAMPLES])
    orders = np.arange(1, top + 1)
    scale = 2.0 / window.sum()
    lines = scale * _peaks_at(spectrum, size, est.fs, orders * est.f0)
    between = scale * spectrum[np.rint((orders[:-1] + 0.5) * est.f0 * size / est.fs).astype(np.int64)]
    noise = float(np.median(between**2)) / math.log(2.0)  # E[A^2] of a line that is not there
    power = np.maximum(lines**2 - noise, 0.0)
    within = float(np.sqrt(np.sum(power[1:est.harmonics])))
    beyond = float(np.sqrt(np.sum(power[est.harmonics:])))
    if not (beyond > TRACKING_FLOOR * lines[0] and within < HOLD_FRACTION * math.hypot(within, beyond)):
        return None
    hold, _ = _holding(power)
    strongest = est.harmonics + 1 + int(np.argmax(power[est.harmonics:]))
    return Diagnostic(
        WarningCode.HARMONICS_BEYOND_N,
        f"harmonics above N={est.harmonics} (strongest: {strongest}, RSS {100 * beyond / lines[0]:.3g} % "
        f"of the fundamental) stay in the tracker's error and keep its estimates rippling; use --harmonics {hold} "
        f"(harmonics={hold}), which holds {100 * HOLD_FRACTION:g} % of the distortion",
    )


def beyond_n_check(signal: Record, est: HarmonicEstimate, *,
                   residual: np.ndarray | None = None) -> Diagnostic | None:
    """The HARMONICS_BEYOND_N warning when harmonics above N hold more distortion than 2..N, else None.

    Parameters
    ----------
    signal : array_like or RecordStream
        The record ``est`` was fitted to.
    est : HarmonicEstimate
        The estimate.
    residual : numpy.ndarray, optional
        The fit's residual, when the caller has it.

    Returns
    -------
    Diagnostic or None
        The warning.
    """
    if est.fundamental_missing:
        return None
    orders, amplitudes = beyond_n(signal, est, residual=residual)
    a = est.amplitudes
    within = float(np.sqrt(np.sum(a[1:] ** 2)))
    beyond = float(np.sqrt(np.sum(amplitudes**2)))
    if not (beyond > within and beyond > BEYOND_FLOOR * a[0]):
        return None
    power = np.zeros(max(int(orders.max()), est.harmonics))
    power[: est.harmonics] = a**2
    power[orders - 1] = amplitudes**2
    hold, total = _holding(power)
    unit = f" {est.unit}" if est.unit else ""
    return Diagnostic(
        WarningCode.HARMONICS_BEYOND_N,
        f"harmonics above N={est.harmonics} (strongest: {int(orders[np.argmax(amplitudes)])}) hold more distortion "
        f"than harmonics 2..{est.harmonics} (RSS {beyond:.3g} against {within:.3g}{unit}): THD over "
        f"{est.harmonics} harmonics is {100 * within / a[0]:.3g} %, over all {100 * total / a[0]:.3g} %; "
        f"use --harmonics {hold} (harmonics={hold}), which holds {100 * HOLD_FRACTION:g} % of it",
    )


# A residual farther than this many robust standard deviations (MAD / 0.6745) is an outlier: Gaussian noise
# puts one sample in 1e23 there.
OUTLIER_SIGMAS = 10.0
# Outliers are said when they hold at least this share of the residual's power.
OUTLIER_SHARE = 0.1


def outlier_check(residual: np.ndarray, level: float) -> Diagnostic | None:
    """The OUTLIERS warning when spikes hold much of the residual's power, else None.

    Spikes: samples more than 10 robust standard deviations from the fit that hold >= 10 % of the residual's
    power (a noiseless record's rounding, below 1e-9 of ``level``, is never one).

    Parameters
    ----------
    residual : numpy.ndarray
        The fit's residual.
    level : float
        The record's RMS (the scale of rounding).

    Returns
    -------
    Diagnostic or None
        The warning.
    """
    sigma = robust_sigma(residual)
    threshold = max(OUTLIER_SIGMAS * sigma, 1e-9 * level)
    far = np.abs(residual) > threshold
    count = int(np.count_nonzero(far))
    if count == 0:
        return None
    share = float(residual[far] @ residual[far]) / float(residual @ residual)
    if share < OUTLIER_SHARE:
        return None
    return Diagnostic(
        WarningCode.OUTLIERS,
        f"{count} samples ({100 * count / residual.size:.2g} %) lie more than {OUTLIER_SIGMAS:g} robust standard "
        f"deviations from the fit and hold {100 * share:.0f} % of the residual's power (spikes?): least squares "
        "gives them full weight; robust='hampel' (--robust) gives them none")
