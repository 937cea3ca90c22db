"""``simulate``: the table driven by an acceleration command, closed loop by default."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate
from .._kernels.layout import COLUMNS as SIGNALS
from .._kernels.layout import SamplesCommand, Status
from ..diagnostics import Diagnostic, WarningCode, codes
from ..errors import InvalidParameterError
from .calibration import table3_model
from .controller import ControllerParameters
from .loop import MAX_PERIODS, SUBSTEPS, ClosedLoop
from .nonlinearities import Nonlinearities
from .parameters import PlantParameters

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# A command: a Sine, a function of time [s], or samples at the control rate.
Command = Union["Sine", Callable[[NDArray[np.float64]], ArrayLike], ArrayLike]

# The unit of each signal (SI; the spool position and the valve command are fractions of full scale).
UNITS = {"command": "m/s^2", "displacement_reference": "m", "velocity_reference": "m/s",
         "acceleration_reference": "m/s^2", "displacement": "m", "velocity": "m/s", "acceleration": "m/s^2",
         "acceleration_true": "m/s^2", "valve_position": "1", "pressure_1": "Pa", "pressure_2": "Pa",
         "valve_command": "1"}


@dataclass(frozen=True)
class Sine:
    """The command a sin(2 pi f t) [m/s^2], faded in over ``ramp`` seconds, as a table controller starts a sine.

    Attributes
    ----------
    amplitude : float
        a [m/s^2], > 0.
    frequency : float
        f [Hz], > 0.
    ramp : float
        The fade-in [s], >= 0 (0: none).

    The fade-in shapes the *displacement*, d(t) = -(a / w^2) e(t) sin(w t) with e a raised
    cosine from 0 to 1, and the command is its second derivative, a e sin - (a / w^2)(e'' sin +
    2 e' w cos). So the velocity and displacement the controller integrates from it start at
    zero and stay centred: fading in the acceleration itself would leave a velocity offset of
    the order of a / w that walks the table into its end stops (at 2 Hz, 1 m/s^2 a 6 mm drift).
    """

    amplitude: float
    frequency: float
    ramp: float = 0.5

    def __post_init__(self) -> None:
        _validate.positive_float(self.amplitude, "amplitude", "m/s^2")
        _validate.positive_float(self.frequency, "frequency", "Hz")
        if isinstance(self.ramp, bool) or not math.isfinite(self.ramp) or self.ramp < 0:
            raise InvalidParameterError(f"ramp={self.ramp!r} s must be finite and >= 0")

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """The command at the times ``t``.

        Parameters
        ----------
        t : array_like
            Times [s] from the start.

        Returns
        -------
        numpy.ndarray
            The command [m/s^2].
        """
        t = np.asarray(t, dtype=np.float64)
        w = 2.0 * math.pi * self.frequency
        s, c = np.sin(w * t), np.cos(w * t)
        if self.ramp == 0:
            return self.amplitude * s
        r = math.pi / self.ramp
        inside = t < self.ramp
        x = r * np.clip(t, 0.0, self.ramp)
        e = np.where(inside, 0.5 - 0.5 * np.cos(x), 1.0)
        de = np.where(inside, 0.5 * r * np.sin(x), 0.0)
        dde = np.where(inside, 0.5 * r * r * np.cos(x), 0.0)
        return self.amplitude * (e * s - (dde * s + 2.0 * de * w * c) / w**2)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Every signal of a simulation, sampled at ``fs``, SI units.

    ``acceleration`` is what the accelerometer and its A/D give (noise and
    quantisation included); ``acceleration_true`` the table's acceleration itself.

    Attributes
    ----------
    t : numpy.ndarray
        Time [s].
    fs : float
        Sampling rate [Hz] (the control rate).
    command : numpy.ndarray
        The acceleration command [m/s^2] (open loop: the valve command [1]).
    displacement_reference, velocity_reference, acceleration_reference : numpy.ndarray
        The controller's references d_r [m], v_r [m/s], a_r [m/s^2].
    displacement, velocity : numpy.ndarray
        The table's [m], [m/s].
    acceleration : numpy.ndarray
        The recorded acceleration [m/s^2]: anti-alias filtered, noisy, quantised.
    acceleration_true : numpy.ndarray
        The table's own acceleration at the control instants [m/s^2].
    valve_position : numpy.ndarray
        The spool position [fraction of full opening].
    pressure_1, pressure_2 : numpy.ndarray
        The cylinder's chamber pressures [Pa].
    valve_command : numpy.ndarray
        The valve command held by the D/A [fraction of full scale].
    status : Status
        What the run reported (end stops, clipping).
    saturated : bool
        The table saturated (a flag of ``status``, or a command beyond its velocity or displacement).
    warnings : tuple of Diagnostic
        What the run and the command gave to say.
    f0 : float or None
        The frequency of a Sine command [Hz] (None for another command).
    """

    t: NDArray[np.float64]
    fs: float
    command: NDArray[np.float64]
    displacement_reference: NDArray[np.float64]
    velocity_reference: NDArray[np.float64]
    acceleration_reference: NDArray[np.float64]
    displacement: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    acceleration_true: NDArray[np.float64]
    valve_position: NDArray[np.float64]
    pressure_1: NDArray[np.float64]
    pressure_2: NDArray[np.float64]
    valve_command: NDArray[np.float64]
    status: Status
    saturated: bool
    warnings: tuple[Diagnostic, ...] = ()
    f0: float | None = None

    @property
    def signals(self) -> dict[str, NDArray[np.float64]]:
        """Every recorded signal by name, in the order of :data:`SIGNALS`."""
        return {name: self.signal(name) for name in SIGNALS}

    def signal(self, name: str) -> NDArray[np.float64]:
        """One recorded signal by name.

        Parameters
        ----------
        name : str
            One of :data:`SIGNALS`.

        Returns
        -------
        numpy.ndarray
            Its samples, in the unit of :data:`UNITS`.

        Raises
        ------
        InvalidParameterError
            For a name that is not a signal.
        """
        if name not in SIGNALS:
            raise InvalidParameterError(f"{name!r} is not a signal of a simulation; use one of {', '.join(SIGNALS)}")
        value: NDArray[np.float64] = getattr(self, name)
        return value

    @property
    def flags(self) -> dict[str, bool]:
        """The saturation flags by name: stroke, command_clipped, spool_limit, sensor_clipped."""
        return {"stroke": Status.STROKE in self.status, "command_clipped": Status.COMMAND_CLIPPED in self.status,
                "spool_limit": Status.SPOOL_LIMIT in self.status,
                "sensor_clipped": Status.SENSOR_CLIPPED in self.status}

    def __repr__(self) -> str:
        return (f"SimulationResult: {self.t.size} samples at {self.fs:g} Hz ({self.t.size / self.fs:g} s), "
                f"{'saturated, ' if self.saturated else ''}{len(self.warnings)} warning(s); signals "
                f"{', '.join(SIGNALS)}")

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write a CSV with a header of names and units.

        ``time [s]``, ``acceleration [m/s^2]`` and every other signal, so that a reader finds
        each unit (``shaketable estimate`` reports in it).

        Parameters
        ----------
        path : str or path-like
            The file (its folder is made if missing).
        """
        names = ["acceleration"] + [s for s in SIGNALS if s != "acceleration"]
        data = np.column_stack([self.t] + [self.signal(n) for n in names])
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        header = ",".join(["time [s]"] + [f"{n} [{UNITS[n]}]" for n in names])
        np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.17g")

    def plot(self, *, path: str | os.PathLike[str] | None = None) -> Figure:
        """Command and response against time, and the response's spectrum.

        Parameters
        ----------
        path : str or path-like, optional
            Where to save the figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from .. import plotting

        return plotting.simulation_figure(self, path=path, f0=self.f0)


def _command_samples(command: Command, n: int, rate: float) -> NDArray[np.float64]:
    if callable(command):
        values = np.asarray(command(np.arange(n) / rate), dtype=np.float64)
        if values.shape != (n,):
            raise InvalidParameterError(
                f"the command returned shape {values.shape} for {n} times; it must give one value per time")
    else:
        values = np.asarray(command, dtype=np.float64)
        if values.ndim != 1 or values.size < n:
            raise InvalidParameterError(
                f"the command has {values.size} samples; {n} are needed (one per control period for the duration)"
            )
        values = values[:n]
    if not np.isfinite(values).all():
        raise InvalidParameterError("the command holds NaN or Inf")
    return values


# A command beyond this multiple of the table's maximum acceleration (Table 1) is a typo, not a test:
# the simulation would only show the valve saturated.
MAX_OVERDRIVE = 20.0


def check_amplitude(command: Sine, plant: PlantParameters) -> None:
    """Refuse a sine command far beyond the table's maximum acceleration (a typo, not a test).

    Parameters
    ----------
    command : Sine
        The command.
    plant : PlantParameters
        The table (its Table 1 limit).

    Raises
    ------
    InvalidParameterError
        Beyond ``MAX_OVERDRIVE`` times the table's maximum acceleration.
    """
    limit = MAX_OVERDRIVE * plant.max_acceleration
    if command.amplitude > limit:
        raise InvalidParameterError(
            f"amplitude={command.amplitude:g} m/s^2 is out of range; at most {limit:g} m/s^2 "
            f"({MAX_OVERDRIVE:g} times the table's maximum acceleration, Table 1)"
        )


def check_sine(command: Sine, plant: PlantParameters, rate: float, *,
               allow_out_of_range: bool = False) -> list[Diagnostic]:
    """Refuse a sine command the table cannot run; the warnings of one beyond Table 1's limits.

    Parameters
    ----------
    command : Sine
        The command.
    plant : PlantParameters
        The table (its Table 1 limits).
    rate : float
        The control rate [Hz].
    allow_out_of_range : bool
        Permit a frequency above the table's range.

    Returns
    -------
    list of Diagnostic
        Velocity, displacement and acceleration beyond Table 1's limits.

    Raises
    ------
    InvalidParameterError
        At or above Nyquist, far beyond the maximum acceleration, or above the table's range unless allowed.
    """
    if command.frequency >= rate / 2:
        raise InvalidParameterError(
            f"frequency={command.frequency:g} Hz is at or above the controller's Nyquist frequency ({rate / 2:g} Hz)"
        )
    check_amplitude(command, plant)
    if command.frequency > plant.max_frequency and not allow_out_of_range:
        raise InvalidParameterError(
            f"frequency={command.frequency:g} Hz is above the table's range (0..{plant.max_frequency:g} Hz, Table 1); "
            "allow it explicitly (allow_out_of_range=True, --allow-out-of-range)"
        )
    warnings = []
    w = 2.0 * math.pi * command.frequency
    if command.amplitude / w > plant.max_velocity:
        warnings.append(Diagnostic(
            WarningCode.VELOCITY_LIMIT,
            f"the command needs a velocity of {command.amplitude / w:.3g} m/s, above the valve's capacity "
            f"({plant.max_velocity:g} m/s, Table 1)"
        ))
    if command.amplitude / w**2 > plant.stroke / 2:
        warnings.append(Diagnostic(
            WarningCode.DISPLACEMENT_LIMIT,
            f"the command needs a displacement of {1e3 * command.amplitude / w**2:.3g} mm, beyond the stroke "
            f"(+-{1e3 * plant.stroke / 2:g} mm, Table 1)"
        ))
    if command.amplitude > plant.max_acceleration:
        warnings.append(Diagnostic(
            WarningCode.ACCELERATION_LIMIT,
            f"the command's {command.amplitude:g} m/s^2 exceeds the table's maximum acceleration "
            f"({plant.max_acceleration:g} m/s^2, Table 1)"
        ))
    return warnings


def session(plant: PlantParameters | None = None, controller: ControllerParameters | None = None,
            nonlinearities: Nonlinearities | None = None, substeps: int = SUBSTEPS, *,
            allow_out_of_range: bool = False) -> tuple[ClosedLoop, list[Diagnostic]]:
    """The :class:`~shaketable.plant.loop.ClosedLoop` of these parts and its warnings.

    Parameters
    ----------
    plant, controller, nonlinearities : optional
        ``PlantParameters``, ``ControllerParameters`` and ``Nonlinearities``; defaults the documented
        table with the shipped calibration.
    substeps : int
        RK4 steps per control period.
    allow_out_of_range : bool
        Permit nonlinearities outside their documented ranges (with a warning).

    Returns
    -------
    loop : ClosedLoop
        The loop, ready to run.
    warnings : list of Diagnostic
        Nonlinearities out of their ranges (when allowed), an unstable linear loop.

    Raises
    ------
    InvalidParameterError
        For nonlinearities outside their documented ranges unless allowed.
    """
    plant = PlantParameters() if plant is None else plant
    controller = ControllerParameters() if controller is None else controller
    if nonlinearities is None:
        nonlinearities = table3_model()  # the shipped calibration to the paper's Table 3
    loop = ClosedLoop(plant, controller, nonlinearities, substeps)
    warnings: list[Diagnostic] = []
    outside = nonlinearities.out_of_range()
    if outside:
        if not allow_out_of_range:
            raise InvalidParameterError(
                f"the nonlinearities leave their documented ranges: {', '.join(outside)} (docs/plant.md); allow it "
                "explicitly (allow_out_of_range=True, --allow-out-of-range)"
            )
        warnings.append(Diagnostic(WarningCode.OUT_OF_RANGE, "the nonlinearities leave their documented ranges: "
                                   + ", ".join(outside)))
    if loop.unstable is not None:
        warnings.append(Diagnostic(
            WarningCode.UNSTABLE,
            f"the linear closed loop is unstable (largest pole radius {loop.unstable:.3g} >= 1): check the controller "
            "gains"
        ))
    return loop, warnings


def simulate(command: Command, duration: float, *, plant: PlantParameters | None = None,
             controller: ControllerParameters | None = None, nonlinearities: Nonlinearities | None = None,
             fs: float | None = None, seed: int | np.random.Generator | None = None, closed_loop: bool = True,
             allow_out_of_range: bool = False, substeps: int = SUBSTEPS) -> SimulationResult:
    """Simulate the table for ``duration`` seconds.

    Parameters
    ----------
    command : Sine, callable or array
        Acceleration command [m/s^2] (closed loop), as a ``Sine``, a function of time,
        or samples at the control rate. With ``closed_loop=False`` it is the valve
        command itself (normalised, -1..1).
    plant, controller, nonlinearities
        ``PlantParameters``, ``ControllerParameters`` and ``Nonlinearities``; defaults
        are the documented table with the nonlinearities calibrated to Table 3.
    fs : float, optional
        Output sampling [Hz]; must be the control rate (the default).
    duration : float
        Simulated time [s].
    seed : None, int or Generator
        Seed of the measurement noise.
    closed_loop : bool
        Run the controller (default); off, the command drives the valve directly.
    allow_out_of_range : bool
        Permit a sine command above the table's frequency range (Table 1: 50 Hz), and
        nonlinearities outside their documented ranges (with a warning).
    substeps : int
        RK4 steps per control period (default 12: 83 us at 1 kHz).

    Returns
    -------
    SimulationResult
        Every signal, the status and the warnings.

    Raises
    ------
    InvalidParameterError
        For a command, duration, rate or parameters the table cannot run, and when the
        simulation diverges.

    Notes
    -----
    The table starts at rest at its equilibrium (a vertical table holding its weight), and
    a ``Sine`` fades in as the second derivative of a faded displacement, so the table
    starts centred and without a velocity offset.
    """
    loop, warnings = session(plant, controller, nonlinearities, substeps, allow_out_of_range=allow_out_of_range)
    plant, controller, nonlinearities = loop.plant, loop.controller, loop.nonlinearities
    duration = _validate.positive_float(duration, "duration", "s")
    rate = loop.rate
    fs = rate if fs is None else _validate.positive_float(fs, "fs", "Hz")
    if not math.isclose(fs, rate, rel_tol=1e-12):
        raise InvalidParameterError(
            f"fs={fs:g} Hz must equal the control rate ({rate:g} Hz): the signals are sampled by the controller "
            "(set ControllerParameters(rate=...) for another rate; decimating would alias)"
        )
    periods = duration * rate
    if periods < 1 or periods > MAX_PERIODS:
        raise InvalidParameterError(
            f"duration={duration:.3g} s gives {periods:.3g} control periods; 1..{MAX_PERIODS:.0e} are allowed"
        )
    n = int(round(periods))
    if isinstance(command, Sine):
        if closed_loop:
            warnings = check_sine(command, plant, rate, allow_out_of_range=allow_out_of_range) + warnings
        elif command.frequency >= rate / 2:
            raise InvalidParameterError(
                f"frequency={command.frequency:g} Hz is at or above the controller's Nyquist frequency "
                f"({rate / 2:g} Hz)"
            )
    values = _command_samples(command, n, rate)
    noise = np.zeros(n)
    if nonlinearities.noise_rms > 0:
        noise = np.random.default_rng(_validate.seed_value(seed)).normal(0.0, nonlinearities.noise_rms, n)
    if not closed_loop:
        warnings = [w for w in warnings if w.code != WarningCode.UNSTABLE]
    run = loop.run(n, SamplesCommand(samples=values), noise=noise, open_loop=not closed_loop)
    if Status.DIVERGED in run.status:
        raise InvalidParameterError(
            f"the simulation diverged at t={run.diverged_at / rate:.4g} s (the state is no longer finite): the "
            "parameters make the model or its integration unstable (stiff contact, unstable gains, or a step too "
            "coarse)"
        )
    warnings += list(run.warnings(loop))
    clipped = Status.STROKE | Status.COMMAND_CLIPPED | Status.SPOOL_LIMIT | Status.SENSOR_CLIPPED
    signals: dict[str, Any] = {name: run.samples[name].copy() for name in SIGNALS}
    t = np.arange(n) / rate
    saturated = bool(run.status & clipped) or bool(
        codes(warnings) & {WarningCode.VELOCITY_LIMIT, WarningCode.DISPLACEMENT_LIMIT})
    return SimulationResult(t=t, fs=fs, **signals, status=run.status, saturated=saturated,
                            warnings=tuple(warnings), f0=command.frequency if isinstance(command, Sine) else None)
