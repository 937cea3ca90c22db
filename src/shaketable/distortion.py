"""Distortion measures: pure functions on amplitudes or RMS values.

* ``thd_f``: eq. (14) of the paper, harmonics relative to the fundamental.
* ``thd_r``: harmonics relative to the RMS of fundamental and harmonics together.
* ``sine_distortion``: the sine-test distortion that includes noise,
  ``sqrt(a_rms_total^2 - a1_rms^2) / a1_rms``.

All return fractions (0.2222, not 22.22).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidParameterError

__all__ = ["thd_f", "thd_r", "sine_distortion"]


def _amplitudes(amplitudes) -> np.ndarray:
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


def thd_f(amplitudes) -> float:
    """THD relative to the fundamental, eq. (14): ``sqrt(A_2^2 + ... + A_N^2) / A_1``.

    ``amplitudes[0]`` is the fundamental. A pure sine gives 0; a zero fundamental
    gives ``inf`` (``nan`` if everything is zero).
    """
    a = _scaled(_amplitudes(amplitudes))
    return _ratio(float(np.sqrt(np.sum(a[1:] ** 2))), float(a[0]))


def thd_r(amplitudes) -> float:
    """THD relative to the total: ``sqrt(A_2^2 + ... + A_N^2) / sqrt(A_1^2 + ... + A_N^2)``.

    Always in [0, 1]; ``thd_r = thd_f / sqrt(1 + thd_f^2)``.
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
