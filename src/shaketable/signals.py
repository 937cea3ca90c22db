"""Test signals: the paper's six-harmonic signal and any harmonic set.

Noise is white and Gaussian, drawn from ``numpy.random.default_rng(seed)``: the
same seed gives the same samples. Its level is set either as an RMS or as a
signal-to-noise ratio, the power of the harmonics (without offset and trend)
over the power of the noise, in dB.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate, paper
from .errors import InvalidParameterError
from .harmonics import amplitude_phase_to_weights, synthesize

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["harmonic_signal", "paper_signal", "noise_rms_for_snr"]

# The generator refuses records longer than this (800 MB of samples).
MAX_SAMPLES = 100_000_000


def noise_rms_for_snr(amplitudes: ArrayLike, snr_db: float) -> float:
    """Noise RMS that gives ``snr_db`` against harmonics of peak ``amplitudes``.

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes of the harmonics (their power is ``sum A_n^2 / 2``).
    snr_db : float
        Signal-to-noise ratio [dB].

    Returns
    -------
    float
        The noise's RMS, in the amplitudes' units.

    Raises
    ------
    InvalidParameterError
        If ``snr_db`` is not finite.
    """
    snr_db = float(snr_db)
    if not math.isfinite(snr_db):
        raise InvalidParameterError(f"snr_db={snr_db} must be a finite number of dB")
    power = float(np.sum(np.asarray(amplitudes, dtype=np.float64) ** 2) / 2.0)
    return math.sqrt(power / 10.0 ** (snr_db / 10.0))


def harmonic_signal(amplitudes: ArrayLike, phases: ArrayLike, *, f0: float, fs: float, duration: float,
                    offset: float = 0.0, trend: float = 0.0, noise_rms: float = 0.0, snr_db: float | None = None,
                    seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``offset + trend t + sum_n A_n sin(2 pi n f0 t + phi_n)`` plus white Gaussian noise.

    Returns ``(t, a)`` with ``t = k / fs`` for ``k = 0 .. round(duration fs) - 1``; the
    duration need not hold a whole number of periods. Give the noise as ``noise_rms``
    or as ``snr_db`` (not both).

    Parameters
    ----------
    amplitudes, phases : array_like
        Peak amplitudes ``A_n`` and phases ``phi_n`` [rad] of harmonics 1..N (vectors of one length).
    f0 : float
        Fundamental frequency [Hz].
    fs : float
        Sampling frequency [Hz].
    duration : float
        Length of the record [s].
    offset : float, optional
        Constant added to the signal.
    trend : float, optional
        Slope [units/s] added to the signal.
    noise_rms : float, optional
        RMS of the noise.
    snr_db : float, optional
        The noise as a signal-to-noise ratio [dB] instead.
    seed : int, optional
        Seed of the noise (None: fresh entropy).

    Returns
    -------
    t : numpy.ndarray
        Sample times [s].
    a : numpy.ndarray
        The samples.

    Raises
    ------
    InvalidParameterError
        If a parameter is out of range, a harmonic reaches Nyquist, both ``noise_rms`` and ``snr_db`` are given,
        or the signal overflows.
    """
    fs = _validate.positive_float(fs, "fs", "Hz")
    f0 = _validate.positive_float(f0, "f0", "Hz")
    duration = _validate.positive_float(duration, "duration", "s")
    n_float = duration * fs
    if n_float > MAX_SAMPLES:
        raise InvalidParameterError(
            f"duration={duration:g} s at fs={fs:g} Hz is {n_float:.3g} samples; at most {MAX_SAMPLES:.0e} are generated"
        )
    n = int(round(n_float))
    if n < 1:
        raise InvalidParameterError(f"duration={duration} s at fs={fs} Hz gives no samples")
    if noise_rms or snr_db is not None:
        seed = _validate.seed_value(seed) if not isinstance(seed, np.random.Generator) else seed
    amplitudes = np.atleast_1d(np.asarray(amplitudes, dtype=np.float64))
    phases = np.atleast_1d(np.asarray(phases, dtype=np.float64))
    if amplitudes.ndim != 1 or amplitudes.shape != phases.shape:
        raise InvalidParameterError(f"amplitudes {amplitudes.shape} and phases {phases.shape} must be vectors of one "
                                    "length")
    if (amplitudes < 0).any() or not np.isfinite(amplitudes).all() or not np.isfinite(phases).all():
        raise InvalidParameterError(f"amplitudes {amplitudes.tolist()} must be finite and >= 0, phases finite")
    if amplitudes.size * f0 >= fs / 2.0:
        raise InvalidParameterError(
            f"f0={f0:g} Hz with {amplitudes.size} harmonics reaches {amplitudes.size * f0:g} Hz, at or above "
            f"Nyquist ({fs / 2:g} Hz)"
        )
    if snr_db is not None:
        if noise_rms:
            raise InvalidParameterError("give the noise as noise_rms or as snr_db, not both")
        noise_rms = noise_rms_for_snr(amplitudes, snr_db)
    noise_rms = float(noise_rms)
    if not math.isfinite(noise_rms) or noise_rms < 0:
        raise InvalidParameterError(f"noise_rms={noise_rms} must be finite and >= 0")
    for name, value in (("offset", offset), ("trend", trend)):
        if not math.isfinite(float(value)):
            raise InvalidParameterError(f"{name}={value} must be finite")
    t = np.arange(n) / fs
    with np.errstate(over="ignore", invalid="ignore"):
        a = synthesize(t, amplitude_phase_to_weights(amplitudes, phases), f0, offset=float(offset), trend=float(trend))
    if not np.isfinite(a).all():
        raise InvalidParameterError("the generated signal overflows: offset, trend or amplitudes are too large")
    if noise_rms > 0:
        a = a + np.random.default_rng(seed).normal(0.0, noise_rms, n)
    return t, a


def paper_signal(*, f0: float = paper.TABLE2_F0, fs: float = paper.TABLE2_FS, duration: float = paper.TABLE2_DURATION,
                 **noise: Any) -> tuple[np.ndarray, np.ndarray]:
    """The six-harmonic signal of the paper's section 5 (Table 2), as ``(t, a)``.

    ``f0`` moves the fundamental (the paper's is 5 Hz); ``noise`` takes the keyword
    arguments ``offset``, ``trend``, ``noise_rms``, ``snr_db`` and ``seed`` of
    :func:`harmonic_signal`.

    Parameters
    ----------
    f0 : float, optional
        Fundamental frequency [Hz].
    fs : float, optional
        Sampling frequency [Hz] (Table 2's).
    duration : float, optional
        Length of the record [s] (Table 2's).
    **noise
        ``offset``, ``trend``, ``noise_rms``, ``snr_db``, ``seed`` of :func:`harmonic_signal`.

    Returns
    -------
    t : numpy.ndarray
        Sample times [s].
    a : numpy.ndarray
        The samples.
    """
    return harmonic_signal(paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES, f0=f0, fs=fs, duration=duration, **noise)
