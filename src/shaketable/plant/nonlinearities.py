"""The nonlinearities that make a table distort, each with its parameters and its switch.

Every one is also a small pure function, so it can be plotted and tested on its own;
the compiled integrator implements the same formulas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import InvalidParameterError


@dataclass(frozen=True)
class Nonlinearities:
    """Switchable nonlinearities (SI units; a value of 0 switches one off).

    Attributes
    ----------
    dead_zone : float
        Half-width of the servo-valve dead zone, as a fraction of full command (0..0.5).
    coulomb_friction, stribeck_friction : float
        Coulomb force and breakaway (static) force [N]; breakaway >= Coulomb.
    stribeck_velocity : float
        Velocity scale of the Stribeck decay [m/s].
    friction_smoothing : float
        Velocity below which the friction sign is smoothed by tanh(v / v_s) [m/s], so the
        integrator does not chatter.
    backlash : float
        Half-width of the play in the joint between rod and table [m]; the joint is a
        contact spring outside the play.
    contact_stiffness, contact_damping : float
        Stiffness [N/m] and damping [N s/m] of that contact.
    valve_saturation : bool
        Limit the spool to its stroke, |x_v| <= 1.
    asymmetry : float
        Flow-gain reduction when retracting, q(-x_v) = (1 - asymmetry) q(x_v) (0..0.9): even harmonics.
    orifice : bool
        Use the orifice law q = K_q x_v sqrt((p_s - sign(x_v) p_L) / p_s); off: its linearisation, eq. (1).
    noise_rms : float
        RMS of white measurement noise on the accelerometer [m/s^2] (seeded).
    """

    dead_zone: float = 0.02
    coulomb_friction: float = 60.0
    stribeck_friction: float = 90.0
    stribeck_velocity: float = 0.01
    friction_smoothing: float = 1e-3
    backlash: float = 2e-6
    contact_stiffness: float = 2e7
    contact_damping: float = 2e3
    valve_saturation: bool = True
    asymmetry: float = 0.05
    orifice: bool = True
    noise_rms: float = 0.01

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("bool", bool):
                if not isinstance(value, (bool, np.bool_)):
                    raise InvalidParameterError(f"{f.name}={value!r} must be True or False")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise InvalidParameterError(f"{f.name}={value!r} is not valid; it must be a finite number >= 0")
        if self.dead_zone >= 0.5:
            raise InvalidParameterError(f"dead_zone={self.dead_zone} must be below 0.5 of full command")
        if self.asymmetry > 0.9:
            raise InvalidParameterError(f"asymmetry={self.asymmetry} must be in [0, 0.9]")
        if self.stribeck_friction < self.coulomb_friction:
            raise InvalidParameterError(
                f"stribeck_friction={self.stribeck_friction} N must be >= coulomb_friction={self.coulomb_friction} N"
            )
        for name in ("stribeck_velocity", "friction_smoothing", "contact_stiffness"):
            if getattr(self, name) <= 0:
                raise InvalidParameterError(f"{name}={getattr(self, name)} must be > 0")

    @classmethod
    def linear(cls) -> "Nonlinearities":
        """Everything off: the plant of eqs. (1)-(3)."""
        return cls(dead_zone=0.0, coulomb_friction=0.0, stribeck_friction=0.0, backlash=0.0,
                   valve_saturation=False, asymmetry=0.0, orifice=False, noise_rms=0.0)

    def with_(self, **changes) -> "Nonlinearities":
        return replace(self, **changes)

    def as_array(self) -> np.ndarray:
        return np.array([
            self.dead_zone, self.coulomb_friction, self.stribeck_friction, self.stribeck_velocity,
            self.friction_smoothing, self.backlash, self.contact_stiffness, self.contact_damping,
            float(self.valve_saturation), self.asymmetry, float(self.orifice),
        ])


def dead_zone(u, width):
    """Valve dead zone: nothing within +-width, then linear, reaching 1 at full command."""
    u = np.asarray(u, dtype=np.float64)
    if width == 0:
        return u
    return np.sign(u) * np.maximum(np.abs(u) - width, 0.0) / (1.0 - width)


def friction(v, coulomb, breakaway, stribeck_velocity, smoothing):
    """Coulomb + Stribeck friction force [N] opposing velocity v, smoothed near v = 0."""
    v = np.asarray(v, dtype=np.float64)
    level = coulomb + (breakaway - coulomb) * np.exp(-((v / stribeck_velocity) ** 2))
    return level * np.tanh(v / smoothing)


def backlash_force(gap, relative_velocity, half_width, stiffness, damping):
    """Joint force [N] for a rod-to-table offset ``gap``: zero inside the play."""
    gap = np.asarray(gap, dtype=np.float64)
    pen = np.sign(gap) * np.maximum(np.abs(gap) - half_width, 0.0)
    if half_width == 0:
        return stiffness * gap + damping * relative_velocity
    # The damping grows smoothly with penetration, so the force is continuous at closing.
    return stiffness * pen + damping * relative_velocity * np.tanh(np.abs(pen) / (0.1 * half_width))
