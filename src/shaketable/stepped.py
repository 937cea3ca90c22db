"""Stepped sine: find the dwells of a record and estimate each one as ``estimate`` does.

A stepped-sine test holds the drive at one frequency, steps to the next and holds again.
The dwells are found from the record's frequency track: short-time spectra (frames of
``frame`` seconds, default 1, Hann window, half overlap) give the frequency of the strongest line, by
parabolic interpolation of the peak; consecutive frames within ``tolerance`` of the running
dwell's median frequency form one dwell. **Settling rule**: a dwell starts three quarters of a
frame after its first frame's start and ends three quarters of a frame before its last frame's
end (a frame there may straddle the step and still read the stronger tone; the record's end is
kept), and its first ``settle`` seconds are skipped
after each step and after the record's start (default: the larger of 0.5 s and 5 periods). A dwell shorter
than ``min_dwell`` seconds (default: the larger of 0.5 s and 5 periods) after that is left
out and said. Each dwell is estimated with ``refine=True`` around its track frequency, so
its f0 is the record's, not the frame's.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from . import _validate
from ._tables import harmonic_columns, write_table
from .diagnostics import Diagnostic, WarningCode, as_json
from .errors import InvalidParameterError, InvalidSignalError
from .estimation import _record, against_reference, check_reference, estimate
from .harmonics import HarmonicEstimate
from .verdict import Spec, Verdict, checks_of, from_estimate, register_evaluation

if TYPE_CHECKING:
    import pandas as pd
    from numpy.typing import ArrayLike, NDArray

    from .io import Channel

__all__ = ["dwells", "Dwell", "DwellResult", "frequency_track"]


@dataclass(frozen=True)
class Dwell:
    """One dwell: where it is in the record and its estimate.

    Attributes
    ----------
    start, end : float
        Where the part estimated starts and ends [s from the record's first sample].
    estimate : HarmonicEstimate
        The dwell's harmonics (``refine=True`` around its track frequency).
    """

    start: float
    end: float
    estimate: HarmonicEstimate

    @property
    def f0(self) -> float:
        """The dwell's fundamental [Hz], as estimated."""
        return self.estimate.f0

    def to_dict(self) -> dict[str, Any]:
        """The dwell as plain data (``--json``).

        Returns
        -------
        dict
            ``start, end`` and the estimate's ``f0, f0_std, harmonics, thd, thd_r, distortion, offset,
            residual_rms, reference, warnings``.
        """
        d = self.estimate.to_dict()
        out = {"start": self.start, "end": self.end}
        out.update({k: d[k] for k in ("f0", "f0_std", "harmonics", "thd", "thd_r", "distortion", "offset",
                                      "residual_rms", "reference", "warnings")})
        return out


@dataclass(frozen=True, eq=False)
class DwellResult:
    """The dwells of a stepped-sine record, each estimated, with the settings that found them.

    Attributes
    ----------
    dwells : tuple of Dwell
        The dwells, in the record's order.
    fs : float
        Sampling frequency [Hz].
    harmonics : int
        N, harmonics 1..N estimated in each dwell.
    settle : float or None
        Seconds skipped after each step (None: the default rule, the larger of 0.5 s and 5 periods).
    frame : float
        Seconds per short-time spectrum of the frequency track.
    tolerance : float
        Relative frequency change that starts a new dwell.
    unit, file, channel : str or None
        The record's unit, file and channel (None for an array).
    warnings : tuple of Diagnostic
        What the analysis has to say (dwells left out, the record's own warnings).
    """

    dwells: tuple[Dwell, ...]
    fs: float
    harmonics: int
    settle: float | None  # None: the default rule (the larger of 0.5 s and 5 periods)
    frame: float
    tolerance: float
    unit: str | None = None
    file: str | None = None
    channel: str | None = None
    warnings: tuple[Diagnostic, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (``--json``).

        Returns
        -------
        dict
            The dwells (:meth:`Dwell.to_dict`), the settings and the warnings.
        """
        return {"dwells": [d.to_dict() for d in self.dwells], "fs": self.fs, "harmonics": self.harmonics,
                "settle": self.settle, "frame": self.frame, "tolerance": self.tolerance, "unit": self.unit,
                "file": self.file, "channel": self.channel, "warnings": as_json(self.warnings)}

    def to_dataframe(self) -> pd.DataFrame:
        """One row per dwell: start, end, f0, thd, distortion, A1..AN, phi1..phiN.

        Returns
        -------
        pandas.DataFrame
            The table, one row per dwell.
        """
        import pandas as pd

        rows = []
        for d in self.dwells:
            e = d.estimate
            row = {"start": d.start, "end": d.end, "f0": e.f0, "thd": e.thd, "distortion": e.distortion}
            row.update(harmonic_columns(e.amplitudes, e.phases))
            rows.append(row)
        return pd.DataFrame(rows)

    def write(self, path: str | os.PathLike[str]) -> None:
        """Write the table (:meth:`to_dataframe`) as CSV or Parquet, by the file's suffix.

        Parameters
        ----------
        path : str or path-like
            The file (``.csv`` or ``.parquet``).
        """
        write_table(self.to_dataframe(), path)

    def __repr__(self) -> str:
        freqs = ", ".join(f"{d.f0:.4g}" for d in self.dwells[:8]) + (", ..." if len(self.dwells) > 8 else "")
        return f"DwellResult: {len(self.dwells)} dwells ({freqs} Hz), {len(self.warnings)} warning(s)"


def frequency_track(x: NDArray[np.float64], fs: float,
                    frame: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The frequency of the strongest line over Hann frames of ``frame`` s with half overlap.

    The peak's frequency is found by parabolic interpolation of the log spectrum.

    Parameters
    ----------
    x : numpy.ndarray
        The samples.
    fs : float
        Sampling frequency [Hz].
    frame : float
        Seconds per frame.

    Returns
    -------
    centres, freqs, level : numpy.ndarray
        Each frame's centre [s], the frequency of its strongest line [Hz] and that line's spectral magnitude.

    Raises
    ------
    InvalidParameterError
        A frame is under 16 samples or longer than the record.
    """
    n = int(round(frame * fs))
    if n < 16 or n > x.size:
        raise InvalidParameterError(f"frame={frame:g} s is {n} samples; it must be 16 samples to the record's length "
                                    f"({x.size / fs:g} s)")
    hop = max(1, n // 2)
    frames = sliding_window_view(x, n)[::hop]
    frames = (frames - frames.mean(axis=1, keepdims=True)) * np.hanning(n)
    pad = 4 * n
    spec = np.abs(np.fft.rfft(frames, pad, axis=1))
    spec[:, :2] = 0.0
    k = np.clip(np.argmax(spec, axis=1), 1, spec.shape[1] - 2)
    rows = np.arange(spec.shape[0])
    a, b, c = (np.log(np.maximum(spec[rows, k + d], 1e-300)) for d in (-1, 0, 1))
    denom = a - 2 * b + c
    shift = np.where(denom != 0, 0.5 * (a - c) / np.where(denom != 0, denom, 1.0), 0.0)
    freqs = (k + np.clip(shift, -0.5, 0.5)) * fs / pad
    centres = (np.arange(frames.shape[0]) * hop + n / 2) / fs
    return centres, freqs, spec[rows, k]


def dwells(signal: ArrayLike | Channel | str | os.PathLike[str], fs: float | None = None, *, harmonics: int = 6,
           method: str = "ls", frame: float | None = None, tolerance: float = 0.01, settle: float | None = None,
           min_dwell: float | None = None, seed: int | None = 0, channel: str | None = None,
           reference: ArrayLike | Channel | None = None) -> DwellResult:
    """The dwells of a stepped-sine record, each estimated (``refine=True`` around its track frequency).

    Parameters
    ----------
    signal : array_like, Channel or path
        The record (a file's path reads its channel ``channel``).
    fs : float, optional
        Sampling frequency [Hz] (required for an array).
    harmonics : int
        N, harmonics 1..N estimated in each dwell (default 6).
    method : str
        The estimator of each dwell, as :func:`shaketable.estimate` (default ``"ls"``).
    frame : float, optional
        Seconds per short-time spectrum of the frequency track (default 1 s: five periods at 5 Hz).
    tolerance : float
        Relative frequency change that starts a new dwell (default 1 %).
    settle : float, optional
        Seconds skipped after each step (default: the larger of 0.5 s and 5 periods).
    min_dwell : float, optional
        Shortest dwell kept after settling [s] (default: the larger of 0.5 s and 5 periods).
    seed : int, optional
        Seed of each dwell's estimate (default 0).
    channel : str, optional
        The channel of a file to read.
    reference : array_like or Channel, optional
        A reference channel sampled with the signal: each dwell's ``estimate.reference`` gives the
        fundamental's gain and phase against it over the dwell.

    Returns
    -------
    DwellResult
        The dwells found, each estimated.

    Raises
    ------
    InvalidParameterError
        A setting out of range, or a reference not sampled with the signal.
    InvalidSignalError
        No dwell found: the record holds no steady tone of at least the minimum dwell after settling.
    """
    record = _record(signal, fs, channel)
    if record is not None:
        fs = record.fs if fs is None else fs
        x = _validate.signal_array(record.values)
    else:
        x = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=200)
    tolerance = _validate.positive_float(tolerance, "tolerance")
    if tolerance >= 0.5:
        raise InvalidParameterError(f"tolerance={tolerance:g} is out of range; it must be in (0, 0.5)")
    frame = 1.0 if frame is None else _validate.positive_float(frame, "frame", "s")
    for name, value in (("settle", settle), ("min_dwell", min_dwell)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise InvalidParameterError(f"{name}={value!r} must be a finite number of seconds >= 0")
    ref_name, ref_values = None, None
    if reference is not None:
        ref_name, ref_values = check_reference(reference, fs=fs, n_samples=x.size)
    centres, freqs, level = frequency_track(x, fs, frame)
    strong = level > 0.05 * float(np.max(level)) if level.size else np.zeros(0, bool)
    # Group the frames: a new dwell when the frequency leaves the current one's median by more than tolerance.
    groups: list[list[int]] = []
    current: list[int] = []
    for i in range(freqs.size):
        if not strong[i]:
            if current:
                groups.append(current)
            current = []
            continue
        if current and abs(freqs[i] / np.median(freqs[current]) - 1.0) > tolerance:
            groups.append(current)
            current = []
        current.append(i)
    if current:
        groups.append(current)
    found: list[Dwell] = []
    warnings: list[Diagnostic] = list(record.warnings) if record is not None else []
    left_out: list[str] = []
    for g in groups:
        if len(g) < 3:  # a frame or two across a step: a transition, not a dwell
            continue
        f_track = float(np.median(freqs[g]))
        rule_settle = max(0.5, 5.0 / f_track) if settle is None else float(settle)
        rule_min = max(0.5, 5.0 / f_track) if min_dwell is None else float(min_dwell)
        # A quarter frame past the first frame's centre and before the last one's (a frame there may straddle
        # the step), then the settling after the step (after the record's start too: a test starts from rest).
        start = (float(centres[g[0]]) + frame / 4 if g[0] > 0 else 0.0) + rule_settle
        end = float(centres[g[-1]]) - frame / 4 if g[-1] < freqs.size - 1 else x.size / fs
        if end - start < rule_min:
            left_out.append(f"{f_track:.4g} Hz ({max(end - start, 0):.3g} s)")
            continue
        part = x[int(round(start * fs)): int(round(end * fs))]
        est = estimate(part, fs, f0=f_track, harmonics=harmonics, method=method, refine=True, seed=seed)
        if ref_values is not None:
            try:
                against = against_reference(est, ref_values[int(round(start * fs)): int(round(end * fs))])
                est = replace(est, reference={**against, "channel": ref_name})
            except InvalidSignalError as exc:  # this dwell's reference holds no tone at its f0: said, not fatal
                est = replace(est, warnings=est.warnings + (Diagnostic(WarningCode.FUNDAMENTAL_MISSING, str(exc)),))
        if record is not None:
            est = replace(est, unit=record.unit, file=record.source, channel=record.name)
        found.append(Dwell(start=float(start), end=float(end), estimate=est))
    if left_out:
        warnings.append(Diagnostic(WarningCode.POINTS_LEFT_OUT,
                                   f"{len(left_out)} dwell(s) too short after settling, left out: "
                                   + ", ".join(left_out)))
    if not found:
        raise InvalidSignalError("no dwell found: the record holds no steady tone of at least the minimum dwell "
                                 "after settling (check --frame, --tolerance, --settle and --min-dwell)")
    return DwellResult(dwells=tuple(found), fs=fs, harmonics=harmonics,
                       settle=None if settle is None else float(settle), frame=frame, tolerance=tolerance,
                       unit=record.unit if record is not None else None,
                       file=record.source if record is not None else None,
                       channel=record.name if record is not None else None, warnings=tuple(warnings))


@register_evaluation(DwellResult)
def _judge_dwells(result: DwellResult, spec: Spec) -> Verdict:
    """The verdict of ``spec`` on a stepped sine: a part per dwell, failed when any dwell fails."""
    spec.require(harmonics=result.harmonics, reference=True)
    if spec.needs_reference and not any(d.estimate.reference is not None for d in result.dwells):
        raise InvalidParameterError("--phase-tolerance needs a reference phase, and no dwell has one: give "
                                    "--reference CH (reference= in Python) with a tone at the dwells' f0")
    no_phase = "this dwell has no reference phase: the reference holds no tone at its f0"
    return Verdict(parts=tuple(Verdict(checks_of(from_estimate(d.estimate, no_phase), spec),
                                       label=f"dwell {i} ({d.f0:.6g} Hz)")
                               for i, d in enumerate(result.dwells, start=1)))
