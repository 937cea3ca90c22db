"""What crosses the Python / numba boundary of the kernels: named records, one layout.

Each record is a one-element numpy structured array; the kernels read fields by name
(``p.area``, or ``s["alpha"]`` in a kernel that also runs interpreted, where a record is a
numpy void), the Python side fills them by name (``plant.simulation`` and friends build
them from the frozen dataclasses; the annealers and trackers in their wrappers). Status
comes back in a :data:`STATUS` record and is decoded once into :class:`Status`; an
annealer's stop into :class:`Stop`. Units are SI; the spool position and the valve
command are fractions of full scale.
"""

from __future__ import annotations

import enum
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

_F = np.float64

# The hydraulics and the masses (plant.PlantParameters, with its load).
PLANT = np.dtype([
    ("area", _F),  # effective annulus area A [m^2]
    ("piston_mass", _F),  # piston and rod [kg]
    ("table_mass", _F),  # platform [kg]
    ("specimen_mass", _F),  # the specimen on its mount [kg] (0: none)
    ("specimen_stiffness", _F),  # its mount's stiffness [N/m]
    ("specimen_damping", _F),  # its mount's damping [N s/m]
    ("gravity", _F),  # acceleration of gravity along the axis [m/s^2] (0: horizontal table)
    ("bulk_modulus", _F),  # effective beta_e [Pa]
    ("total_volume", _F),  # V_t [m^3]
    ("flow_gain", _F),  # K_q, flow at full opening and no load [m^3/s]
    ("valve_omega", _F),  # spool bandwidth [rad/s]
    ("flow_pressure", _F),  # K_c at null [m^3/(s Pa)]
    ("leakage", _F),  # C_tp, across the piston (seals and the damping bypass) [m^3/(s Pa)]
    ("viscous_damping", _F),  # B [N s/m]
    ("supply_pressure", _F),  # p_s [Pa]
    ("return_pressure", _F),  # p_r [Pa]
    ("half_stroke", _F),  # [m]
    ("filter_omega", _F),  # corner of the recorded acceleration channel's 4-pole Butterworth [rad/s] (0: none)
])

# The nonlinearities (plant.Nonlinearities); 0 switches one off.
NONLINEAR = np.dtype([
    ("overlap_extend", _F),  # spool overlap on the extending side [fraction of full opening]
    ("overlap_retract", _F),  # ... and on the retracting side
    ("coulomb", _F),  # Coulomb friction [N]
    ("breakaway", _F),  # breakaway (static) friction [N]
    ("stribeck_velocity", _F),  # [m/s]
    ("presliding", _F),  # Dahl presliding displacement, Coulomb / bristle stiffness [m]
    ("friction_asymmetry", _F),  # friction (1 +- a) extending / retracting
    ("backlash", _F),  # half play of the rod-to-table joint [m]
    ("contact_stiffness", _F),  # joint stiffness [N/m]
    ("contact_damping", _F),  # joint damping [N s/m]
    ("valve_saturation", _F),  # 1: spool limited to |x_v| <= 1
    ("flow_asymmetry", _F),  # flow gain (1 +- a / 2) extending / retracting
    ("orifice", _F),  # 1: orifice law; 0: its linearisation, eq. (1)
])

# The three-variable controller (plant.ControllerParameters) and its converters.
CONTROL = np.dtype([
    ("period", _F),  # T [s]
    ("kdr", _F), ("kvr", _F), ("kar", _F),  # feedforward gains
    ("kdf", _F), ("kvf", _F), ("kaf", _F),  # feedback gains
    ("input_beta", _F),  # input filter: a_r += beta (command - a_r)
    ("reference_leak", _F),  # rho of the leaky reference integrators
    ("velocity_crossover", _F),  # w_c of the velocity synthesis [rad/s]
    ("displacement_range", _F),  # A/D full scale [m]
    ("acceleration_range", _F),  # A/D full scale [m/s^2]
    ("adc_bits", np.int64),
    ("dac_bits", np.int64),
])

# The harmonic canceller's settings (cancellation.cancel).
CANCELLER = np.dtype([
    ("ratio", _F),  # f0 / control rate
    ("rate", _F),  # control rate [Hz]
    ("driven", np.int64),  # harmonics synthesised in the command (1..N)
    ("tracked", np.int64),  # harmonics the in-loop analyser follows (>= driven; all below Nyquist)
    ("ramp", np.int64),  # fade-in [control periods]
    ("adapt_from", np.int64),  # first period of adaptation
    ("step", _F),  # of the in-loop normalised-LMS harmonic analyser, in (0, 1]
    ("gain", _F),  # adaptation gain per sample (mu / samples per period)
    ("every", np.int64),  # the phasor history is kept every this many samples
])

# What a run reports.
STATUS = np.dtype([
    ("stroke", np.int64),  # the piston touched an end stop
    ("command_clipped", np.int64),  # the valve command exceeded the D/A range
    ("spool_limit", np.int64),  # the spool sat at its stroke
    ("sensor_clipped", np.int64),  # a sensor exceeded its A/D range
    ("diverged", np.int64),  # the state is no longer finite
    ("diverged_at", np.int64),  # the control period where it stopped
])

# The weight annealer's settings (estimators.SimulatedAnnealing, _kernels.annealing.anneal).
ANNEALING = np.dtype([
    ("alpha", _F),  # cooling factor, T <- alpha T after each stage
    ("sweeps", np.int64),  # passes over the m coordinates per temperature stage
    ("initial_acceptance", _F),  # probability with which the mean uphill trial move is accepted at T0
    ("target", _F),  # acceptance rate the per-coordinate steps steer towards
    ("gain", _F),  # of the step adaptation
    ("xtol", _F),  # relative tolerance on the weights
    ("max_moves", np.int64),  # budget of neighbour evaluations
])

# The frequency annealer's settings (frequency.refine_f0, _kernels.projection.anneal_frequency).
FREQUENCY_SEARCH = np.dtype([
    ("harmonics", np.int64),  # N
    ("offset", np.int64),  # 1: an offset column
    ("trend", np.int64),  # 1: a centred ramp column
    ("lo", _F), ("hi", _F),  # the searched interval [Hz]
    ("alpha", _F),  # cooling factor
    ("moves", np.int64),  # evaluations of r(f0) per temperature stage (and trial moves for T0)
    ("initial_acceptance", _F),
    ("target", _F), ("gain", _F),  # step adaptation
    ("ftol", _F),  # stop once the step is below this [Hz]
    ("max_evals", np.int64),  # budget of evaluations of r(f0)
])

# What a tracker's kernel needs besides its state arrays (tracking.*; _kernels.trackers).
TRACKER = np.dtype([
    ("ratio", _F),  # f0 / fs
    ("harmonics", np.int64),  # N
    ("offset", np.int64),  # 1: the last weight is an offset
    ("beta", _F),  # memory of the running statistics
    ("forgetting", _F),  # rls, sa: lambda
    ("mu", _F), ("eps", _F),  # nlms
    ("q", _F), ("r", _F),  # kalman: random-walk and measurement variances
    ("moves", np.int64),  # sa: coordinate moves per sample
    ("innovation_moves", np.int64),  # sa, whitened: moves along the sample's direction
    ("theta", _F),  # sa: temperature as a fraction of the noise variance
    ("target", _F), ("gain", _F), ("rate_memory", _F),  # sa: step adaptation
])


class Stop(enum.IntEnum):
    """Why an annealer stopped (``primitives.stopping``; the values are the kernels')."""

    RUNNING = 0
    CONVERGED = 1
    BUDGET_EXHAUSTED = 2


class AnnealOutcome(NamedTuple):
    """What one run of the weight annealer gives back (``_kernels.annealing.anneal``).

    Attributes
    ----------
    x : numpy.ndarray
        The final weights.
    stages, moves, accepted : int
        Temperature stages, neighbour evaluations, accepted moves.
    initial_temperature : float
        T0.
    first_acceptance : float
        Acceptance rate of the first stage.
    stop : Stop
        CONVERGED, or BUDGET_EXHAUSTED.
    n_trace : int
        Accepted moves written to the trace.
    """

    x: np.ndarray
    stages: int
    moves: int
    accepted: int
    initial_temperature: float
    first_acceptance: float
    stop: Stop
    n_trace: int


class FrequencyOutcome(NamedTuple):
    """What the frequency annealer gives back (``_kernels.projection.anneal_frequency``).

    Attributes
    ----------
    f0 : float
        The best fundamental found [Hz].
    residual : float
        r(f0) there.
    evaluations, stages : int
        Evaluations of r and temperature stages.
    stop : Stop
        CONVERGED (the step fell below ``ftol``) or BUDGET_EXHAUSTED.
    """

    f0: float
    residual: float
    evaluations: int
    stages: int
    stop: Stop


# The state vector of the integrator, by index.
(SPOOL, LOAD_PRESSURE, PISTON, PISTON_VELOCITY, TABLE, TABLE_VELOCITY, FRICTION, SPECIMEN, SPECIMEN_VELOCITY,
 FILTER_1, FILTER_1_RATE, FILTER_2, FILTER_2_RATE) = range(13)
N_STATES = 13
# The controller's state: a_r, v_r, d_r and the velocity synthesis' integrator w.
N_CONTROL = 4

# What one control period records (a run's record is an array of these, one per period; SI units, the spool
# position and the valve command as fractions of full scale).
SAMPLE = np.dtype([
    ("command", _F),  # the acceleration command of the period (open loop: the valve command) [m/s^2]
    ("displacement_reference", _F),  # d_r [m]
    ("velocity_reference", _F),  # v_r [m/s]
    ("acceleration_reference", _F),  # a_r [m/s^2]
    ("displacement", _F),  # the table's [m]
    ("velocity", _F),  # the table's [m/s]
    ("acceleration", _F),  # recorded: anti-alias filtered, noisy, quantised [m/s^2]
    ("acceleration_true", _F),  # the table's own, at the instant [m/s^2]
    ("valve_position", _F),  # spool position [1]
    ("pressure_1", _F),  # [Pa]
    ("pressure_2", _F),  # [Pa]
    ("valve_command", _F),  # held by the D/A [1]
])
# The names of a run's signals, in the record's order (plant.simulation.SIGNALS).
COLUMNS: tuple[str, ...] = tuple(SAMPLE.names or ())


class SamplesCommand(NamedTuple):
    """The command of each control period given in advance (the ``samples_hook`` of ``_kernels.plant``).

    Attributes
    ----------
    samples : numpy.ndarray
        One acceleration command per period [m/s^2] (open loop: the valve command).
    """

    samples: NDArray[np.float64]


class CancellerState(NamedTuple):
    """The in-loop harmonic canceller's state (the ``cancel_hook`` of ``_kernels.plant``), updated in place.

    Attributes
    ----------
    config : numpy.ndarray
        Its :data:`CANCELLER` record.
    weights : numpy.ndarray
        (2 tracked + 1,) the analyser's phasors of the measured acceleration (sine, cosine parts, eq. 9) and
        offset.
    row : numpy.ndarray
        (2 tracked + 1,) work space of the regressor row h(k).
    drive : numpy.ndarray
        (2 driven,) the drive phasors D_n.
    target : numpy.ndarray
        (2 driven,) the target phasors T_n.
    gain_re, gain_im : numpy.ndarray
        (driven,) the model's inverse 1 / H_n, real and imaginary parts.
    active : numpy.ndarray
        (driven,) 1 where harmonic n is adapted, else 0.
    drive_history, response_history : numpy.ndarray
        (kept, 2 driven) the drive and response phasors every ``config.every`` samples.
    """

    config: NDArray[Any]
    weights: NDArray[np.float64]
    row: NDArray[np.float64]
    drive: NDArray[np.float64]
    target: NDArray[np.float64]
    gain_re: NDArray[np.float64]
    gain_im: NDArray[np.float64]
    active: NDArray[np.float64]
    drive_history: NDArray[np.float64]
    response_history: NDArray[np.float64]


def record(dtype: np.dtype[Any], **values: float) -> NDArray[Any]:
    """A one-element record of ``dtype`` with every field given by name (a missing or unknown one is an error)."""
    names = set(dtype.names or ())
    if set(values) != names:
        missing, extra = sorted(names - set(values)), sorted(set(values) - names)
        raise KeyError(f"record fields missing {missing} or unknown {extra}")
    out = np.zeros(1, dtype=dtype)
    for name, value in values.items():
        out[0][name] = value
    return out


class Status(enum.Flag):
    """What happened in a run, decoded once from the kernel's :data:`STATUS` record."""

    NONE = 0
    STROKE = enum.auto()
    COMMAND_CLIPPED = enum.auto()
    SPOOL_LIMIT = enum.auto()
    SENSOR_CLIPPED = enum.auto()
    DIVERGED = enum.auto()

    @classmethod
    def decode(cls, status: NDArray[Any]) -> Status:
        """The flags set in a :data:`STATUS` record.

        Parameters
        ----------
        status : numpy.ndarray
            The kernel's one-element :data:`STATUS` record.

        Returns
        -------
        Status
            The union of the flags set.
        """
        s = status[0]
        out = cls.NONE
        for name, flag in (("stroke", cls.STROKE), ("command_clipped", cls.COMMAND_CLIPPED),
                           ("spool_limit", cls.SPOOL_LIMIT), ("sensor_clipped", cls.SENSOR_CLIPPED),
                           ("diverged", cls.DIVERGED)):
            if s[name]:
                out |= flag
        return out
