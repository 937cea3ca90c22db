"""``estimate``: one record in, a :class:`~shaketable.harmonics.HarmonicEstimate` out."""

from __future__ import annotations

import math

import numpy as np

from . import _validate
from .errors import InvalidParameterError
from .estimators import Problem, get_estimator
from .harmonics import HarmonicEstimate, check_signal_length

__all__ = ["estimate", "make_problem"]


def make_problem(signal, fs, *, f0, harmonics=6, offset=True) -> Problem:
    """Validate a record and its model size; raises naming the bad value and the valid range."""
    a = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    f0 = _validate.positive_float(f0, "f0", "Hz")
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1)
    if not isinstance(offset, (bool, np.bool_)):
        raise InvalidParameterError(f"offset={offset!r} must be True or False")
    if harmonics * f0 >= fs / 2.0:
        raise InvalidParameterError(
            f"f0={f0:g} Hz puts harmonic {harmonics} at {harmonics * f0:g} Hz, at or above Nyquist "
            f"({fs / 2.0:g} Hz); use at most {max(math.ceil(fs / (2.0 * f0)) - 1, 0)} harmonics or a higher fs"
        )
    check_signal_length(a.size, 2 * harmonics + int(bool(offset)))
    return Problem(signal=a, fs=fs, f0=f0, harmonics=harmonics, offset=bool(offset))


def estimate(signal, fs, *, f0, harmonics=6, method="sa", seed=None, offset=True) -> HarmonicEstimate:
    """Estimate amplitude and phase of every harmonic of ``f0`` in a record.

    Parameters
    ----------
    signal : array_like
        One-dimensional record ``a(k)``, uniformly sampled, finite.
    fs : float
        Sampling frequency [Hz].
    f0 : float
        Fundamental frequency [Hz], known exactly.
    harmonics : int, optional
        Number of harmonics ``N``; ``N f0`` must stay below ``fs / 2``. Default 6.
    method : str or Estimator, optional
        ``"sa"`` (default), ``"ls"``, ``"fft"``, or an estimator instance.
    seed : None, int or numpy.random.Generator, optional
        Seed of a stochastic method; the same seed gives the same bits.
    offset : bool, optional
        Estimate an offset (DC) term alongside the harmonics. Default True.

    Returns
    -------
    HarmonicEstimate
        Phases use the sine convention of eq. (5) with the time origin at the first sample.
    """
    problem = make_problem(signal, fs, f0=f0, harmonics=harmonics, offset=offset)
    estimator = get_estimator(method)
    seed_used = _validate.seed_value(seed) if estimator.stochastic else None
    fit = estimator.fit(problem, seed_used)
    return _to_estimate(problem, estimator.name, fit)


def _to_estimate(problem: Problem, method: str, fit) -> HarmonicEstimate:
    h = problem.design
    m = 2 * problem.harmonics
    residual = problem.signal - h[:, :m] @ fit.weights - fit.offset
    ac = problem.signal - fit.offset
    return HarmonicEstimate(
        weights=fit.weights,
        f0=problem.f0,
        fs=problem.fs,
        n_samples=problem.n_samples,
        offset=fit.offset,
        residual_rms=float(np.sqrt(residual @ residual / problem.n_samples)),
        total_rms=float(np.sqrt(ac @ ac / problem.n_samples)),
        method=method,
        seed=fit.seed,
        warnings=fit.warnings,
    )
