"""Distortion measures: pure functions on amplitudes or RMS values.

* ``thd_f``: eq. (14) of the paper, harmonics relative to the fundamental.
* ``thd_r``: harmonics relative to the RMS of fundamental and harmonics together.
* ``sine_distortion``: the sine-test distortion that includes noise,
  ``sqrt(a_rms_total^2 - a1_rms^2) / a1_rms``.
* ``Waveform``: the measures of one window of a record over every harmonic below Nyquist
  (total distortion, THD, peak, crest factor, the fundamental's phase on the record's clock),
  as cancellation and calibration judge a run; :func:`shaketable.fitting.waveform` fits them
  (a least-squares fit: the estimation layer's, above this one).

All return fractions (0.2222, not 22.22).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InvalidParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["thd_f", "thd_r", "sine_distortion", "decibels", "sinad_db", "snr_db", "sfdr_db", "enob", "Waveform"]


def _amplitudes(amplitudes: ArrayLike) -> np.ndarray:
    a = np.asarray(amplitudes, dtype=np.float64)
    if a.ndim != 1 or a.size < 1:
        raise InvalidParameterError(f"amplitudes have shape {a.shape}; they must be a vector A_1..A_N with N >= 1")
    if not np.isfinite(a).all() or (a < 0).any():
        raise InvalidParameterError(f"amplitudes {a.tolist()} must be finite and >= 0")
    return a


def _ratio(numerator: float, denominator: float) -> float:
    if denominator > 0.0:
        return numerator / denominator
    return math.nan if numerator == 0.0 else math.inf


def _scaled(a: np.ndarray) -> np.ndarray:
    """Amplitudes divided by the largest, so squaring neither overflows nor underflows."""
    top = float(a.max())
    return a / top if top > 0 else a


def thd_f(amplitudes: ArrayLike) -> float:
    """THD relative to the fundamental, eq. (14): ``sqrt(A_2^2 + ... + A_N^2) / A_1``.

    A pure sine gives 0; a zero fundamental gives ``inf`` (``nan`` if everything is zero).

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes ``A_1 .. A_N``, finite and >= 0; ``amplitudes[0]`` is the fundamental.

    Returns
    -------
    float
        THD_F as a fraction.

    Raises
    ------
    InvalidParameterError
        If ``amplitudes`` is not a non-empty vector of finite values >= 0.

    Examples
    --------
    >>> thd_f([1.0, 0.3, 0.4])
    0.5
    """
    a = _scaled(_amplitudes(amplitudes))
    return _ratio(float(np.sqrt(np.sum(a[1:] ** 2))), float(a[0]))


def thd_r(amplitudes: ArrayLike) -> float:
    """THD relative to the total: ``sqrt(A_2^2 + ... + A_N^2) / sqrt(A_1^2 + ... + A_N^2)``.

    Always in [0, 1]; ``thd_r = thd_f / sqrt(1 + thd_f^2)``.

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes ``A_1 .. A_N``, finite and >= 0.

    Returns
    -------
    float
        THD_R as a fraction.

    Raises
    ------
    InvalidParameterError
        If ``amplitudes`` is not a non-empty vector of finite values >= 0.

    Examples
    --------
    >>> round(thd_r([1.0, 0.3, 0.4]), 6)  # thd_f 0.5: 0.5 / sqrt(1.25)
    0.447214
    """
    a = _scaled(_amplitudes(amplitudes))
    return _ratio(float(np.sqrt(np.sum(a[1:] ** 2))), float(np.sqrt(np.sum(a**2))))


def sine_distortion(total_rms: float, fundamental_amplitude: float) -> float:
    """Distortion including noise: ``sqrt(a_rms_total^2 - a1_rms^2) / a1_rms``.

    Parameters
    ----------
    total_rms : float
        RMS of the whole record after removing its offset (harmonics and noise).
    fundamental_amplitude : float
        Peak amplitude ``A_1`` of the fundamental; ``a1_rms = A_1 / sqrt(2)``.

    Returns
    -------
    float
        The distortion as a fraction (NaN when ``total_rms`` is NaN).

    Raises
    ------
    InvalidParameterError
        If either value is negative or infinite.
    """
    total_rms = float(total_rms)
    a1 = float(fundamental_amplitude)
    if not (math.isfinite(total_rms) and total_rms >= 0) or not (math.isfinite(a1) and a1 >= 0):
        if math.isnan(total_rms):
            return math.nan
        raise InvalidParameterError(
            f"total_rms={total_rms} and fundamental_amplitude={a1} must be finite and >= 0"
        )
    a1_rms = a1 / math.sqrt(2.0)
    # The fundamental's RMS can exceed the record's RMS by rounding; clip at zero.
    return _ratio(math.sqrt(max(total_rms**2 - a1_rms**2, 0.0)), a1_rms)


def decibels(ratio: float, *, power: bool = False) -> float:
    """A ratio in decibels: ``20 log10(ratio)`` (``10 log10`` for a power ratio).

    Parameters
    ----------
    ratio : float
        An amplitude ratio (a power ratio with ``power``).
    power : bool, optional
        Whether ``ratio`` is a ratio of powers.

    Returns
    -------
    float
        The ratio in dB; -inf for 0, NaN for NaN or a negative ratio.
    """
    ratio = float(ratio)
    if not ratio >= 0.0:
        return math.nan
    if ratio == 0.0:
        return -math.inf
    return (10.0 if power else 20.0) * math.log10(ratio)


def sinad_db(amplitudes: ArrayLike, noise_power: float) -> float:
    """SINAD [dB] (IEEE 1241, MATLAB ``sinad``): the fundamental's power over everything else's but DC.

    ``10 log10((A_1^2 / 2) / (sum_{n>=2} A_n^2 / 2 + noise_power))``.

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes ``A_1 .. A_N``.
    noise_power : float
        The mean square of what the harmonics do not explain (NaN: not measured).

    Returns
    -------
    float
        SINAD in dB (NaN when the noise was not measured).
    """
    a = _amplitudes(amplitudes)
    if math.isnan(noise_power):  # the noise was not measured
        return math.nan
    return decibels(_ratio(a[0] ** 2 / 2.0, float(np.sum(a[1:] ** 2)) / 2.0 + float(noise_power)), power=True)


def snr_db(amplitudes: ArrayLike, noise_power: float) -> float:
    """SNR [dB] with the harmonics excluded (IEEE 1241, MATLAB ``snr``): ``10 log10((A_1^2 / 2) / noise_power)``.

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes ``A_1 .. A_N``.
    noise_power : float
        The mean square of what harmonics 1..N and DC do not explain (NaN: not measured).

    Returns
    -------
    float
        SNR in dB (NaN when the noise was not measured).
    """
    a = _amplitudes(amplitudes)
    if math.isnan(noise_power):  # the noise was not measured
        return math.nan
    return decibels(_ratio(a[0] ** 2 / 2.0, float(noise_power)), power=True)


def sfdr_db(amplitudes: ArrayLike, spur_amplitude: float | None = None) -> float:
    """SFDR [dB] (MATLAB ``sfdr``): the fundamental over the largest other component.

    ``20 log10(A_1 / max(A_2..A_N, spur))``, the other component a harmonic 2..N or a line of the residual.

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes ``A_1 .. A_N``.
    spur_amplitude : float, optional
        Peak amplitude of the residual's largest line.

    Returns
    -------
    float
        SFDR in dB (inf when there is no other component).
    """
    a = _amplitudes(amplitudes)
    spurs = list(a[1:]) + ([] if spur_amplitude is None else [float(spur_amplitude)])
    return decibels(_ratio(float(a[0]), max(spurs))) if spurs else math.inf


def enob(sinad: float) -> float:
    """Effective number of bits from SINAD (IEEE 1241 for a full-scale sine, MATLAB's convention).

    Parameters
    ----------
    sinad : float
        SINAD [dB].

    Returns
    -------
    float
        ``(SINAD - 1.76) / 6.02``.
    """
    return (float(sinad) - 1.76) / 6.02


# The whole waveform of one window, as cancellation and calibration judge a run (every harmonic below Nyquist).
WINDOW = 1.0  # s


def _finite_or_none(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass(frozen=True)
class Waveform:
    """Measures of one window of the acceleration, over every harmonic below Nyquist.

    Attributes
    ----------
    start : float
        The window's first sample's time [s].
    amplitudes : numpy.ndarray
        A_1..A_M (M: the last harmonic below Nyquist, at most 200).
    phase : float
        The fundamental's phase on the command's clock [rad].
    total_distortion : float
        sqrt(a_rms^2 - a1_rms^2) / a1_rms with a_rms the window's RMS (offset removed): all harmonics and the
        noise.
    peak : float
        The largest absolute sample.
    rms : float
        The window's RMS (offset removed).
    """

    start: float
    amplitudes: np.ndarray
    phase: float
    total_distortion: float
    peak: float
    rms: float

    @property
    def crest_factor(self) -> float:
        """Peak over RMS (NaN for a silent window)."""
        return self.peak / self.rms if self.rms > 0 else math.nan

    def thd(self, harmonics: int) -> float:
        """THD_F (eq. 14) over harmonics 2..``harmonics``.

        Parameters
        ----------
        harmonics : int
            The last harmonic counted.

        Returns
        -------
        float
            THD_F as a fraction.
        """
        return thd_f(self.amplitudes[:harmonics])

    def to_dict(self) -> dict[str, Any]:
        """The measures as a JSON-ready dictionary (non-finite values as ``None``).

        Returns
        -------
        dict
            ``start, amplitudes, phase, total_distortion, peak, rms, crest_factor``.
        """
        return {"start": self.start, "amplitudes": self.amplitudes.tolist(), "phase": self.phase,
                "total_distortion": _finite_or_none(self.total_distortion), "peak": self.peak, "rms": self.rms,
                "crest_factor": _finite_or_none(self.crest_factor)}
