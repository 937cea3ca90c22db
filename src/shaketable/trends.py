"""THD over time: the harmonics of every window of a long record (an endurance run, a long dwell).

For each window of ``window`` seconds, every ``hop`` seconds: f0 (followed when it drifts: each window's
Gauss-Newton fit of f0 with the harmonics starts from its neighbour's f0), A_n, phi_n (at the window's first
sample, the sine convention of eq. 5), THD_F (eq. 14), the noise-inclusive distortion and the residual RMS.
The windows are fitted by a compiled kernel, each from its neighbour; a record on disk (.npy, HDF5, TDMS, raw
binary) is read a chunk at a time, so memory does not grow with its length. The chunks are fitted in this process,
on a pool of processes (``workers``: contiguous ranges of windows, one a process) or on a Dask cluster
(``scheduler``: each worker reads its own chunks of the file); docs/trend.md says how the ranges start and how
close their windows come to those of one process.
"""

from __future__ import annotations

import copy
import json
import math
import multiprocessing
import os
import threading
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import shared_memory
from types import TracebackType
from typing import IO, TYPE_CHECKING, Any, Literal, NamedTuple, Protocol, Self

import numpy as np

from . import _validate
from ._blas import single_thread
from ._cluster import (
    SchedulerError,
    check_address,
    connect,
    main_without_script,
    one_line,
    one_thread_per_worker,
    worker_init,
)
from ._tables import write_table
from .diagnostics import Diagnostic, WarningCode, as_json
from .errors import InvalidParameterError
from .estimation import estimate
from .frequency import _interpolated_peak
from .harmonics import FUNDAMENTAL_FLOOR, NOISE_STANDARD_ERRORS, wrap_phase
from .io.stream import RecordStream, open_stream

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike, NDArray

    from .io import Channel

__all__ = ["trend", "TrendResult"]

CHUNK_SAMPLES = 1 << 21  # 16 MB of float64 read at a time
# A range of windows fitted in parallel whose first f0 differs from its neighbour's by more than this is refitted
# from the neighbour (a drift never moves f0 that far in one window; a wrong start does).
JUMP = 0.005
# The refit of a range stops at the first chunk whose start f0 is within this (relative) of the f0 the refit
# ends its predecessor on: the two fits have joined (they differ by the fit's convergence, ~1e-12, there).
JOIN = 1e-9
MIN_PERIODS = 2.0  # a window holds at least two periods of f0
# A process of the pool has at least this many chunks (CHUNK_SAMPLES samples each) to fit, or the pool is smaller
# (down to none: this process): starting one costs a second or two (numpy, numba, the kernel).
POOL_MIN_CHUNKS = 4
# While the pool's processes start, this process fits chunks itself (tests turn it off to have every chunk fitted
# by a worker).
FIT_WHILE_POOL_STARTS = True
MAX_TIMEOUT = 3600.0
# What the pool's fork server imports before it forks a worker: batch's list (its _preload loads numba's code
# generator and the estimate kernels: a trend worker then loads its kernel in 0.05 s, not 0.7 s) and trend's
# modules. There is one fork server a process, made by whichever pool starts first, so both lists are here.
FORK_SERVER_PRELOAD = ["shaketable.batch._jobs", "shaketable.io", "shaketable.batch._preload", "shaketable.trends",
                       "shaketable._kernels.trend"]
JOURNAL_VERSION = 2  # the journal's entries: a chunk each, in any order, with its seed; the first line the plan


def _finite(v: float) -> float | None:
    """``v`` as a float, None when it is not finite (JSON has no NaN)."""
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass(frozen=True, eq=False)
class TrendResult:
    """The harmonics window by window.

    Attributes
    ----------
    start, end : numpy.ndarray
        Each window's first sample and its end [s from the record's first sample].
    f0 : numpy.ndarray
        Each window's fundamental [Hz] (NaN where the fit failed).
    amplitudes, phases : numpy.ndarray
        (windows, N): A_n and phi_n [rad] (at the window's first sample, the sine convention of eq. 5).
    thd, distortion : numpy.ndarray
        THD_F (eq. 14) and the noise-inclusive distortion, fractions (NaN without a fundamental).
    residual_rms : numpy.ndarray
        The RMS of each window's residual, in the signal's unit.
    fs : float
        Sampling frequency [Hz].
    window, hop : float
        Window length and step [s].
    harmonics : int
        N, the harmonics fitted in each window.
    f0_nominal : float
        The f0 the record starts at [Hz] (given or found).
    unit, file, channel : str
        The record's unit, file and channel ("" when not known).
    warnings : tuple of Diagnostic
        What the analysis has to say.
    """

    start: np.ndarray
    end: np.ndarray
    f0: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    thd: np.ndarray
    distortion: np.ndarray
    residual_rms: np.ndarray
    fs: float
    window: float
    hop: float
    harmonics: int
    f0_nominal: float
    unit: str = ""
    file: str = ""
    channel: str = ""
    warnings: tuple[Diagnostic, ...] = field(default=())

    def __len__(self) -> int:
        return int(self.start.size)

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (``--json``), NaN as None.

        Returns
        -------
        dict
            The record and settings, ``windows`` (start, end, f0, harmonics, thd, distortion, residual_rms of
            each) and the warnings.
        """
        windows = []
        for i in range(len(self)):
            harmonics = [{"order": n + 1, "frequency": _finite((n + 1) * self.f0[i]),
                          "amplitude": _finite(self.amplitudes[i, n]), "phase": _finite(self.phases[i, n])}
                         for n in range(self.harmonics)]
            windows.append({"start": float(self.start[i]), "end": float(self.end[i]), "f0": _finite(self.f0[i]),
                            "harmonics": harmonics, "thd": _finite(self.thd[i]),
                            "distortion": _finite(self.distortion[i]), "residual_rms": _finite(self.residual_rms[i])})
        return {"file": self.file, "channel": self.channel, "unit": self.unit, "fs": self.fs, "window": self.window,
                "hop": self.hop, "harmonics": self.harmonics, "f0_nominal": self.f0_nominal, "windows": windows,
                "warnings": as_json(self.warnings)}

    def to_dataframe(self) -> pd.DataFrame:
        """One row per window: start, end, f0, thd, distortion, residual_rms, A1..AN, phi1..phiN.

        Returns
        -------
        pandas.DataFrame
            The table, one row per window.
        """
        import pandas as pd

        data = {"start": self.start, "end": self.end, "f0": self.f0, "thd": self.thd, "distortion": self.distortion,
                "residual_rms": self.residual_rms}
        data.update({f"A{n + 1}": self.amplitudes[:, n] for n in range(self.harmonics)})
        data.update({f"phi{n + 1}": self.phases[:, n] for n in range(self.harmonics)})
        return pd.DataFrame(data)

    def write(self, path: str | os.PathLike[str]) -> None:
        """Write the window table (:meth:`to_dataframe`) as CSV or Parquet, by the file's suffix.

        Parameters
        ----------
        path : str or path-like
            The file (``.csv`` or ``.parquet``).
        """
        write_table(self.to_dataframe(), path)

    def plot(self, *, path: str | os.PathLike[str] | None = None) -> Figure:
        """THD and each harmonic's amplitude against time.

        Parameters
        ----------
        path : str or path-like, optional
            Also write the figure there (format from the extension).

        Returns
        -------
        matplotlib.figure.Figure
            The figure (:func:`shaketable.plotting.plot_trend`).
        """
        from . import plotting

        return plotting.plot_trend(self, path=path)

    def __repr__(self) -> str:
        span = f"{self.start[0]:g}-{self.end[-1]:g} s" if len(self) else "no windows"
        return (f"TrendResult: {len(self)} windows of {self.window:g} s every {self.hop:g} s, {span}, "
                f"THD {100 * np.nanmin(self.thd):.3g}-{100 * np.nanmax(self.thd):.3g} %, "
                f"{len(self.warnings)} warning(s)")


def trend(signal: ArrayLike | Channel | str | os.PathLike[str], fs: float | None = None, *, f0: float | str,
          window: float = 1.0, hop: float | None = None, harmonics: int = 6, channel: str | None = None,
          follow: bool = True, seed: int | None = None, progress: Callable[[int, int], object] | None = None,
          journal: str | os.PathLike[str] | None = None, workers: int | None = None, scheduler: str | None = None,
          timeout: float = 10.0, security: Any = None) -> TrendResult:
    """The harmonics of every window of a record: THD over time.

    Parameters
    ----------
    signal : array_like, Channel or path
        The record; a ``.npy`` file (give ``fs``), an HDF5 dataset (give ``fs`` and ``channel``), a TDMS
        channel or a raw binary file is read a chunk at a time (:func:`shaketable.io.open_stream`), any other
        file whole (:func:`shaketable.read_signal`).
    fs : float, optional
        Sampling frequency [Hz] (required for an array, a ``.npy`` file, an HDF5 dataset).
    f0 : float or "auto"
        The fundamental [Hz] where the record starts (``"auto"``: found in its first windows); with
        ``follow`` each window's f0 is fitted from its neighbour's.
    window, hop : float
        Window length and step [s] (hop defaults to the window: windows side by side). A window holds at
        least two periods of f0.
    harmonics : int
        N, the harmonics fitted in each window (N f0 below Nyquist; default 6).
    channel : str, optional
        The channel (a file's column or dataset) to read.
    follow : bool
        Fit f0 in every window (default); False keeps it at ``f0``.
    seed : optional
        Seed of the f0 search of ``f0="auto"``.
    progress : callable, optional
        ``progress(done, total)`` in windows, after each chunk.
    journal : path, optional
        A file that records each chunk of windows as it is done (JSON lines). A run interrupted (Ctrl-C, a
        killed process) keeps what it finished there, and the same call again continues from it (with the
        interrupted run's split into ranges, whatever ``workers`` is now: the result is the one the run would
        have given); a journal of other settings or another record is refused. The caller removes it when the
        result is safe.
    workers : int, optional
        Processes that fit the windows (default 1: this process alone; a pool adds about 100 MB). The windows are
        split into ``workers`` contiguous ranges, each fitted in order by one process from a spectral start (see
        docs/trend.md); while the processes start, this one fits windows itself. A record of fewer than
        ``POOL_MIN_CHUNKS`` chunks (``CHUNK_SAMPLES`` samples each) per process has fewer processes, down to
        none (this process). An array in memory is copied once into shared memory for them.
    scheduler : str, optional
        ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` of a running Dask scheduler: the ranges go to its workers
        (one range per worker thread), each of which reads its own chunks of the file (the same path must hold
        the same file there). Samples held in memory are refused. Not with ``workers``.
    timeout : float
        Seconds to wait for the scheduler, and for a first worker when it has none
        (:class:`~shaketable.batch.SchedulerError` after; 0 < timeout <= 3600; default 10).
    security : distributed.Security, optional
        TLS settings for a ``tls://`` scheduler (default: from the Dask configuration).

    Returns
    -------
    TrendResult
        The harmonics window by window.

    Raises
    ------
    InvalidParameterError
        A setting out of range (a window of fewer than two periods, N f0 at or above Nyquist, ...), a journal of
        another record or other settings, or samples in memory with ``scheduler``.
    shaketable.batch.SchedulerError
        The scheduler does not answer, has no worker, or is lost mid-run.
    """
    if scheduler is not None:
        if workers is not None:
            raise InvalidParameterError(f"workers={workers!r} is for the local process pool; a Dask cluster "
                                        "(scheduler=) has its own workers")
        scheduler = check_address(scheduler)
    processes = _workers(workers)
    timeout = _timeout(timeout)
    src = open_stream(signal, fs, channel=channel)
    if scheduler is not None and src.kind == "memory":
        raise InvalidParameterError("scheduler=: the cluster's workers read the record themselves, and samples held "
                                    "in memory are not sent to them; give a file they can read at the same path "
                                    "(.npy, HDF5, TDMS or raw binary)")
    fs = src.fs
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=200)
    window = _validate.positive_float(window, "window", "s")
    hop = window if hop is None else _validate.positive_float(hop, "hop", "s")
    length = int(round(window * fs))
    step = int(round(hop * fs))
    if step < 1:
        raise InvalidParameterError(f"hop={hop:g} s is below one sample at fs={fs:g} Hz")
    if length > src.n:
        raise InvalidParameterError(f"window={window:g} s ({length} samples) is longer than the record "
                                    f"({src.n} samples, {src.n / fs:g} s)")
    if isinstance(f0, str):
        if f0 != "auto":
            raise InvalidParameterError(f"f0={f0!r} is not valid; give a frequency in Hz or 'auto'")
        first = src.read(0, min(src.n, max(length, int(10 * fs))))
        f0 = estimate(first, fs, f0="auto", harmonics=harmonics, method="ls", seed=seed).f0
    f0 = _validate.positive_float(f0, "f0", "Hz")
    if length < MIN_PERIODS * fs / f0:
        raise InvalidParameterError(f"window={window:g} s holds {window * f0:.3g} periods of f0={f0:g} Hz; at least "
                                    f"{MIN_PERIODS:g} are needed")
    if harmonics * f0 >= fs / 2:
        raise InvalidParameterError(f"harmonic {harmonics} of f0={f0:g} Hz is at or above Nyquist ({fs / 2:g} Hz)")
    if length < 2 * (2 * harmonics + 2):
        raise InvalidParameterError(f"window={window:g} s is {length} samples: fewer than twice the "
                                    f"{2 * harmonics + 2} unknowns of a window")
    starts = np.arange(0, src.n - length + 1, step, dtype=np.int64)
    count = starts.size
    per_chunk = max(1, (CHUNK_SAMPLES - length) // step + 1)
    layout = _Layout(length, step, fs, harmonics, bool(follow), per_chunk, count, f0)
    windows = _Windows(layout)
    client = None
    if scheduler is not None:  # before anything is written: a scheduler that does not answer leaves nothing
        client = connect(scheduler, timeout=timeout, security=security)
    log = None
    try:
        if client is not None:
            plan = _plan(windows.chunks, _cluster_threads(client, scheduler, timeout), minimum=1)
        else:
            plan = _plan(windows.chunks, processes, minimum=POOL_MIN_CHUNKS)
        if journal is not None:
            key = {"file": src.file, "channel": src.channel, "n": src.n, "fs": fs, "length": length, "step": step,
                   "harmonics": harmonics, "f0": f0, "follow": bool(follow), "per_chunk": per_chunk,
                   "stamp": src.stamp(), "journal": JOURNAL_VERSION}
            saved = _resume(journal, key, windows)
            if windows.done and saved is not None:  # chunks done: the journal has its plan
                plan = saved
            log = _open_journal(journal, key, plan, fresh=not windows.done)
            if progress is not None and windows.done:
                progress(windows.done, count)
        windows.log, windows.progress = log, progress
        with single_thread(), _backend(src, layout, windows, plan, processes, client) as backend:
            _fit(backend, windows, plan)
    finally:  # interrupted too: what is journalled stays journalled
        if log is not None:
            log.close()
        if client is not None:
            client.close()
    notes = tuple(getattr(backend, "warnings", ()))
    return _result(src, starts, length, fs, window, hop, harmonics, f0, windows.f0, windows.coef, windows.rss,
                   follow, notes)


def _cluster_threads(client: Any, address: object, timeout: float) -> int:
    """The worker threads of the cluster (one range each).

    It waits up to ``timeout`` for a first worker (an adaptive cluster may start with none).
    """
    if not client.nthreads():
        try:
            client.wait_for_workers(1, timeout=timeout)
        except (TimeoutError, OSError):
            raise SchedulerError(f"scheduler {address} has no workers, and none joined within {timeout:g} s") from None
    return max(1, sum(client.nthreads().values()))


# -- the windows, a chunk at a time --------------------------------------------------------------------------
#
# The windows are cut into chunks of ``per_chunk`` windows (CHUNK_SAMPLES samples read at once). Each chunk is
# fitted by one call of the compiled kernel in one run: its first window from a start f0 (its "seed"), every
# other window from its neighbour's f0 and coefficients. A chunk's numbers are a function of its samples and
# its seed alone, whichever process fits it, so a chunk fitted again (a worker killed, a journal resumed) comes
# out the same to the bit. The seed of a chunk is the f0 its predecessor ended on ("carry"): fitted in order,
# that is the serial fit. To fit in parallel, the chunks are split into contiguous ranges (the "plan": the
# chunk each range starts at); a range's first chunk starts from its first window's spectral peak near f0,
# as its neighbour's f0 is not known yet. When all are done, a range whose first f0 disagrees with its
# neighbour's last by more than JUMP is refitted from the neighbour, chunk by chunk, until a refitted chunk
# ends where the first fit's next chunk started (within JOIN): from there the first fit stands.


@dataclass(frozen=True)
class _Layout:
    """What every chunk's fit needs (plain numbers: a worker gets them pickled)."""

    length: int
    step: int
    fs: float
    harmonics: int
    follow: bool
    per_chunk: int
    count: int
    f0: float  # the nominal f0: the first chunk's seed, and where a range's spectral search looks

    @property
    def chunks(self) -> int:
        """How many chunks the windows make."""
        return -(-self.count // self.per_chunk)

    def bounds(self, c: int) -> tuple[int, int]:
        """The windows of chunk ``c``: first, last + 1."""
        first = c * self.per_chunk
        return first, min(self.count, first + self.per_chunk)

    def samples(self, c: int) -> tuple[int, int]:
        """The samples chunk ``c``'s windows cover."""
        first, last = self.bounds(c)
        return first * self.step, (last - 1) * self.step + self.length


class _Readable(Protocol):
    """A record a chunk is read from: a :class:`~shaketable.io.stream.RecordStream` or a :class:`_SharedRecord`."""

    def read(self, start: int, stop: int) -> np.ndarray: ...


class _ChunkFit(NamedTuple):
    """One chunk's fit, as :meth:`_Windows.put` takes it."""

    chunk: int
    seed: float  # the f0 the chunk's first window started from
    spectral: bool  # whether that seed was its first window's spectral peak
    f0: NDArray[np.float64]
    coef: NDArray[np.float64]
    rss: NDArray[np.float64]


def _fit_chunk(source: _Readable, layout: _Layout, c: int, seed: float, spectral: bool) -> _ChunkFit:
    """What a worker runs: :func:`_fit_source` on the record it was sent (its file kept open), BLAS on one thread."""
    with single_thread():
        return _fit_source(_opened(source), layout, c, seed, spectral)


def _fit_source(source: _Readable, layout: _Layout, c: int, seed: float, spectral: bool) -> _ChunkFit:
    """Fit chunk ``c`` from ``seed`` (with ``spectral``: from its first window's spectral peak near the nominal f0)."""
    from ._kernels.trend import fit_windows

    first, last = layout.bounds(c)
    a, b = layout.samples(c)
    x = np.ascontiguousarray(source.read(a, b), dtype=np.float64)
    if spectral:
        seed = _spectral_seed(x[:layout.length], layout.fs, layout.f0)
    m = last - first
    f0 = np.empty(m)
    coef = np.empty((m, 2 * layout.harmonics + 1))
    rss = np.empty(m)
    local = np.arange(m, dtype=np.int64) * layout.step
    with _one_kernel_thread():
        fit_windows(x, local, layout.length, layout.fs, np.array([float(seed)]), layout.harmonics, layout.follow,
                    f0, coef, rss)
    return _ChunkFit(c, float(seed), bool(spectral), f0, coef, rss)


class _Windows:
    """The windows' numbers as chunks are fitted, in any order; journalled and reported as they come."""

    def __init__(self, layout: _Layout):
        self.layout = layout
        self.chunks = layout.chunks
        self.f0 = np.full(layout.count, np.nan)
        self.coef = np.full((layout.count, 2 * layout.harmonics + 1), np.nan)
        self.rss = np.full(layout.count, np.nan)
        self.have = np.zeros(self.chunks, dtype=bool)
        self.seed = np.full(self.chunks, np.nan)
        self.spectral = np.zeros(self.chunks, dtype=bool)
        self.done = 0  # windows
        self.log: IO[str] | None = None
        self.progress: Callable[[int, int], object] | None = None

    def put(self, c: int, seed: float, spectral: bool, f0: NDArray[np.float64], coef: NDArray[np.float64],
            rss: NDArray[np.float64], *, record: bool = True) -> None:
        """Take chunk ``c``'s fit (journalled and reported unless ``record`` is off: a journal read back)."""
        first, last = self.layout.bounds(c)
        self.f0[first:last] = f0
        self.coef[first:last] = coef
        self.rss[first:last] = rss
        self.seed[c], self.spectral[c] = seed, spectral
        if not self.have[c]:
            self.have[c] = True
            self.done += last - first
        if record and self.log is not None:
            _record_chunk(self.log, c, self)
        if record and self.progress is not None:
            self.progress(self.done, self.layout.count)

    def carry(self, c: int) -> float:
        """The f0 the chunk after ``c`` starts from: ``c``'s last f0, or its seed if that window failed."""
        f = self.f0[self.layout.bounds(c)[1] - 1]
        return float(f) if math.isfinite(f) else float(self.seed[c])

    def opening(self, c: int, head: bool) -> tuple[float, bool]:
        """(seed, spectral) of chunk ``c``.

        That is when a range of the plan starts there (``head``) or continues from its predecessor (which is done).
        """
        if not self.layout.follow or c == 0:
            return self.layout.f0, False
        if head:
            return math.nan, True
        return self.carry(c - 1), False

    def invalid(self, c: int) -> bool:
        """Whether chunk ``c`` (done, as its predecessor is) disagrees with its predecessor.

        That is a range's spectral start more than JUMP from the f0 before it, or a chunk started from an f0 its
        predecessor no longer ends on (that predecessor was refitted).
        """
        if not self.layout.follow or c == 0:
            return False
        if self.spectral[c]:
            first = self.layout.bounds(c)[0]
            before, here = self.f0[first - 1], self.f0[first]
            return math.isfinite(before) and not abs(here - before) <= JUMP * before
        expected = self.carry(c - 1)
        return not abs(self.seed[c] - expected) <= JOIN * abs(expected)

    def first_invalid(self) -> int | None:
        """The first chunk done that disagrees with its predecessor (done too), None when none does."""
        for c in range(1, self.chunks):
            if self.have[c] and self.have[c - 1] and self.invalid(c):
                return c
        return None


class _Chain:
    """Chunks fitted one after another, each from the f0 its predecessor ended on.

    That is a range of the plan (up to ``end``), or a refit (``repair``: on while the next chunk disagrees with
    the one refitted).
    """

    def __init__(self, c: int, end: int, seed: float, spectral: bool, *, repair: bool = False) -> None:
        self.next: int | None = c
        self.end, self.seed, self.spectral, self.repair = end, seed, spectral, repair
        self.fitted = 0

    def task(self) -> tuple[int, float, bool]:
        """(chunk, seed, spectral) of the next chunk to fit."""
        assert self.next is not None  # a chain is fitted while it has a next chunk
        return self.next, self.seed, self.spectral

    def advance(self, windows: _Windows) -> None:
        """After chunk ``self.next`` is put: the next chunk to fit, or None."""
        assert self.next is not None
        c, n = self.next, self.next + 1
        self.fitted += 1
        more = n < self.end and (windows.invalid(n) if self.repair else not windows.have[n])
        if more:
            self.next, self.seed, self.spectral = n, windows.carry(c), False
        else:
            self.next = None


def _plan(chunks: int, parallel: int, *, minimum: int) -> list[int]:
    """The chunk each range starts at: ``parallel`` ranges of at least ``minimum`` chunks (one when fewer)."""
    ranges = max(1, min(parallel, chunks // max(1, minimum)))
    return [chunks * k // ranges for k in range(ranges)]


def _fit(backend: _InProcess | _Dask, windows: _Windows, plan: list[int]) -> None:
    """Every chunk not done: the plan's ranges (split where chunks are already done), then the refits."""
    heads = set(plan)
    chains: list[_Chain] = []
    c = 0
    while c < windows.chunks:
        if windows.have[c]:
            c += 1
            continue
        end = c + 1
        while end < windows.chunks and not windows.have[end] and end not in heads:
            end += 1
        chains.append(_Chain(c, end, *windows.opening(c, c in heads)))
        c = end
    if chains:
        backend.run(chains, windows)
    while (bad := windows.first_invalid()) is not None:
        backend.run([_Chain(bad, windows.chunks, windows.carry(bad - 1), False, repair=True)], windows)


# -- where the chunks are fitted -----------------------------------------------------------------------------


def _backend(src: RecordStream, layout: _Layout, windows: _Windows, plan: list[int], processes: int,
             client: Any) -> _InProcess | _Dask:
    """Where the chunks are fitted: the Dask cluster of ``client``, a pool of processes, or this process."""
    if client is not None:
        return _Dask(client, _portable(src), layout)
    todo = int(windows.chunks - windows.have.sum())
    size = min(processes, len(plan), max(1, todo // POOL_MIN_CHUNKS))
    if size <= 1:
        return _InProcess(src, layout)
    return _Pool(src, layout, size)


class _InProcess:
    """Every chunk fitted here, in order."""

    def __init__(self, src: RecordStream, layout: _Layout) -> None:
        self.src, self.layout = src, layout
        self.warnings: list[Diagnostic] = []

    def fit(self, chain: _Chain) -> _ChunkFit:
        """Fit the chain's next chunk here."""
        return _fit_source(self.src, self.layout, *chain.task())

    def run(self, chains: list[_Chain], windows: _Windows) -> None:
        """Fit every chain to its end."""
        for chain in chains:
            while chain.next is not None:
                windows.put(*self.fit(chain))
                chain.advance(windows)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        return False


class _Pool(_InProcess):
    """A pool of ``size`` processes (forkserver), one chain of chunks in flight per process.

    While the processes start (importing numpy and numba, loading the kernel: a second or two) this process fits
    chunks itself, the chain furthest behind first. A worker that dies breaks the pool: its chunks in flight are
    fitted again on a new pool (the same numbers: a chunk is a function of its samples and seed); three pools in a
    row that give nothing, and the rest is fitted here (``pool_fallback``); a chunk in flight at two breaks is
    fitted here.
    """

    def __init__(self, src: RecordStream, layout: _Layout, size: int) -> None:
        super().__init__(src, layout)
        self.size = size
        self.remote: _Readable | None = None
        self.pool: ProcessPoolExecutor | None = None
        self.starter: threading.Thread | None = None  # the thread making the pool
        # what it made: (pool, warm-up futures, error)
        self.made: tuple[ProcessPoolExecutor | None, set[Future[int]], Exception | None] | None = None
        self.starting: set[Future[int]] = set()  # futures of the workers' warm-up, not finished yet
        self.ready = 0  # workers warmed up
        self.gave = False  # this pool has returned a chunk
        self.fruitless = 0  # pools in a row that broke before returning anything
        self.usable = True
        self.crashes: dict[int | None, int] = {}  # chunk -> breaks it was in flight at

    def __enter__(self) -> Self:
        self.remote = _portable(self.src) if self.src.kind != "memory" else _SharedRecord(self.src.read(0, self.src.n))
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        try:
            if self.starter is not None:  # a pool being made: take it, to end it
                self._started(wait=True)
            if self.pool is not None:
                if kind is None:
                    self.pool.shutdown(wait=True)
                else:  # Ctrl-C or an error: end the workers now (they ignore SIGINT), what is done is journalled
                    _end_pool(self.pool)
                self.pool = None
        finally:
            if isinstance(self.remote, _SharedRecord):
                self.remote.release()
        return False

    def _start(self) -> None:
        """Make the pool in a thread.

        Its first process waits for the fork server to import numpy and numba (about a second), and this process
        fits chunks meanwhile.
        """
        self.made = None
        self.starter = threading.Thread(target=self._open, name="shaketable-trend-pool", daemon=True)
        self.starter.start()

    def _open(self) -> None:
        """Make the pool (in the starter thread) and start its workers' warm-up; ``made`` says what came of it."""
        pool = None
        try:
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(FORK_SERVER_PRELOAD)
            # One thread per worker (numba, BLAS), as batch's pool: the fork server keeps the environment it starts in.
            with one_thread_per_worker(), main_without_script():
                pool = ProcessPoolExecutor(self.size, mp_context=context, initializer=_worker_init,
                                           initargs=(os.getpid(),))
                starting = {pool.submit(os.getpid) for _ in range(self.size)}
            self.made = (pool, starting, None)
        except Exception as exc:  # noqa: BLE001 - no fork server here, no memory, ...: counted as a broken pool
            if pool is not None:
                _end_pool(pool)
            self.made = (None, set(), exc)

    def _started(self, *, wait: bool) -> None:
        """Take the pool the thread made, once it is done (``wait``: wait for it)."""
        if self.starter is None or (not wait and self.starter.is_alive()):
            return
        self.starter.join()
        self.starter = None
        assert self.made is not None  # the thread has ended: it made something
        pool, starting, error = self.made
        self.ready, self.gave = 0, False
        if error is None:
            self.pool, self.starting = pool, starting
        else:
            self._gave_nothing()

    def _gave_nothing(self) -> None:
        """A pool ended (or never started) without a chunk: three in a row, and the rest is fitted here."""
        self.fruitless = 0 if self.gave else self.fruitless + 1
        if self.fruitless >= 3:
            self.usable = False
            self.warnings.append(Diagnostic(WarningCode.POOL_FALLBACK, f"the {self.size} worker processes could "
                                            "not start; the windows were fitted in this process"))

    def _broken(self, flight: dict[Future[_ChunkFit], _Chain], waiting: list[_Chain], windows: _Windows) -> None:
        """The pool broke: its chains in flight wait again, and the next turn makes a new pool.

        A chain's chunk is not advanced; one that finished before the break is taken.
        """
        for future, chain in flight.items():
            if future.done() and future.exception() is None:
                self._took(future.result(), chain, waiting, windows)
                continue
            self.crashes[chain.next] = self.crashes.get(chain.next, 0) + 1
            waiting.append(chain)
        flight.clear()
        if self.pool is not None:
            _end_pool(self.pool)
        self.pool, self.starting, self.ready = None, set(), 0
        self._gave_nothing()

    def _harvest(self, flight: dict[Future[_ChunkFit], _Chain], waiting: list[_Chain], windows: _Windows, *,
                 block: bool) -> None:
        """Take what has finished (``block``: wait for something to finish): warm-ups and chunks."""
        pending: set[Future[Any]] = set(flight) | self.starting
        if not pending:
            return
        finished = wait(pending, return_when=FIRST_COMPLETED)[0] if block else {f for f in pending if f.done()}
        broken = False
        for future in finished:
            if future in self.starting:
                self.starting.discard(future)
                if future.exception() is None:
                    self.ready += 1
                else:
                    broken = True
                continue
            chain = flight.pop(future)
            try:
                result = future.result()
            except BrokenProcessPool:
                flight[future] = chain  # waits again with the others in flight
                broken = True
                continue
            self._took(result, chain, waiting, windows)
        if broken:
            self._broken(flight, waiting, windows)

    def _took(self, result: _ChunkFit, chain: _Chain, waiting: list[_Chain], windows: _Windows) -> None:
        """A chunk's fit taken: its chain waits again for its next chunk, if it has one."""
        windows.put(*result)
        self.gave = True
        chain.advance(windows)
        if chain.next is not None:
            waiting.append(chain)

    def run(self, chains: list[_Chain], windows: _Windows) -> None:
        """Fit every chain to its end, on the pool and (while it starts, or when it cannot) here."""
        remote = self.remote
        assert remote is not None  # made on entering the context
        waiting = [chain for chain in chains if chain.next is not None]
        flight: dict[Future[_ChunkFit], _Chain] = {}  # future -> chain
        while waiting or flight:
            if self.usable and self.pool is None and self.starter is None:
                self._start()
            self._started(wait=False)
            self._harvest(flight, waiting, windows, block=False)
            while waiting and self.pool is not None and len(flight) < self.ready:
                chain = next((ch for ch in waiting if self.crashes.get(ch.next, 0) < 2), None)
                if chain is None:
                    break
                waiting.remove(chain)
                try:
                    future = self.pool.submit(_fit_chunk, remote, self.layout, *chain.task())
                except BrokenProcessPool:  # it broke since the harvest: a worker died a moment ago
                    waiting.append(chain)
                    self._broken(flight, waiting, windows)
                    break
                flight[future] = chain
            here = [ch for ch in waiting if self.crashes.get(ch.next, 0) >= 2]
            starting = FIT_WHILE_POOL_STARTS and (self.starter is not None or self.ready < self.size)
            if waiting and (not self.usable or starting or here):
                chain = here[0] if here else min(waiting, key=lambda ch: ch.fitted)
                windows.put(*self.fit(chain))
                chain.advance(windows)
                if chain.next is None:
                    waiting.remove(chain)
            elif flight or self.starting:
                self._harvest(flight, waiting, windows, block=True)
            elif self.starter is not None:
                self._started(wait=True)


def _end_pool(pool: ProcessPoolExecutor) -> None:
    """End a pool's workers now (they ignore SIGINT) and wait for its manager thread to see them gone.

    Its queues' semaphores are released then, not reported leaked at exit.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(5)
    pool.shutdown(wait=True, cancel_futures=True)


class _Dask:
    """The chains on a Dask cluster: one chunk of each in flight, the next submitted when it returns.

    The scheduler reruns the tasks of a worker that dies; a chunk that has killed several (``KilledWorker``) stops
    the run, the chunks done kept in the journal.
    """

    def __init__(self, client: Any, remote: RecordStream, layout: _Layout) -> None:
        self.client, self.remote, self.layout = client, remote, layout
        self.warnings: list[Diagnostic] = []

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        return False

    def run(self, chains: list[_Chain], windows: _Windows) -> None:
        """Fit every chain to its end on the cluster."""
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        flight: dict[Any, _Chain] = {}

        def submit(chain: _Chain) -> Any:
            future = self.client.submit(_fit_chunk, self.remote, self.layout, *chain.task(), pure=False)
            flight[future.key] = chain
            return future

        try:
            pending = as_completed([submit(chain) for chain in chains if chain.next is not None], loop=self.client.loop)
            for future in pending:
                chain = flight.pop(future.key)
                try:
                    result = future.result()
                except KilledWorker:
                    assert chain.next is not None  # it was in flight
                    first, last = self.layout.bounds(chain.next)
                    raise SchedulerError(f"the chunk of windows {first}..{last - 1} killed every Dask worker it ran on "
                                         "(KilledWorker); the windows done are kept in the journal") from None
                windows.put(*result)
                chain.advance(windows)
                if chain.next is not None:
                    pending.add(submit(chain))
        except (OSError, TimeoutError) as exc:
            raise SchedulerError(f"lost the Dask scheduler mid-run ({one_line(exc)}); the windows done are kept in "
                                 "the journal: run the same call again to complete the rest") from None


# -- what the workers read -----------------------------------------------------------------------------------


def _portable(src: RecordStream) -> RecordStream:
    """The stream as a worker gets it: its file by absolute path (a worker's directory may be another)."""
    remote = copy.copy(src)
    remote.file = os.path.abspath(src.file)
    return remote


class _SharedRecord:
    """Samples held in memory, copied once into shared memory for the pool's processes.

    Each read maps the block and copies out its chunk.
    """

    def __init__(self, values: ArrayLike) -> None:
        values = np.ascontiguousarray(values, dtype=np.float64)
        self._block: shared_memory.SharedMemory | None = shared_memory.SharedMemory(create=True,
                                                                                   size=max(8, values.nbytes))
        self.name, self.n = self._block.name, int(values.size)
        view = np.ndarray((self.n,), dtype=np.float64, buffer=self._block.buf)
        view[:] = values
        del view

    def __getstate__(self) -> dict[str, object]:
        return {"name": self.name, "n": self.n}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._block = None

    def read(self, start: int, stop: int) -> np.ndarray:
        """Samples ``start`` to ``stop``, copied out of the shared block."""
        block = shared_memory.SharedMemory(name=self.name)
        try:
            view = np.ndarray((self.n,), dtype=np.float64, buffer=block.buf)
            out = view[start:stop].copy()
            del view
        finally:
            block.close()
        return out

    def release(self) -> None:
        """Free the shared block (in the process that made it)."""
        if self._block is not None:
            self._block.close()
            self._block.unlink()
            self._block = None


# In a worker: the stream it has open (an HDF5 or TDMS file stays open from chunk to chunk).
_OPENED: dict[str, tuple[tuple[object, ...], RecordStream]] = {}


def _opened(source: _Readable) -> _Readable:
    """``source`` as this process reads it: a worker keeps the file of the last stream it was given open."""
    if not isinstance(source, RecordStream) or source.kind not in ("hdf5", "tdms") or source._handle is not None:
        return source
    key = (source.kind, source.file, source.channel, source.n, str(source.stamp()))
    held = _OPENED.get("stream")
    if held is not None and held[0] == key:
        return held[1]
    if held is not None:
        held[1].close()
    _OPENED["stream"] = (key, source)
    return source


class _one_kernel_thread:
    """The kernel fits one run at a time: numba's other threads stay asleep (restored on the way out)."""

    def __enter__(self) -> None:
        import numba

        self.saved = numba.get_num_threads()
        numba.set_num_threads(1)

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        import numba

        numba.set_num_threads(self.saved)
        return False


def _worker_init(parent: int) -> None:
    """A pool worker: ends with the process that made it, ignores Ctrl-C (batch's rule), loads the kernel."""
    worker_init(parent)
    # numba guards its threading layer's start with a multiprocessing lock when processes are forked ("fork" is in
    # "forkserver"); a worker ended mid-chunk (Ctrl-C, an error elsewhere) would leave that named semaphore to the
    # resource tracker, which says so at exit. A worker starts no process: it need not say it forks.
    multiprocessing.set_start_method("spawn", force=True)
    try:
        _warm_kernel()
    except Exception:  # noqa: BLE001 - warming is an optimisation; the first chunk loads the kernel instead
        pass


def _warm_kernel() -> None:
    """Compile (or load from numba's cache) the trend kernel on a tiny record."""
    from ._kernels.trend import fit_windows

    x = np.sin(2.0 * math.pi * 5.0 * np.arange(400) / 400.0)
    out = np.empty(1), np.empty((1, 3)), np.empty(1)
    fit_windows(x, np.zeros(1, dtype=np.int64), 400, 400.0, np.array([5.0]), 1, True, *out)


def _spectral_seed(window: np.ndarray, fs: float, near: float) -> float:
    """The strongest line within +-25 % of ``near`` in a window's Hann-windowed spectrum.

    The spectrum is 8 x zero-padded and the peak interpolated: a start for Gauss-Newton when the neighbour's f0
    is not known yet.
    """
    size = 8 * window.size
    power = np.abs(np.fft.rfft((window - window.mean()) * np.hanning(window.size), size)) ** 2
    freqs = np.fft.rfftfreq(size, 1.0 / fs)
    band = np.flatnonzero((freqs >= 0.75 * near) & (freqs <= 1.25 * near))
    if band.size < 3:
        return near
    i = int(band[np.argmax(power[band])])
    return float(_interpolated_peak(power, i) * fs / size)


def _workers(workers: object) -> int:
    """Processes to fit with: 1 by default, else as asked.

    A pool's fork server and workers each load numpy and numba, about 100 MB in all: the 24-hour run stays
    within 300 MB and 60 s in one process.
    """
    if workers is None:
        return 1
    return _validate.integer(workers, "workers", minimum=1, maximum=256)


def _timeout(timeout: object) -> float:
    """The scheduler's timeout, checked: 0 < timeout <= MAX_TIMEOUT [s]."""
    timeout = _validate.positive_float(timeout, "timeout", "s")
    if timeout > MAX_TIMEOUT:
        raise InvalidParameterError(f"timeout={timeout:g} s is out of range; 0 < timeout <= {MAX_TIMEOUT:g} s")
    return timeout


# -- the journal ---------------------------------------------------------------------------------------------


def _resume(path: str | os.PathLike[str], key: dict[str, Any], windows: _Windows) -> list[int] | None:
    """Fill the chunks a journal holds (in any order; a chunk's last entry wins).

    Returns the journal's plan (None when it holds no chunk).
    """
    if not os.path.exists(path):
        return None
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    if not lines:
        return None
    try:
        head = json.loads(lines[0])
    except ValueError:
        head = None
    if not isinstance(head, dict) or "trend" not in head:
        raise InvalidParameterError(f"journal {path} is not a shaketable trend journal; move it away")
    if head["trend"] != key:
        raise InvalidParameterError(f"journal {path} is of another record or other settings; move it away or "
                                    "repeat the run that wrote it")
    plan = head.get("plan")
    if (not isinstance(plan, list) or not plan or plan[0] != 0 or plan != sorted(set(plan))
            or not all(isinstance(c, int) and 0 <= c < windows.chunks for c in plan)):
        raise InvalidParameterError(f"journal {path} is not a shaketable trend journal (its plan is damaged); "
                                    "move it away")
    good = len(lines[0]) + 1  # bytes up to the end of the last whole entry (the JSON is ASCII)
    for line in lines[1:]:
        try:
            entry = json.loads(line)
            c = int(entry["chunk"])
            if not 0 <= c < windows.chunks or [entry["first"], entry["last"]] != list(windows.layout.bounds(c)):
                break
            windows.put(c, float(entry["seed"]), bool(entry["spectral"]), np.array(entry["f0"], dtype=np.float64),
                        np.array(entry["coef"], dtype=np.float64), np.array(entry["rss"], dtype=np.float64),
                        record=False)
        except (ValueError, KeyError, TypeError):  # a line cut short by the interruption: done up to before it
            break
        good += len(line) + 1
    with open(path, "r+b") as f:  # drop what follows the last whole entry, so that appending starts clean
        f.truncate(good)
    return plan


def _open_journal(path: str | os.PathLike[str], key: dict[str, Any], plan: list[int], *, fresh: bool) -> IO[str]:
    """The journal open for appending (``fresh``: written anew, its first line the settings and the plan)."""
    log = open(path, "w" if fresh else "a", encoding="utf-8")
    if fresh:
        log.write(json.dumps({"trend": key, "plan": [int(c) for c in plan]}) + "\n")
        log.flush()
    return log


def _record_chunk(log: IO[str], c: int, windows: _Windows) -> None:
    """Append chunk ``c``'s entry to the journal."""
    first, last = windows.layout.bounds(c)
    entry = {"chunk": int(c), "first": first, "last": last, "seed": float(windows.seed[c]),
             "spectral": bool(windows.spectral[c]), "f0": windows.f0[first:last].tolist(),  # NaN as JSON's NaN
             "coef": windows.coef[first:last].tolist(), "rss": windows.rss[first:last].tolist()}
    log.write(json.dumps(entry) + "\n")
    log.flush()


def _result(src: RecordStream, starts: NDArray[np.int64], length: int, fs: float, window: float, hop: float,
            harmonics: int, f0: float, out_f0: NDArray[np.float64], coef: NDArray[np.float64],
            rss: NDArray[np.float64], follow: bool, notes: Iterable[Diagnostic] = ()) -> TrendResult:
    """The windows' numbers as a :class:`TrendResult`: amplitudes and phases (eq. 12), THD, and the warnings."""
    m = 2 * harmonics
    x1, x2 = coef[:, 0:m:2], coef[:, 1:m:2]
    amplitudes = np.hypot(x1, x2)
    orders = np.arange(1, harmonics + 1)
    t_mid = (length - 1) / (2.0 * fs)
    phases = wrap_phase(np.arctan2(x2, x1) - orders[None, :] * 2.0 * math.pi * out_f0[:, None] * t_mid)
    a1 = amplitudes[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        thd = np.sqrt(np.sum(amplitudes[:, 1:] ** 2, axis=1)) / a1
        residual_rms = np.sqrt(rss / length)
        distortion = np.sqrt(np.sum((amplitudes[:, 1:] / a1[:, None]) ** 2, axis=1)
                             + (residual_rms / (a1 / math.sqrt(2.0))) ** 2)
    notes = list(src.warnings) + list(notes)
    start = starts / fs
    failed = ~np.isfinite(out_f0)
    if failed.any():
        first = float(start[np.argmax(failed)])
        notes.append(Diagnostic(WarningCode.NOT_CONVERGED, f"{int(failed.sum())} of {failed.size} windows could not "
                                f"be fitted (the first at {first:g} s): f0 may have jumped there (a step, not a drift) "
                                "or stopped; their numbers are NaN. Run trend from there (--start) with the new --f0"))
    # No fundamental, as estimate says it: A1 within three of its standard errors (five when f0 is fitted in the
    # window: it then picks the strongest of the noise's lines near f0), or 40 dB below a harmonic.
    floor = 5.0 if follow else NOISE_STANDARD_ERRORS
    with np.errstate(invalid="ignore"):
        missing = ~failed & ((a1 < floor * residual_rms * math.sqrt(2.0 / length))
                             | (a1 < FUNDAMENTAL_FLOOR * np.max(amplitudes, axis=1)))
    if missing.any():
        notes.append(Diagnostic(WarningCode.FUNDAMENTAL_MISSING, f"{int(missing.sum())} of {missing.size} windows "
                                "have no fundamental (A1 within the noise, or far below a harmonic): their THD and "
                                "distortion are NaN"))
    thd[failed | missing] = np.nan
    distortion[failed | missing] = np.nan
    with np.errstate(invalid="ignore"):
        above = harmonics * out_f0 >= fs / 2.0
    if above.any():
        notes.append(Diagnostic(WarningCode.HARMONIC_ABOVE_NYQUIST, f"in {int(above.sum())} windows f0 drifted so "
                                f"far that harmonic {harmonics} reached Nyquist ({fs / 2:g} Hz): its amplitude there "
                                "is an alias; use fewer harmonics"))
    if follow and np.isfinite(out_f0).any():
        drift = float(np.nanmax(np.abs(out_f0 / f0 - 1.0)))
        if drift > 0.05:
            notes.append(Diagnostic(WarningCode.F0_OFF, f"f0 moved {100 * drift:.3g} % from the {f0:g} Hz it started "
                                    "at: check that the windows follow the table's fundamental, not a harmonic"))
    step = float(starts[1] - starts[0]) / fs if starts.size > 1 else hop
    return TrendResult(start=start, end=start + length / fs, f0=out_f0, amplitudes=amplitudes, phases=phases,
                       thd=thd, distortion=distortion, residual_rms=residual_rms, fs=fs, window=length / fs,
                       hop=step, harmonics=harmonics, f0_nominal=f0, unit=src.unit, file=src.file,
                       channel=src.channel, warnings=tuple(notes))
