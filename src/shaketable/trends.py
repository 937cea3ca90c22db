"""THD over time: the harmonics of every window of a long record (an endurance run, a long dwell).

For each window of ``window`` seconds, every ``hop`` seconds: f0 (followed when it drifts: each window's
Gauss-Newton fit of f0 with the harmonics starts from its neighbour's f0), A_n, phi_n (at the window's first
sample, the sine convention of eq. 5), THD_F (eq. 14), the noise-inclusive distortion and the residual RMS.
The windows are fitted by a compiled kernel in two runs at once (both cores), each following f0 from window
to window; a record on disk (.npy, HDF5) is read a chunk at a time, so memory does not grow with its length.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from . import _validate
from ._tables import write_table
from .diagnostics import Diagnostic, WarningCode, as_json
from .errors import InvalidParameterError
from .harmonics import FUNDAMENTAL_FLOOR, NOISE_STANDARD_ERRORS

__all__ = ["trend", "TrendResult"]

CHUNK_SAMPLES = 1 << 21  # 16 MB of float64 read at a time
# A run of windows fitted in parallel whose first f0 differs from its neighbour's by more than this is refitted
# from the neighbour (a drift never moves f0 that far in one window; a wrong start does).
JUMP = 0.005
MIN_PERIODS = 2.0  # a window holds at least two periods of f0


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass(frozen=True, eq=False)
class TrendResult:
    """The harmonics window by window: ``start``, ``end`` [s], ``f0`` [Hz], ``amplitudes`` and ``phases`` (windows x
    N), ``thd``, ``distortion`` (fractions), ``residual_rms``."""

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
    warnings: tuple = field(default=())

    def __len__(self) -> int:
        return int(self.start.size)

    def to_dict(self) -> dict:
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

    def to_dataframe(self):
        """One row per window: start, end, f0, thd, distortion, residual_rms, A1..AN, phi1..phiN."""
        import pandas as pd

        data = {"start": self.start, "end": self.end, "f0": self.f0, "thd": self.thd, "distortion": self.distortion,
                "residual_rms": self.residual_rms}
        data.update({f"A{n + 1}": self.amplitudes[:, n] for n in range(self.harmonics)})
        data.update({f"phi{n + 1}": self.phases[:, n] for n in range(self.harmonics)})
        return pd.DataFrame(data)

    def write(self, path) -> None:
        """The window table as CSV or Parquet, by the file's suffix."""
        write_table(self.to_dataframe(), path)

    def plot(self, *, path=None):
        """THD and each harmonic's amplitude against time."""
        from . import plotting

        return plotting.plot_trend(self, path=path)

    def __repr__(self) -> str:
        span = f"{self.start[0]:g}-{self.end[-1]:g} s" if len(self) else "no windows"
        return (f"TrendResult: {len(self)} windows of {self.window:g} s every {self.hop:g} s, {span}, "
                f"THD {100 * np.nanmin(self.thd):.3g}-{100 * np.nanmax(self.thd):.3g} %, {len(self.warnings)} warning(s)")


def trend(signal, fs=None, *, f0, window=1.0, hop=None, harmonics=6, channel=None, follow=True, seed=None,
          progress=None, journal=None, workers=None) -> TrendResult:
    """The harmonics of every window of a record: THD over time.

    Parameters
    ----------
    signal : array_like, Channel or path
        The record; a ``.npy`` file (give ``fs``) or an HDF5 dataset (give ``fs`` and ``channel``) is read
        a chunk at a time, any other file whole (:func:`shaketable.read_signal`).
    f0 : float or "auto"
        The fundamental [Hz] where the record starts (``"auto"``: found in its first windows); with
        ``follow`` each window's f0 is fitted from its neighbour's.
    window, hop : float
        Window length and step [s] (hop defaults to the window: windows side by side). A window holds at
        least two periods of f0.
    harmonics : int
        N, the harmonics fitted in each window (N f0 below Nyquist).
    follow : bool
        Fit f0 in every window (default); False keeps it at ``f0``.
    seed : optional
        Seed of the f0 search of ``f0="auto"``.
    progress : callable, optional
        ``progress(done, total)`` in windows, after each chunk.
    journal : path, optional
        A file that records each chunk of windows as it is done (JSON lines). A run interrupted (Ctrl-C, a
        killed process) keeps what it finished there, and the same call again continues from it; a journal of
        other settings or another record is refused. The caller removes it when the result is safe.
    workers : int, optional
        Runs of windows fitted at once by the compiled kernel's threads (default: the CPUs, at most 2 runs a
        chunk; 1 fits every window from its neighbour).
    """
    from .io.stream import open_stream

    src = open_stream(signal, fs, channel=channel)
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
        from .estimation import estimate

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
    out_f0 = np.empty(count)
    out_coef = np.empty((count, 2 * harmonics + 1))
    out_rss = np.empty(count)
    per_chunk = max(1, (CHUNK_SAMPLES - length) // step + 1)
    f_start = f0
    runs = _workers(workers)
    done_upto = 0
    log = None
    if journal is not None:
        key = {"file": src.file, "channel": src.channel, "n": src.n, "fs": fs, "length": length, "step": step,
               "harmonics": harmonics, "f0": f0, "follow": bool(follow), "per_chunk": per_chunk,
               "stamp": src.stamp()}
        done_upto = _resume(journal, key, out_f0, out_coef, out_rss)
        if done_upto and follow and math.isfinite(out_f0[done_upto - 1]):
            f_start = float(out_f0[done_upto - 1])
        log = _open_journal(journal, key, fresh=done_upto == 0)
        if progress is not None and done_upto:
            progress(done_upto, count)
    from ._blas import single_thread

    try:
        with single_thread():  # the kernel's threads are the parallelism: a threaded BLAS under each only contends
            _chunks(src, starts, length, step, fs, harmonics, follow, runs, per_chunk, done_upto, count, f_start,
                    out_f0, out_coef, out_rss, log, progress)
    finally:  # interrupted too: what is journalled stays journalled
        if log is not None:
            log.close()
    return _result(src, starts, length, fs, window, hop, harmonics, f0, out_f0, out_coef, out_rss, follow)


def _chunks(src, starts, length, step, fs, harmonics, follow, runs, per_chunk, done_upto, count, f_start,
            out_f0, out_coef, out_rss, log, progress):
    """Fit the windows from ``done_upto`` on, a chunk of the record at a time."""
    from ._kernels.trend import fit_windows

    for first in range(done_upto, count, per_chunk):
        last = min(count, first + per_chunk)
        a, b = int(starts[first]), int(starts[last - 1]) + length
        x = np.ascontiguousarray(src.read(a, b), dtype=np.float64)
        local = starts[first:last] - a
        groups = min(runs, max(1, (last - first) // 32))
        per = (last - first + groups - 1) // groups
        heads = [g * per for g in range(groups)]
        # Run 0 follows from the previous chunk; each other run starts from its first window's spectral peak
        # near f0 (its neighbour's fit is not done yet), then is refitted from its neighbour if it disagrees.
        seeds = np.array([f_start] + [_spectral_seed(x[local[h]: local[h] + length], fs, f_start) if follow
                                      else f_start for h in heads[1:]])
        fit_windows(x, local, length, fs, seeds, harmonics, bool(follow), out_f0[first:last],
                    out_coef[first:last], out_rss[first:last])
        for h, h_next in zip(heads[1:], heads[2:] + [last - first]):
            i = first + h
            before, here = out_f0[i - 1], out_f0[i]
            if follow and math.isfinite(before) and not abs(here - before) <= JUMP * before:
                fit_windows(x, local[h:h_next], length, fs, np.array([before]), harmonics, True,
                            out_f0[i: first + h_next], out_coef[i: first + h_next], out_rss[i: first + h_next])
        if follow and math.isfinite(out_f0[last - 1]):
            f_start = float(out_f0[last - 1])
        if log is not None:
            _record_chunk(log, first, last, out_f0, out_coef, out_rss)
        if progress is not None:
            progress(last, count)


def _spectral_seed(window: np.ndarray, fs: float, near: float) -> float:
    """The strongest line within +-25 % of ``near`` in a window's Hann-windowed spectrum (8 x zero-padded,
    the peak interpolated): a start for Gauss-Newton when the neighbour's f0 is not known yet."""
    from .frequency import _interpolated_peak

    size = 8 * window.size
    power = np.abs(np.fft.rfft((window - window.mean()) * np.hanning(window.size), size)) ** 2
    freqs = np.fft.rfftfreq(size, 1.0 / fs)
    band = np.flatnonzero((freqs >= 0.75 * near) & (freqs <= 1.25 * near))
    if band.size < 3:
        return near
    i = int(band[np.argmax(power[band])])
    return float(_interpolated_peak(power, i) * fs / size)


def _workers(workers) -> int:
    if workers is None:
        return min(2, os.cpu_count() or 1)
    return _validate.integer(workers, "workers", minimum=1, maximum=256)


def _resume(path, key, out_f0, out_coef, out_rss) -> int:
    """Fill the windows a journal holds; returns how many from the first are done (0: none, or no journal)."""
    import json

    if not os.path.exists(path):
        return 0
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    if not lines:
        return 0
    try:
        head = json.loads(lines[0])
    except ValueError:
        raise InvalidParameterError(f"journal {path} is not a shaketable trend journal; move it away") from None
    if head != {"trend": key}:
        raise InvalidParameterError(f"journal {path} is of another record or other settings; move it away or "
                                    "repeat the run that wrote it")
    done = 0
    good = len(lines[0]) + 1  # bytes up to the end of the last whole entry
    for line in lines[1:]:
        try:
            entry = json.loads(line)
            first, last = int(entry["first"]), int(entry["last"])
            if first != done:
                break
            out_f0[first:last] = np.array(entry["f0"], dtype=np.float64)
            out_coef[first:last] = np.array(entry["coef"], dtype=np.float64)
            out_rss[first:last] = np.array(entry["rss"], dtype=np.float64)
        except (ValueError, KeyError, TypeError):  # a line cut short by the interruption: done up to before it
            break
        done = last
        good += len(line) + 1
    with open(path, "r+b") as f:  # drop what follows the last whole entry, so that appending starts clean
        f.truncate(good)
    return done


def _open_journal(path, key, *, fresh):
    import json

    log = open(path, "w" if fresh else "a", encoding="utf-8")
    if fresh:
        log.write(json.dumps({"trend": key}) + "\n")
        log.flush()
    return log


def _record_chunk(log, first, last, out_f0, out_coef, out_rss) -> None:
    import json

    entry = {"first": first, "last": last, "f0": out_f0[first:last].tolist(),  # NaN as JSON's NaN: read back
             "coef": out_coef[first:last].tolist(), "rss": out_rss[first:last].tolist()}
    log.write(json.dumps(entry) + "\n")
    log.flush()


def _result(src, starts, length, fs, window, hop, harmonics, f0, out_f0, coef, rss, follow) -> TrendResult:
    from .harmonics import wrap_phase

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
    notes = list(src.warnings)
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
