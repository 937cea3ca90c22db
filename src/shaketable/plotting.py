"""Figures. The only module that imports matplotlib (no pyplot, no global state).

matplotlib is imported inside the functions that draw, so that importing this module stays cheap; the result
types are named for annotations only.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import units
from .errors import InvalidParameterError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure
    from matplotlib.legend import Legend
    from numpy.typing import ArrayLike

    from .cancellation import CancellationResult
    from .harmonics import HarmonicEstimate
    from .plant import SimulationResult
    from .sweeps import SweepResult
    from .tracking import Track
    from .trends import TrendResult

__all__ = ["plot_estimate", "estimate_figure", "save_estimate_figure", "track_figure", "track_panel",
           "single_panel_figure"]

PathLike = str | os.PathLike[str]


def _spectrum(signal: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided peak-amplitude spectrum of the Hann-windowed, offset-removed signal."""
    window = np.hanning(signal.size)
    spectrum = np.fft.rfft((signal - signal.mean()) * window)
    return np.fft.rfftfreq(signal.size, 1.0 / fs), 2.0 * np.abs(spectrum) / window.sum()


def _unit(thing: Any) -> str:
    """`` [unit]`` of an estimate or a track (its final estimate), ``""`` without one."""
    unit = getattr(thing, "unit", None)
    if unit is None and hasattr(thing, "final"):
        unit = thing.final.unit
    return units.label(unit or "")


def _quantity(thing: Any) -> str:
    """An axis label for the record's values: ``acceleration [m/s^2]``, ``signal [V]``, ``signal``."""
    unit = getattr(thing, "unit", None) or (thing.final.unit if hasattr(thing, "final") else "")
    return ("acceleration" if units.is_acceleration(unit) or not unit else "signal") + _unit(thing)


def _thd_text(estimate: HarmonicEstimate) -> str:
    """THD in percent for a title, or why it is undefined."""
    return "undefined (no fundamental)" if estimate.fundamental_missing else f"{100 * estimate.thd:.2f} %"


DPI = 150  # every figure written to a file


def _legend(ax: Axes, **options: Any) -> Legend:
    """A legend beside the axes, outside the data (constrained layout makes room for it)."""
    options.setdefault("fontsize", "small")
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **options)


def _grid(ax: Axes) -> Axes:
    """A light major grid on ``ax``; returns it."""
    ax.grid(True, which="major", alpha=0.35)
    return ax


def _finish(fig: Figure) -> Figure:
    """A grid on every axes of ``fig``; returns it."""
    for ax in fig.axes:
        _grid(ax)
    return fig


def _spectrum_right(estimate: HarmonicEstimate) -> float:
    """The spectrum's axis drawn past the N-th harmonic (at least N f0, and 1.5 f0 beyond it)."""
    return (estimate.harmonics + 1.5) * estimate.f0


def plot_estimate(estimate: HarmonicEstimate, signal: ArrayLike | None = None, *,
                  ax: Axes | None = None) -> Figure | SubFigure:
    """Time-domain plot of the reconstruction (and the record) on ``ax``.

    Without ``ax`` a new figure is made with :func:`estimate_figure`.

    Parameters
    ----------
    estimate : HarmonicEstimate
        The estimate to draw.
    signal : array_like, optional
        The record it was estimated from, drawn behind the reconstruction.
    ax : matplotlib.axes.Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure or matplotlib.figure.SubFigure
        The figure drawn on (``ax``'s, or the new one).
    """
    if ax is None:
        return estimate_figure(estimate, signal)
    t = np.arange(estimate.n_samples) / estimate.fs
    if signal is not None:
        ax.plot(t, np.asarray(signal, dtype=float), color="0.6", lw=1.0, label="record")
    ax.plot(t, estimate.reconstruct(), color="C0", lw=1.2, label="reconstruction (eq. 10)")
    ax.set_xlabel("time from first sample [s]")
    ax.set_ylabel(_quantity(estimate))
    _legend(ax)
    _grid(ax)
    return ax.figure


def estimate_figure(estimate: HarmonicEstimate, signal: ArrayLike | None = None) -> Figure:
    """Figure with the record and reconstruction, each harmonic, and the spectrum.

    Parameters
    ----------
    estimate : HarmonicEstimate
        The estimate to draw.
    signal : array_like, optional
        The record it was estimated from (its first five periods and its spectrum are drawn).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 8.0), constrained_layout=True)
    ax_time, ax_harm, ax_spec = fig.subplots(3, 1)
    # Show at most five periods so the waveform stays readable.
    shown = min(estimate.n_samples, int(np.ceil(5 * estimate.fs / estimate.f0)))
    t = np.arange(shown) / estimate.fs
    if signal is not None:
        signal = np.asarray(signal, dtype=float)
        ax_time.plot(t, signal[:shown], color="0.75", lw=3.0, label="record")
    ax_time.plot(t, estimate.reconstruct(t), color="C0", lw=1.3, label="reconstruction (eq. 10)")
    ax_time.set_title(
        f"{estimate.method}: f0 = {estimate.f0:g} Hz, THD = {_thd_text(estimate)}, "
        f"residual RMS = {estimate.residual_rms:.3g}{_unit(estimate)}"
    )
    ax_time.set_ylabel(_quantity(estimate))
    ax_time.set_xlabel("time from first sample [s]")
    _legend(ax_time)
    for n in estimate.orders:
        ax_harm.plot(t, estimate.reconstruct(t, order=int(n)), lw=1.0, label=f"n = {n}")
    ax_harm.set_ylabel("harmonic (eq. 13)" + _unit(estimate))
    ax_harm.set_xlabel("time from first sample [s]")
    _legend(ax_harm, fontsize="x-small", ncol=1 if estimate.harmonics <= 8 else 2)
    if signal is not None:
        freqs, amps = _spectrum(signal, estimate.fs)
        ax_spec.semilogy(freqs, np.maximum(amps, 1e-12), color="0.55", lw=1.0, label="spectrum (Hann)")
    ax_spec.semilogy(estimate.frequencies, np.maximum(estimate.amplitudes, 1e-12), "o", color="C3",
                     label="estimated A_n")
    ax_spec.set_xlim(0, _spectrum_right(estimate))
    ax_spec.set_xlabel("frequency [Hz]")
    ax_spec.set_ylabel("peak amplitude" + _unit(estimate))
    _legend(ax_spec)
    return _finish(fig)


def save_estimate_figure(estimate: HarmonicEstimate, signal: ArrayLike | None, path: PathLike) -> Path:
    """Write :func:`estimate_figure` to ``path`` (format from the extension).

    Parameters
    ----------
    estimate : HarmonicEstimate
        The estimate to draw.
    signal : array_like or None
        The record it was estimated from.
    path : str or path-like
        The file; its extension names the format (png, pdf, svg, ...).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InvalidParameterError
        The extension names no format matplotlib writes.
    """
    return _save(estimate_figure(estimate, signal), path)


def _save(fig: Figure, path: PathLike) -> Path:
    """Write ``fig`` to ``path``, the format from its extension."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    path = Path(path)
    FigureCanvasAgg(fig)
    fmt = path.suffix.lstrip(".").lower()
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise InvalidParameterError(f"plot file {path}: format {fmt or '(none)'!r} is not one of "
                                    f"{', '.join(sorted(supported))}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def track_panel(ax: Axes, tracks: Sequence[Track], quantity: str, *, given: Iterable[float] | None = None,
                orders: Sequence[int] | None = None) -> Axes:
    """Draw one quantity of one or more tracks against time on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    tracks : sequence of Track
        The tracks (one line style each).
    quantity : str
        ``"amplitudes"``, ``"phases"``, ``"error"``, ``"abs_error"``, ``"tve"`` or ``"harmonics"``.
    given : sequence of float, optional
        Reference values (amplitudes or phases) drawn as dashed lines.
    orders : sequence of int, optional
        The harmonic orders drawn of amplitudes or phases (default all).

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.

    Raises
    ------
    InvalidParameterError
        ``quantity`` is none of the above.
    """
    styles = ["-", "--", ":", "-."]
    for i, tr in enumerate(tracks):
        ls = styles[i % len(styles)]
        label = tr.method
        if quantity in ("amplitudes", "phases"):
            values = tr.amplitudes if quantity == "amplitudes" else tr.phases
            for n in range(values.shape[1]) if orders is None else [o - 1 for o in orders]:
                ax.plot(tr.t, values[:, n], ls, color=f"C{n}", lw=1.1,
                        label=f"{label} n={n + 1}" if len(tracks) > 1 else f"n={n + 1}")
            ax.set_ylabel("amplitude" + _unit(tr) if quantity == "amplitudes" else "phase [rad]")
        elif quantity == "error":
            ax.plot(tr.t, tr.error, ls, lw=0.9, label=label)
            ax.set_ylabel("error e(k) = a(k) - a_hat(k)" + _unit(tr))
        elif quantity == "abs_error":  # the whole transient, down to rounding, on a log axis
            ax.semilogy(tr.t, np.maximum(np.abs(tr.error), 1e-16), ls, lw=0.9, label=label)
            ax.set_ylabel("|e(k)| = |a(k) - a_hat(k)|" + _unit(tr))
        elif quantity == "tve":
            ax.semilogy(tr.t, np.maximum(tr.tve, 1e-16), ls, lw=1.0, label=label)
            ax.axhline(0.01, color="0.5", lw=0.8)
            ax.set_ylabel("total vector error [1]")
        elif quantity == "harmonics":
            for n in range(1, tr.weights.shape[1] // 2 + 1):
                ax.plot(tr.t, tr.harmonic(n), lw=0.9, label=f"n={n}")
            ax.set_ylabel("harmonic (eq. 13)" + _unit(tr))
        else:
            raise InvalidParameterError(f"quantity={quantity!r} is not one of amplitudes, phases, error, abs_error, "
                                        "tve, harmonics")
    if given is not None:
        for n, value in enumerate(given):
            ax.axhline(value, color=f"C{n}", lw=0.7, ls=(0, (2, 3)), alpha=0.8)
    if quantity == "amplitudes":
        # The first samples of a tracker with a weak prior can be wild: scale to the settled half.
        settled = max(float(np.nanmax(tr.amplitudes[tr.t.size // 2 :])) for tr in tracks)
        if np.isfinite(settled) and settled > 0:
            ax.set_ylim(0, 1.6 * settled)
    elif quantity == "phases":
        ax.set_ylim(-np.pi * 1.05, np.pi * 1.05)
    elif quantity in ("error", "harmonics"):
        tail = [tr.error if quantity == "error" else tr.harmonic(1) for tr in tracks]
        level = max(float(np.nanmax(np.abs(x[x.size // 2 :]))) for x in tail)
        if np.isfinite(level) and level > 0:
            ax.set_ylim(-2.0 * level, 2.0 * level)
    ax.set_xlabel("time [s]")
    _legend(ax, fontsize="x-small", ncol=1 if len(ax.get_lines()) <= 12 else 2)
    return _grid(ax)


def track_figure(tracks: Sequence[Track], *, path: PathLike | None = None) -> Figure:
    """Amplitudes, phases, TVE and error of one or more tracks; written to ``path`` if given.

    Parameters
    ----------
    tracks : sequence of Track
        The tracks.
    path : str or path-like, optional
        Also write the figure there (format from the extension).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 10.0), constrained_layout=True)
    axes = fig.subplots(4, 1, sharex=True)
    for ax, quantity in zip(axes, ("amplitudes", "phases", "tve", "error")):
        track_panel(ax, tracks, quantity)
    names = ", ".join(
        f"{tr.method}: {'n/a' if tr.convergence_time is None else f'{tr.convergence_time:.3f} s'}" for tr in tracks
    )
    axes[0].set_title(f"convergence (TVE <= 1 %): {names}")
    _finish(fig)
    if path is not None:
        _save(fig, path)
    return fig


def single_panel_figure(tracks: Sequence[Track], quantity: str, path: PathLike, *, title: str,
                        given: Iterable[float] | None = None) -> Path:
    """One quantity against time, as one of the paper's figures, written to ``path``.

    Parameters
    ----------
    tracks : sequence of Track
        The tracks.
    quantity : str
        As :func:`track_panel`.
    path : str or path-like
        The file (format from the extension).
    title : str
        The figure's title.
    given : sequence of float, optional
        Reference values drawn as dashed lines.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.5), constrained_layout=True)
    ax = fig.subplots()
    track_panel(ax, tracks, quantity, given=given)
    ax.set_title(title)
    return _save(_finish(fig), path)


def _spectrum_top(result: Any, f0: float | None = None, orders: int = 12) -> float:
    """The spectrum drawn to at least ``orders`` harmonics of the command (the whole band without one)."""
    f0 = f0 if f0 is not None else getattr(result, "f0", None)
    return result.fs / 2 if f0 is None else min(result.fs / 2, (orders + 0.5) * f0)


def simulation_figure(result: SimulationResult, *, path: PathLike | None = None, periods: float | None = None,
                      f0: float | None = None) -> Figure:
    """Command and response against time, and the response's spectrum (Figures 9 and 10).

    Parameters
    ----------
    result : SimulationResult
        The simulation.
    path : str or path-like, optional
        Also write the figure there (format from the extension).
    periods : float, optional
        Not used: the whole run is drawn.
    f0 : float, optional
        The command's frequency [Hz]: the spectrum is drawn to its 20th harmonic (default: to Nyquist).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 7.0), constrained_layout=True)
    ax_t, ax_f = fig.subplots(2, 1)
    t = result.t
    ax_t.plot(t, result.command, color="0.6", lw=1.0, label="command")
    ax_t.plot(t, result.acceleration, color="C0", lw=1.0, label="acceleration response")
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("acceleration [m/s^2]")
    _legend(ax_t)
    ax_t.set_title("response in the time domain")
    freqs, amps = _spectrum(np.asarray(result.acceleration), result.fs)
    ax_f.semilogy(freqs, np.maximum(amps, 1e-6), color="C0", lw=1.0)
    ax_f.set_xlim(0, result.fs / 2 if f0 is None else _spectrum_top(result, f0, 20))
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("peak amplitude [m/s^2]")
    ax_f.set_title("response in the frequency domain")
    _finish(fig)
    if path is not None:
        _save(fig, path)
    return fig


def single_axes_time(result: SimulationResult, path: PathLike, *, title: str, periods: float = 5) -> Path:
    """Command and response over the last ``periods`` periods of a simulation (Figure 9), written to ``path``.

    Parameters
    ----------
    result : SimulationResult
        The simulation (a 5 Hz command).
    path : str or path-like
        The file (format from the extension).
    title : str
        The figure's title.
    periods : float
        Periods of 5 Hz drawn (default 5).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.5), constrained_layout=True)
    ax = fig.subplots()
    n = result.t.size
    shown = slice(max(0, n - int(periods * result.fs / 5.0)), n)
    ax.plot(result.t[shown], result.command[shown], color="0.6", lw=1.2, label="excitation (command)")
    ax.plot(result.t[shown], result.acceleration[shown], color="C0", lw=1.0, label="acceleration response")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("acceleration [m/s^2]")
    ax.set_title(title)
    _legend(ax)
    return _save(_finish(fig), path)


def single_axes_spectrum(result: SimulationResult, path: PathLike, *, title: str, f0: float = 5.0,
                         orders: int = 20) -> Path:
    """Amplitude spectrum of a simulated response (Figure 10), written to ``path``.

    It is drawn to ``orders`` harmonics of ``f0`` (the paper cuts it at 40 Hz, which hid the higher harmonics of
    an earlier model).

    Parameters
    ----------
    result : SimulationResult
        The simulation (its last two thirds are analysed).
    path : str or path-like
        The file (format from the extension).
    title : str
        The figure's title.
    f0 : float
        The command's frequency [Hz] (default 5).
    orders : int
        Harmonics of ``f0`` the axis reaches (default 20).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.5), constrained_layout=True)
    ax = fig.subplots()
    start = result.t.size // 3
    freqs, amps = _spectrum(np.asarray(result.acceleration[start:]), result.fs)
    ax.semilogy(freqs, np.maximum(amps, 1e-5), color="C0", lw=1.0)
    ax.set_xlim(0, min(result.fs / 2, (orders + 0.5) * f0))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("peak amplitude [m/s^2]")
    ax.set_title(title)
    return _save(_finish(fig), path)


def sweep_figure(result: SweepResult, *, path: PathLike | None = None) -> Figure:
    """A swept-sine analysis: each harmonic's amplitude, and THD_F and the distortion, against frequency (log).

    Parameters
    ----------
    result : SweepResult
        The swept-sine analysis.
    path : str or path-like, optional
        Also write the figure there (format from the extension).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 7.0), dpi=DPI, constrained_layout=True)
    ax_a, ax_t = fig.subplots(2, 1, sharex=True)
    f = result.f0
    unit = result.unit or "signal units"
    amps = result.amplitudes
    for n in range(result.harmonics):
        ax_a.loglog(f, amps[:, n], lw=1.2 if n == 0 else 1.0, label=f"A{n + 1}")
    ax_a.set_ylabel(f"amplitude [{unit}]")
    ax_a.grid(True, which="both", alpha=0.3)
    _legend(ax_a)
    ax_t.semilogx(f, 100 * result.thd, label="THD_F (eq. 14)")
    ax_t.semilogx(f, 100 * np.array([p.distortion for p in result.points]), ls="--", label="distortion (with noise)")
    ax_t.set_ylabel("distortion [%]")
    ax_t.set_xlabel("fundamental frequency [Hz]")
    ax_t.grid(True, which="both", alpha=0.3)
    _legend(ax_t)
    source = f"{result.law} sweep law" if result.source == "law" else "drive channel"
    ax_a.set_title(f"Swept sine: {len(result.points)} points, phase from the {source}")
    if path is not None:
        _save(fig, path)
    return fig


def plot_trend(result: TrendResult, *, path: PathLike | None = None) -> Figure:
    """THD over time: THD_F and the distortion, each harmonic's amplitude (log) and f0, against time.

    Parameters
    ----------
    result : TrendResult
        The windows' harmonics.
    path : str or path-like, optional
        Also write the figure there (format from the extension).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 8.0), dpi=DPI, constrained_layout=True)
    ax_t, ax_a, ax_f = fig.subplots(3, 1, sharex=True)
    centre = 0.5 * (result.start + result.end)
    span = float(result.end[-1]) if len(result) else 0.0
    scale, label = (3600.0, "h") if span > 7200 else ((60.0, "min") if span > 600 else (1.0, "s"))
    t = centre / scale
    ax_t.plot(t, 100 * result.thd, lw=1.0, label="THD_F (eq. 14)")
    ax_t.plot(t, 100 * result.distortion, lw=0.8, ls="--", label="distortion (with noise)")
    ax_t.set_ylabel("distortion [%]")
    _grid(ax_t)
    _legend(ax_t)
    unit = result.unit or "signal units"
    for n in range(result.harmonics):
        ax_a.semilogy(t, result.amplitudes[:, n], lw=1.0, label=f"A{n + 1}")
    ax_a.set_ylabel(f"amplitude [{unit}]")
    ax_a.grid(True, which="both", alpha=0.3)
    _legend(ax_a, fontsize="x-small")
    ax_f.plot(t, result.f0, lw=1.0, label="f0")
    ax_f.set_ylabel("f0 [Hz]")
    ax_f.set_xlabel(f"time from the first sample [{label}]")
    _grid(ax_f)
    _legend(ax_f)
    ax_t.set_title(f"THD over time: {len(result)} windows of {result.window:g} s every {result.hop:g} s")
    if path is not None:
        _save(fig, path)
    return fig


def cancellation_figure(result: CancellationResult, *, path: PathLike | None = None) -> Figure:
    """Waveform and spectrum before (the uncancelled run) and after cancellation, and the harmonics over time.

    Parameters
    ----------
    result : CancellationResult
        The cancellation run.
    path : str or path-like, optional
        Also write the figure there (format from the extension).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 10.0), constrained_layout=True)
    ax_w, ax_s, ax_h = fig.subplots(3, 1)
    period = int(round(result.fs / result.f0))
    t = np.arange(2 * period) / result.fs
    ax_w.plot(t, result.reference[-2 * period:], color="C3", lw=1.0, label="before (uncancelled run)")
    ax_w.plot(t, result.acceleration[-2 * period:], color="C0", lw=1.2, label="after")
    ax_w.plot(t, result.command[-2 * period:], color="0.5", lw=0.8, ls="--", label="command")
    ax_w.set_xlabel("time within the last two periods [s]")
    ax_w.set_ylabel("acceleration [m/s^2]")
    ax_w.set_title(f"{result.amplitude:g} m/s^2 at {result.f0:g} Hz: total distortion "
                   f"{100 * result.total_distortion_before:.1f} % -> {100 * result.total_distortion_after:.2f} %")
    _legend(ax_w)
    one = int(result.fs)
    for segment, color, name in ((result.reference[-one:], "C3", "before"),
                                 (result.acceleration[-one:], "C0", "after")):
        freqs, amps = _spectrum(np.asarray(segment), result.fs)
        ax_s.semilogy(freqs, np.maximum(amps, 1e-6), color=color, lw=1.0, label=name)
    ax_s.axvline(result.limit, color="0.5", lw=0.8, ls=":")
    ax_s.set_xlim(0, min(result.fs / 2, max(result.limit * 1.3, 12.5 * result.f0)))
    ax_s.set_xlabel("frequency [Hz] (dotted: the highest harmonic driven)")
    ax_s.set_ylabel("peak amplitude [m/s^2]")
    _legend(ax_s)
    amps = result.response_amplitudes
    shown = result.phasor_t >= 0.5 * result.adapt_from  # after the fade-in: the analyser's start-up is not shown
    for n in range(min(amps.shape[1], 10)):
        ax_h.semilogy(result.phasor_t[shown], np.maximum(amps[shown, n], 1e-5), lw=1.0, label=f"A{n + 1}")
    ax_h.axvline(result.adapt_from, color="0.5", lw=0.8)
    ax_h.set_xlabel("time [s]")
    ax_h.set_ylabel("harmonic amplitude [m/s^2] (in-loop estimate)")
    _legend(ax_h, fontsize="x-small", ncol=1)
    _finish(fig)
    if path is not None:
        _save(fig, path)
    return fig


# The names report_figures gives its figures (report --figures DIR writes DIR/NAME.png).
REPORT_FIGURES = ("signal", "spectrum", "amplitudes", "phases", "harmonics", "residual")


def report_figures(estimate: HarmonicEstimate, signal: ArrayLike, tracks: Sequence[Track]) -> dict[str, Figure]:
    """The report's figures: record and reconstruction, spectrum, SA against RLS, harmonics, residual.

    Parameters
    ----------
    estimate : HarmonicEstimate
        The estimate the report shows.
    signal : array_like
        The samples it was estimated from.
    tracks : sequence of Track
        The SA track first, then RLS.

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        Name (:data:`REPORT_FIGURES`) -> figure.
    """
    from matplotlib.figure import Figure

    signal = np.asarray(signal, dtype=float)
    t = np.arange(signal.size) / estimate.fs
    figs = {}

    fig = Figure(figsize=(8.0, 3.6), constrained_layout=True)
    ax = fig.subplots()
    shown = min(signal.size, int(np.ceil(5 * estimate.fs / estimate.f0)))
    ax.plot(t[:shown], signal[:shown], color="0.7", lw=2.5, label="record")
    ax.plot(t[:shown], estimate.reconstruct(t[:shown]), color="C0", lw=1.1, label="reconstruction (eq. 10)")
    ax.set_xlabel("time from first sample [s]")
    ax.set_ylabel(_quantity(estimate))
    ax.set_title("signal and reconstruction (first five periods)")
    _legend(ax)
    figs["signal"] = fig

    fig = Figure(figsize=(8.0, 3.6), constrained_layout=True)
    ax = fig.subplots()
    freqs, amps = _spectrum(signal, estimate.fs)
    ax.semilogy(freqs, np.maximum(amps, 1e-9), color="0.5", lw=1.0, label="spectrum (Hann)")
    ax.semilogy(estimate.frequencies, np.maximum(estimate.amplitudes, 1e-9), "o", color="C3", label="harmonics A_n")
    ax.set_xlim(0, _spectrum_right(estimate))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("peak amplitude" + _unit(estimate))
    ax.set_title("spectrum with the harmonics marked (paper Fig. 10)")
    _legend(ax)
    figs["spectrum"] = fig

    for name, quantity, title in (("amplitudes", "amplitudes", "SA (solid) against RLS (dashed): amplitudes (Fig. 11)"),
                                  ("phases", "phases", "SA (solid) against RLS (dashed): phases (Fig. 12)")):
        fig = Figure(figsize=(8.0, 3.6), constrained_layout=True)
        track_panel(fig.subplots(), tracks, quantity)
        fig.axes[0].set_title(title)
        figs[name] = fig

    fig = Figure(figsize=(8.0, 3.6), constrained_layout=True)
    track_panel(fig.subplots(), tracks[:1], "harmonics")
    fig.axes[0].set_title("each harmonic extracted over time, SA (Fig. 13)")
    figs["harmonics"] = fig

    fig = Figure(figsize=(8.0, 3.0), constrained_layout=True)
    ax = fig.subplots()
    ax.plot(t, signal - estimate.reconstruct(), color="C2", lw=0.8)
    ax.set_xlabel("time from first sample [s]")
    ax.set_ylabel("residual" + _unit(estimate))
    ax.set_title(f"residual a(k) - a_hat(k), RMS {estimate.residual_rms:.3g}{_unit(estimate)}")
    figs["residual"] = fig
    return {name: _finish(fig) for name, fig in figs.items()}


def save_figure(fig: Figure, path: PathLike) -> Path:
    """Write any figure of this module to ``path`` (format from the extension).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or path-like
        The file; its extension names the format.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InvalidParameterError
        The extension names no format matplotlib writes.
    """
    return _save(fig, path)


def batch_figure(table: pd.DataFrame, *, path: PathLike | None = None) -> Figure:
    """THD_F [%] of every ok row of a batch table, one bar per file and channel, in the table's order.

    Parameters
    ----------
    table : pandas.DataFrame
        A batch table (``status``, ``file``, ``channel``, ``thd`` columns).
    path : str or path-like, optional
        Also write the figure there (format from the extension).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    ok = table[table["status"] == "ok"]
    labels = [f"{Path(str(f)).name} [{c}]" if c else Path(str(f)).name for f, c in zip(ok["file"], ok["channel"])]
    fig = Figure(figsize=(9.0, max(2.5, 0.28 * len(labels) + 1.2)), layout="constrained")
    ax = fig.add_subplot()
    ax.barh(np.arange(len(labels)), 100.0 * ok["thd"].to_numpy(dtype=float), color="C0")
    ax.set_yticks(np.arange(len(labels)), labels, fontsize="small")
    ax.invert_yaxis()
    ax.set_xlabel("THD_F (eq. 14) [%]")
    errors = int((table["status"] != "ok").sum())
    ax.set_title(f"{len(ok)} channels ok" + (f", {errors} not ok (see the status column)" if errors else ""))
    _grid(ax).grid(False, axis="y")
    if path is not None:
        _save(fig, path)
    return fig


def thd_map_figure(table: pd.DataFrame) -> Figure:
    """Heat map of THD_F [%] over command frequency x amplitude; saturated points marked, failed ones blank.

    Parameters
    ----------
    table : pandas.DataFrame
        A simulated sweep's table (``f0``, ``amplitude``, ``thd``, ``status``, ``saturated`` columns).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    f0s = np.array(sorted(set(table["f0"])), dtype=float)
    amps = np.array(sorted(set(table["amplitude"])), dtype=float)
    thd = np.full((amps.size, f0s.size), np.nan)
    saturated = np.zeros_like(thd, dtype=bool)
    col = {f: j for j, f in enumerate(f0s)}
    row = {a: i for i, a in enumerate(amps)}
    for f, a, value, status, sat in zip(table["f0"], table["amplitude"], table["thd"], table["status"],
                                        table["saturated"]):
        if status == "ok":
            thd[row[a], col[f]] = 100.0 * value
            saturated[row[a], col[f]] = bool(sat)
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot()
    finite = thd[np.isfinite(thd) & (thd > 0)]
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size and finite.min() < finite.max() else None
    mesh = ax.pcolormesh(f0s, amps, np.ma.masked_invalid(thd), shading="nearest", cmap="viridis", norm=norm)
    fig.colorbar(mesh, ax=ax, label="THD_F (eq. 14) [%]")
    if saturated.any():
        i, j = np.nonzero(saturated)
        ax.plot(f0s[j], amps[i], "x", color="0.2", ms=4, mew=0.8, label="saturated (stroke, valve or sensor)")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize="small")  # below: the colour bar is right
    ax.set_xlabel("command frequency f0 [Hz]")
    ax.set_ylabel("command amplitude [m/s^2]")
    ax.set_title("Simulated acceleration distortion over the operating envelope")
    return fig


def save_thd_map(table: pd.DataFrame, path: PathLike) -> Path:
    """Write :func:`thd_map_figure` to ``path`` (format from the extension).

    Parameters
    ----------
    table : pandas.DataFrame
        As :func:`thd_map_figure`.
    path : str or path-like
        The file; its extension names the format.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return _save(thd_map_figure(table), path)
