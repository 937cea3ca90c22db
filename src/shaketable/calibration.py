"""Fit the nonlinearity parameters so the simulated response has a measured spectrum.

Calibration sits above the simulator and the analysis: it runs :func:`~shaketable.plant.simulate`
and measures what comes out, so the plant (``shaketable.plant``) knows nobody who estimates it.
The calibrated table it writes is read back by ``shaketable.plant.calibration`` (``load``,
``table3_model``).

The default target is the paper's Table 3 (A1..A6 at 4 sin(2 pi 5 t) m/s^2) **and** its
statement that "higher harmonics are less dominant": every harmonic above the Nth below the
dominant one, their RSS below that of A2..AN (so the waveform's total distortion is at most
sqrt 2 THD_F) and a peak below 1.6 times the command. The fit anneals
(``shaketable.optimize.anneal``) over the spool overlaps, the seals' Coulomb and breakaway
friction, Stribeck velocity, presliding displacement and friction asymmetry, the joint's
play and the valve's flow asymmetry, each within its documented range
(``nonlinearities.RANGES``), minimising the fourth powers of the errors in units of their
tolerances (A1: 5 %, A2..AN: 20 %, THD: one percentage point), so that the worst one is driven
down, plus penalties for the bounds. The spectrum is measured by least squares over every
harmonic below Nyquist, as the targets are stated.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate, paper
from .distortion import thd_f
from .errors import InvalidParameterError
from .fitting import waveform
from .optimize import anneal
from .plant import ControllerParameters, Nonlinearities, PlantParameters, Sine, simulate
from .plant.calibration import table3_model
from .plant.controller import closed_loop_poles, closed_loop_response
from .plant.nonlinearities import RANGES

__all__ = ["Calibration", "Spectrum", "calibrate", "misfit", "response_amplitudes", "response_spectrum"]

# (name, low, high) of each fitted parameter: the documented ranges, and for the breakaway its excess
# over the Coulomb level.
FITTED = (
    ("overlap_extend",) + RANGES["overlap_extend"],
    ("overlap_retract",) + RANGES["overlap_retract"],
    ("coulomb_friction",) + RANGES["coulomb_friction"],
    ("stribeck_excess", 0.0, 100.0),  # breakaway minus Coulomb
    ("stribeck_velocity",) + RANGES["stribeck_velocity"],
    ("presliding", 1e-5, 3e-4),
    ("friction_asymmetry",) + RANGES["friction_asymmetry"],
    ("flow_asymmetry",) + RANGES["flow_asymmetry"],
    ("backlash", 0.0, 2e-5),
)
# The specimen's mount, when it is fitted too (fit_specimen=True): the paper does not say what was on its table.
SPECIMEN_FITTED = (("specimen_frequency", 8.0, 40.0), ("specimen_damping", 0.01, 0.2))
# The controller's feedback gains, when they are fitted too (fit_controller=True): the paper gives none. A
# fitted controller must leave the linear closed loop stable and flat (|T| within 15 % over 1-50 Hz).
CONTROLLER_FITTED = (("kdf", 30.0, 200.0), ("kvf", 0.1, 0.6))
FLATNESS = 0.15
TOLERANCE_A1, TOLERANCE_HARMONICS, TOLERANCE_THD = 0.05, 0.20, 0.01
# The paper's statement on higher harmonics, as bounds (with a margin, so the fit lands inside them).
HIGHER_BELOW_DOMINANT = 0.9  # every harmonic above the Nth below this fraction of the dominant target harmonic
TOTAL_OVER_THD = 1.35  # total distortion (all harmonics and noise) over THD_F
PEAK_OVER_COMMAND = 1.5
# Across the envelope (inside Table 1's stroke, velocity and acceleration) the uncancelled fundamental stays
# within 20 % of the command (with a margin: 15 %).
ENVELOPE = ((2.0, 1.0), (10.0, 4.0), (20.0, 4.0), (40.0, 4.0))
ENVELOPE_TOLERANCE = 0.18
MIN_CALIBRATION_FREQUENCY = 2.0  # Hz: two periods in the one-second window
SETTLE = 1.0  # s before the analysed window
WINDOW = 1.0  # s analysed (five periods at 5 Hz)


def _nonlinearities(x: Sequence[float] | NDArray[np.float64], base: Nonlinearities) -> Nonlinearities:
    values = dict(zip([name for name, *_ in FITTED], (float(v) for v in x)))
    excess = values.pop("stribeck_excess")
    return base.with_(stribeck_friction=values["coulomb_friction"] + excess, **values)


@dataclass(frozen=True)
class Spectrum:
    """The simulated response measured as the targets are stated: every harmonic below Nyquist.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        A1..AM, every harmonic below Nyquist.
    total_distortion : float
        All harmonics and noise, from the RMS, over A1's RMS.
    peak : float
        The waveform's peak [m/s^2].
    """

    amplitudes: NDArray[np.float64]
    total_distortion: float
    peak: float

    def thd(self, harmonics: int) -> float:
        """THD_F (eq. 14) over harmonics 2..``harmonics``.

        Parameters
        ----------
        harmonics : int
            The highest harmonic counted.

        Returns
        -------
        float
            THD_F of A1..A_harmonics.
        """
        return thd_f(self.amplitudes[:harmonics])


def response_spectrum(nonlinearities: Nonlinearities | None, *, f0: float = 5.0, amplitude: float = 4.0,
                      plant: PlantParameters | None = None, controller: ControllerParameters | None = None,
                      seed: int | None = 0) -> Spectrum:
    """The spectrum of the simulated acceleration over the settled window (least squares, all harmonics).

    Parameters
    ----------
    nonlinearities : Nonlinearities or None
        The table's nonlinearities (None: the shipped calibration).
    f0 : float
        Frequency of the sine command [Hz].
    amplitude : float
        Its amplitude [m/s^2].
    plant, controller : PlantParameters, ControllerParameters, optional
        The table and its controller (defaults: the documented ones).
    seed : int or None
        Seed of the measurement noise.

    Returns
    -------
    Spectrum
        Amplitudes, total distortion and peak of the last ``WINDOW`` seconds after ``SETTLE``.
    """
    r = simulate(Sine(amplitude, f0), SETTLE + WINDOW, plant=plant, controller=controller,
                 nonlinearities=nonlinearities, seed=seed, allow_out_of_range=True)
    w = waveform(r.acceleration, r.fs, f0, SETTLE, WINDOW)
    return Spectrum(w.amplitudes, w.total_distortion, w.peak)


def response_amplitudes(nonlinearities: Nonlinearities | None, *, f0: float = 5.0, amplitude: float = 4.0,
                        harmonics: int = 6, plant: PlantParameters | None = None,
                        controller: ControllerParameters | None = None, seed: int | None = 0) -> NDArray[np.float64]:
    """A1..AN of the simulated acceleration (least squares over the settled window).

    Parameters
    ----------
    nonlinearities : Nonlinearities or None
        The table's nonlinearities (None: the shipped calibration).
    f0 : float
        Frequency of the sine command [Hz].
    amplitude : float
        Its amplitude [m/s^2].
    harmonics : int
        N, the number of amplitudes returned.
    plant, controller : PlantParameters, ControllerParameters, optional
        The table and its controller (defaults: the documented ones).
    seed : int or None
        Seed of the measurement noise.

    Returns
    -------
    numpy.ndarray
        A1..AN [m/s^2].
    """
    return response_spectrum(nonlinearities, f0=f0, amplitude=amplitude, plant=plant, controller=controller,
                             seed=seed).amplitudes[:harmonics]


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` found.

    Attributes
    ----------
    nonlinearities : Nonlinearities
        The fitted nonlinearities.
    amplitudes : tuple of float
        A1..AN of the fitted response.
    target_amplitudes : tuple of float
        The target A1..AN.
    f0 : float
        Frequency of the calibration's command [Hz].
    amplitude : float
        Its amplitude [m/s^2].
    evaluations : int
        Simulations the search ran.
    higher : tuple of float
        A_{N+1}.. of the fitted response.
    total_distortion : float
        All harmonics and noise of the fitted response, from the RMS, over A1's RMS.
    peak : float
        The fitted response's peak [m/s^2].
    plant : PlantParameters or None
        With ``fit_specimen``: the plant with the fitted specimen.
    controller : ControllerParameters or None
        With ``fit_controller``: the fitted controller.
    """

    nonlinearities: Nonlinearities
    amplitudes: tuple[float, ...]
    target_amplitudes: tuple[float, ...]
    f0: float
    amplitude: float
    evaluations: int
    higher: tuple[float, ...] = ()
    total_distortion: float = math.nan
    peak: float = math.nan
    plant: PlantParameters | None = None
    controller: ControllerParameters | None = None

    @property
    def thd(self) -> float:
        """THD_F (eq. 14) of the fitted A1..AN."""
        return thd_f(self.amplitudes)

    @property
    def target_thd(self) -> float:
        """THD_F (eq. 14) of the target A1..AN."""
        return thd_f(self.target_amplitudes)

    def to_dict(self) -> dict[str, Any]:
        """The calibration as plain values (JSON).

        Returns
        -------
        dict
            Nonlinearities, amplitudes and THD (fitted and target), the higher harmonics' maximum,
            total distortion, peak, the command and the number of evaluations.
        """
        return {
            "nonlinearities": asdict(self.nonlinearities),
            "amplitudes": list(self.amplitudes),
            "thd": self.thd,
            "target_amplitudes": list(self.target_amplitudes),
            "target_thd": self.target_thd,
            "higher_harmonics_max": max(self.higher) if self.higher else None,
            "total_distortion": self.total_distortion,
            "peak": self.peak,
            "f0": self.f0,
            "amplitude": self.amplitude,
            "evaluations": self.evaluations,
        }


def misfit(spectrum: Spectrum, target: ArrayLike, amplitude: float) -> float:
    """The calibration's objective.

    The fourth powers of the scaled errors of A1..AN and THD, and penalties when the higher
    harmonics, the total distortion or the peak leave their bounds.

    Parameters
    ----------
    spectrum : Spectrum
        The simulated response.
    target : array_like
        Target A1..AN.
    amplitude : float
        The command's amplitude [m/s^2] (the peak's bound is relative to it).

    Returns
    -------
    float
        The objective (1e9 where the response is not finite).
    """
    target = np.asarray(target, dtype=np.float64)
    a = spectrum.amplitudes
    if not np.all(np.isfinite(a)) or a.size < target.size:
        return 1e9
    scaled = (a[: target.size] - target) / target / np.r_[TOLERANCE_A1, np.full(target.size - 1, TOLERANCE_HARMONICS)]
    value = float(np.sum(scaled**4)) + ((spectrum.thd(target.size) - thd_f(target)) / TOLERANCE_THD) ** 4
    dominant = float(target[1:].max())
    if a.size > target.size:
        value += 50.0 * max(float(a[target.size:].max()) / (HIGHER_BELOW_DOMINANT * dominant) - 1.0, 0.0)
    ratio = spectrum.total_distortion / max(spectrum.thd(target.size), 1e-12)
    value += 100.0 * max(ratio - TOTAL_OVER_THD, 0.0)
    value += 100.0 * max(spectrum.peak / amplitude - PEAK_OVER_COMMAND, 0.0)
    return value if math.isfinite(value) else 1e9


def calibrate(target: ArrayLike = paper.TABLE3_AMPLITUDES, *, f0: float = paper.TABLE3_F0,
              amplitude: float = paper.TABLE3_EXCITATION_AMPLITUDE, seed: int | None = 0, evaluations: int = 300,
              start: Nonlinearities | None = None, initial_step: float = 0.25,
              progress: Callable[[int, int, float], None] | None = None, plant: PlantParameters | None = None,
              controller: ControllerParameters | None = None,
              envelope: Sequence[tuple[float, float]] = ENVELOPE, fit_specimen: bool = False,
              fit_controller: bool = False) -> Calibration:
    """Anneal the nonlinearities until the response's spectrum matches ``target`` and the bounds.

    Parameters
    ----------
    target : array_like
        Target amplitudes A1..AN [m/s^2] (two or more, all > 0); default Table 3.
    f0 : float
        Frequency of the calibration's sine command [Hz] (2 Hz to the table's range).
    amplitude : float
        Its amplitude [m/s^2].
    seed : int or None
        Seed of the search and of the simulations' noise.
    evaluations : int
        Simulations the search may run.
    start : Nonlinearities, optional
        Where the search begins (default the shipped calibration).
    initial_step : float
        First step, as a fraction of each parameter's range; a small one refines around ``start``.
    progress : callable, optional
        ``progress(done, total, best)`` after each evaluation.
    plant, controller : PlantParameters, ControllerParameters, optional
        The table and its controller (defaults: the documented ones).
    envelope : sequence of (float, float)
        (f0, amplitude) commands whose fundamental must stay within 20 % of the command (``()``: none).
    fit_specimen : bool
        Fit the specimen mount's frequency and damping too (the result's ``plant``).
    fit_controller : bool
        Fit the controller's feedback gains Kdf, Kvf too (the result's ``controller``).

    Returns
    -------
    Calibration
        The fitted nonlinearities and the response they give.

    Raises
    ------
    InvalidParameterError
        For a target, frequency, amplitude, number of evaluations or start out of range.
    """
    target = np.asarray(target, dtype=np.float64)
    if target.ndim != 1 or target.size < 2 or not np.all(np.isfinite(target)) or np.any(target <= 0):
        raise InvalidParameterError(f"target {target.tolist()} must be two or more amplitudes A1..AN, all > 0")
    if np.any(target < 1e-6 * target.max()):
        raise InvalidParameterError(f"target {target.tolist()}: amplitudes below 1e-6 of the largest cannot be fitted")
    f0 = _validate.positive_float(f0, "f0", "Hz")
    amplitude = _validate.positive_float(amplitude, "amplitude", "m/s^2")
    limits = PlantParameters() if plant is None else plant
    if not MIN_CALIBRATION_FREQUENCY <= f0 <= limits.max_frequency:
        raise InvalidParameterError(
            f"f0={f0:g} Hz is out of range; calibration needs "
            f"{MIN_CALIBRATION_FREQUENCY:g}..{limits.max_frequency:g} Hz "
            "(at least two periods in its one-second window, inside the table's range)"
        )
    if target.size * f0 >= 500.0:
        raise InvalidParameterError(f"target of {target.size} harmonics at f0={f0:g} Hz reaches Nyquist (500 Hz)")
    if amplitude > 10 * limits.max_acceleration:
        raise InvalidParameterError(
            f"amplitude={amplitude:g} m/s^2 is out of range; at most {10 * limits.max_acceleration:g} m/s^2"
        )
    evaluations = _validate.integer(evaluations, "evaluations", minimum=2, maximum=100_000)
    base = table3_model() if start is None else start
    x0 = [base.overlap_extend, base.overlap_retract, base.coulomb_friction,
          base.stribeck_friction - base.coulomb_friction, base.stribeck_velocity, base.presliding,
          base.friction_asymmetry, base.flow_asymmetry, base.backlash]
    bounds = [(lo, hi) for _, lo, hi in FITTED]
    for (name, lo, hi), value in zip(FITTED, x0):
        if not lo <= value <= hi:
            raise InvalidParameterError(f"start: {name}={value:g} is outside the fitted range {lo:g}..{hi:g}")
    base_plant = PlantParameters() if plant is None else plant
    base_controller = ControllerParameters() if controller is None else controller
    n_s = len(SPECIMEN_FITTED) if fit_specimen else 0
    if fit_specimen:
        x0 = x0 + [min(max(getattr(base_plant, name), lo), hi) for name, lo, hi in SPECIMEN_FITTED]
        bounds = bounds + [(lo, hi) for _, lo, hi in SPECIMEN_FITTED]
    if fit_controller:
        x0 = x0 + [min(max(getattr(base_controller, name), lo), hi) for name, lo, hi in CONTROLLER_FITTED]
        bounds = bounds + [(lo, hi) for _, lo, hi in CONTROLLER_FITTED]

    def plant_of(x: NDArray[np.float64]) -> PlantParameters | None:
        if not fit_specimen:
            return plant
        return replace(base_plant, **{name: float(v) for (name, *_), v in
                                      zip(SPECIMEN_FITTED, x[len(FITTED):len(FITTED) + n_s])})

    def controller_of(x: NDArray[np.float64]) -> ControllerParameters | None:
        if not fit_controller:
            return controller
        gains: dict[str, Any] = {name: float(v) for (name, *_), v in zip(CONTROLLER_FITTED, x[len(FITTED) + n_s:])}
        return replace(base_controller, **gains)

    def objective(x: NDArray[np.float64]) -> float:
        with np.errstate(all="ignore"):
            plant_x = plant_of(x)
            controller_x = controller_of(x)
            if fit_controller:  # the loop of the table alone must be stable and flat
                rigid = replace(base_plant if plant_x is None else plant_x, specimen_mass=0.0)
                if np.abs(closed_loop_poles(rigid, controller_x)).max() >= 0.995:
                    return 1e9
                t = np.abs(closed_loop_response(np.linspace(1.0, 50.0, 50), rigid, controller_x))
                flat = 100.0 * float(np.sum(np.maximum(np.abs(t - 1.0) - FLATNESS, 0.0)))
            else:
                flat = 0.0
            try:
                spectrum = response_spectrum(_nonlinearities(x[:len(FITTED)], base), f0=f0, amplitude=amplitude,
                                             plant=plant_x, controller=controller_x, seed=seed)
            except InvalidParameterError:  # a point where the model diverges
                return 1e9
            value = misfit(spectrum, target, amplitude) + flat
            for f, a in envelope:  # the fundamental across the envelope
                a1 = response_spectrum(_nonlinearities(x[:len(FITTED)], base), f0=f, amplitude=a, plant=plant_x,
                                       controller=controller_x, seed=seed).amplitudes[0]
                value += 100.0 * max(abs(a1 / a - 1.0) / ENVELOPE_TOLERANCE - 1.0, 0.0)
            return value

    result = anneal(objective, x0, bounds, seed=seed, evaluations=evaluations, initial_step=initial_step,
                    progress=progress)
    fitted = _nonlinearities(result.x[:len(FITTED)], base)
    fitted_plant = plant_of(result.x)
    fitted_controller = controller_of(result.x)
    spectrum = response_spectrum(fitted, f0=f0, amplitude=amplitude, plant=fitted_plant, controller=fitted_controller,
                                 seed=seed)
    n = target.size
    return Calibration(fitted, tuple(float(a) for a in spectrum.amplitudes[:n]), tuple(float(t) for t in target), f0,
                       amplitude, result.evaluations, tuple(float(a) for a in spectrum.amplitudes[n:]),
                       float(spectrum.total_distortion), float(spectrum.peak), plant=fitted_plant,
                       controller=fitted_controller)
