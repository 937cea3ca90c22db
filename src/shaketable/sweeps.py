"""Swept-sine analysis: the amplitude and phase of every harmonic through a sweep.

The instantaneous phase theta(t) of the fundamental comes either from the sweep law as a
controller specifies it (start and end frequency, a rate in octaves/min for a log sweep or
Hz/s for a linear one; the sweep's start time found from the record) or from a drive
channel (its analytic signal's phase). At each output point t_c (where the sweep passes a
chosen frequency) a window of ``periods`` local periods is fitted by least squares with the
swept phase in the regressor, harmonic n having n times the fundamental's phase:

    x(t) ~ c(u) + sum_n a_n(u) sin(n theta) + b_n(u) cos(n theta),   u = (t - t_c) / window,

with c, a_n, b_n quadratic in u, so a harmonic whose amplitude changes through the window (a
resonance) is measured at the window's centre without the first- and second-order bias;
A_n = hypot(a_n, b_n), phi_n = atan2(b_n, a_n) (eq. 12) relative to n theta(t_c). THD_F is eq. (14) over
A_1..A_N; the distortion is the RMS of all but the fitted fundamental (noise included) over the fundamental's RMS.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from . import _validate
from ._tables import harmonic_columns, write_table
from .diagnostics import Diagnostic, WarningCode, as_json
from .errors import InvalidParameterError, InvalidSignalError
from .estimation import _record
from .harmonics import phase_regressor
from .io import Channel
from .uncertainty import propagate
from .verdict import Measured, Spec, Verdict, checks_of, register_evaluation

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike, NDArray

__all__ = ["sweep", "SweepResult", "SweepPoint", "sweep_phase"]

LAWS = ("log", "linear")
MIN_PERIODS = 2.0  # a window holds at least two periods of the local fundamental
DEFAULT_POINTS = 50
BLOCKS = 16  # blocks through the sweep that find its start time
DRIVE_ORDER = 5  # the drive's phase over a window: a polynomial of this degree, fitted to the drive


def _finite(v: float | None) -> float | None:
    """``v`` as a float, None when it is None or not finite (JSON has no NaN)."""
    return None if v is None or not math.isfinite(v) else float(v)


def sweep_phase(t: ArrayLike, *, f_start: float, f_end: float, rate: float, law: str = "log",
                start_time: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The sweep law's phase [rad] and frequency [Hz] at times ``t`` [s].

    ``law="log"``: f = f_start 2^(rate (t - t0) / 60), ``rate`` in octaves/min; ``"linear"``:
    f = f_start + rate (t - t0), ``rate`` in Hz/s. Before its start and after its end the sweep
    is taken to dwell at f_start and f_end.

    Parameters
    ----------
    t : array_like
        Times [s from the record's first sample].
    f_start, f_end : float
        The sweep's start and end frequency [Hz].
    rate : float
        Octaves/min (log) or Hz/s (linear).
    law : {"log", "linear"}
        The sweep law (default ``"log"``).
    start_time : float
        When the sweep starts, t0 [s] (default 0).

    Returns
    -------
    theta, f : numpy.ndarray
        The phase of the fundamental [rad] and its frequency [Hz] at ``t``.
    """
    t = np.asarray(t, dtype=np.float64)
    duration = sweep_duration(f_start, f_end, rate, law)
    tau = np.clip(t - start_time, 0.0, duration)
    if law == "log":
        k = rate * math.log(2.0) / 60.0 * math.copysign(1.0, f_end - f_start)  # d ln f / dt
        f = f_start * np.exp(k * tau)
        theta = 2.0 * math.pi * f_start * np.expm1(k * tau) / k
    else:
        r = rate * math.copysign(1.0, f_end - f_start)
        f = f_start + r * tau
        theta = 2.0 * math.pi * (f_start * tau + 0.5 * r * tau * tau)
    # dwell before the start and after the end
    before, after = t - start_time < 0.0, t - start_time > duration
    theta = theta + 2.0 * math.pi * np.where(before, f_start * (t - start_time), 0.0)
    theta = theta + 2.0 * math.pi * np.where(after, f_end * (t - start_time - duration), 0.0)
    return theta, f


def sweep_duration(f_start: float, f_end: float, rate: float, law: str) -> float:
    """Seconds the sweep takes from f_start to f_end.

    Parameters
    ----------
    f_start, f_end : float
        The sweep's start and end frequency [Hz].
    rate : float
        Octaves/min (``law="log"``) or Hz/s (``"linear"``).
    law : {"log", "linear"}
        The sweep law.

    Returns
    -------
    float
        The sweep's duration [s].
    """
    if law == "log":
        return 60.0 * abs(math.log2(f_end / f_start)) / rate
    return abs(f_end - f_start) / rate


@dataclass(frozen=True)
class SweepPoint:
    """One output point: the window centred where the sweep passes ``f0``.

    Attributes
    ----------
    time : float
        The window's centre [s from the record's first sample].
    f0 : float
        The fundamental there [Hz].
    start, end : float
        The window's first and last sample [s].
    amplitudes : numpy.ndarray
        A_1..A_N (NaN above Nyquist).
    phases : numpy.ndarray
        phi_1..phi_N [rad], relative to n theta(t_c).
    thd : float
        THD_F (eq. 14), a fraction (NaN without a fundamental).
    distortion : float
        The RMS of all but the fundamental over the fundamental's RMS.
    gain : float or None
        A_1 over the drive's fundamental (None without a drive).
    phase_lag : float or None
        phi_1 minus the drive's fundamental phase [rad] (None without a drive).
    amplitude_u, phase_u : numpy.ndarray or None
        Standard uncertainties of A_n and phi_n from the window's fit (the phase law taken as exact).
    thd_u : float or None
        Standard uncertainty of THD_F.
    """

    time: float  # window centre [s from the record's first sample]
    f0: float  # the fundamental there [Hz]
    start: float
    end: float
    amplitudes: np.ndarray  # A_1..A_N
    phases: np.ndarray  # phi_1..phi_N [rad], relative to n theta(t_c)
    thd: float
    distortion: float
    gain: float | None = None  # A_1 over the drive's fundamental
    phase_lag: float | None = None  # phi_1 minus the drive's fundamental phase [rad]
    # Standard uncertainties from the window's fit (the phase law taken as exact); NaN above Nyquist.
    amplitude_u: np.ndarray | None = None
    phase_u: np.ndarray | None = None
    thd_u: float | None = None

    def to_dict(self, unit: str | None = None) -> dict[str, Any]:
        """The point as plain data (``--json``), NaN as None.

        Parameters
        ----------
        unit : str, optional
            Not used (the unit is the result's).

        Returns
        -------
        dict
            ``time, start, end, f0``, ``harmonics`` (order, frequency, amplitude, amplitude_u, phase, phase_u
            of each), ``thd, thd_u, distortion, gain, phase_lag``.
        """
        n_h = len(self.amplitudes)
        au: Any = [None] * n_h if self.amplitude_u is None else self.amplitude_u
        pu: Any = [None] * n_h if self.phase_u is None else self.phase_u
        harmonics = [{"order": n + 1, "frequency": (n + 1) * self.f0, "amplitude": _finite(float(a)),
                      "amplitude_u": _finite(ua), "phase": _finite(float(p)), "phase_u": _finite(up)}
                     for n, (a, p, ua, up) in enumerate(zip(self.amplitudes, self.phases, au, pu))]
        return {"time": self.time, "start": self.start, "end": self.end, "f0": self.f0, "harmonics": harmonics,
                "thd": _finite(self.thd), "thd_u": _finite(self.thd_u), "distortion": _finite(self.distortion),
                "gain": _finite(self.gain), "phase_lag": _finite(self.phase_lag)}


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The harmonics of a swept-sine record, point by point, with how the phase was found.

    Attributes
    ----------
    points : tuple of SweepPoint
        The output points, in the record's order.
    fs : float
        Sampling frequency [Hz].
    harmonics : int
        N, harmonics 1..N estimated.
    source : {"law", "drive"}
        Where the fundamental's phase came from.
    law : {"log", "linear"} or None
        The sweep law (None with a drive).
    f_start, f_end, rate : float or None
        The sweep law's start and end frequency [Hz] and rate (octaves/min or Hz/s; None with a drive).
    start_time : float or None
        When the sweep law starts [s from the first sample] (found or given; None with a drive).
    periods : float
        Window length in periods of the local fundamental.
    unit, file, channel : str or None
        The record's unit, file and channel (None for an array).
    drive_channel : str or None
        The drive channel's name.
    warnings : tuple of Diagnostic
        What the analysis has to say.
    """

    points: tuple[SweepPoint, ...]
    fs: float
    harmonics: int
    source: str  # "law" or "drive"
    law: str | None
    f_start: float | None
    f_end: float | None
    rate: float | None
    start_time: float | None  # when the sweep law starts [s from the first sample] (found or given)
    periods: float
    unit: str | None = None
    file: str | None = None
    channel: str | None = None
    drive_channel: str | None = None
    warnings: tuple[Diagnostic, ...] = field(default=())

    @property
    def f0(self) -> np.ndarray:
        """The points' fundamental [Hz]."""
        return np.array([p.f0 for p in self.points])

    @property
    def amplitudes(self) -> np.ndarray:
        """(points, N) A_n through the sweep."""
        return np.array([p.amplitudes for p in self.points]).reshape(len(self.points), self.harmonics)

    @property
    def thd(self) -> np.ndarray:
        """The points' THD_F (eq. 14), fractions."""
        return np.array([p.thd for p in self.points])

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (``--json``).

        Returns
        -------
        dict
            The points (:meth:`SweepPoint.to_dict`), the settings and the warnings.
        """
        return {"points": [p.to_dict() for p in self.points], "fs": self.fs, "harmonics": self.harmonics,
                "source": self.source, "law": self.law, "f_start": self.f_start, "f_end": self.f_end,
                "rate": self.rate, "start_time": _finite(self.start_time), "periods": self.periods, "unit": self.unit,
                "file": self.file, "channel": self.channel, "drive_channel": self.drive_channel,
                "warnings": as_json(self.warnings)}

    def to_dataframe(self) -> pd.DataFrame:
        """One row per point: time, f0, thd, distortion, gain, phase_lag, A1..AN, phi1..phiN.

        Returns
        -------
        pandas.DataFrame
            The table, one row per point (with the uncertainties ``An_u``, ``phin_u``).
        """
        import pandas as pd

        rows = []
        for p in self.points:
            row = {"time": p.time, "f0": p.f0, "thd": p.thd, "thd_u": p.thd_u, "distortion": p.distortion,
                   "gain": p.gain, "phase_lag": p.phase_lag}
            row.update(harmonic_columns(p.amplitudes, p.phases))
            if p.amplitude_u is not None and p.phase_u is not None:
                row.update({f"A{n + 1}_u": float(v) for n, v in enumerate(p.amplitude_u)})
                row.update({f"phi{n + 1}_u": float(v) for n, v in enumerate(p.phase_u)})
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

    def plot(self, *, path: str | os.PathLike[str] | None = None) -> Figure:
        """Amplitude of each harmonic and THD against frequency (log axis).

        Parameters
        ----------
        path : str or path-like, optional
            Also write the figure there (format from the extension).

        Returns
        -------
        matplotlib.figure.Figure
            The figure (:func:`shaketable.plotting.sweep_figure`).
        """
        from . import plotting

        return plotting.sweep_figure(self, path=path)

    def __repr__(self) -> str:
        f = self.f0
        span = f"{f.min():g}-{f.max():g} Hz" if f.size else "no points"
        return (f"SweepResult: {len(self.points)} points, {span}, {self.harmonics} harmonics, phase from the "
                f"{self.source}, {len(self.warnings)} warning(s)")


@overload
def _fit_window(x: NDArray[np.float64], theta: NDArray[np.float64], tau: NDArray[np.float64], harmonics: int, *,
                order: int = ..., covariance: Literal[False] = ...) -> tuple[NDArray[np.float64], float]: ...
@overload
def _fit_window(x: NDArray[np.float64], theta: NDArray[np.float64], tau: NDArray[np.float64], harmonics: int, *,
                order: int = ...,
                covariance: Literal[True]) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]: ...
def _fit_window(x: NDArray[np.float64], theta: NDArray[np.float64], tau: NDArray[np.float64], harmonics: int, *,
                order: int = 2, covariance: bool = False
                ) -> tuple[NDArray[np.float64], float] | tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """Least squares of one window.

    The offset and each harmonic's sine and cosine parts are polynomials of degree ``order`` (0 or 2) in time;
    returns (weights at the centre (2N,), the RMS of all but the fundamental), and with ``covariance`` (order 2)
    the centre weights' covariance ``sigma^2 [(H'H)^-1]``, sigma^2 = RSS / (n - p).
    """
    cols = phase_regressor(theta, harmonics)
    m = 2 * harmonics
    if order == 0:
        h = np.column_stack([np.ones_like(tau), cols])
        coef = np.linalg.solve(h.T @ h, h.T @ x)
        rest = x - h[:, :3] @ coef[:3]
        return coef[1: 1 + m], float(np.sqrt(np.mean(rest * rest)))
    u = tau / (tau[-1] - tau[0]) if tau.size > 1 else tau  # in window lengths: a well-conditioned basis
    h = np.column_stack([np.ones_like(u), u, u * u, cols, cols * u[:, None], cols * (u * u)[:, None]])
    x = x - float(x.mean())  # the offset column takes it back; a large offset then costs no precision
    gram = h.T @ h
    moments = h.T @ x
    try:  # the normal equations (the basis is scaled to the window, so they are well conditioned)
        coef = np.linalg.solve(gram, moments)
    except np.linalg.LinAlgError:
        coef, *_ = np.linalg.lstsq(h, x, rcond=None)
    weights = coef[3: 3 + m]
    # Everything but the fundamental (its offset, trend and amplitude terms): harmonics and noise.
    keep = [0, 1, 2, 3, 4, 3 + m, 4 + m, 3 + 2 * m, 4 + 2 * m]
    rest = x - h[:, keep] @ coef[keep]
    if not covariance:
        return weights, float(np.sqrt(np.mean(rest * rest)))
    residual = x - h @ coef  # directly: x'x - coef' H'x would cancel away a small noise under a large signal
    sigma2 = float(residual @ residual) / max(x.size - h.shape[1], 1)
    unit = np.zeros((gram.shape[0], m))
    unit[3: 3 + m] = np.eye(m)
    cov = sigma2 * np.linalg.solve(gram, unit)[3: 3 + m]
    return weights, float(np.sqrt(np.mean(rest * rest))), cov


def _drive_phase(drive: ArrayLike, fs: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The drive's instantaneous phase (unwrapped, its analytic signal's) and frequency [Hz]."""
    from scipy.signal import hilbert

    d = np.asarray(drive, dtype=np.float64)
    d = d - d.mean()
    theta = np.unwrap(np.angle(hilbert(d))) + math.pi / 2  # sin(theta) for a sine drive
    f = np.gradient(theta) * fs / (2.0 * math.pi)
    return theta, f


def _law_time(f: ArrayLike, *, f_start: float, rate: float, law: str, start_time: float) -> NDArray[np.float64]:
    """When the sweep law passes ``f`` [Hz] (the inverse of :func:`sweep_phase`'s frequency)."""
    f = np.asarray(f, dtype=np.float64)
    if law == "log":
        return start_time + 60.0 * np.abs(np.log2(f / f_start)) / rate
    return start_time + np.abs(f - f_start) / rate


def _fit_drive_phase(d: NDArray[np.float64], theta0: NDArray[np.float64],
                     u: NDArray[np.float64]) -> NDArray[np.float64]:
    """The drive's phase over one window, fitted.

    A polynomial in u (degree DRIVE_ORDER) started from its analytic signal's phase, then Gauss-Newton on
    d ~ c + A sin(p(u)) (the Hilbert phase ripples near the record's ends and where the sweep's rate changes;
    the fit follows the drive itself).
    """
    v = np.vander(u, DRIVE_ORDER + 1, increasing=True)  # 1, u, u^2, ...
    coef, *_ = np.linalg.lstsq(v, theta0, rcond=None)
    c, amp = float(np.mean(d)), float(np.sqrt(2.0) * np.std(d))
    for _ in range(6):
        p = v @ coef
        s, co = np.sin(p), np.cos(p)
        r = d - c - amp * s
        jac = np.column_stack([np.ones_like(u), s, (amp * co)[:, None] * v])
        step, *_ = np.linalg.lstsq(jac, r, rcond=None)
        c, amp, coef = c + step[0], amp + step[1], coef + step[2:]
        if np.max(np.abs(step[2:])) < 1e-12:
            break
    if amp < 0:
        amp, coef = -amp, coef + np.r_[math.pi, np.zeros(DRIVE_ORDER)]
    return v @ coef


def _find_start(x: NDArray[np.float64], fs: float, f_start: float, f_end: float, rate: float, law: str,
                periods: float) -> float:
    """The time the sweep law starts, from the record.

    Short-time spectra give the frequency of the strongest line through the record and the law's inverse a
    start time per segment (their median); then the fundamental's demodulated energy over BLOCKS blocks of
    ``periods`` local periods (at most 2 s) spread through the sweep is maximised around it (a coarse scan, then
    Brent's method), and the blocks' fundamental phases correct it (Gauss-Newton).
    """
    from scipy.optimize import minimize_scalar

    n = x.size
    lo, hi = sorted((f_start, f_end))
    seg = int(min(n, max(64, round(fs * periods / lo))))
    hop = max(seg // 2, (n - seg) // 128 or 1)
    frames = sliding_window_view(x, seg)[::hop]
    frames = (frames - frames.mean(axis=1, keepdims=True)) * np.hanning(seg)
    pad = 2 * seg
    freqs = np.fft.rfftfreq(pad, 1.0 / fs)
    band = (freqs >= 0.7 * lo) & (freqs <= 1.3 * hi)
    spectra = np.abs(np.fft.rfft(frames, pad, axis=1))
    spectra[:, freqs < 0.5 * lo] = 0.0  # the offset's leakage
    strongest = freqs[np.argmax(spectra, axis=1)]  # a frame counts when its strongest line is the sweep's
    spectra[:, ~band] = 0.0
    peak = freqs[np.argmax(spectra, axis=1)]
    peak = np.where(np.abs(strongest - peak) <= 2 * fs / pad, peak, np.nan)
    centres = (np.arange(frames.shape[0]) * hop + seg / 2) / fs
    with np.errstate(invalid="ignore"):
        inside = (peak > lo * 1.02) & (peak < hi * 0.98)  # dwelling before or after the sweep: no time from it
    if not inside.any():
        raise InvalidSignalError(
            f"no part of the record sweeps between {lo:g} and {hi:g} Hz: check the sweep law, or give its start time")
    guesses = centres[inside] - (_law_time(peak[inside], f_start=f_start, rate=rate, law=law, start_time=0.0))
    t0 = float(np.median(guesses))
    spread = max(2.0 * seg / fs, 2.0 * float(np.percentile(np.abs(guesses - t0), 75)))
    # 32 blocks of `periods` local periods, spread through the part of the sweep inside the record.
    duration = sweep_duration(f_start, f_end, rate, law)
    times = np.linspace(max(t0, 0.0) + 0.05 * duration, min(t0 + duration, n / fs) - 0.05 * duration, BLOCKS)
    times = times[(times > 0) & (times < n / fs)]
    _, f_local = sweep_phase(times, f_start=f_start, f_end=f_end, rate=rate, law=law, start_time=t0)
    # `periods` local periods each, at most 2 s
    half = np.maximum(2, np.round(np.minimum(0.5 * periods / f_local, 1.0) * fs)).astype(int)
    centre = np.round(times * fs).astype(int)
    blocks = [np.arange(max(0, c - h), min(n, c + h)) for c, h in zip(centre, half)]
    index = np.concatenate(blocks)
    owner = np.repeat(np.arange(len(blocks)), [b.size for b in blocks])
    sizes = np.array([b.size for b in blocks], dtype=np.float64)
    xs, ts = x[index], index / fs
    xs = xs - (np.bincount(owner, xs, minlength=len(blocks)) / sizes)[owner]  # each block's mean: an offset leaks

    def energy(t0_: float) -> float:
        theta, _ = sweep_phase(ts, f_start=f_start, f_end=f_end, rate=rate, law=law, start_time=t0_)
        re = np.bincount(owner, xs * np.cos(theta), minlength=len(blocks))
        im = np.bincount(owner, xs * np.sin(theta), minlength=len(blocks))
        return -float(np.sum((re * re + im * im) / sizes))

    grid = np.linspace(t0 - spread, t0 + spread, 11)
    best = int(np.argmin([energy(g) for g in grid]))
    step = grid[1] - grid[0]
    found = minimize_scalar(energy, bounds=(grid[best] - step, grid[best] + step), method="bounded",
                            options={"xatol": 1e-3 * step})
    t0 = float(found.x)
    # Then the fundamental's phase in each block (least squares with the harmonics, so nothing leaks into it):
    # with the law started at t0 instead of t0*, it reads phi + 2 pi f_b (t0 - t0*); the slope of the phases
    # (unwrapped in order of frequency) against 2 pi f_b is the correction (Gauss-Newton, a few steps).
    for _ in range(4):
        phases: list[float] = []
        freqs_b: list[float] = []
        for block in blocks:
            theta, f_b = sweep_phase(block / fs, f_start=f_start, f_end=f_end, rate=rate, law=law, start_time=t0)
            centre_f = float(f_b[f_b.size // 2])
            n_h = max(1, min(6, int(0.98 * fs / 2 // centre_f)))
            u = (block - block[block.size // 2]) / max(block.size, 1)
            w, _ = _fit_window(x[block], theta, u, n_h, order=0)
            phases.append(math.atan2(w[1], w[0]))
            freqs_b.append(centre_f)
        order = np.argsort(freqs_b)
        psi = np.unwrap(np.array(phases)[order])
        omega = 2.0 * math.pi * np.array(freqs_b)[order]
        slope = np.polyfit(omega, psi, 1)[0]
        t0 -= float(slope)
        if abs(slope) < 1e-8:
            break
    return t0


def sweep(signal: ArrayLike | Channel | str | os.PathLike[str], fs: float | None = None, *,
          drive: ArrayLike | Channel | None = None, f_start: float | None = None, f_end: float | None = None,
          rate: float | None = None, law: str = "log", harmonics: int = 6, points: int | None = None,
          step: float | None = None, periods: float = 8.0, start_time: float | None = None,
          channel: str | None = None) -> SweepResult:
    """Amplitude and phase of every harmonic through a swept-sine record.

    Parameters
    ----------
    signal : array_like, Channel or path
        The response (a file's path reads its channel ``channel``).
    fs : float, optional
        Sampling frequency [Hz] (required for an array).
    drive : array_like or Channel, optional
        The drive, sampled with the signal: the fundamental's phase is its phase, and each point
        reports the gain and phase of A_1 against it. Excludes ``f_start``/``f_end``/``rate``.
    f_start, f_end, rate, law : float, float, float, {"log", "linear"}
        The sweep law as a controller specifies it: ``rate`` in octaves/min (log) or Hz/s (linear);
        ``law`` defaults to ``"log"``.
    harmonics : int
        N, harmonics 1..N estimated (default 6).
    points, step : int or float, optional
        The output points: ``points`` frequencies spaced as the law (log or linear), or one every
        ``step`` Hz; default 50 points.
    periods : float
        Window length in periods of the local fundamental (at least 2; default 8).
    start_time : float, optional
        When the sweep starts [s from the first sample]; default: found from the record.
    channel : str, optional
        The channel of a file to read.

    Returns
    -------
    SweepResult
        The harmonics point by point.

    Raises
    ------
    InvalidParameterError
        A setting out of range, the sweep law and a drive both given (or neither), or a drive not sampled
        with the signal.
    InvalidSignalError
        A drive without a tone below Nyquist, a record that does not sweep between ``f_start`` and ``f_end``,
        or no point with a whole window inside the record.
    """
    record = _record(signal, fs, channel)
    if record is not None:
        fs = record.fs if fs is None else fs
        x = _validate.signal_array(record.values)
    else:
        if fs is None:
            raise InvalidParameterError("fs is required for an array of samples (give fs=, or pass a Channel)")
        x = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=200)
    periods = _validate.positive_float(periods, "periods")
    if periods < MIN_PERIODS:
        raise InvalidParameterError(f"periods={periods:g} is too short; a window needs at least {MIN_PERIODS:g} "
                                    "periods")
    if points is not None and step is not None:
        raise InvalidParameterError("give points or step, not both")
    warnings = list(record.warnings) if record is not None else []
    drive_channel = None
    theta_all: NDArray[np.float64] | None
    f_all: NDArray[np.float64] | None
    t0: float | None
    if drive is not None:
        if any(v is not None for v in (f_start, f_end, rate)):
            raise InvalidParameterError("a drive channel gives the sweep's phase: leave f_start, f_end and rate out")
        if isinstance(drive, Channel):
            if not math.isclose(drive.fs, fs, rel_tol=1e-9):
                raise InvalidParameterError(f"the drive is sampled at {drive.fs:g} Hz, the signal at {fs:g} Hz; they "
                                            "must be sampled together")
            drive_channel = drive.name
            drive = drive.values
        d = _validate.signal_array(drive)
        if d.size != x.size:
            raise InvalidParameterError(f"the drive has {d.size} samples, the signal {x.size}; they must be sampled "
                                        "together")
        if not np.ptp(d) > 0:
            raise InvalidSignalError("the drive channel is constant: it has no tone to take the sweep's phase from")
        theta_all, f_all = _drive_phase(d, fs)
        source, law_used = "drive", None
        edge = int(min(x.size // 4, 2 * fs / max(np.median(np.abs(f_all)), 1e-9)))  # the analytic signal's ends
        inner = f_all[edge: x.size - edge] if x.size - 2 * edge > 8 else f_all
        lo_f, hi_f = float(np.percentile(inner, 1)), float(np.percentile(inner, 99))
        if not (lo_f > 0 and hi_f < fs / 2):
            raise InvalidSignalError("the drive channel has no tone below Nyquist to take the sweep's phase from")
        t0 = None
    else:
        if law not in LAWS:
            raise InvalidParameterError(f"law={law!r} is not known; use 'log' or 'linear'")
        if f_start is None or f_end is None or rate is None:
            raise InvalidParameterError("give the sweep law (f_start, f_end and rate) or a drive channel")
        f_start = _validate.positive_float(f_start, "f_start", "Hz")
        f_end = _validate.positive_float(f_end, "f_end", "Hz")
        rate = _validate.positive_float(rate, "rate", "octaves/min" if law == "log" else "Hz/s")
        if f_start == f_end:
            raise InvalidParameterError(f"f_start = f_end = {f_start:g} Hz is a dwell, not a sweep (use estimate)")
        if max(f_start, f_end) * harmonics >= fs / 2:
            warnings.append(Diagnostic(WarningCode.HARMONIC_ABOVE_NYQUIST,
                                       f"harmonic {harmonics} of {max(f_start, f_end):g} Hz is at or above Nyquist "
                                       f"({fs / 2:g} Hz): points where it is are estimated with fewer harmonics"))
        t0 = _find_start(x, fs, f_start, f_end, rate, law, periods) if start_time is None else float(start_time)
        if not math.isfinite(t0):
            raise InvalidParameterError(f"start_time={start_time!r} must be finite")
        theta_all = f_all = None  # the law's phase is computed window by window
        source, law_used = "law", law
        lo_f, hi_f = sorted((f_start, f_end))
        end_of_sweep = sweep_end = t0 + sweep_duration(f_start, f_end, rate, law)
        if t0 < -1.0 / fs or end_of_sweep > x.size / fs + 1.0 / fs:
            warnings.append(Diagnostic(
                WarningCode.SWEEP_OUTSIDE_RECORD,
                f"the sweep law ({t0:.4g} s to {end_of_sweep:.4g} s) leaves the record (0 to {x.size / fs:.4g} s): "
                "only the part inside it is analysed"))
    # The output frequencies.
    if step is not None:
        step = _validate.positive_float(step, "step", "Hz")
        targets = np.arange(lo_f, hi_f + 1e-9 * hi_f, step)
    else:
        count = DEFAULT_POINTS if points is None else _validate.integer(points, "points", minimum=1, maximum=100_000)
        if law_used == "linear":
            targets = np.linspace(lo_f, hi_f, count)
        else:
            targets = np.geomspace(lo_f, hi_f, count)
    # Where the sweep passes each target (its frequency is monotonic in time along the record).
    if source == "drive":
        assert f_all is not None  # the drive's, found above
        f_smooth = f_all.copy()  # the analytic signal's ends are not the drive's frequency
        if x.size > 2 * edge + 8:
            f_smooth[:edge], f_smooth[x.size - edge:] = f_all[edge], f_all[x.size - edge - 1]
        rising = f_smooth[-1] >= f_smooth[0]
        f_track = np.maximum.accumulate(f_smooth) if rising else np.maximum.accumulate(-f_smooth)
        centres = [int(np.searchsorted(f_track, f if rising else -f)) for f in targets]
    else:
        assert f_start is not None and f_end is not None and rate is not None and t0 is not None  # the law's
        times = _law_time(targets, f_start=f_start, rate=rate, law=law, start_time=t0)
        centres = [int(round(t * fs)) for t in times]
    out = []
    skipped = 0
    for f, k in zip(targets, centres):
        if not 0 <= k < x.size:
            skipped += 1
            continue
        half = int(round(0.5 * periods / f * fs))
        a, b = k - half, k + half + 1
        if a < 0 or b > x.size or (b - a) < 2 * (6 * harmonics + 3):
            skipped += 1
            continue
        if source == "law" and t0 is not None and (a < t0 * fs - 0.5 or b > sweep_end * fs + 0.5):
            skipped += 1  # the window would reach over the sweep's start or end, where its rate jumps
            continue
        if source == "drive":
            assert theta_all is not None
            u = (np.arange(a, b) - k) / (b - a)
            theta = _fit_drive_phase(d[a:b], theta_all[a:b], u)
            f_k = float((theta[k - a + 1] - theta[k - a - 1]) * fs / (4.0 * math.pi))
        else:
            assert f_start is not None and f_end is not None and rate is not None and t0 is not None
            theta, f_here = sweep_phase(np.arange(a, b) / fs, f_start=f_start, f_end=f_end, rate=rate, law=law,
                                        start_time=t0)
            f_k = float(f_here[k - a])
        n_here = harmonics
        while n_here > 1 and n_here * f_k >= 0.98 * fs / 2:
            n_here -= 1
        tau = (np.arange(a, b) - k) / fs
        weights, rest, cov = _fit_window(x[a:b], theta, tau, n_here, covariance=True)
        amp_u, phase_u, _, thd_u = propagate(cov, weights, n_here)
        amps = np.hypot(weights[0::2], weights[1::2])
        phases = np.arctan2(weights[1::2], weights[0::2])
        amps_full, phases_full = np.full(harmonics, np.nan), np.full(harmonics, np.nan)
        amps_full[:n_here], phases_full[:n_here] = amps, phases
        amp_u_full, phase_u_full = np.full(harmonics, np.nan), np.full(harmonics, np.nan)
        amp_u_full[:n_here], phase_u_full[:n_here] = amp_u, phase_u
        thd = float(np.sqrt(np.sum(amps[1:] ** 2)) / amps[0]) if amps[0] > 0 else math.nan
        distortion = rest / (amps[0] / math.sqrt(2.0)) if amps[0] > 0 else math.nan
        gain = lag = None
        if source == "drive":
            wd, _ = _fit_window(d[a:b], theta, tau, 1)
            ad = math.hypot(wd[0], wd[1])
            gain = float(amps[0] / ad) if ad > 0 else math.nan
            lag = float(math.remainder(phases[0] - math.atan2(wd[1], wd[0]), 2.0 * math.pi))
        out.append(SweepPoint(time=k / fs, f0=f_k, start=a / fs, end=b / fs, amplitudes=amps_full,
                              phases=phases_full, thd=thd, distortion=float(distortion), gain=gain, phase_lag=lag,
                              amplitude_u=amp_u_full, phase_u=phase_u_full, thd_u=thd_u))
    if skipped:
        warnings.append(Diagnostic(
            WarningCode.POINTS_LEFT_OUT,
            f"{skipped} of {len(targets)} points left out: their {periods:g}-period window does not fit in the record "
            "or in the sweep (or the sweep does not reach them)"))
    if not out:
        raise InvalidSignalError(f"no point of the sweep has a whole {periods:g}-period window inside the record; use "
                                 "fewer periods or a longer record")
    return SweepResult(points=tuple(out), fs=fs, harmonics=harmonics, source=source, law=law_used,
                       f_start=f_start, f_end=f_end, rate=rate, start_time=t0, periods=periods,
                       unit=record.unit if record is not None else None,
                       file=record.source if record is not None else None,
                       channel=record.name if record is not None else None, drive_channel=drive_channel,
                       warnings=tuple(warnings))


def _measured_at(p: SweepPoint, unit: str | None, drive: bool) -> Measured:
    """What the checks read from one sweep point (its phase is ``phase_lag``, against the drive)."""
    a1 = float(p.amplitudes[0])
    missing = "" if a1 > 0 and math.isfinite(p.thd) else f"A1 = {a1:.3g} at this point"
    phase = p.phase_lag if drive and p.phase_lag is not None and math.isfinite(p.phase_lag) else None
    return Measured(tuple(float(a) for a in p.amplitudes), float(p.thd), missing, phase,
                    "" if phase is not None else "no drive phase at this point", unit or "")


@register_evaluation(SweepResult)
def _judge_sweep(result: SweepResult, spec: Spec) -> Verdict:
    """The verdict of ``spec`` on a sweep: a part per point, failed when any point fails."""
    if spec.needs_reference and result.source != "drive":
        raise InvalidParameterError("a phase check on a sweep needs its phase from a drive channel (--drive CH, "
                                    "drive= in Python): the phase checked is phase_lag, against the drive")
    spec.require(harmonics=result.harmonics, reference=True)
    return Verdict(parts=tuple(Verdict(checks_of(_measured_at(p, result.unit, result.source == "drive"), spec),
                                       label=f"point {i} ({p.f0:.6g} Hz)")
                               for i, p in enumerate(result.points, start=1)))
