"""Estimates of records too long to hold, or to fit whole: one pass of block moments, a chunk at a time.

:func:`estimate_stream` is what :func:`shaketable.estimate` runs for a ``.npy``, raw binary, HDF5 or TDMS
file longer than :data:`shaketable.io.stream.STREAM_SAMPLES` samples (and for an array too long for the whole
regressor when f0 is searched). The record is read :data:`CHUNK_SAMPLES` at a time (or by the workers of a Dask
cluster, each reading its own range), and only its block moments (:mod:`shaketable.blocksums`: with 6 harmonics
at most 15 MB, 30 MB when f0 is fitted) are kept:

* known f0: one pass; the normal equations at f0, then the estimator (``ls`` or ``sa``) on them;
* ``refine`` / ``f0="auto"``: the f0 search of :func:`shaketable.frequency.find_f0` on the record's first
  :data:`SEARCH_SAMPLES` samples (or :data:`SEARCH_PERIODS` periods) gives the start; one pass of moments of
  order 3 there; Gauss-Newton of f0 with the linear terms on the moments (no pass per iteration). A pass is
  taken again at the f0 reached only when it lies beyond the moments' Taylor reach (a start far from the
  record's f0), at most :data:`MAX_PASSES` passes.

The checks of :mod:`shaketable.checks` read the few spans of the record they look at (a few hundred thousand
samples); the residual's spectrum (uncertainty widening) is not taken: the white-noise uncertainty is reported
and said to be so (``uncertainty.widening`` is empty).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate, blocksums
from ._blas import all_cores
from ._cluster import SchedulerError, one_line
from .diagnostics import Diagnostic, WarningCode
from .errors import InvalidParameterError, InvalidSignalError
from .estimators import Problem, get_estimator
from .fitting import (
    F0_STREAM,
    MAX_HARMONICS,
    MIN_RECORD_PERIODS,
    SHORT_RECORD_PERIODS,
    check_nyquist,
    f0_search,
    flag,
    residual_checks,
    to_estimate,
    with_uncertainty,
)
from .frequency import F0Estimate, NoFundamentalError, find_f0, nominal_band

if TYPE_CHECKING:
    from .estimators import Estimator
    from .harmonics import HarmonicEstimate
    from .io.stream import RecordStream

__all__ = ["estimate_stream", "CHUNK_SAMPLES"]

CHUNK_SAMPLES = 1 << 20  # samples read at a time (8 MB of float64), a whole number of blocks
SEARCH_SAMPLES = 1 << 16  # the f0 search's segment: at least this many samples ...
SEARCH_PERIODS = 200  # ... or this many periods of the nominal f0, whichever is more (at most the record)
MAX_PASSES = 4


@dataclass(frozen=True, eq=False)
class StreamedProblem(Problem):
    """A :class:`~shaketable.estimators.Problem` held as block moments: the estimators see its normal equations.

    Attributes
    ----------
    signal : numpy.ndarray
        Empty: the record is held only as its moments.
    fs, f0, harmonics, offset, detrend
        As :class:`~shaketable.estimators.Problem` has them.
    moments : blocksums.Moments
        The record's block moments at f0.
    count : int
        Samples of the record.
    """

    moments: blocksums.Moments | None = None
    count: int = 0

    @property
    def n_samples(self) -> int:
        """Samples of the record (held only as moments)."""
        return self.count

    @property
    def large(self) -> bool:
        """Always: a streamed record is held only as sums."""
        return True

    @cached_property
    def sums(self) -> blocksums.NormalSums:
        """The record's sums at f0, from its moments."""
        return blocksums.sums_at(self._moments, 2.0 * math.pi * self.f0 / self.fs,
                                 derivative=self._moments.order >= 1)

    @property
    def _moments(self) -> blocksums.Moments:
        assert self.moments is not None, "a StreamedProblem is built with its moments"
        return self.moments

    def f0_step(self, solution: np.ndarray) -> tuple[float, float] | None:
        """The f0 step from the moments (None when they are of order 0).

        Parameters
        ----------
        solution : numpy.ndarray
            A solution over the design's columns.

        Returns
        -------
        (float, float) or None
            The step and its standard deviation [Hz].
        """
        return super().f0_step(solution) if self._moments.order >= 1 else None

    @cached_property
    def normal_equations(self) -> tuple[np.ndarray, np.ndarray, float]:
        return blocksums.normal_equations(self.sums, self.harmonics, self.offset, self.detrend, self.fs)

    @cached_property
    def signal_mean(self) -> float:
        return float(self.sums.D[0, 0].real) / self.count

    @property
    def signal_range(self) -> tuple[float, float]:
        """The record's smallest and largest sample, from its moments."""
        return self._moments.lo, self._moments.hi

    def gram_with_f0(self, weights: np.ndarray) -> np.ndarray:
        """J'J of the design's columns and d a_hat / d f0 at ``weights``, from the moments.

        Parameters
        ----------
        weights : numpy.ndarray
            The harmonic weights the derivative is taken at.

        Returns
        -------
        numpy.ndarray
            ``(unknowns + 1) x (unknowns + 1)``, the f0 column last.
        """
        return blocksums.augmented_gram(self.sums, weights, self.harmonics, self.offset, self.detrend, self.fs)


def _checked(record: RecordStream, x: np.ndarray, a: int, theta0: float, harmonics: int, order: int, block: int,
             table: np.ndarray, extremes: bool) -> blocksums.Moments:
    """The moments of samples ``x`` read at ``a``, refused (naming the first bad sample) unless finite."""
    m = blocksums.chunk_moments(x, a, record.n, theta0, harmonics, order, block, table=table, extremes=extremes)
    if not math.isfinite(m.energy):
        record.refuse_nonfinite(x, a)
        raise InvalidSignalError(f"{record.file or 'the record'}: samples from {a} are too large: their squares "
                                 "overflow")
    return m


def _moments_of(record: RecordStream, start: int, stop: int, theta0: float, harmonics: int, order: int, block: int,
                extremes: bool, progress: Callable[..., object] | None = None) -> blocksums.Moments:
    """The moments of samples start .. stop of ``record``, read a chunk at a time.

    The next chunk is read on a thread while this one's matrix product runs (here, and as a Dask task, which
    opens the record itself).
    """
    from concurrent.futures import ThreadPoolExecutor

    spans = [(a, min(a + CHUNK_SAMPLES, stop)) for a in range(start, stop, CHUNK_SAMPLES)]
    table = blocksums.table_for(theta0, harmonics, order, block)
    into = blocksums.Collector(-(-(stop - start) // block), block, order, harmonics, n=record.n, theta0=theta0,
                               start=start)
    try:
        with all_cores(), ThreadPoolExecutor(1) as reader:
            ahead = reader.submit(record.read, *spans[0], check=False)
            for i, (a, _) in enumerate(spans):
                x = ahead.result()
                if i + 1 < len(spans):
                    ahead = reader.submit(record.read, *spans[i + 1], check=False)
                into.add(_checked(record, x, a, theta0, harmonics, order, block, table, extremes))
                del x
                if progress is not None:
                    progress(i + 1, len(spans))
    finally:
        record.close()
    return into.moments()


def record_moments(record: RecordStream, theta0: float, harmonics: int, order: int, *, extremes: bool = True,
                   client: Any = None,
                   progress: Callable[[int, int], object] | None = None) -> tuple[blocksums.Moments, int]:
    """The block moments of the whole record at ``theta0``, and the chunks read.

    Here, or on a Dask cluster
    (``client``), one task per chunk, each reading its own range; the same numbers either way.

    Parameters
    ----------
    record : RecordStream
        The record.
    theta0 : float
        The fundamental [rad/sample], ``2 pi f0 / fs``.
    harmonics : int
        N.
    order : int
        The moments' highest power ``q`` (3 for the Gauss-Newton fit of f0; 1 for a trend's sums, else 0).
    extremes : bool, optional
        Take the smallest and largest sample too.
    client : distributed.Client, optional
        A Dask client: one task per chunk on its workers.
    progress : callable, optional
        ``progress(done, total)`` in chunks.

    Returns
    -------
    moments : blocksums.Moments
        The block moments.
    chunks : int
        The chunks read.

    Raises
    ------
    InvalidSignalError
        If a sample is too large for its square to be finite.
    SchedulerError
        If the workers cannot read a chunk or the scheduler is lost.
    """
    block = blocksums.block_length(record.n, blocksums.MAX_BLOCKS if order < 2 else blocksums.MAX_BLOCKS // 2)
    if CHUNK_SAMPLES % block:
        raise ValueError(f"chunks of {CHUNK_SAMPLES} samples do not hold whole blocks of {block}")  # a setting's bug
    spans = [(a, min(a + CHUNK_SAMPLES, record.n)) for a in range(0, record.n, CHUNK_SAMPLES)]
    if client is None:
        return _moments_of(record, 0, record.n, theta0, harmonics, order, block, extremes, progress), len(spans)
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    futures = [client.submit(_moments_of, record, a, b, theta0, harmonics, order, block, extremes, pure=False)
               for a, b in spans]
    where = {f.key: i for i, f in enumerate(futures)}
    parts: list[blocksums.Moments | None] = [None] * len(spans)
    try:  # a task of a worker that dies is run again on another: every chunk arrives, once
        for done, future in enumerate(as_completed(futures, loop=client.loop), 1):
            parts[where[future.key]] = future.result()
            if progress is not None:
                progress(done, len(spans))
    except KilledWorker:
        raise SchedulerError("a chunk of the record killed every worker that read it (Dask: KilledWorker); is the "
                             f"file {record.file} readable at the same path on the workers?") from None
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"lost the Dask scheduler mid-run ({one_line(exc)}); run the same command again") \
            from None
    arrived = [part for part in parts if part is not None]
    assert len(arrived) == len(spans)  # as_completed yields every future, once
    return blocksums.concatenate(arrived), len(spans)


def _search_start(record: RecordStream, nominal: float | None, *, harmonics: int, offset: bool,
                  detrend: bool, band: tuple[float, float] | None, seed: int) -> F0Estimate:
    """f0 found on the record's first segment (the start of the Gauss-Newton fit on the whole record).

    ``nominal`` is the f0 [Hz] refined, None for an ``"auto"`` search.
    """
    length = SEARCH_SAMPLES if nominal is None else max(SEARCH_SAMPLES, int(SEARCH_PERIODS * record.fs / nominal))
    segment = record.read(0, min(record.n, length))
    found = find_f0(segment, record.fs, nominal=nominal, band=band, harmonics=harmonics, offset=offset,
                    detrend=detrend, seed=seed)
    return found


def estimate_stream(record: RecordStream, *, f0: float | str, harmonics: int = 6, method: str | Estimator = "sa",
                    seed: int | None = None, offset: bool = True, refine: bool = False, detrend: bool = False,
                    band: tuple[float, float] | None = None, client: Any = None,
                    progress: Callable[[int, int], object] | None = None) -> HarmonicEstimate:
    """Estimate a long record held as a :class:`~shaketable.io.stream.RecordStream` (see the module's text).

    Parameters
    ----------
    record : RecordStream
        The record.
    f0 : float or str
        Fundamental frequency [Hz], or ``"auto"``.
    harmonics : int, optional
        N.
    method : str or Estimator, optional
        ``"ls"`` or ``"sa"`` (the estimators that work on normal equations).
    seed : int, optional
        Seed of the annealing and the f0 search.
    offset, refine, detrend : bool, optional
        As :func:`shaketable.estimate` takes them.
    band : (float, float), optional
        The band [Hz] an ``"auto"`` search is limited to.
    client : distributed.Client, optional
        A Dask client: the chunks are read and reduced to moments on its workers.
    progress : callable, optional
        ``progress(done, total)`` in chunks.

    Returns
    -------
    HarmonicEstimate
        What :func:`shaketable.estimate` returns; its ``streamed`` says how the record was read (passes, chunks,
        the f0 of each pass's moments, the scheduler).

    Raises
    ------
    InvalidParameterError
        If a parameter is out of range or ``method`` needs the whole record in memory.
    InvalidSignalError
        If the record holds too few periods of f0 or a sample that is not finite.
    NoFundamentalError
        If the fit of f0 over the whole record diverges or leaves the searched band.
    """
    fs = record.fs
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=MAX_HARMONICS)
    refine = flag(refine, "refine")
    detrend = flag(detrend, "detrend")
    offset = flag(offset, "offset")
    estimator = get_estimator(method)
    if estimator.name not in ("ls", "sa"):
        raise InvalidParameterError(f"method={estimator.name!r} needs the whole record in memory; a record read a "
                                    "chunk at a time is estimated by 'ls' or 'sa'")
    search = f0_search(f0, refine, band)
    nominal = None if search else _validate.positive_float(f0, "f0", "Hz")
    _validate.signal_length(record.n, 2 * harmonics + int(offset) + int(detrend) + int(search or refine))
    seed_used = _validate.seed_value(seed) if (estimator.stochastic or search or refine) else None
    found = None
    at = []
    if search or refine:
        assert seed_used is not None  # drawn whenever f0 is searched or refined
        found = _search_start(record, nominal, harmonics=harmonics, offset=offset, detrend=detrend,
                              band=band, seed=(seed_used + F0_STREAM) % (1 << 64))
        if nominal is not None:
            found = replace(found, band=nominal_band(nominal, fs, harmonics, record.n))
        f0 = start = found.f0
        passes = 0
        while True:
            passes += 1
            at.append(f0)
            moments, chunks = record_moments(record, 2 * math.pi * f0 / fs, harmonics, 3, client=client,
                                             progress=progress)
            f0, _, reach = blocksums.gauss_newton(moments, f0, fs, harmonics=harmonics, offset=offset,
                                                  detrend=detrend)
            if not math.isfinite(f0):
                raise NoFundamentalError(f"no fundamental found near {start:g} Hz: the fit of f0 over the whole "
                                         "record diverged (does f0 drift? use shaketable trend)")
            if reach <= blocksums.TAYLOR_LIMIT or passes >= MAX_PASSES:
                break
        lo, hi = found.band
        if not lo * (1 - 1e-9) <= f0 <= hi * (1 + 1e-9):
            raise NoFundamentalError(f"no fundamental found in the searched band {lo:g}..{hi:g} Hz: the fit over "
                                     f"the whole record left it (reached {f0:g} Hz; does f0 drift? use shaketable "
                                     "trend)")
        found = replace(found, f0=f0)
    else:
        assert nominal is not None  # neither searched nor refined: the f0 given
        f0 = nominal
        passes, reach = 1, 0.0
        at.append(f0)
        # order 1 for the trend's sums; without one, order 0 (the f0 check reads its spans of the record)
        moments, chunks = record_moments(record, 2 * math.pi * f0 / fs, harmonics, int(detrend), client=client,
                                         progress=progress)
    check_nyquist(f0, fs, harmonics)
    problem = StreamedProblem(signal=np.empty(0), fs=fs, f0=f0, harmonics=harmonics, offset=offset, detrend=detrend,
                              moments=moments, count=record.n)
    if problem.cycles < MIN_RECORD_PERIODS:
        raise InvalidSignalError(f"the record holds only {problem.cycles:.3g} periods of f0={f0:g} Hz")
    fit = estimator.fit(problem, seed_used if estimator.stochastic else None)
    est, _ = to_estimate(problem, estimator.name, fit, seed_used)
    est = with_uncertainty(problem, est, None, f0_estimated=found is not None)
    if found is not None:
        assert est.uncertainty is not None  # with_uncertainty attached it
        est = replace(est, f0_source=found.source, f0_nominal=found.nominal, f0_std=est.uncertainty.f0)
    notes = list(residual_checks(record, est, seed_used, problem, None))
    if problem.cycles < SHORT_RECORD_PERIODS:
        notes.append(Diagnostic(WarningCode.SHORT_RECORD, f"the record holds only {problem.cycles:.3g} periods of f0"))
    if found is not None and reach > blocksums.TAYLOR_LIMIT:
        notes.append(Diagnostic(WarningCode.NOT_CONVERGED, f"the fit of f0 ended {reach:.2g} block-phase units from "
                                f"the moments of its last pass (limit {blocksums.TAYLOR_LIMIT:g}) after {MAX_PASSES} "
                                "passes: the estimate may be inexact (does f0 drift? use shaketable trend)"))
    est = replace(est, streamed={"passes": passes, "chunks": chunks, "f0_at": at, "block": moments.block,
                                 "scheduler": None if client is None else str(client.scheduler.address),
                                 "min": moments.lo, "max": moments.hi, "at_min": moments.at_lo,
                                 "at_max": moments.at_hi})
    return replace(est, warnings=est.warnings + tuple(notes)) if notes else est
