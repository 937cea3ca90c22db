"""Closed-loop harmonic cancellation on the simulated table, judged on the whole waveform.

Inside the control loop, at the control rate, a normalised-LMS harmonic analyser (the
adaptive Fourier analyser; O(N) per sample) estimates the phasor of every harmonic of the
measured acceleration below Nyquist. The acceleration command given to the
three-variable controller is synthesised from drive phasors D_n; after the fade-in and a
settling time, each is adapted once per sample,

    D_n <- D_n + (mu / N_p) (T_n - R_n) / H_n,

towards T_1 = the commanded fundamental (its amplitude and phase on the command's clock)
and T_n = 0 for n >= 2. H_n is the model of the table's response at n f0: the linear closed
loop of controller and plant (``plant.closed_loop_response``), computed before the test.
With the true response H the error of each harmonic shrinks by |1 - mu H / H_n| per
fundamental period. Every harmonic up to the loop's -3 dB bandwidth is driven (the loop can
follow it there); above it a warning says what is left alone.

What is reported is measured on the whole waveform of the last second, as a DAQ would
(least squares over every harmonic below Nyquist, and the RMS): the total distortion (all
harmonics and noise), THD over the driven harmonics, peak and crest factor, the fundamental
on the command's clock; "before" is an uncancelled run of the same command and seed over
the same window, in steady state. ``docs/cancellation.md`` has the details and the results.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _validate
from ._kernels.layout import CANCELLER, CancellerState, Status, record
from .diagnostics import Diagnostic, WarningCode, as_json
from .distortion import WINDOW, Waveform
from .errors import InvalidParameterError
from .estimation import estimate
from .fitting import waveform
from .harmonics import weights_to_amplitude_phase
from .plant import ControllerParameters, Nonlinearities, PlantParameters, Sine, simulate
from .plant.controller import closed_loop_response
from .plant.loop import MAX_PERIODS
from .plant.simulation import check_sine, session
from .tracking import forgetting_factor

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["cancel", "CancellationResult", "Waveform", "drive_limit", "waveform", "MU_MAX"]

# Drives beyond this multiple of the command mean the canceller is not converging.
RUNAWAY = 5.0
# Adaptation gains above this are refused: |1 - mu| < 1 needs mu < 2 for a perfect
# model, and the estimator's lag of about a period halves the usable range.
MU_MAX = 1.0
# The in-loop analyser follows every harmonic below Nyquist (so none leaks into the driven ones), at most
# MAX_TRACKED (its cost grows linearly: 500 is every harmonic of 1 Hz at 1 kHz).
MAX_TRACKED = 500
# The drive and response phasors are kept at this rate [Hz] (they change over periods, not samples).
HISTORY_RATE = 200.0
# The settling time is measured on total distortion over windows of this length every STEP.
STEP = 0.1  # (WINDOW, one second, is distortion.WINDOW)


@functools.lru_cache(maxsize=32)  # every cancel() asks; the parameters are frozen (hashable) dataclasses
def drive_limit(plant: PlantParameters, controller: ControllerParameters) -> float:
    """The highest frequency the canceller drives [Hz].

    The table's own closed loop (the specimen's mode is in the model, so its notch is no limit)
    up to its -3 dB bandwidth, at most 0.45 of the control rate.

    Parameters
    ----------
    plant : PlantParameters
        The table (its specimen is left out).
    controller : ControllerParameters
        Its controller.

    Returns
    -------
    float
        The frequency [Hz].
    """
    top = 0.45 * controller.rate
    f = np.arange(1.0, top, 0.5)
    t = closed_loop_response(f, replace(plant, specimen_mass=0.0), controller, channel="control")
    beyond = np.flatnonzero(np.abs(t) < 1.0 / math.sqrt(2.0))
    return float(f[beyond[0]]) if beyond.size else float(top)


def _finite(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass(frozen=True, eq=False)
class CancellationResult:
    """A cancellation run and the uncancelled run it is judged against.

    Attributes
    ----------
    t, command, drive, acceleration, reference : numpy.ndarray
        Time [s], the sine commanded, the command the canceller gave the controller, the
        measured acceleration of the cancelled run and of the uncancelled one.
    drive_phasors, response_phasors : numpy.ndarray
        (k, 2N) drive and estimated response phasors over time (sine, cosine parts, eq. 9), kept at
        ``HISTORY_RATE`` (200 Hz), at the times ``phasor_t`` [s].
    driven : tuple of bool
        Which of harmonics 1..N were driven (those up to ``limit``).
    limit : float
        The highest frequency driven [Hz] (the loop's -3 dB bandwidth, or as given).
    before, after : Waveform
        The last second of the uncancelled and of the cancelled run.
    settling_time : float or None
        Simulated time [s] from which the total distortion, over one-second windows every
        0.1 s, stays below ``target`` to the end (None if it never does).
    phasor_t : numpy.ndarray
        Times [s] of the phasor history.
    f0 : float
        The command's frequency [Hz].
    amplitude : float
        The command's amplitude [m/s^2].
    fs : float
        The control rate [Hz].
    adapt_from : float
        Time [s] from which the drive adapted.
    target : float
        The total distortion the settling time is measured against (fraction).
    distortion_windows : numpy.ndarray
        (k, 2): end time and total distortion of those windows.
    warnings : tuple of Diagnostic
        What the run gave to say.
    """

    t: NDArray[np.float64]
    command: NDArray[np.float64]
    drive: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    reference: NDArray[np.float64]
    drive_phasors: NDArray[np.float64]
    response_phasors: NDArray[np.float64]
    phasor_t: NDArray[np.float64]
    f0: float
    amplitude: float
    fs: float
    driven: tuple[bool, ...]
    limit: float
    adapt_from: float
    target: float
    before: Waveform
    after: Waveform
    settling_time: float | None
    distortion_windows: NDArray[np.float64]
    warnings: tuple[Diagnostic, ...] = field(default=())

    @property
    def harmonics(self) -> int:
        """N, the harmonics the canceller handled (driven or not)."""
        return len(self.driven)

    @property
    def active(self) -> tuple[bool, ...]:
        """The harmonics driven (an older name of ``driven``)."""
        return self.driven

    @property
    def driven_count(self) -> int:
        """Harmonics 1..K driven, K the last one driven."""
        return int(np.flatnonzero(self.driven)[-1]) + 1

    @property
    def thd_before(self) -> float:
        """THD_F over the driven harmonics, uncancelled."""
        return self.before.thd(self.driven_count)

    @property
    def thd_after(self) -> float:
        """THD_F over the driven harmonics, cancelled."""
        return self.after.thd(self.driven_count)

    @property
    def thd_after_driven(self) -> float:
        """THD_F over the driven harmonics, cancelled (the same as ``thd_after``)."""
        return self.thd_after

    @property
    def total_distortion_before(self) -> float:
        """Total distortion (all harmonics and noise), uncancelled."""
        return self.before.total_distortion

    @property
    def total_distortion_after(self) -> float:
        """Total distortion (all harmonics and noise), cancelled."""
        return self.after.total_distortion

    @property
    def peak_before(self) -> float:
        """Peak of the uncancelled response [m/s^2]."""
        return self.before.peak

    @property
    def peak_after(self) -> float:
        """Peak of the cancelled response [m/s^2]."""
        return self.after.peak

    @property
    def crest_factor_before(self) -> float:
        """Crest factor of the uncancelled response."""
        return self.before.crest_factor

    @property
    def crest_factor_after(self) -> float:
        """Crest factor of the cancelled response."""
        return self.after.crest_factor

    @property
    def harmonics_before(self) -> NDArray[np.float64]:
        """A1..AN of the uncancelled response."""
        return self.before.amplitudes[: self.harmonics]

    @property
    def harmonics_after(self) -> NDArray[np.float64]:
        """A1..AN of the cancelled response."""
        return self.after.amplitudes[: self.harmonics]

    @property
    def fundamental_amplitude_error(self) -> float:
        """Relative error of the cancelled response's fundamental."""
        return float(self.after.amplitudes[0] / self.amplitude - 1.0)

    @property
    def fundamental_phase_error(self) -> float:
        """Phase error [rad] of the cancelled response's fundamental on the command's clock."""
        return self.after.phase

    @property
    def response_amplitudes(self) -> NDArray[np.float64]:
        """(n, N) estimated response amplitudes over time."""
        return weights_to_amplitude_phase(self.response_phasors)[0]

    def to_dict(self) -> dict[str, Any]:
        """The figures of the run as plain values (JSON; non-finite values as None).

        Returns
        -------
        dict
            The command, what was driven, before and after, settling, fundamental errors, warnings.
        """
        return {
            "f0": self.f0,
            "amplitude": self.amplitude,
            "limit": self.limit,
            "driven": [bool(a) for a in self.driven],
            "total_distortion_before": _finite(self.total_distortion_before),
            "total_distortion_after": _finite(self.total_distortion_after),
            "thd_before": _finite(self.thd_before),
            "thd_after": _finite(self.thd_after),
            "thd_after_driven": _finite(self.thd_after),
            "peak_before": self.before.peak,
            "peak_after": self.after.peak,
            "crest_factor_before": _finite(self.before.crest_factor),
            "crest_factor_after": _finite(self.after.crest_factor),
            "settling_time": _finite(self.settling_time),
            "fundamental_amplitude_error": _finite(self.fundamental_amplitude_error),
            "fundamental_phase_error": _finite(self.fundamental_phase_error),
            "harmonics_before": self.harmonics_before.tolist(),
            "harmonics_after": self.harmonics_after.tolist(),
            "warnings": as_json(self.warnings),
        }

    def __repr__(self) -> str:
        settled = "never settles" if self.settling_time is None else f"settles in {self.settling_time:.3g} s"
        return (f"CancellationResult: {self.amplitude:g} m/s^2 at {self.f0:g} Hz, total distortion "
                f"{100 * self.total_distortion_before:.3g} % -> {100 * self.total_distortion_after:.3g} %, {settled}, "
                f"{len(self.warnings)} warning(s)")

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write ``time [s], command, drive, acceleration [m/s^2]`` of the cancelled run.

        Parameters
        ----------
        path : str or path-like
            The file (its folder is made if missing).
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(path, np.column_stack([self.t, self.command, self.drive, self.acceleration]), delimiter=",",
                   header="time [s],command [m/s^2],drive [m/s^2],acceleration [m/s^2]", comments="", fmt="%.17g")

    def plot(self, *, path: str | os.PathLike[str] | None = None) -> Figure:
        """The cancelled and uncancelled responses and their spectra.

        Parameters
        ----------
        path : str or path-like, optional
            Where to save the figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from . import plotting

        return plotting.cancellation_figure(self, path=path)


def identify(command: Sine, *, plant: PlantParameters | None = None, controller: ControllerParameters | None = None,
             nonlinearities: Nonlinearities | None = None, harmonics: int = 6, probe: float = 0.1,
             seed: int | None = None, duration: float = 2.0) -> NDArray[np.complex128]:
    """The table's response H_n at n f0 (n = 1..N) from a short sweep before the test.

    One run with the command alone, then one per harmonic with a small probe
    ``probe`` sin(n w t) [m/s^2] added: H_n is the change of the response's n-th phasor
    over the probe's, so the table's own distortion at n w cancels out and what is
    measured is its gain around the operating point (the describing function), with
    the nonlinearities in. H_1 is the response's fundamental over the command's.

    Parameters
    ----------
    command : plant.Sine
        The test's command.
    plant, controller, nonlinearities : optional
        The table (defaults as :func:`~shaketable.plant.simulate`).
    harmonics : int
        N.
    probe : float
        The probe's amplitude [m/s^2].
    seed : int or None
        Seed of the measurement noise.
    duration : float
        Each run's length [s] (more than the fade-in plus 1 s).

    Returns
    -------
    numpy.ndarray
        (N,) complex H_1..H_N (NaN at and above Nyquist).

    Raises
    ------
    InvalidParameterError
        For a probe or duration out of range.
    """
    probe = _validate.positive_float(probe, "probe", "m/s^2")
    duration = _validate.positive_float(duration, "duration", "s")
    if duration < command.ramp + 1.0:
        raise InvalidParameterError(f"duration={duration:g} s must exceed the fade-in plus 1 s of measurement")

    def phasors(extra: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> tuple[NDArray[np.complex128], float]:
        r = simulate(lambda t: command(t) + extra(t), duration, plant=plant, controller=controller,
                     nonlinearities=nonlinearities, seed=seed)
        start = int(round((command.ramp + 0.5) * r.fs))
        w = estimate(r.acceleration[start:], r.fs, f0=command.frequency, harmonics=harmonics, method="ls").weights
        shift = np.exp(-1j * 2.0 * math.pi * command.frequency * np.arange(1, harmonics + 1) * start / r.fs)
        return (w[0::2] + 1j * w[1::2]) * shift, r.fs  # on the command's clock

    base, fs = phasors(lambda t: 0.0 * t)
    response = np.empty(harmonics, dtype=complex)
    response[0] = base[0] / command.amplitude
    w0 = 2.0 * math.pi * command.frequency
    for n in range(2, harmonics + 1):
        if n * command.frequency >= fs / 2:
            response[n - 1] = np.nan
            continue

        def extra(t: NDArray[np.float64], n: int = n) -> NDArray[np.float64]:
            return probe * np.sin(n * w0 * np.asarray(t, dtype=np.float64))

        probed, _ = phasors(extra)
        response[n - 1] = (probed[n - 1] - base[n - 1]) / probe
    return response


def _check(command: Sine, duration: float, mu: float, forgetting: float, model_gain: float,
           model_phase: float, settle: float, target: float, limit: float | None,
           rate: float) -> tuple[float, float, float, float, float, float, float, float | None]:
    if not isinstance(command, Sine):
        raise InvalidParameterError(f"command={command!r} must be a plant.Sine (the canceller drives a sine test)")
    duration = _validate.positive_float(duration, "duration", "s")
    mu = _validate.positive_float(mu, "mu")
    if mu > MU_MAX:
        raise InvalidParameterError(
            f"mu={mu} is outside the stable range of the adaptation; it must be in (0, {MU_MAX}]")
    forgetting = forgetting_factor(forgetting)
    if forgetting < 0.9:
        raise InvalidParameterError(
            f"forgetting={forgetting} is out of range for the in-loop tracker; it must be in [0.9, 1] "
            "(shorter memories make the estimates too noisy to adapt on)"
        )
    model_gain = _validate.positive_float(model_gain, "model_gain")
    model_phase = float(model_phase)
    if not math.isfinite(model_phase):
        raise InvalidParameterError(f"model_phase={model_phase} must be finite")
    settle = float(settle)
    if not math.isfinite(settle) or settle < 0:
        raise InvalidParameterError(f"settle={settle} s must be finite and >= 0")
    target = _validate.positive_float(target, "target")
    if limit is not None:
        limit = _validate.positive_float(limit, "limit", "Hz")
        if limit >= rate / 2:
            raise InvalidParameterError(f"limit={limit:g} Hz is at or above the controller's Nyquist "
                                        f"({rate / 2:g} Hz); "
                                        "harmonics there cannot be driven")
    return duration, mu, forgetting, model_gain, model_phase, settle, target, limit


def cancel(command: Sine, duration: float, *, plant: PlantParameters | None = None,
           controller: ControllerParameters | None = None, nonlinearities: Nonlinearities | None = None,
           harmonics: int | None = None, limit: float | None = None, mu: float = 0.7, forgetting: float = 0.99,
           model: str = "linear", model_gain: float = 1.0, model_phase: float = 0.0, settle: float = 0.5,
           target: float = 0.03, seed: int | None = None, allow_out_of_range: bool = False) -> CancellationResult:
    """Run the simulated table with the harmonic canceller for ``duration`` seconds.

    Parameters
    ----------
    command : plant.Sine
        The acceleration command a sin(2 pi f0 t); it is faded in over ``command.ramp``.
    duration : float
        Simulated time [s]: the fade-in, ``settle``, and at least 1 s of measurement.
    plant, controller, nonlinearities : optional
        The table (defaults as :func:`~shaketable.plant.simulate`).
    harmonics : int, optional
        The highest harmonic the canceller may drive; default every harmonic up to ``limit``.
    limit : float, optional
        The highest frequency driven [Hz]; default the loop's -3 dB bandwidth
        (:func:`drive_limit`). Must be below the controller's Nyquist frequency.
    mu : float
        Adaptation gain per fundamental period, in (0, 1].
    forgetting : float
        Memory of the in-loop harmonic analyser, as a forgetting factor: 1 / (1 - forgetting)
        samples, at least one fundamental period.
    model : {"linear", "sweep"}
        The canceller's model H_n of the table: the linear closed loop of controller and
        plant (default), or a short sweep before the test (:func:`identify`).
    model_gain, model_phase : float
        Deliberate error of the canceller's model of the table (gain factor, phase [rad]),
        for robustness studies; 1 and 0 use the model as it is.
    settle : float
        Seconds after the fade-in before adaptation starts.
    target : float
        The total distortion the settling time is measured against (fraction, default 3 %).
    seed : int or None
        Seed of the measurement noise (the same for both runs).
    allow_out_of_range : bool
        Permit a command above the table's range and nonlinearities outside their documented ranges.

    Returns
    -------
    CancellationResult
        The cancelled run, the uncancelled one, and the figures that judge them.

    Raises
    ------
    InvalidParameterError
        For a command, duration or setting out of range, and when the run diverges.
    """
    loop, warnings = session(plant, controller, nonlinearities, allow_out_of_range=allow_out_of_range)
    plant, controller, nonlinearities = loop.plant, loop.controller, loop.nonlinearities
    rate = loop.rate
    duration, mu, forgetting, model_gain, model_phase, settle, target, limit = _check(
        command, duration, mu, forgetting, model_gain, model_phase, settle, target, limit, rate)
    f0 = command.frequency
    warnings = check_sine(command, plant, rate, allow_out_of_range=allow_out_of_range) + warnings
    n = int(round(duration * rate))
    adapt_from = int(round((command.ramp + settle) * rate))
    if adapt_from + int(rate) > n:
        raise InvalidParameterError(
            f"duration={duration:g} s leaves no time to adapt: it needs more than the fade-in, {settle:g} s of "
            f"settling and 1 s of measurement ({command.ramp + settle + 1:g} s)"
        )
    if n > MAX_PERIODS:
        raise InvalidParameterError(f"duration={duration:.3g} s is {n:.3g} control periods; at most {MAX_PERIODS:.0e}")
    top = limit if limit is not None else drive_limit(plant, controller)
    below_nyquist = int((rate / 2 - 1e-9) // f0)
    reach = max(1, int(math.floor(top / f0 + 1e-9)))  # harmonics up to the limit
    if harmonics is None:
        nh = max(1, min(reach, below_nyquist, MAX_TRACKED))
    else:
        nh = _validate.integer(harmonics, "harmonics", minimum=1, maximum=MAX_TRACKED)
    active = np.array([1.0 if (k == 0 or ((k + 1) * f0 <= top and (k + 1) * f0 < rate / 2)) else 0.0
                       for k in range(nh)])
    left = [k + 1 for k in range(1, nh) if not active[k]]
    if left:
        warnings.append(Diagnostic(
            WarningCode.HARMONIC_OUT_OF_BAND,
            f"harmonic(s) {', '.join(map(str, left))} lie above {top:g} Hz, the loop's -3 dB bandwidth (or the limit "
            "given): left alone"))
    if reach < below_nyquist and harmonics is None:
        warnings.append(Diagnostic(
            WarningCode.HARMONIC_OUT_OF_BAND,
            f"harmonics above the {reach}th ({top:g} Hz, the loop's -3 dB bandwidth) are not driven: the loop cannot "
            "follow them"))
    nt = max(nh, min(below_nyquist, MAX_TRACKED))  # the analyser follows every harmonic below Nyquist
    orders = np.arange(1, nh + 1)
    if model == "sweep":
        response = identify(command, plant=plant, controller=controller, nonlinearities=nonlinearities,
                            harmonics=nh, seed=seed)
        linear = closed_loop_response(np.minimum(orders * f0, rate / 2 * 0.999), plant, controller)
        trusted = np.isfinite(response) & (np.abs(response) > 0.2 * np.abs(linear))
        if not trusted.all():
            warnings.append(Diagnostic(
                WarningCode.MODEL_IMPLAUSIBLE,
                "the sweep measured implausible gains at harmonic(s) "
                f"{', '.join(str(k + 1) for k in np.flatnonzero(~trusted))}; the linear model is used there"))
        response = np.where(trusted, response, linear)
    elif model == "linear":
        response = closed_loop_response(np.minimum(orders * f0, rate / 2 * 0.999), plant, controller)
    else:
        raise InvalidParameterError(f"model={model!r} is not known; use 'sweep' or 'linear'")
    inverse = 1.0 / (response * model_gain * np.exp(1j * model_phase))
    target_phasors = np.zeros(2 * nh)
    target_phasors[0] = command.amplitude  # the fundamental's phasor on the command's clock: amplitude, phase 0
    drive = target_phasors.copy()
    m = 2 * nt + 1
    every = max(1, int(round(rate / HISTORY_RATE)))
    # The analyser's memory: 1 / (1 - forgetting) samples, at least one period (its step is at most 1).
    step = min(1.0, (nt + 1.0) * (1.0 - forgetting)) if forgetting < 1.0 else 1.0 / (nt + 1.0)
    cfg = record(CANCELLER, ratio=f0 / rate, rate=rate, driven=nh, tracked=nt, ramp=int(round(command.ramp * rate)),
                 adapt_from=adapt_from, step=step, gain=mu * f0 / rate, every=every)
    kept = (n + every - 1) // every
    drive_hist, response_hist = np.zeros((kept, 2 * nh)), np.zeros((kept, 2 * nh))
    state = CancellerState(config=cfg, weights=np.zeros(m), row=np.zeros(m), drive=drive, target=target_phasors,
                           gain_re=np.ascontiguousarray(inverse.real), gain_im=np.ascontiguousarray(inverse.imag),
                           active=active, drive_history=drive_hist, response_history=response_hist)
    noise = np.zeros(n)
    if nonlinearities.noise_rms > 0:
        noise = np.random.default_rng(_validate.seed_value(seed)).normal(0.0, nonlinearities.noise_rms, n)
    # The uncancelled reference run (same command, table and seed) on the other core while the canceller runs:
    # the compiled loop releases the GIL.
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending = pool.submit(simulate, command, duration, plant=plant, controller=controller,
                              nonlinearities=nonlinearities, seed=seed, allow_out_of_range=allow_out_of_range)
        run = loop.run(n, state, noise=noise)
        reference = pending.result()
    if Status.DIVERGED in run.status:
        raise InvalidParameterError(
            f"the cancellation diverged at t={run.diverged_at / rate:.4g} s (the state is no longer finite): lower mu "
            "or check the model of the table"
        )
    warnings += list(run.warnings(loop))
    if np.abs(drive_hist).max() > RUNAWAY * command.amplitude:
        warnings.append(Diagnostic(
            WarningCode.RUNAWAY,
            f"the canceller ran away: its drive reached {np.abs(drive_hist).max():.3g} m/s^2 for a "
            f"{command.amplitude:g} "
            "m/s^2 command; the table cannot follow it here; the result is not a cancellation"))
    acc = run.samples["acceleration"]
    window = duration - WINDOW  # the last second, of both runs
    before = waveform(reference.acceleration, rate, f0, window)
    after = waveform(acc, rate, f0, window)
    if after.total_distortion > before.total_distortion:
        warnings.append(Diagnostic(WarningCode.NOT_CANCELLED, "the total distortion after is higher than before: the "
                                   "cancellation did not converge"))
    windows = _distortion_windows(acc, rate, f0)
    above = np.flatnonzero(~(windows[:, 1] <= target))
    if above.size == 0:
        settling = float(windows[0, 0])
    elif above[-1] + 1 < windows.shape[0]:
        settling = float(windows[above[-1] + 1, 0])
    else:
        settling = None
    t = np.arange(n) / rate
    return CancellationResult(
        t=t, command=command(t), drive=run.samples["command"].copy(), acceleration=acc.copy(),
        reference=reference.acceleration.copy(), drive_phasors=drive_hist,
        response_phasors=response_hist, phasor_t=np.arange(kept) * every / rate, f0=f0, amplitude=command.amplitude,
        fs=rate,
        driven=tuple(bool(a) for a in active), limit=float(top), adapt_from=adapt_from / rate, target=target,
        before=before, after=after, settling_time=settling, distortion_windows=windows, warnings=tuple(warnings),
    )


def _distortion_windows(acc: NDArray[np.float64], rate: float, f0: float, window: float = WINDOW,
                        step: float = STEP) -> NDArray[np.float64]:
    """(end time, total distortion) over sliding windows of the response.

    The offset and fundamental by least squares (3 x 3 normal equations from running sums), the rest
    from the RMS of what they leave (every harmonic and the noise).
    """
    w, s = int(round(window * rate)), int(round(step * rate))
    x = np.asarray(acc, dtype=np.float64)
    if x.size < w:
        return np.zeros((0, 2))
    phase = 2.0 * math.pi * f0 * np.arange(x.size) / rate
    cols = np.stack([np.ones_like(x), np.sin(phase), np.cos(phase)])

    def window_sums(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        c = np.concatenate([[0.0], np.cumsum(v)])
        starts = np.arange(0, x.size - w + 1, s)
        return c[starts + w] - c[starts], starts

    gram = np.empty((len(range(0, x.size - w + 1, s)), 3, 3))
    rhs = np.empty((gram.shape[0], 3))
    for i in range(3):
        rhs[:, i], starts = window_sums(cols[i] * x)
        for j in range(i, 3):
            gram[:, i, j] = gram[:, j, i] = window_sums(cols[i] * cols[j])[0]
    xx = window_sums(x * x)[0]
    coef = np.linalg.solve(gram, rhs[..., None])[..., 0]
    residual = np.maximum(xx - np.einsum("ki,ki->k", coef, rhs), 0.0) / w  # |x|^2 - c'H'x at the optimum
    a1 = np.hypot(coef[:, 1], coef[:, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(a1 > 0, np.sqrt(residual) / (a1 / math.sqrt(2.0)), np.inf)
    return np.column_stack([(starts + w) / rate, d])
