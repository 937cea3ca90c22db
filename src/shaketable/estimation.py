"""``estimate``: one record in, a :class:`~shaketable.harmonics.HarmonicEstimate` out."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate
from ._blas import single_thread
from .diagnostics import Diagnostic, WarningCode, merge
from .errors import InvalidParameterError, InvalidSignalError, InvalidTypeError
from .estimators import Fit, Problem, get_estimator
from .estimators._base import LARGE_REGRESSOR
from .fitting import (
    F0_STREAM,
    MAX_HARMONICS,
    MIN_RECORD_PERIODS,
    SHORT_RECORD_PERIODS,
    check_nyquist,
    f0_search,
    flag,
    least_squares,
    make_problem,
    residual_checks,
    to_estimate,
    waveform,
    with_uncertainty,
)
from .frequency import F0Estimate, find_f0, residual_tone
from .harmonics import HarmonicEstimate, wrap_phase
from .io import Channel, read_signal
from .io.stream import RAW_SUFFIXES, STREAM_SAMPLES, RecordStream, open_stream, streamable
from .robust import RobustFit, check_estimator, irls

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .estimators import Estimator

# The long-record path (shaketable.longrecord: a record read a chunk at a time, or one too long for one design
# matrix; shaketable._cluster: its Dask scheduler and workers) is imported where a record takes it, not at the top:
# a fresh `shaketable estimate` of a lab's CSV never does (docs/architecture.md gives the cost; tests/
# test_architecture.py's LAZY lists it).

# make_problem, least_squares, waveform, check_nyquist and MAX_HARMONICS live in shaketable.fitting (below
# shaketable.longrecord, which this module calls); their names here are kept for the callers that use them.
__all__ = ["estimate", "make_problem", "least_squares", "waveform", "check_nyquist", "check_reference",
           "against_reference", "streamed_record", "MAX_HARMONICS"]

def estimate(signal: ArrayLike | Channel | str | os.PathLike[str], fs: float | None = None, *, f0: float | str,
             harmonics: int = 6, method: str | Estimator = "sa", seed: int | None = None, offset: bool = True,
             refine: bool = False, detrend: bool = False, band: tuple[float, float] | None = None,
             channel: str | int | None = None, reference: ArrayLike | Channel | None = None, robust: str | None = None,
             dtype: str | None = None, header_bytes: int = 0, stream: bool | None = None, scheduler: str | None = None,
             timeout: float = 10.0, progress: Callable[[int, int], object] | None = None) -> HarmonicEstimate:
    """Estimate amplitude and phase of every harmonic of ``f0`` in a record.

    Parameters
    ----------
    signal : array_like, Channel, str or Path
        One-dimensional record ``a(k)``, uniformly sampled, finite; or a
        :class:`~shaketable.io.Channel` from :func:`~shaketable.io.read_signal` (fs, unit,
        file, channel name and the reader's warnings come with it); or a file's path, read
        with ``read_signal(path, column=channel, fs=fs)``.
    fs : float, optional
        Sampling frequency [Hz]; required for an array, optional (and checked) for a channel.
    f0 : float or "auto"
        Fundamental frequency [Hz]. A number is taken as exact unless ``refine``;
        ``"auto"`` searches the whole band (or ``band``) for it.
    harmonics : int, optional
        Number of harmonics ``N``; ``N f0`` must stay below ``fs / 2``. Default 6.
    method : str or Estimator, optional
        ``"sa"`` (default), ``"ls"``, ``"fft"``, or an estimator instance.
    seed : None, int or numpy.random.Generator, optional
        Seed of the stochastic parts (the ``sa`` method, the frequency search); the
        same seed gives the same bits. The seed used is recorded in the result.
    offset : bool, optional
        Estimate an offset (DC) term alongside the harmonics. Default True.
    refine : bool, optional
        Take ``f0`` as a nominal value and search the fundamental within +-10 % of it.
    detrend : bool, optional
        Estimate a linear trend alongside the harmonics (reported as ``trend``).
    band : (float, float), optional
        With ``f0="auto"``: the band [Hz] to search; default from 1.5 periods in the
        record up to the frequency whose N-th harmonic reaches Nyquist.
    channel : str or int, optional
        With a path: the channel or column to read (default the first).
    reference : array_like or Channel, optional
        A reference channel sampled with the signal (the drive, or a second accelerometer): the
        result's ``reference`` gives the fundamental's gain and phase [rad] against the
        reference's fundamental at the same f0 (least squares over the same samples).
    robust : None, "huber" or "hampel", optional
        Fit by an M-estimator (iteratively reweighted least squares, :mod:`shaketable.robust`) instead of
        least squares, for records with spikes; the estimator's own fit is the start. The result's
        ``robust`` says how many samples were down-weighted and rejected; ``method`` is then
        ``"<method>+<robust>"``; ``residual_rms`` is the M-estimate's scale (the noise without the spikes;
        ``robust["residual_rms_all"]`` with them). With ``refine``/``"auto"`` f0 is fitted with the harmonics
        by the M-estimator, from the f0 the search found.

    dtype : str, optional
        The sample type of a raw binary file (``float64``, ``<f4``, ``int16`` ...; a ``.bin``, ``.raw``, ``.f32``,
        ``.f64`` file, or any file when given); ``fs`` is then required.
    header_bytes : int, optional
        Bytes skipped at the start of a raw binary file.
    stream : None or bool, optional
        Read a ``.npy``, raw binary, HDF5 or TDMS file a chunk at a time and keep only its block moments
        (:mod:`shaketable.longrecord`): memory independent of the record's length, the same numbers as in
        memory. Default (None): when the file holds more than ``STREAM_SAMPLES`` (4,194,304) samples.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler: the record's chunks are read and reduced to moments by its
        workers (each reads its own range; the file must be at the same path there); the same result as
        here.
    timeout : float, optional
        Seconds to wait for the scheduler.
    progress : callable, optional
        ``progress(done, total)`` in chunks, for a record read a chunk at a time.

    Returns
    -------
    HarmonicEstimate
        Phases use the sine convention of eq. (5) with the time origin at the first sample.
        ``warnings`` says what may make it wrong: the given f0 is not the fundamental
        (F0_OFF), harmonics above N hold most of the distortion (HARMONICS_BEYOND_N), there
        is no fundamental (FUNDAMENTAL_MISSING; THD is then NaN), and what reading found.
    """
    streamed = streamed_record(signal, fs, channel, dtype=dtype, header_bytes=header_bytes, stream=stream,
                         scheduler=scheduler)
    if streamed is not None and not isinstance(streamed, Channel):
        for value, name in ((robust, "robust"), (reference, "reference")):
            if value is not None:
                raise InvalidParameterError(f"{name}= needs the record in memory; a record read a chunk at a time "
                                            "(stream=True, a long file, scheduler=) has no residual to reweight or "
                                            "reference channel beside it")
        return _estimate_streamed(streamed, f0=f0, harmonics=harmonics, method=method, seed=seed, offset=offset,
                                  refine=refine, detrend=detrend, band=band, scheduler=scheduler, timeout=timeout,
                                  progress=progress)
    if isinstance(streamed, Channel):  # a raw binary file short enough to hold: read whole
        signal, fs, channel = streamed, None, None
    record = _record(signal, fs, channel)
    if record is None:  # _record read no file and found no Channel: an array, with fs given
        assert fs is not None and not isinstance(signal, (Channel, str, os.PathLike))
        values, rate = signal, fs
    else:
        values, rate = record.values, record.fs
    with single_thread():
        est = _estimate(values, rate, f0=f0, harmonics=harmonics, method=method, seed=seed,
                        offset=offset, refine=refine, detrend=detrend, band=band, robust=robust)
    if record is not None:
        est = replace(est, unit=record.unit, file=record.source, channel=record.name,
                      warnings=merge(record.warnings, est.warnings))
    if reference is not None:
        est = replace(est, reference=against_reference(est, reference, n_samples=est.n_samples))
    return est


def check_reference(reference: ArrayLike | Channel, *, fs: float, n_samples: int) -> tuple[str | None, np.ndarray]:
    """``(name, samples)`` of a reference channel, refused unless sampled with the signal.

    Parameters
    ----------
    reference : array_like or Channel
        The reference channel.
    fs : float
        The signal's sampling frequency [Hz] (a Channel's must agree).
    n_samples : int
        The signal's length (the reference's must agree).

    Returns
    -------
    name : str or None
        The channel's name (None for an array).
    samples : numpy.ndarray
        Its samples.

    Raises
    ------
    InvalidParameterError
        If it is sampled at another rate or has another length.
    """
    name = None
    if isinstance(reference, Channel):
        if not math.isclose(reference.fs, fs, rel_tol=1e-9):
            raise InvalidParameterError(f"the reference is sampled at {reference.fs:g} Hz, the signal at {fs:g} Hz; "
                                        "they must be sampled together")
        name, reference = reference.name, reference.values
    r = _validate.signal_array(reference)
    if r.size != n_samples:
        raise InvalidParameterError(f"the reference has {r.size} samples, the signal {n_samples}; they must be "
                                    "sampled together")
    return name, r


def against_reference(est: HarmonicEstimate, reference: ArrayLike | Channel, *,
                      n_samples: int | None = None) -> dict[str, Any]:
    """``est``'s fundamental against a reference channel's: gain and phase.

    The reference's fundamental is fitted at the same f0 over the same samples (least squares, offset included).

    Parameters
    ----------
    est : HarmonicEstimate
        The signal's estimate.
    reference : array_like or Channel
        The reference channel.
    n_samples : int, optional
        The signal's length (default: ``est.n_samples``).

    Returns
    -------
    dict
        ``{"channel", "gain", "phase"}``, and ``gain_u``, ``phase_u`` when ``est`` has uncertainties.

    Raises
    ------
    InvalidSignalError
        If the reference has no fundamental at f0.
    """
    name, r = check_reference(reference, fs=est.fs, n_samples=est.n_samples if n_samples is None else n_samples)
    ref = least_squares(r, est.fs, f0=est.f0, harmonics=1, uncertainty=True)
    a_ref = float(ref.amplitudes[0])
    rms = float(np.sqrt(np.mean((r - r.mean()) ** 2)))
    if not a_ref > 0.1 * math.sqrt(2.0) * rms:  # its fundamental under a tenth of its content
        raise InvalidSignalError(
            f"the reference channel has no fundamental at f0={est.f0:.6g} Hz (its A1 {a_ref:.3g} against an RMS of "
            f"{rms:.3g}): nothing to measure against")
    gain = float(est.amplitudes[0] / a_ref)
    out = {"channel": name, "gain": gain, "phase": float(wrap_phase(est.phases[0] - ref.phases[0]))}
    if est.uncertainty is not None:  # the two channels' noises taken as independent
        u, ur = est.uncertainty, ref.uncertainty
        assert ur is not None  # least_squares(uncertainty=True) attaches it
        out["gain_u"] = gain * math.hypot(u.amplitude[0] / est.amplitudes[0], ur.amplitude[0] / a_ref)
        # Both phases are measured at the same f0: its error shifts them alike and cancels in the difference.
        at_f0 = u.phase if u.phase_at_f0 is None else u.phase_at_f0
        out["phase_u"] = math.hypot(at_f0[0], ur.phase[0])
    return out


def streamed_record(signal: Any, fs: float | None, channel: str | int | None, *, dtype: str | None = None,
                    header_bytes: int = 0, stream: bool | None = None,
                    scheduler: str | None = None) -> RecordStream | Channel | None:
    """The record as a RecordStream, a Channel, or None, as it is to be read.

    Parameters
    ----------
    signal, fs, channel, dtype, header_bytes, stream, scheduler
        As :func:`estimate` takes them.

    Returns
    -------
    RecordStream, Channel or None
        A RecordStream when the record is to be read a chunk at a time, a Channel (a raw binary file short
        enough to hold), or None (an array, or a file read whole by read_signal).

    Raises
    ------
    InvalidParameterError
        If the options do not go together (``scheduler=`` or ``stream=True`` without a streamable file, ...).
    """
    if stream is not None and not isinstance(stream, (bool, np.bool_)):
        raise InvalidTypeError(f"stream={stream!r} must be True, False or None")
    if scheduler is not None:
        from ._cluster import check_address  # the long-record path (see the top)

        check_address(scheduler)
        if stream is False:
            raise InvalidParameterError("scheduler= reads the record a chunk at a time on the workers; drop "
                                        "stream=False")
    path = isinstance(signal, (str, os.PathLike))
    if not path or not streamable(signal, dtype=dtype):
        if dtype is not None or header_bytes:
            raise InvalidParameterError("dtype= and header_bytes= describe a raw binary file; give its path")
        if scheduler is not None:
            raise InvalidParameterError("scheduler= has the workers read the record's file where they are: give a "
                                        ".npy, raw binary, HDF5 or TDMS file's path")
        if stream:
            raise InvalidParameterError("stream=True reads a .npy, raw binary, HDF5 or TDMS file a chunk at a "
                                        "time; give such a file's path")
        return None
    chunked = stream or scheduler is not None
    try:
        record = open_stream(signal, fs, channel=channel, dtype=dtype, header_bytes=header_bytes)
    except ValueError:
        if chunked or dtype is not None or Path(signal).suffix.lower() in RAW_SUFFIXES:
            raise
        return None  # read whole, as any file: read_signal says what it finds (a cut file, a choice of channels)
    if chunked or (stream is None and record.n > STREAM_SAMPLES):
        return record
    if record.kind == "raw":
        return Channel(values=record.read(0, record.n), fs=record.fs, name=record.channel, source=record.file)
    return None


def _estimate_streamed(record: RecordStream, *, scheduler: str | None, timeout: float,
                       **options: Any) -> HarmonicEstimate:
    from ._cluster import connect  # the long-record path (see the top)
    from .longrecord import estimate_stream

    client = None
    if scheduler is not None:
        client = connect(scheduler, timeout=_validate.positive_float(timeout, "timeout", "s"))
    try:
        est = estimate_stream(record, client=client, **options)
    finally:
        if client is not None:
            client.close()
        record.close()
    return replace(est, unit=record.unit, file=record.file, channel=record.channel,
                   warnings=merge(record.warnings, est.warnings))


def _record(signal: Any, fs: float | None, channel: str | int | None) -> Channel | None:
    """The record as a Channel when it is one or a path to read (None for an array)."""
    if isinstance(signal, (str, os.PathLike)):
        return read_signal(Path(signal), column=channel, fs=fs)
    if channel is not None:
        raise InvalidParameterError("channel= names a channel of a file; give the file's path as the signal")
    if isinstance(signal, Channel):
        if fs is not None and not math.isclose(_validate.positive_float(fs, "fs", "Hz"), signal.fs, rel_tol=1e-9):
            raise InvalidParameterError(f"fs={fs:g} Hz disagrees with the channel's {signal.fs:g} Hz; leave fs out")
        return signal
    if fs is None:
        raise InvalidParameterError("fs is required for an array of samples (give fs=, or pass a Channel or a path)")
    return None


def _estimate(signal: ArrayLike, fs: float, *, f0: float | str, harmonics: int, method: str | Estimator,
              seed: int | None, offset: bool, refine: bool, detrend: bool, band: tuple[float, float] | None,
              robust: str | None = None) -> HarmonicEstimate:
    if robust is not None:
        robust = check_estimator(robust)
    a = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=MAX_HARMONICS)
    refine = flag(refine, "refine")
    detrend = flag(detrend, "detrend")
    estimator = get_estimator(method)
    search = f0_search(f0, refine, band)
    seed_used = _validate.seed_value(seed) if (estimator.stochastic or search or refine) else None

    found = None
    if (search or refine) and robust is None and \
            a.size * (2 * harmonics + 2 + int(detrend)) > LARGE_REGRESSOR:  # Gauss-Newton on block moments
        from .longrecord import estimate_stream  # the long-record path (see the top)

        return estimate_stream(RecordStream("memory", a.size, fs, values=a), f0=f0, harmonics=harmonics,
                               method=method, seed=seed, offset=offset, refine=refine, detrend=detrend, band=band)
    if search or refine:
        nominal = None if search else _validate.positive_float(f0, "f0", "Hz")
        assert seed_used is not None  # drawn whenever f0 is searched or refined
        _validate.signal_length(a.size, 2 * harmonics + 1 + int(flag(offset, "offset")) + int(detrend))
        _validate.regressor_size(a.size, 2 * harmonics + 2 + int(detrend))
        found = find_f0(a, fs, nominal=nominal, band=band, harmonics=harmonics, offset=offset, detrend=detrend,
                        seed=(seed_used + F0_STREAM) % (1 << 64))
        f0 = found.f0
    assert not isinstance(f0, str)  # f0_search refused any string but "auto", which the search replaced
    problem = make_problem(a, fs, f0=f0, harmonics=harmonics, offset=offset, detrend=detrend, validated=True)
    if problem.cycles < MIN_RECORD_PERIODS:
        raise InvalidSignalError(
            f"the record holds only {problem.cycles:.3g} periods of f0={f0:g} Hz ({a.size} samples at fs={fs:g} Hz); "
            f"at least {MIN_RECORD_PERIODS:g} of a period is needed (check fs and f0)"
        )
    fit = estimator.fit(problem, seed_used if estimator.stochastic else None)
    robust_fit = None
    if robust is not None:
        problem, fit, robust_fit, found = _robust_fit(problem, fit, robust, found=found)
    name = estimator.name if robust is None else f"{estimator.name}+{robust}"
    est, residual = to_estimate(problem, name, fit, seed_used)
    if robust_fit is None:
        est = with_uncertainty(problem, est, residual, f0_estimated=found is not None)
    else:
        est = with_uncertainty(problem, est, residual * np.sqrt(robust_fit.weights), f0_estimated=found is not None,
                                sigma2=robust_fit.scale**2, scale=robust_fit.covariance_scale,
                                how=f"{robust} M-estimate (Huber's covariance)")
        # The noise is what the M-estimate measures it to be (its scale): the rejected spikes are not the
        # record's noise, and SNR, SINAD, ENOB and the distortion would otherwise count them
        # (robust["residual_rms_all"]).
        est = replace(est, residual_rms=robust_fit.scale,
                      robust={**robust_fit.summary(estimator.name), "residual_rms_all": est.residual_rms})
    if found is not None:
        assert est.uncertainty is not None  # with_uncertainty attached it
        est = replace(est, f0_source=found.source, f0_nominal=found.nominal, f0_std=est.uncertainty.f0)
    if robust_fit is None:
        notes = list(residual_checks(a, est, seed_used, problem, residual))
    else:  # the checks see the record as the M-estimate does: each sample moved towards the fit by its lost weight
        w = robust_fit.weights
        assert residual is not None  # robust= refuses a problem too large to hold its residual
        notes = list(residual_checks(problem.signal - (1.0 - w) * residual, est, seed_used, problem, w * residual,
                             robust=robust_fit))
    if problem.cycles < SHORT_RECORD_PERIODS:
        notes.append(Diagnostic(
            WarningCode.SHORT_RECORD,
            f"the record holds only {problem.cycles:.3g} periods of f0: the harmonics are poorly separated "
            "and the estimate is sensitive to noise"
        ))
    if found is not None:
        tone = residual_tone(a - est.reconstruct() if residual is None else residual, fs, level=est.total_rms)
        if tone is not None:
            notes.append(Diagnostic(
                WarningCode.RESIDUAL_TONE,
                f"the residual still holds a tone at {tone:.6g} Hz: the fundamental may be a sub-multiple of "
                f"the {est.f0:.6g} Hz found, or more harmonics are needed"
            ))
    return replace(est, warnings=est.warnings + tuple(notes)) if notes else est


def _robust_fit(problem: Problem, fit: Fit, robust: str, *,
                found: F0Estimate | None) -> tuple[Problem, Fit, RobustFit, F0Estimate | None]:
    """The M-estimate from the estimator's ``fit``.

    At the problem's f0, or, when f0 was searched (``found``), of f0
    and the linear terms together (IRLS with a weighted Gauss-Newton step, from the f0 the search found: the
    spikes moved it, the M-estimate moves it back). Returns (problem, fit, robust fit, f0 found).
    """
    if problem.large:
        raise InvalidParameterError(
            f"robust= needs the record's whole regressor; {problem.n_samples} samples x {problem.unknowns} unknowns "
            f"is beyond {LARGE_REGRESSOR:g} elements: analyse a shorter segment")

    def problem_at(f: float) -> Problem:
        if f == problem.f0:
            return problem
        return make_problem(problem.signal, problem.fs, f0=f, harmonics=problem.harmonics, offset=problem.offset,
                            detrend=problem.detrend)

    start = np.concatenate([fit.weights, [fit.offset] if problem.offset else [],
                            [fit.trend] if problem.detrend else []])
    rf, f0 = irls(problem_at, problem.signal, problem.f0, start, robust, fit_f0=found is not None)
    if found is not None:
        lo, hi = found.band
        if not (math.isfinite(f0) and lo <= f0 <= hi):
            raise InvalidSignalError(f"the {robust} fit of f0 left the searched band {lo:g}..{hi:g} Hz (reached "
                                     f"{f0:g} Hz): no fundamental the M-estimate can follow")
        found = replace(found, f0=f0)
    problem = problem_at(f0)
    weights, off, trend = problem.split(rf.solution)
    return problem, Fit(weights=weights, offset=off, trend=trend, warnings=_robust_notes(fit, rf, robust)), rf, found


def _robust_notes(start_fit: Fit, rf: RobustFit, robust: str) -> tuple[Diagnostic, ...]:
    if rf.converged:
        return tuple(start_fit.warnings)
    return tuple(start_fit.warnings) + (Diagnostic(
        WarningCode.NOT_CONVERGED, f"the {robust} iteration stopped after {rf.iterations} iterations without "
        "converging: the robust fit may not be the M-estimate"),)



