"""The three-variable controller (paper section 2.2, Figure 3), discrete at its control rate.

Reference generator: a first-order input filter on the acceleration command, then two
leaky integrators giving the velocity and displacement references (the leak keeps them
free of drift; corner ``reference_highpass``). Control law at sample k:

    u = Kdr d_r + Kvr v_r + Kar a_r - (Kdf d_f + Kvf v_f + Kaf a_f),

with the feedback velocity synthesised from the measured displacement (low
frequencies) and acceleration (high frequencies) by complementary first-order filters,
v_f = (w_c s d + a) / (s + w_c). The output is clipped to the D/A range, quantised and
held for one control period. ``closed_loop_response`` gives the linear closed loop of
exactly these difference equations with the ZOH-discretised linear plant.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.layout import CONTROL, record
from ..errors import InvalidParameterError
from .parameters import PlantParameters

_Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerParameters:
    """Gains and filters of the three-variable controller (SI units; u is the normalised valve command).

    The feedforward gains default to the feedback gains plus the inverse of the plant's
    velocity gain (and of the spool lag), so the references are tracked without a
    steady error: Kdr = Kdf, Kvr = Kvf + A / K_q, Kar = Kaf + A / (K_q w_v).
    ``docs/plant.md`` explains the tuning.

    Attributes
    ----------
    rate : float
        The control rate [Hz].
    kdf, kvf, kaf : float
        Feedback gains on displacement [1/m], velocity [s/m] and acceleration [s^2/m]; Kdf and Kvf
        fitted with the plant to Table 3 (``docs/plant.md``).
    kdr, kvr, kar : float or None
        Feedforward gains on the references (None: the defaults above).
    input_filter : float
        Corner of the first-order filter on the command [Hz].
    reference_highpass : float
        Corner of the leak of the reference integrators [Hz].
    velocity_crossover : float
        w_c of the velocity synthesis [Hz].
    displacement_range, acceleration_range : float
        A/D full scales [m] (the half stroke) and [m/s^2].
    adc_bits, dac_bits : int
        Resolution of the converters (0: no quantisation).
    """

    rate: float = 1000.0  # Hz
    kdf: float = 72.86  # 1/m (fitted with the plant to Table 3: docs/plant.md)
    kvf: float = 0.1002  # s/m (fitted)
    kaf: float = 0.002  # s^2/m
    kdr: float | None = None
    kvr: float | None = None
    kar: float | None = None
    input_filter: float = 200.0  # Hz, first order on the command
    reference_highpass: float = 0.2  # Hz, leak of the reference integrators
    velocity_crossover: float = 5.0  # Hz, w_c of the velocity synthesis
    displacement_range: float = 0.0125  # m, A/D full scale (the half stroke)
    acceleration_range: float = 100.0  # m/s^2, A/D full scale
    adc_bits: int = 16
    dac_bits: int = 16

    def __post_init__(self) -> None:
        for name in ("rate", "kdf", "input_filter", "reference_highpass", "velocity_crossover", "displacement_range",
                     "acceleration_range"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise InvalidParameterError(f"{name}={value!r} is not valid; it must be a finite number > 0")
        for name in ("kvf", "kaf", "kdr", "kvr", "kar"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not math.isfinite(value) or value < 0):
                raise InvalidParameterError(f"{name}={value!r} is not valid; it must be a finite number >= 0")
        for name in ("adc_bits", "dac_bits"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 32:
                raise InvalidParameterError(f"{name}={value!r} must be an integer from 0 (no quantisation) to 32")

    @property
    def period(self) -> float:
        """The control period T [s]."""
        return 1.0 / self.rate

    def gains(self, plant: PlantParameters) -> tuple[float, float, float, float, float, float]:
        """The six gains with the feedforward defaults resolved for ``plant``.

        Parameters
        ----------
        plant : PlantParameters
            The table (its velocity gain and spool lag set the defaults).

        Returns
        -------
        tuple of float
            (Kdr, Kvr, Kar, Kdf, Kvf, Kaf).
        """
        velocity_gain = plant.flow_gain / plant.area  # m/s per unit command
        wv = 2.0 * math.pi * plant.valve_bandwidth
        kdr = self.kdf if self.kdr is None else self.kdr
        kvr = self.kvf + 1.0 / velocity_gain if self.kvr is None else self.kvr
        kar = self.kaf + 1.0 / (velocity_gain * wv) if self.kar is None else self.kar
        return kdr, kvr, kar, self.kdf, self.kvf, self.kaf

    @property
    def input_beta(self) -> float:
        """The input filter's coefficient: a_r += beta (command - a_r)."""
        return 1.0 - math.exp(-2.0 * math.pi * self.input_filter * self.period)

    @property
    def reference_leak(self) -> float:
        """The rho of the leaky reference integrators: v_r = rho v_r + T a_r."""
        return math.exp(-2.0 * math.pi * self.reference_highpass * self.period)

    def record(self, plant: PlantParameters) -> NDArray[Any]:
        """The kernels' CONTROL record (``_kernels.layout``).

        Parameters
        ----------
        plant : PlantParameters
            The table (for the feedforward defaults).

        Returns
        -------
        numpy.ndarray
            A one-element CONTROL record.
        """
        kdr, kvr, kar, kdf, kvf, kaf = self.gains(plant)
        return record(
            CONTROL, period=self.period, kdr=kdr, kvr=kvr, kar=kar, kdf=kdf, kvf=kvf, kaf=kaf,
            input_beta=self.input_beta, reference_leak=self.reference_leak,
            velocity_crossover=2.0 * math.pi * self.velocity_crossover, displacement_range=self.displacement_range,
            acceleration_range=self.acceleration_range, adc_bits=self.adc_bits, dac_bits=self.dac_bits,
        )


def linear_plant(plant: PlantParameters) -> tuple[_Matrix, _Matrix, _Matrix]:
    """Continuous state space of the linear plant.

    The spool, eqs. (1)-(3), the specimen on its mount and the recorded acceleration channel's
    anti-alias filter.

    States x_v, p_L, y, v (and y_s, v_s with a specimen, and four filter states); outputs the
    table's displacement, its acceleration (the controller's feedback) and the recorded
    acceleration (through the filter; the acceleration itself when there is none). Gravity
    only sets the operating point; the joint is rigid.

    Parameters
    ----------
    plant : PlantParameters
        The table.

    Returns
    -------
    A, B, C : numpy.ndarray
        dx/dt = A x + B u, y = C x.
    """
    A, B, C = _mechanics(plant)
    if plant.accelerometer_filter == 0:
        return A, B, np.vstack([C, C[1]])
    n = A.shape[0]
    w = 2.0 * math.pi * plant.accelerometer_filter
    z1, z2 = math.cos(math.pi / 8.0), math.cos(3.0 * math.pi / 8.0)
    F = np.zeros((n + 4, n + 4))
    F[:n, :n] = A
    F[n, n + 1] = 1.0
    F[n + 1, :n] = w * w * C[1]
    F[n + 1, n] = -w * w
    F[n + 1, n + 1] = -2.0 * z1 * w
    F[n + 2, n + 3] = 1.0
    F[n + 3, n] = w * w
    F[n + 3, n + 2] = -w * w
    F[n + 3, n + 3] = -2.0 * z2 * w
    G = np.vstack([B, np.zeros((4, 1))])
    H = np.zeros((3, n + 4))
    H[:2, :n] = C
    H[2, n + 2] = 1.0
    return F, G, H


def _mechanics(plant: PlantParameters) -> tuple[_Matrix, _Matrix, _Matrix]:
    """Spool, eqs. (1)-(3) and the specimen: (A, B, C) with outputs displacement and acceleration."""
    a, m, be, vt = plant.area, plant.moving_mass, plant.bulk_modulus, plant.total_volume
    wv, kq, b = 2.0 * math.pi * plant.valve_bandwidth, plant.flow_gain, plant.viscous_damping
    kce = plant.flow_pressure_coefficient + plant.leakage
    k = 4.0 * be / vt
    if plant.specimen_mass > 0:
        ms, ks = plant.specimen_mass, plant.specimen_stiffness
        cs = 2.0 * plant.specimen_damping * ms * 2.0 * math.pi * plant.specimen_frequency
        A = np.array([
            [-wv, 0.0, 0.0, 0.0, 0.0, 0.0],
            [k * kq, -k * kce, 0.0, -k * a, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, a / m, -ks / m, -(b + cs) / m, ks / m, cs / m],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, ks / ms, cs / ms, -ks / ms, -cs / ms],
        ])
        B = np.array([[wv], [0.0], [0.0], [0.0], [0.0], [0.0]])
        C = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], A[3]])
        return A, B, C
    A = np.array([
        [-wv, 0.0, 0.0, 0.0],
        [k * kq, -k * kce, 0.0, -k * a],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, a / m, 0.0, -b / m],
    ])
    B = np.array([[wv], [0.0], [0.0], [0.0]])
    C = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, a / m, 0.0, -b / m]])
    return A, B, C


def _response(Ad: _Matrix, Bd: _Matrix, C: _Matrix, z: ArrayLike) -> NDArray[Any]:
    """C (z I - Ad)^-1 Bd for each z, shape (len(z), outputs): one batched solve."""
    z = np.atleast_1d(z)
    systems = z[:, None, None] * np.eye(Ad.shape[0]) - Ad
    return (np.linalg.solve(systems, np.broadcast_to(Bd, (z.size,) + Bd.shape))[..., 0]) @ C.T


def closed_loop_response(frequencies: ArrayLike, plant: PlantParameters | None = None,
                         controller: ControllerParameters | None = None, *,
                         channel: str = "recorded") -> NDArray[np.complex128]:
    """Linear closed loop, acceleration over acceleration command, at ``frequencies``.

    The recorded channel (through its anti-alias filter, what ``simulate`` returns as
    ``acceleration``) or, with ``channel="control"``, the controller's own feedback sensor
    (the loop itself).

    Parameters
    ----------
    frequencies : array_like
        [Hz].
    plant, controller : PlantParameters, ControllerParameters, optional
        Defaults: the documented table and controller.
    channel : {"recorded", "control"}
        Which acceleration is the output.

    Returns
    -------
    numpy.ndarray
        The complex response at each frequency.

    Raises
    ------
    InvalidParameterError
        For an unknown channel.
    """
    from scipy.signal import cont2discrete

    if channel not in ("recorded", "control"):
        raise InvalidParameterError(f"channel={channel!r} is not known; use 'recorded' or 'control'")
    plant = PlantParameters() if plant is None else plant
    controller = ControllerParameters() if controller is None else controller
    T = controller.period
    A, B, C = linear_plant(plant)
    Ad, Bd, _, _, _ = cont2discrete((A, B, C, np.zeros((3, 1))), T, method="zoh")
    z = np.exp(2j * np.pi * np.asarray(frequencies, dtype=np.float64) * T)
    g = _response(Ad, Bd, C, z)
    g_d, g_a = g[:, 0], g[:, 1]
    g_out = g[:, 2] if channel == "recorded" else g_a
    kdr, kvr, kar, kdf, kvf, kaf = controller.gains(plant)
    beta, rho, wc = controller.input_beta, controller.reference_leak, 2.0 * math.pi * controller.velocity_crossover
    zi = 1.0 / z
    a_r = beta / (1.0 - (1.0 - beta) * zi)
    v_r = T * a_r / (1.0 - rho * zi)
    d_r = T * v_r / (1.0 - rho * zi)
    feedforward = kdr * d_r + kvr * v_r + kar * a_r
    # v_f = w + w_c d with w[k+1] = w[k] + T (a - w_c v_f):  w = T (a - w_c^2 d) / (z - 1 + T w_c)
    wd = -T * wc**2 / (z - 1.0 + T * wc)
    wa = T / (z - 1.0 + T * wc)
    h_d = kdf + kvf * (wc + wd)
    h_a = kaf + kvf * wa
    return g_out * feedforward / (1.0 + h_d * g_d + h_a * g_a)


def closed_loop_poles(plant: PlantParameters | None = None,
                      controller: ControllerParameters | None = None) -> NDArray[np.inexact[Any]]:
    """Poles (in z) of the linear closed loop; all inside the unit circle means stable.

    Parameters
    ----------
    plant, controller : PlantParameters, ControllerParameters, optional
        Defaults: the documented table and controller.

    Returns
    -------
    numpy.ndarray
        The poles (complex, or real when all of them are).
    """
    plant = PlantParameters() if plant is None else plant
    controller = ControllerParameters() if controller is None else controller
    return _poles(plant, controller).copy()


@functools.lru_cache(maxsize=64)  # simulate() asks for every run; the matrix exponential costs ~7 ms
def _poles(plant: PlantParameters, controller: ControllerParameters) -> NDArray[np.inexact[Any]]:
    from scipy.signal import cont2discrete

    T = controller.period
    A, B, C = _mechanics(plant)
    Ad, Bd, _, _, _ = cont2discrete((A, B, C, np.zeros((2, 1))), T, method="zoh")
    _, _, _, kdf, kvf, kaf = controller.gains(plant)
    wc = 2.0 * math.pi * controller.velocity_crossover
    # Augmented state [x, w]: u = -Kdf d - Kvf (w + wc d) - Kaf a
    cd, ca = C[0], C[1]
    k_x = (kdf + kvf * wc) * cd + kaf * ca
    top = np.hstack([Ad - Bd @ k_x[None, :], -Bd * kvf])
    bottom = np.hstack([(T * (ca - wc * wc * cd))[None, :], np.array([[1.0 - T * wc]])])
    return np.linalg.eigvals(np.vstack([top, bottom]))
