"""Fundamental-frequency estimation, for when f0 is not known exactly.

1. ``spectral_f0``: the interpolated peak of the Hann-windowed, offset-removed
   (and optionally detrended) spectrum, searched within a band; for a search over
   the whole band the lowest sub-multiple of the strongest peak that stands out
   is taken, so a second harmonic larger than the fundamental is not mistaken
   for it.
2. ``refine_f0``: simulated annealing over f0 on the variable-projection
   objective r(f0) (the harmonic weights, offset and trend solved exactly by
   least squares for each candidate), then a Gauss-Newton polish of f0 with all
   linear terms, as in the IEEE 1057 four-parameter sine fit extended to N
   harmonics. The polish also gives the standard deviation of f0 from the
   residual and the Jacobian.

``find_f0`` chains both; :func:`shaketable.estimate` calls it for ``f0="auto"``
and ``refine=True``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from . import _validate
from .errors import InvalidParameterError, InvalidSignalError
from .harmonics import design, f0_derivative, trend_column

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "NoFundamentalError",
    "F0Estimate",
    "default_band",
    "nominal_band",
    "spectral_f0",
    "projected_residual",
    "refine_f0",
    "find_f0",
]

# A fundamental must complete at least this many periods in the record to be searched for.
MIN_PERIODS = 1.5
# With refine=True the fundamental is searched within +-10 % of the nominal value.
REFINE_SPAN = 0.10
# A spectral peak counts as a fundamental when its power is this many times the
# median power of the spectrum (about 15 dB; white noise exceeds it with p ~ 1e-9).
DETECTION_RATIO = 30.0
# For a search over the whole band, a sub-multiple f_peak / m of the strongest peak
# is taken as the fundamental when its amplitude is at least this fraction of it.
SUBHARMONIC_RATIO = 0.1
# Annealing over f0: cooling factor, moves per temperature, step gain, budget.
_ALPHA, _MOVES, _GAIN, _MAX_EVALS = 0.3, 4, 2.0, 5000
# Zero-padding of the spectrum: the peak is located on a grid of 1/8 bin, then interpolated.
PAD = 8


class NoFundamentalError(InvalidSignalError):
    """No fundamental stands out of the noise in the searched band."""


@dataclass(frozen=True)
class F0Estimate:
    """A fundamental frequency found in a record.

    Attributes
    ----------
    f0 : float
        The estimate [Hz].
    f0_std : float
        Its standard deviation [Hz], from the residual and the Jacobian.
    initial : float
        The spectral estimate the refinement started from [Hz].
    band : tuple of float
        The searched band [Hz].
    nominal : float or None
        The nominal value given with ``refine=True``; ``None`` for ``f0="auto"``.
    evaluations : int
        Evaluations of the projected residual during annealing.
    """

    f0: float
    f0_std: float
    initial: float
    band: tuple[float, float]
    nominal: float | None = None
    evaluations: int = 0

    @property
    def source(self) -> str:
        """``"refined"`` (from a nominal value) or ``"found"`` (searched)."""
        return "found" if self.nominal is None else "refined"


def _check_band(band: Sequence[float], fs: float, harmonics: int, n_samples: int) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"band={band!r} must be two frequencies (low, high) in Hz") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise InvalidParameterError(f"band=({lo:g}, {hi:g}) Hz is not valid; it needs 0 < low < high")
    if harmonics * hi >= fs / 2.0:
        raise InvalidParameterError(
            f"band=({lo:g}, {hi:g}) Hz puts harmonic {harmonics} up to {harmonics * hi:g} Hz, at or above "
            f"Nyquist ({fs / 2:g} Hz); the band must stay below {fs / (2 * harmonics):g} Hz"
        )
    lowest = MIN_PERIODS * fs / n_samples
    if lo < lowest * (1 - 1e-12):
        raise InvalidParameterError(
            f"band=({lo:g}, {hi:g}) Hz: the record of {n_samples / fs:g} s holds fewer than {MIN_PERIODS:g} periods "
            f"below {lowest:g} Hz; the band must start at {lowest:g} Hz or above"
        )
    return lo, hi


def default_band(fs: float, n_samples: int, harmonics: int) -> tuple[float, float]:
    """The whole band: at least 1.5 periods in the record, every harmonic below Nyquist.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    n_samples : int
        Length of the record.
    harmonics : int
        Harmonics in the model, N.

    Returns
    -------
    tuple of float
        (low, high) [Hz].

    Raises
    ------
    InvalidSignalError
        When the record is too short for any fundamental.
    """
    fs = _validate.positive_float(fs, "fs", "Hz")
    lo = MIN_PERIODS * fs / n_samples
    hi = fs / (2.0 * harmonics) * (1.0 - 1e-9)
    if lo >= hi:
        raise InvalidSignalError(
            f"a record of {n_samples} samples cannot hold 1.5 periods of a fundamental whose "
            f"{harmonics} harmonics stay below Nyquist; use a longer record or fewer harmonics"
        )
    return lo, hi


def nominal_band(nominal: float, fs: float, harmonics: int, n_samples: int | None = None) -> tuple[float, float]:
    """``nominal`` +-10 %, checked against Nyquist (and against the record length if given).

    Parameters
    ----------
    nominal : float
        The nominal fundamental [Hz].
    fs : float
        Sampling rate [Hz].
    harmonics : int
        Harmonics in the model, N.
    n_samples : int, optional
        Length of the record.

    Returns
    -------
    tuple of float
        (low, high) [Hz].

    Raises
    ------
    InvalidParameterError
        When the band puts harmonic N at or above Nyquist, or holds fewer than 1.5 periods.
    """
    lo, hi = nominal * (1 - REFINE_SPAN), nominal * (1 + REFINE_SPAN)
    if n_samples is not None and lo < MIN_PERIODS * fs / n_samples:
        raise InvalidParameterError(
            f"refining f0={nominal:g} Hz searches down to {lo:g} Hz, which completes fewer than {MIN_PERIODS:g} "
            f"periods in the record of {n_samples / fs:g} s; use a longer record"
        )
    if harmonics * hi >= fs / 2.0:
        raise InvalidParameterError(
            f"refining f0={nominal:g} Hz searches up to {hi:g} Hz, which puts harmonic {harmonics} at "
            f"{harmonics * hi:g} Hz, at or above Nyquist ({fs / 2:g} Hz); use fewer harmonics or a higher fs"
        )
    return lo, hi


def _remove_baseline(a: np.ndarray, detrend: bool) -> np.ndarray:
    if not detrend:
        return a - a.mean()
    u = trend_column(a.size, 1.0)
    return a - a.mean() - u * (u @ a) / (u @ u)


def _interpolated_peak(power: np.ndarray, i: int) -> float:
    """Fractional index of a spectral peak: parabola through the log powers around ``i``."""
    if i <= 0 or i >= power.size - 1:
        return float(i)
    left, mid, right = np.log(power[i - 1 : i + 2] + 1e-300)
    denom = left - 2.0 * mid + right
    return float(i + 0.5 * (left - right) / denom) if denom < 0 else float(i)


def spectral_f0(signal: ArrayLike, fs: float, *, band: tuple[float, float], harmonics: int = 6,
                detrend: bool = False, search: str = "near") -> float:
    """The fundamental from the spectrum, searched in ``band`` (Hz).

    ``search="near"`` takes the strongest peak in the band (a nominal value is
    known); ``search="whole"`` also looks at the sub-multiples of the strongest peak
    and takes the lowest that stands out (amplitude >= 10 % of the peak and clear
    of the noise), so a dominant harmonic is not mistaken for the fundamental.

    Parameters
    ----------
    signal : array_like
        The record.
    fs : float
        Sampling rate [Hz].
    band : tuple of float
        (low, high) [Hz] to search.
    harmonics : int
        Harmonics in the model (the sub-multiples looked at).
    detrend : bool
        Remove a linear trend before the spectrum (the offset is always removed).
    search : {"near", "whole"}
        The strongest peak, or the lowest sub-multiple of it that stands out.

    Returns
    -------
    float
        The interpolated peak [Hz].

    Raises
    ------
    NoFundamentalError
        When no peak in the band stands out of the noise.
    InvalidParameterError
        For a bad band or ``search``.
    """
    a = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    lo, hi = _check_band(band, fs, harmonics, a.size)
    x = _remove_baseline(a, detrend)
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    if not np.any(np.abs(x) > 1e-12 * max(scale, 1e-300)) or scale == 0.0:
        raise NoFundamentalError(
            f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the signal is constant"
            + (" after removing its trend" if detrend else "")
        )
    window = np.hanning(a.size)
    xw = x * window
    # Noise floor from the unpadded periodogram; peak location from the padded one.
    floor = float(np.median(np.abs(np.fft.rfft(xw)) ** 2))
    nfft = PAD * a.size
    power = np.abs(np.fft.rfft(xw, nfft)) ** 2
    df = fs / nfft
    i_lo, i_hi = max(int(math.ceil(lo / df)), 1), min(int(math.floor(hi / df)), power.size - 1)
    if i_hi < i_lo:
        raise NoFundamentalError(f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the band is narrower "
                                 "than the spectrum's grid")

    def stands_out(i: int) -> bool:
        return power[i] >= DETECTION_RATIO * floor

    i_peak = i_lo + int(np.argmax(power[i_lo : i_hi + 1]))
    if not stands_out(i_peak):
        raise NoFundamentalError(
            f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the strongest peak "
            f"({i_peak * df:.4g} Hz) is only {10 * math.log10(max(power[i_peak], 1e-300) / max(floor, 1e-300)):.1f} dB "
            f"above the median of the spectrum (needs {10 * math.log10(DETECTION_RATIO):.0f} dB)"
        )
    if search == "whole":
        f_peak = _interpolated_peak(power, i_peak) * df
        half_bin = 0.6 * fs / a.size * 1.0 / df  # +-0.6 bin, in padded grid points
        for m in range(harmonics, 1, -1):
            centre = f_peak / m / df
            j_lo, j_hi = int(math.floor(centre - half_bin)), int(math.ceil(centre + half_bin))
            if centre * df < lo or j_lo < 1:
                continue
            j = j_lo + int(np.argmax(power[j_lo : j_hi + 1]))
            if stands_out(j) and power[j] >= SUBHARMONIC_RATIO**2 * power[i_peak] and j not in (j_lo, j_hi):
                i_peak = j
                break
    elif search != "near":
        raise InvalidParameterError(f"search={search!r} is not known; use 'near' or 'whole'")
    return _interpolated_peak(power, i_peak) * df


def projected_residual(signal: ArrayLike, fs: float, f0: float, *, harmonics: int = 6, offset: bool = True,
                       detrend: bool = False) -> float:
    """The variable-projection objective r(f0): eq. (11) minimised over all linear terms.

    Parameters
    ----------
    signal : array_like
        The record.
    fs : float
        Sampling rate [Hz].
    f0 : float
        The candidate fundamental [Hz].
    harmonics : int
        Harmonics in the model, N.
    offset : bool
        Whether an offset is among the linear terms.
    detrend : bool
        Whether a linear trend is among the linear terms.

    Returns
    -------
    float
        r(f0), the least sum of squared errors at ``f0``; +inf where the Gram matrix is singular.
    """
    from ._kernels import projection

    a = _validate.signal_array(signal)
    return float(projection.projected_residual(a, float(fs), float(f0), int(harmonics), int(bool(offset)),
                                               int(bool(detrend))))


def gauss_newton_f0(a: NDArray[np.float64], fs: float, f0: float, *, harmonics: int, offset: bool, detrend: bool,
                    max_iter: int = 30) -> tuple[float, float]:
    """Polish f0 jointly with all linear terms (IEEE 1057 four-parameter fit, N harmonics).

    Each iteration linearises the model in f0 around the current estimate and solves
    for the linear terms and the frequency step together.

    Parameters
    ----------
    a : numpy.ndarray
        The record.
    fs : float
        Sampling rate [Hz].
    f0 : float
        The starting fundamental [Hz].
    harmonics : int
        Harmonics in the model, N.
    offset : bool
        Whether an offset is among the linear terms.
    detrend : bool
        Whether a linear trend is among the linear terms.
    max_iter : int
        Iterations at most (it stops once the step is below 1e-14 of f0).

    Returns
    -------
    tuple of float
        ``(f0, f0_std)``, the standard deviation from ``sigma^2 (A'A)^-1`` with ``A = [H, d/df0]``.
    """
    n = a.size
    t = np.arange(n) / fs
    h = design(a.size, fs, f0, harmonics, offset=offset, detrend=detrend)
    x = np.linalg.lstsq(h, a, rcond=None)[0]
    for _ in range(max_iter):
        full = np.column_stack([h, f0_derivative(h, x[: 2 * harmonics], t)])
        # Normal equations of the column-equilibrated system: a small, well-scaled solve.
        scale = np.sqrt(np.einsum("ij,ij->j", full, full))
        scaled = full / scale
        normal = scaled.T @ scaled
        sol = np.linalg.solve(normal, scaled.T @ a) / scale
        x, step = sol[:-1], float(sol[-1])
        f0 += step
        h = design(a.size, fs, f0, harmonics, offset=offset, detrend=detrend)
        if abs(step) <= 1e-14 * f0:
            break
    residual = a - h @ x
    sigma2 = float(residual @ residual) / max(n - full.shape[1], 1)
    # Var(f0) = sigma^2 [(A'A)^-1]_ff, A = [H, d/df0], from the equilibrated normal matrix.
    unit = np.zeros(full.shape[1])
    unit[-1] = 1.0
    var = float(np.linalg.solve(normal, unit)[-1]) / scale[-1] ** 2
    return float(f0), float(math.sqrt(sigma2 * var))


def refine_f0(signal: ArrayLike, fs: float, start: float, *, band: tuple[float, float], harmonics: int = 6,
              offset: bool = True, detrend: bool = False, seed: int | np.random.Generator | None = None,
              accept: tuple[float, float] | None = None) -> tuple[float, float, int]:
    """Anneal f0 over ``band`` from ``start`` on r(f0), then polish by Gauss-Newton.

    Parameters
    ----------
    signal : array_like
        The record.
    fs : float
        Sampling rate [Hz].
    start : float
        Where the annealing starts [Hz] (the spectral estimate).
    band : tuple of float
        (low, high) [Hz] the annealing searches.
    harmonics : int
        Harmonics in the model, N.
    offset : bool
        Whether an offset is among the linear terms.
    detrend : bool
        Whether a linear trend is among the linear terms.
    seed : None, int or numpy.random.Generator
        The annealer's seed (the same seed gives the same bits).
    accept : tuple of float, optional
        The band the polished f0 must lie in; default ``band``.

    Returns
    -------
    tuple
        ``(f0, f0_std, evaluations)``: [Hz], [Hz], evaluations of r(f0).

    Raises
    ------
    NoFundamentalError
        When the joint fit is singular, diverges or leaves ``accept``.
    """
    from ._kernels import projection

    a = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    lo, hi = _check_band(band, fs, harmonics, a.size)
    seed = _validate.seed_value(seed)
    # Stop annealing once the step is 1 % of the harmonics' resolution fs / (n N):
    # well inside the Gauss-Newton basin.
    ftol = 1e-2 * fs / (a.size * harmonics)
    search = projection.frequency_search(harmonics=int(harmonics), offset=bool(offset), trend=bool(detrend), lo=lo,
                                         hi=hi, alpha=_ALPHA, moves=_MOVES, initial_acceptance=0.95, target=0.3,
                                         gain=_GAIN, ftol=ftol, max_evals=_MAX_EVALS)
    found = projection.anneal_frequency(a=a, fs=fs, start=float(start), seed=seed, settings=search)
    try:
        f0, f0_std = gauss_newton_f0(a, fs, found.f0, harmonics=harmonics, offset=offset, detrend=detrend)
    except np.linalg.LinAlgError:
        raise NoFundamentalError(
            f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the joint fit of f0 and the "
            "harmonics is singular there"
        ) from None
    if not math.isfinite(f0):
        raise NoFundamentalError(f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the fit diverged")
    lo, hi = band if accept is None else accept
    if not lo * (1 - 1e-9) <= f0 <= hi * (1 + 1e-9):
        raise NoFundamentalError(
            f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the fit left the band (reached {f0:g} Hz)"
        )
    return f0, f0_std, found.evaluations


def residual_tone(residual: ArrayLike, fs: float, *, level: float) -> float | None:
    """Frequency [Hz] of a tone that stands out of a residual's spectrum, or None.

    A tone counts when its power is 300 times the spectrum's median and its peak
    amplitude at least 1e-6 of ``level`` (the record's RMS), so rounding noise never does.

    Parameters
    ----------
    residual : array_like
        The residual of a fit.
    fs : float
        Sampling rate [Hz].
    level : float
        The record's RMS.

    Returns
    -------
    float or None
        The tone's frequency [Hz] (on the FFT's grid), or None.
    """
    x = np.asarray(residual, dtype=np.float64)
    x = x - x.mean()
    if x.size < 8 or not np.any(x):
        return None
    window = np.hanning(x.size)
    spectrum = np.abs(np.fft.rfft(x * window))
    power = spectrum**2
    floor = float(np.median(power))
    i = 1 + int(np.argmax(power[1:]))
    amplitude = 2.0 * spectrum[i] / window.sum()
    if floor > 0 and power[i] >= 10 * DETECTION_RATIO * floor and amplitude >= 1e-6 * level:
        return i * fs / x.size
    return None


def find_f0(signal: ArrayLike, fs: float, *, nominal: float | None = None, band: tuple[float, float] | None = None,
            harmonics: int = 6, offset: bool = True, detrend: bool = False,
            seed: int | np.random.Generator | None = None) -> F0Estimate:
    """Find the fundamental: near ``nominal`` (+-10 %) if given, else over ``band`` (default: the whole band).

    Parameters
    ----------
    signal : array_like
        The record.
    fs : float
        Sampling rate [Hz].
    nominal : float, optional
        The nominal fundamental [Hz]; searched within +-10 %.
    band : tuple of float, optional
        (low, high) [Hz] to search without a nominal value; default :func:`default_band`.
    harmonics : int
        Harmonics in the model, N.
    offset : bool
        Whether an offset is among the linear terms.
    detrend : bool
        Whether a linear trend is among the linear terms.
    seed : None, int or numpy.random.Generator
        The annealer's seed (the same seed gives the same bits).

    Returns
    -------
    F0Estimate
        The fundamental, its standard deviation, the spectral start and the band.

    Raises
    ------
    NoFundamentalError
        When no fundamental stands out in the band or the fit fails there.
    InvalidParameterError
        For a band with a nominal value, or a band that puts a harmonic above Nyquist.
    """
    a = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1)
    if nominal is not None:
        nominal = _validate.positive_float(nominal, "f0", "Hz")
        if band is not None:
            raise InvalidParameterError("band is for f0='auto'; with a nominal f0 the band is f0 +-10 %")
        band = nominal_band(nominal, fs, harmonics, a.size)
        search = "near"
    else:
        band = default_band(fs, a.size, harmonics) if band is None else band
        search = "whole"
    band = _check_band(band, fs, harmonics, a.size)
    initial = spectral_f0(a, fs, band=band, harmonics=harmonics, detrend=detrend, search=search)
    window = band
    if nominal is None:
        # Anneal within a bin of the spectral estimate: the peak is reliable to a fraction of a bin.
        width = fs / a.size
        window = (max(band[0], initial - width), min(band[1], initial + width))
    f0, f0_std, evals = refine_f0(a, fs, initial, band=window, harmonics=harmonics, offset=offset, detrend=detrend,
                                  seed=seed, accept=band)
    return F0Estimate(f0=f0, f0_std=f0_std, initial=initial, band=band, nominal=nominal, evaluations=evals)
