"""A record's fit turned into a :class:`~shaketable.harmonics.HarmonicEstimate`.

The model's size checked, the estimate and its residual from an estimator's fit, its standard uncertainties and
the checks on its residual.

The steps :func:`shaketable.estimate` takes for a record in memory and :mod:`shaketable.longrecord` for one read a
chunk at a time, and the bare least-squares fit (:func:`least_squares`, :func:`waveform`) the measures built on
many fits use. Below both: :mod:`shaketable.estimation` (the front door: files, streams, schedulers, f0 searches)
and :mod:`shaketable.longrecord` import it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate, checks
from .diagnostics import Diagnostic, WarningCode
from .distortion import WINDOW, Waveform
from .errors import InvalidParameterError, InvalidTypeError
from .estimators import Fit, Problem, get_estimator
from .estimators._base import PARALLEL_SAMPLES
from .harmonics import COS, SIN, HarmonicEstimate, trend_column, wrap_phase
from .uncertainty import fit_uncertainty, residual_spectrum

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .robust import RobustFit

__all__ = ["MAX_HARMONICS", "SHORT_RECORD_PERIODS", "MIN_RECORD_PERIODS", "F0_STREAM", "flag", "make_problem",
           "check_nyquist", "f0_search", "least_squares", "waveform", "to_estimate", "with_uncertainty",
           "residual_checks"]

# More harmonics than this is never a shaking-table question and only exhausts memory.
MAX_HARMONICS = 10_000
# Records shorter than this many periods of f0 get a warning.
SHORT_RECORD_PERIODS = 1.0
# Below this the columns of the regressor are nearly collinear: nothing can be separated.
MIN_RECORD_PERIODS = 0.2
# The frequency search draws its own random stream from the same seed.
F0_STREAM = 0x9E3779B97F4A7C15


def flag(value: object, name: str) -> bool:
    """A boolean option, refused unless it is one (``1`` or ``"yes"`` is not).

    Parameters
    ----------
    value : object
        The option's value.
    name : str
        The option's name, for the message.

    Returns
    -------
    bool
        ``value``.

    Raises
    ------
    InvalidTypeError
        If ``value`` is not a bool.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidTypeError(f"{name}={value!r} must be True or False")
    return bool(value)


def make_problem(signal: ArrayLike, fs: float, *, f0: float, harmonics: int = 6, offset: bool = True,
                 detrend: bool = False, validated: bool = False) -> Problem:
    """Validate a record and its model size; raises naming the bad value and the valid range.

    Parameters
    ----------
    signal : array_like
        The record's samples.
    fs : float
        Sampling frequency [Hz].
    f0 : float
        Fundamental frequency [Hz].
    harmonics : int, optional
        Number of harmonics ``N`` (1 .. MAX_HARMONICS, below Nyquist).
    offset : bool, optional
        Estimate the offset (DC) term.
    detrend : bool, optional
        Estimate a linear trend with the harmonics.
    validated : bool, optional
        The samples are a float64 array already checked by ``_validate.signal_array``.

    Returns
    -------
    Problem
        The validated problem.

    Raises
    ------
    InvalidParameterError
        If a value is out of its range (harmonic N at or above Nyquist, too few samples, ...).
    InvalidSignalError
        If the samples are not a finite vector.
    InvalidTypeError
        If ``offset`` or ``detrend`` is not a bool.
    """
    a = np.asarray(signal) if validated else _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    f0 = _validate.positive_float(f0, "f0", "Hz")
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=MAX_HARMONICS)
    offset = flag(offset, "offset")
    detrend = flag(detrend, "detrend")
    check_nyquist(f0, fs, harmonics)
    _validate.signal_length(a.size, 2 * harmonics + int(offset) + int(detrend))
    _validate.work(a.size, 2 * harmonics + int(offset) + int(detrend), moments=a.size >= PARALLEL_SAMPLES)
    return Problem(signal=a, fs=fs, f0=f0, harmonics=harmonics, offset=offset, detrend=detrend)


def check_nyquist(f0: float, fs: float, harmonics: int) -> None:
    """Refuse an f0 whose N-th harmonic is at or above Nyquist, naming how many harmonics fit.

    Parameters
    ----------
    f0 : float
        Fundamental frequency [Hz].
    fs : float
        Sampling frequency [Hz].
    harmonics : int
        Number of harmonics ``N``.

    Raises
    ------
    InvalidParameterError
        If ``N f0 >= fs / 2``.
    """
    if harmonics * f0 >= fs / 2.0:
        raise InvalidParameterError(
            f"f0={f0:g} Hz puts harmonic {harmonics} at {harmonics * f0:g} Hz, at or above Nyquist "
            f"({fs / 2.0:g} Hz); use at most {max(math.ceil(fs / (2.0 * f0)) - 1, 0)} harmonics or a higher fs"
        )


def least_squares(signal: ArrayLike, fs: float, *, f0: float, harmonics: int, offset: bool = True,
                  uncertainty: bool = False) -> HarmonicEstimate:
    """The least-squares fit alone, at a known f0, without the checks ``estimate`` runs on it.

    For the measures built on many fits of records the code made itself (a waveform's window, a reference).

    Parameters
    ----------
    signal : array_like
        The record's samples.
    fs : float
        Sampling frequency [Hz].
    f0 : float
        Fundamental frequency [Hz].
    harmonics : int
        Number of harmonics ``N``.
    offset : bool, optional
        Estimate the offset (DC) term.
    uncertainty : bool, optional
        Add the standard uncertainties (as ``estimate`` gives them).

    Returns
    -------
    HarmonicEstimate
        The fit (method ``"ls"``).

    Raises
    ------
    InvalidParameterError
        If a value is out of its range (see :func:`make_problem`).
    """
    problem = make_problem(signal, fs, f0=f0, harmonics=harmonics, offset=offset)
    est, residual = to_estimate(problem, "ls", get_estimator("ls").fit(problem, None), None)
    return with_uncertainty(problem, est, residual, f0_estimated=False) if uncertainty else est


def f0_search(f0: float | str, refine: bool, band: tuple[float, float] | None) -> bool:
    """Whether f0 is searched (``"auto"``); refuses f0, refine and band that do not go together.

    Parameters
    ----------
    f0 : float or str
        A frequency [Hz] or ``"auto"``.
    refine : bool
        Whether a nominal f0 is refined.
    band : (float, float) or None
        The band [Hz] an ``"auto"`` search is limited to.

    Returns
    -------
    bool
        True for ``"auto"``.

    Raises
    ------
    InvalidParameterError
        If ``f0`` is another string, or ``refine`` or ``band`` does not go with ``f0``.
    """
    search = isinstance(f0, str)
    if search and f0 != "auto":
        raise InvalidParameterError(f"f0={f0!r} is not valid; give a frequency in Hz or 'auto'")
    if search and refine:
        raise InvalidParameterError("refine=True needs a nominal f0 in Hz, not f0='auto'")
    if band is not None and not search:
        raise InvalidParameterError("band is only used with f0='auto'; with refine=True the band is f0 +-10 %")
    return search


def with_uncertainty(problem: Problem, est: HarmonicEstimate, residual: np.ndarray | None, *, f0_estimated: bool,
                     sigma2: float | None = None, scale: float = 1.0, how: str = "least squares") -> HarmonicEstimate:
    """``est`` with its standard uncertainties (:mod:`shaketable.uncertainty`) and the residual's largest line.

    J is the fit's design, with the column d a_hat / d f0 when f0 was estimated from the record; a record
    held only as sums (``problem.large``) has no residual to widen the white-noise covariance by.

    Parameters
    ----------
    problem : Problem
        The fit's problem.
    est : HarmonicEstimate
        The estimate.
    residual : numpy.ndarray or None
        The fit's residual (None for a record held only as sums).
    f0_estimated : bool
        Whether f0 was estimated from the record (its column joins J).
    sigma2 : float, optional
        The noise variance (default: from the residual's RMS, over the degrees of freedom).
    scale : float, optional
        A factor on the covariance (an M-estimate's).
    how : str, optional
        What the covariance is of, for the uncertainty's description.

    Returns
    -------
    HarmonicEstimate
        ``est`` with ``uncertainty`` and ``spur``.
    """
    if problem.large:
        gram, spectrum = problem.normal_equations[0], None
    else:
        gram = problem.gram
        assert residual is not None  # a record held whole has its residual
        spectrum = residual_spectrum(residual, problem.fs, problem.f0, problem.harmonics)
    if f0_estimated:
        gram = problem.gram_with_f0(est.weights)
    dof = problem.n_samples - gram.shape[0]
    if sigma2 is None:  # no sample to spare: nothing measures the noise (u and SNR are NaN, not zero)
        sigma2 = est.residual_rms**2 * problem.n_samples / dof if dof > 0 else math.nan
    u = fit_uncertainty(gram, sigma2, est.weights, harmonics=problem.harmonics, offset=problem.offset,
                        f0_column=f0_estimated, spectrum=spectrum, dof=dof, scale=scale, how=how)
    spur = None
    if spectrum is not None and spectrum.spur_frequency is not None and spectrum.spur_amplitude is not None:
        spur = (spectrum.spur_frequency, spectrum.spur_amplitude)
    return replace(est, uncertainty=u, spur=spur)


def residual_checks(a: Any, est: HarmonicEstimate, seed: int | None, problem: Problem | None,
                    residual: np.ndarray | None, robust: RobustFit | None = None) -> Iterator[Diagnostic]:
    """What the tests on the residual find (:mod:`shaketable.checks`), as warnings.

    Parameters
    ----------
    a : numpy.ndarray or RecordStream
        The record (as the M-estimate sees it with ``robust``).
    est : HarmonicEstimate
        The estimate.
    seed : int or None
        The seed of the f0 search the F0_OFF check may run.
    problem : Problem or None
        The fit's problem (its design and Gram matrix).
    residual : numpy.ndarray or None
        The fit's residual (None for a record too long to hold it).
    robust : RobustFit, optional
        The M-estimate's fit, when there is one (no outlier check then).

    Yields
    ------
    Diagnostic
        Each warning found.
    """
    if robust is None and residual is not None:
        found = checks.outlier_check(residual, est.total_rms)
        if found is not None:
            yield found
    large = problem is not None and problem.large  # held as sums: no design, the f0 step from them
    design = None if problem is None or large else problem.design
    gram = None if problem is None or large or "gram" not in problem.__dict__ else problem.gram  # built by the fit
    step = slope = None
    if problem is not None and large and not est.fundamental_missing:
        solution = np.concatenate([est.weights, [est.offset] if problem.offset else [],
                                   [est.trend] if problem.detrend else []])
        step = problem.f0_step(solution) if est.f0_source == "given" else None
        slope = problem.drift(solution)
    missing = est.fundamental_missing
    if missing:
        yield Diagnostic(WarningCode.FUNDAMENTAL_MISSING, f"THD is undefined: {missing}; check f0 (or use "
                         "--f0 auto)")
        return
    for found in (checks.f0_check(a, est, seed=seed, design=design, residual=residual, gram=gram, step=step),
                  checks.drift_check(a, est, residual=residual, slope=slope),
                  checks.beyond_n_check(a, est, residual=residual)):
        if found is not None:
            yield found


def to_estimate(problem: Problem, method: str, fit: Fit,
                seed: int | None) -> tuple[HarmonicEstimate, np.ndarray | None]:
    """The estimate from an estimator's fit, and its residual.

    Parameters
    ----------
    problem : Problem
        The fit's problem.
    method : str
        The estimator's name, for the estimate.
    fit : Fit
        What the estimator returned.
    seed : int or None
        The seed it used.

    Returns
    -------
    HarmonicEstimate
        The estimate (residual and total RMS included).
    numpy.ndarray or None
        The residual (None for a record too long to hold it).
    """
    m = 2 * problem.harmonics
    residual = None
    if problem.large:
        residual_rms, total_rms = _rms_from_normal_equations(problem, fit)
    else:
        baseline = fit.offset + (fit.trend * trend_column(problem.n_samples, problem.fs) if problem.detrend else 0.0)
        ac = problem.signal - baseline
        residual = ac - problem.design[:, :m] @ fit.weights
        residual_rms = float(np.sqrt(residual @ residual / problem.n_samples))
        total_rms = float(np.sqrt(ac @ ac / problem.n_samples))
    return HarmonicEstimate(
        weights=fit.weights,
        f0=problem.f0,
        fs=problem.fs,
        n_samples=problem.n_samples,
        offset=fit.offset,
        trend=fit.trend,
        residual_rms=residual_rms,
        total_rms=total_rms,
        method=method,
        seed=seed,
        warnings=fit.warnings,
        f0_nominal=problem.f0,
    ), residual


def _rms_from_normal_equations(problem: Problem, fit: Fit) -> tuple[float, float]:
    """Residual and total RMS of a long record from G, b, c (no pass over the samples).

    Sum (a - Hx)^2 = c - 2 b'x + x'Gx; for a record this long the cancellation limits
    the residual RMS to about 1e-5 of the signal's RMS: below the noise of any recording,
    but not the exact zero of a synthetic noiseless one.
    """
    G, b, c = problem.normal_equations
    m = 2 * problem.harmonics
    x = np.zeros(problem.unknowns)
    x[:m] = fit.weights
    if problem.offset:
        x[m] = fit.offset
    if problem.detrend:
        x[-1] = fit.trend
    n = problem.n_samples
    rss = c - 2.0 * float(b @ x) + float(x @ G @ x)
    base = np.zeros(problem.unknowns)
    base[m:] = x[m:]
    ac = c - 2.0 * float(b @ base) + float(base @ G @ base)  # the record less offset and trend
    return float(np.sqrt(max(rss, 0.0) / n)), float(np.sqrt(max(ac, 0.0) / n))


def waveform(acceleration: ArrayLike, rate: float, f0: float, start: float, duration: float = WINDOW) -> Waveform:
    """The :class:`~shaketable.distortion.Waveform` of a window of ``acceleration`` (least squares, all harmonics).

    Parameters
    ----------
    acceleration : array_like
        The record.
    rate : float
        Its sampling frequency [Hz].
    f0 : float
        The fundamental [Hz].
    start : float
        The window's start [s].
    duration : float, optional
        The window's length [s].

    Returns
    -------
    Waveform
        Every harmonic below Nyquist (at most 200), the total distortion, peak and RMS.
    """
    first = int(round(start * rate))
    x = np.asarray(acceleration, dtype=np.float64)[first: first + int(round(duration * rate))]
    harmonics = min(200, max(1, int((rate / 2.0 - 1e-9) // f0)))
    est = least_squares(x, rate, f0=f0, harmonics=harmonics)  # a simulated window: no checks needed
    ac = x - est.offset
    rms = float(np.sqrt(np.mean(ac * ac)))
    a1 = est.amplitudes[0]
    total = _total_distortion(ac, est.weights[:2], rate, f0, float(a1))
    phase = wrap_phase(est.phases[0] - 2.0 * math.pi * f0 * first / rate)  # on the command's clock
    return Waveform(start=first / rate, amplitudes=est.amplitudes, phase=float(phase), total_distortion=total,
                    peak=float(np.abs(x).max()), rms=rms)


def _total_distortion(ac: np.ndarray, fundamental_weights: np.ndarray, rate: float, f0: float, a1: float) -> float:
    """RMS of everything but the fitted fundamental (every harmonic and the noise) over the fundamental's RMS.

    (Not sqrt(rms^2 - A1^2 / 2): over a window of a non-whole number of periods the fundamental's mean square
    is not A1^2 / 2, and that difference would be counted as distortion.)
    """
    if not a1 > 0:
        return math.inf
    phase = 2.0 * math.pi * f0 * np.arange(ac.size) / rate
    rest = ac - (fundamental_weights[SIN] * np.sin(phase) + fundamental_weights[COS] * np.cos(phase))
    return float(np.sqrt(np.mean(rest * rest))) / (a1 / math.sqrt(2.0))
