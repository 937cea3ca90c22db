"""Physical parameters of the table (paper Table 1 and section 2.1) and the linear model of eq. (4).

Table 1 gives the geometry and the limits; the rest is chosen in ``docs/plant.md``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.layout import PLANT, record
from ..errors import InvalidParameterError


def _positive(obj: object, names: Iterable[str]) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise InvalidParameterError(f"{name}={value!r} is not valid; it must be a finite number > 0")


def _non_negative(obj: object, names: Iterable[str]) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise InvalidParameterError(f"{name}={value!r} is not valid; it must be a finite number >= 0")


@dataclass(frozen=True)
class PlantParameters:
    """The valve-controlled symmetric cylinder and its load (SI units).

    Table 1: piston and rod diameter, stroke, supply pressure, frequency, velocity and
    acceleration limits. The others are this project's choices (``docs/plant.md``).

    Attributes
    ----------
    piston_diameter, rod_diameter : float
        [m], Table 1.
    stroke : float
        Total travel [m], Table 1 (+-12.5 mm).
    supply_pressure, return_pressure : float
        [Pa]; the supply from Table 1.
    max_frequency, max_velocity, max_acceleration : float
        The table's limits [Hz, m/s, m/s^2], Table 1.
    table_mass, piston_mass : float
        The platform; piston and rod [kg].
    specimen_mass : float
        The specimen on the table [kg] (0: none).
    specimen_frequency, specimen_damping : float
        The first mode of the specimen on its mount [Hz] and its damping ratio (fitted to Table 3).
    gravity : float
        Along the axis [m/s^2]: a vertical table lifts its load (0: horizontal).
    bulk_modulus : float
        Effective beta_e [Pa] (oil, a stiff manifold, short rigid lines).
    total_volume : float
        V_t = V_i + V_o with the manifold [m^3].
    rated_flow : float
        At full opening and no load [m^3/s].
    valve_bandwidth : float
        First-order spool dynamics [Hz].
    flow_pressure_coefficient : float
        K_c of eq. (1) at null [m^3/(s Pa)].
    leakage : float
        C_tp of eq. (2) [m^3/(s Pa)]: seals and a laminar bypass that damps the oil column.
    viscous_damping : float
        B of eq. (3) [N s/m].
    fluid_density : float
        [kg/m^3].
    accelerometer_filter : float
        Corner of the recorded acceleration channel's 4-pole Butterworth anti-alias filter [Hz] (0: none).
    """

    piston_diameter: float = 0.040  # m, Table 1
    rod_diameter: float = 0.035  # m, Table 1
    stroke: float = 0.025  # m, Table 1 (total travel, +-12.5 mm)
    supply_pressure: float = 8e6  # Pa, Table 1
    return_pressure: float = 0.0  # Pa
    max_frequency: float = 50.0  # Hz, Table 1
    max_velocity: float = 1.4  # m/s, Table 1
    max_acceleration: float = 10.0  # m/s^2, Table 1
    table_mass: float = 20.0  # kg, the platform
    piston_mass: float = 1.5  # kg, piston and rod
    specimen_mass: float = 30.0  # kg, the specimen on the table (0: none)
    specimen_frequency: float = 12.07  # Hz, the first mode of the specimen on its mount (fitted to Table 3)
    specimen_damping: float = 0.01005  # damping ratio of that mode (fitted: a bolted steel specimen)
    gravity: float = 9.80665  # m/s^2 along the axis: a vertical table lifts its load (0: horizontal)
    bulk_modulus: float = 1.0e9  # Pa, effective (oil, a stiff manifold, short rigid lines)
    total_volume: float = 1.2e-5  # m^3, V_t = V_i + V_o with the manifold
    rated_flow: float = 4.5e-4  # m^3/s at full opening and no load (27 L/min)
    valve_bandwidth: float = 120.0  # Hz, first-order spool dynamics
    flow_pressure_coefficient: float = 1.0e-12  # m^3/(s Pa), K_c of eq. (1) at null
    leakage: float = 3.0e-12  # m^3/(s Pa), C_tp of eq. (2): seals and a laminar bypass that damps the oil column
    viscous_damping: float = 300.0  # N s/m, B of eq. (3)
    fluid_density: float = 870.0  # kg/m^3
    accelerometer_filter: float = 200.0  # Hz, the recorded channel's 4-pole Butterworth anti-alias filter (0: none)

    def __post_init__(self) -> None:
        optional = ("return_pressure", "specimen_mass", "specimen_damping", "gravity", "accelerometer_filter")
        _positive(self, [f.name for f in fields(self) if f.name not in optional])
        _non_negative(self, list(optional))
        if self.rod_diameter >= self.piston_diameter:
            raise InvalidParameterError(
                f"rod_diameter={self.rod_diameter} m must be smaller than piston_diameter={self.piston_diameter} m"
            )
        if self.return_pressure >= self.supply_pressure:
            raise InvalidParameterError(
                f"return_pressure={self.return_pressure} Pa must be below supply_pressure={self.supply_pressure} Pa"
            )

    @property
    def area(self) -> float:
        """Effective annulus area A = pi / 4 (D^2 - d^2) [m^2]."""
        return math.pi / 4.0 * (self.piston_diameter**2 - self.rod_diameter**2)

    @property
    def moving_mass(self) -> float:
        """The m of eq. (3) and (4): table and piston together [kg].

        The specimen rides on its mount, whose mode lies below the oil column's: at omega_h it
        is decoupled, so it is not part of m.
        """
        return self.table_mass + self.piston_mass

    @property
    def total_mass(self) -> float:
        """Everything the cylinder carries: piston, table and specimen [kg]."""
        return self.table_mass + self.piston_mass + self.specimen_mass

    @property
    def static_load_pressure(self) -> float:
        """The load pressure that holds a vertical table's weight at rest, m g / A [Pa]."""
        return self.total_mass * self.gravity / self.area

    @property
    def specimen_stiffness(self) -> float:
        """Stiffness of the specimen's mount, m_s (2 pi f_s)^2 [N/m]."""
        return self.specimen_mass * (2.0 * math.pi * self.specimen_frequency) ** 2

    @property
    def pressure_drop(self) -> float:
        """p_s - p_r [Pa]."""
        return self.supply_pressure - self.return_pressure

    @property
    def flow_gain(self) -> float:
        """K_q of eq. (1) at null [m^3/s per unit spool position]."""
        return self.rated_flow

    @property
    def hydraulic_frequency(self) -> float:
        """omega_h = sqrt(4 beta_e A^2 / (m V_t)) of eq. (4) [rad/s]."""
        return math.sqrt(4.0 * self.bulk_modulus * self.area**2 / (self.moving_mass * self.total_volume))

    @property
    def hydraulic_damping(self) -> float:
        """zeta_h of eq. (4), with K_ce = K_c + C_tp."""
        kce = self.flow_pressure_coefficient + self.leakage
        m, a, vt, be = self.moving_mass, self.area, self.total_volume, self.bulk_modulus
        return kce / a * math.sqrt(be * m / vt) + self.viscous_damping / (4.0 * a) * math.sqrt(vt / (be * m))

    @property
    def leakage_load_term(self) -> float:
        """K_ce B / A^2, the term eq. (4) drops against 1 (the steady velocity gain is K_q / A / (1 + it))."""
        return (self.flow_pressure_coefficient + self.leakage) * self.viscous_damping / self.area**2

    def transfer_function(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Eq. (4) as eqs. (1)-(3) give it exactly.

        Y / X_v = (K_q / A) / (s (s^2 / w_h^2 + 2 zeta_h s / w_h + 1 + K_ce B / A^2)); the paper
        drops K_ce B / A^2 (``leakage_load_term``).

        Returns
        -------
        num, den : numpy.ndarray
            Polynomials in s, highest power first.
        """
        wh, zh = self.hydraulic_frequency, self.hydraulic_damping
        num = np.array([self.flow_gain / self.area])
        den = np.array([1.0 / wh**2, 2.0 * zh / wh, 1.0 + self.leakage_load_term, 0.0])
        return num, den

    def frequency_response(self, frequencies: ArrayLike) -> NDArray[np.complex128]:
        """Eq. (4) (exact form, :meth:`transfer_function`) at ``frequencies``.

        Parameters
        ----------
        frequencies : array_like
            [Hz].

        Returns
        -------
        numpy.ndarray
            Complex displacement per unit spool position [m].
        """
        num, den = self.transfer_function()
        s = 2j * np.pi * np.asarray(frequencies, dtype=np.float64)
        return np.polyval(num, s) / np.polyval(den, s)

    def valve_response(self, frequencies: ArrayLike) -> NDArray[np.complexfloating[Any, Any]]:
        """First-order spool dynamics X_v / U at ``frequencies``.

        Parameters
        ----------
        frequencies : array_like
            [Hz].

        Returns
        -------
        numpy.ndarray
            Complex X_v / U.
        """
        response = 1.0 / (1.0 + 1j * np.asarray(frequencies, dtype=np.float64) / self.valve_bandwidth)
        return np.asarray(response, dtype=np.complex128)  # complex already; numpy's stubs read it as float

    def record(self) -> NDArray[Any]:
        """The kernels' PLANT record (``_kernels.layout``).

        Returns
        -------
        numpy.ndarray
            A one-element PLANT record.
        """
        w = 2.0 * math.pi * self.specimen_frequency
        return record(
            PLANT, area=self.area, piston_mass=self.piston_mass, table_mass=self.table_mass,
            specimen_mass=self.specimen_mass, specimen_stiffness=self.specimen_stiffness,
            specimen_damping=2.0 * self.specimen_damping * self.specimen_mass * w, gravity=self.gravity,
            bulk_modulus=self.bulk_modulus, total_volume=self.total_volume, flow_gain=self.rated_flow,
            valve_omega=2.0 * math.pi * self.valve_bandwidth, flow_pressure=self.flow_pressure_coefficient,
            leakage=self.leakage, viscous_damping=self.viscous_damping, supply_pressure=self.supply_pressure,
            return_pressure=self.return_pressure, half_stroke=self.stroke / 2.0,
            filter_omega=2.0 * math.pi * self.accelerometer_filter,
        )

    def accelerometer_response(self, frequencies: ArrayLike) -> NDArray[np.complex128]:
        """The recorded acceleration channel's anti-alias filter at ``frequencies``.

        Parameters
        ----------
        frequencies : array_like
            [Hz].

        Returns
        -------
        numpy.ndarray
            Its complex response (1 when off).
        """
        f = np.asarray(frequencies, dtype=np.float64)
        if self.accelerometer_filter == 0:
            return np.ones(f.shape, dtype=complex)
        s = 1j * f / self.accelerometer_filter
        out: NDArray[np.complex128] = np.ones(f.shape, dtype=np.complex128)
        for zeta in (math.cos(math.pi / 8.0), math.cos(3.0 * math.pi / 8.0)):
            out = out / (s * s + 2.0 * zeta * s + 1.0)
        return out
