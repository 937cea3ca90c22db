"""Test signals: the paper's six-harmonic signal and any harmonic set."""

from __future__ import annotations

import numpy as np

from . import _validate, paper
from .errors import InvalidParameterError
from .harmonics import amplitude_phase_to_weights, synthesize

__all__ = ["harmonic_signal", "paper_signal"]


def harmonic_signal(amplitudes, phases, *, f0, fs, duration, offset=0.0, noise_rms=0.0, seed=None):
    """Sample ``offset + sum_n A_n sin(2 pi n f0 t + phi_n)`` plus white Gaussian noise.

    Returns ``(t, a)`` with ``t = k / fs`` for ``k = 0 .. round(duration fs) - 1``.
    The noise is drawn from ``numpy.random.default_rng(seed)``: the same seed gives the
    same samples.
    """
    fs = _validate.positive_float(fs, "fs", "Hz")
    duration = _validate.positive_float(duration, "duration", "s")
    n = int(round(duration * fs))
    if n < 1:
        raise InvalidParameterError(f"duration={duration} s at fs={fs} Hz gives no samples")
    noise_rms = float(noise_rms)
    if not np.isfinite(noise_rms) or noise_rms < 0:
        raise InvalidParameterError(f"noise_rms={noise_rms} must be finite and >= 0")
    amplitudes = np.atleast_1d(np.asarray(amplitudes, dtype=np.float64))
    if (amplitudes < 0).any() or not np.isfinite(amplitudes).all():
        raise InvalidParameterError(f"amplitudes {amplitudes.tolist()} must be finite and >= 0")
    t = np.arange(n) / fs
    a = synthesize(t, amplitude_phase_to_weights(amplitudes, np.atleast_1d(phases)), f0, offset=float(offset))
    if noise_rms > 0:
        a = a + np.random.default_rng(seed).normal(0.0, noise_rms, n)
    return t, a


def paper_signal(*, fs=paper.TABLE2_FS, duration=paper.TABLE2_DURATION):
    """The six-harmonic signal of the paper's section 5 (Table 2), as ``(t, a)``."""
    return harmonic_signal(
        paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES, f0=paper.TABLE2_F0, fs=fs, duration=duration
    )
