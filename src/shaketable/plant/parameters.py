"""Physical parameters of the table (paper Table 1 and section 2.1) and the linear model of eq. (4).

Table 1 gives the geometry and the limits; the rest is chosen in ``docs/plant.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import InvalidParameterError


def _positive(obj, names):
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise InvalidParameterError(f"{name}={value!r} is not valid; it must be a finite number > 0")


def _non_negative(obj, names):
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise InvalidParameterError(f"{name}={value!r} is not valid; it must be a finite number >= 0")


@dataclass(frozen=True)
class PlantParameters:
    """The valve-controlled symmetric cylinder and its load (SI units).

    Table 1: piston and rod diameter, stroke, supply pressure, frequency, velocity and
    acceleration limits. The others are this project's choices (``docs/plant.md``).
    """

    piston_diameter: float = 0.040  # m, Table 1
    rod_diameter: float = 0.035  # m, Table 1
    stroke: float = 0.025  # m, Table 1 (total travel, +-12.5 mm)
    supply_pressure: float = 8e6  # Pa, Table 1
    return_pressure: float = 0.0  # Pa
    max_frequency: float = 50.0  # Hz, Table 1
    max_velocity: float = 1.4  # m/s, Table 1
    max_acceleration: float = 10.0  # m/s^2, Table 1
    table_mass: float = 20.0  # kg, platform and specimen
    piston_mass: float = 1.5  # kg, piston and rod
    bulk_modulus: float = 7e8  # Pa, effective (oil with entrained air and hoses)
    total_volume: float = 2.0e-5  # m^3, V_t = V_i + V_o with the lines
    rated_flow: float = 4.5e-4  # m^3/s at full opening and no load (27 L/min)
    valve_bandwidth: float = 120.0  # Hz, first-order spool dynamics
    flow_pressure_coefficient: float = 1.0e-12  # m^3/(s Pa), K_c of eq. (1) at null
    leakage: float = 1.0e-12  # m^3/(s Pa), C_tp of eq. (2)
    viscous_damping: float = 300.0  # N s/m, B of eq. (3)
    fluid_density: float = 870.0  # kg/m^3

    def __post_init__(self):
        _positive(self, [f.name for f in fields(self) if f.name not in ("return_pressure",)])
        _non_negative(self, ["return_pressure"])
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
        """m of eq. (3): table and piston together [kg]."""
        return self.table_mass + self.piston_mass

    @property
    def pressure_drop(self) -> float:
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

    def transfer_function(self):
        """Eq. (4), Y / X_v = (K_q / A) / (s (s^2 / w_h^2 + 2 zeta_h s / w_h + 1)), as (num, den) in s."""
        wh, zh = self.hydraulic_frequency, self.hydraulic_damping
        num = np.array([self.flow_gain / self.area])
        den = np.array([1.0 / wh**2, 2.0 * zh / wh, 1.0, 0.0])
        return num, den

    def frequency_response(self, frequencies) -> np.ndarray:
        """Eq. (4) at ``frequencies`` [Hz], complex, displacement per unit spool position."""
        num, den = self.transfer_function()
        s = 2j * np.pi * np.asarray(frequencies, dtype=np.float64)
        return np.polyval(num, s) / np.polyval(den, s)

    def valve_response(self, frequencies) -> np.ndarray:
        """First-order spool dynamics X_v / U at ``frequencies`` [Hz]."""
        return 1.0 / (1.0 + 1j * np.asarray(frequencies, dtype=np.float64) / self.valve_bandwidth)

    def as_array(self) -> np.ndarray:
        """The values the compiled integrator reads, in a fixed order (see ``_kernels/plant.py``)."""
        return np.array([
            self.area, self.table_mass, self.piston_mass, self.bulk_modulus, self.total_volume, self.rated_flow,
            2.0 * math.pi * self.valve_bandwidth, self.flow_pressure_coefficient, self.leakage,
            self.viscous_damping, self.supply_pressure, self.return_pressure, self.stroke / 2.0,
        ])
