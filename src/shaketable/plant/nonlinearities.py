"""The nonlinearities that make a table distort, each with its parameters, its documented range and its switch.

The formulas are the compiled kernel's own (``_kernels.plant``: :func:`opening`,
:func:`friction_level`), called here through numba's Python fallback-free dispatch, so the
functions a test plots and checks are the functions the simulator runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.layout import NONLINEAR, record
from ..errors import InvalidParameterError

# The range of every parameter a reviewer would accept for this table, with the reason
# (docs/plant.md); outside them a plant file is refused unless allowed explicitly.
RANGES = {
    "overlap_extend": (0.0, 0.05),  # servo-valve lap: critically lapped to a few percent of spool stroke
    "overlap_retract": (0.0, 0.05),
    "coulomb_friction": (0.0, 150.0),  # seals of a 40 mm cylinder at 8 MPa: up to ~6 % of A p_s
    "stribeck_friction": (0.0, 300.0),  # breakaway, up to twice the Coulomb level
    "stribeck_velocity": (1e-3, 0.02),  # m/s: seals in mineral oil reach their Coulomb level within ~1-20 mm/s
    "presliding": (5e-6, 5e-4),  # m, seals' presliding displacement (Dahl/LuGre literature: 10-100 um)
    "friction_asymmetry": (-0.5, 0.5),  # extending vs retracting friction, seal lips differ
    "backlash": (0.0, 5e-5),  # m, half play of a rod-end joint
    "contact_stiffness": (1e7, 1e9),  # N/m, a steel rod end and its mount
    "contact_damping": (0.0, 1e4),  # N s/m
    "flow_asymmetry": (-0.05, 0.05),  # metering edges of a symmetric valve: a few percent at most
    "noise_rms": (0.0, 1.0),  # m/s^2 on the accelerometer
}


@dataclass(frozen=True)
class Nonlinearities:
    """Switchable nonlinearities (SI units; a value of 0 switches one off).

    Attributes
    ----------
    overlap_extend, overlap_retract : float
        Spool overlap on each side of null, as a fraction of full opening: the metering
        opening is x - w tanh(x / w), a dead zone with a smooth edge (zero flow gain at null,
        the full gain beyond the overlap).
    coulomb_friction, stribeck_friction : float
        Coulomb force and breakaway (static) force [N] of the seals; breakaway >= Coulomb.
    stribeck_velocity : float
        Velocity scale of the Stribeck decay [m/s].
    presliding : float
        Presliding displacement of the seals [m]: the Dahl model's friction is a spring of
        stiffness Coulomb / presliding that saturates at the Coulomb/Stribeck level, so a
        velocity reversal is a smooth transition, not a jump.
    friction_asymmetry : float
        Friction is (1 + a) times the level when extending and (1 - a) when retracting.
    backlash : float
        Half-width of the play in the joint between rod and table [m].
    contact_stiffness, contact_damping : float
        Stiffness [N/m] and damping [N s/m] of that joint (outside the play).
    valve_saturation : bool
        Limit the spool to its stroke, |x_v| <= 1.
    flow_asymmetry : float
        Flow gain (1 + a/2) K_q through the extending edges and (1 - a/2) K_q through the retracting ones.
    orifice : bool
        Use the orifice law q = K_q x_v sqrt((p_s - sign(x_v) p_L) / p_s); off: its linearisation, eq. (1).
    noise_rms : float
        RMS of white measurement noise on the accelerometer [m/s^2] (seeded).
    """

    overlap_extend: float = 0.005
    overlap_retract: float = 0.005
    coulomb_friction: float = 60.0
    stribeck_friction: float = 90.0
    stribeck_velocity: float = 0.01
    presliding: float = 5e-5
    friction_asymmetry: float = 0.0
    backlash: float = 0.0
    contact_stiffness: float = 2e8
    contact_damping: float = 2e3
    valve_saturation: bool = True
    flow_asymmetry: float = 0.0
    orifice: bool = True
    noise_rms: float = 0.01

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("bool", bool):
                if not isinstance(value, (bool, np.bool_)):
                    raise InvalidParameterError(f"{f.name}={value!r} must be True or False")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidParameterError(f"{f.name}={value!r} is not valid; it must be a finite number")
            if value < 0 and f.name not in ("friction_asymmetry", "flow_asymmetry"):
                raise InvalidParameterError(f"{f.name}={value!r} is not valid; it must be >= 0")
        for name in ("overlap_extend", "overlap_retract"):
            if getattr(self, name) >= 0.5:
                raise InvalidParameterError(f"{name}={getattr(self, name)} must be below 0.5 of full opening")
        for name in ("friction_asymmetry", "flow_asymmetry"):
            if abs(getattr(self, name)) >= 1.0:
                raise InvalidParameterError(f"{name}={getattr(self, name)} must be in (-1, 1)")
        if self.stribeck_friction < self.coulomb_friction:
            raise InvalidParameterError(
                f"stribeck_friction={self.stribeck_friction} N must be >= coulomb_friction={self.coulomb_friction} N"
            )
        for name in ("stribeck_velocity", "presliding", "contact_stiffness"):
            if getattr(self, name) <= 0:
                raise InvalidParameterError(f"{name}={getattr(self, name)} must be > 0")

    @classmethod
    def linear(cls) -> Nonlinearities:
        """Everything off: the plant of eqs. (1)-(3) (a stiff joint without play).

        Returns
        -------
        Nonlinearities
            Every nonlinearity and the noise switched off.
        """
        return cls(overlap_extend=0.0, overlap_retract=0.0, coulomb_friction=0.0, stribeck_friction=0.0,
                   friction_asymmetry=0.0, backlash=0.0, valve_saturation=False, flow_asymmetry=0.0, orifice=False,
                   noise_rms=0.0)

    def with_(self, **changes: Any) -> Nonlinearities:
        """A copy with some parameters changed.

        Parameters
        ----------
        **changes
            Parameters by name.

        Returns
        -------
        Nonlinearities
            The copy (checked as any other).
        """
        return replace(self, **changes)

    def out_of_range(self) -> list[str]:
        """The parameters outside their documented range (:data:`RANGES`).

        Returns
        -------
        list of str
            Each as ``name=value (lo..hi)``; empty when all are inside.
        """
        out = []
        for name, (lo, hi) in RANGES.items():
            value = getattr(self, name)
            if value != 0 and not lo <= value <= hi:  # 0 switches one off (or is refused where it cannot be)
                out.append(f"{name}={value:g} ({lo:g}..{hi:g})")
        return out

    def record(self) -> NDArray[Any]:
        """The kernels' NONLINEAR record (``_kernels.layout``).

        Returns
        -------
        numpy.ndarray
            A one-element NONLINEAR record.
        """
        return record(
            NONLINEAR, overlap_extend=self.overlap_extend, overlap_retract=self.overlap_retract,
            coulomb=self.coulomb_friction, breakaway=self.stribeck_friction, stribeck_velocity=self.stribeck_velocity,
            presliding=self.presliding, friction_asymmetry=self.friction_asymmetry, backlash=self.backlash,
            contact_stiffness=self.contact_stiffness, contact_damping=self.contact_damping,
            valve_saturation=float(self.valve_saturation), flow_asymmetry=self.flow_asymmetry,
            orifice=float(self.orifice),
        )


def opening(x: ArrayLike, nonlinearities: Nonlinearities) -> NDArray[np.float64]:
    """The metering opening the kernel uses for spool positions ``x`` (its smooth dead zone).

    x - w tanh(x / w), with w the overlap on the side of ``x``: the compiled
    ``_kernels.plant.opening`` itself.

    Parameters
    ----------
    x : array_like
        Spool positions [fraction of full opening].
    nonlinearities : Nonlinearities
        Its overlaps.

    Returns
    -------
    numpy.ndarray
        The openings, shaped as ``x``.
    """
    from .._kernels import plant as kernel

    nl = nonlinearities.record()[0]
    return np.array([kernel.opening(float(v), nl) for v in np.ravel(x)]).reshape(np.shape(x))


def steady_friction(v: ArrayLike, nonlinearities: Nonlinearities) -> NDArray[np.float64]:
    """The Dahl model's friction at a steady velocity ``v``: the kernel's level, signed.

    (Coulomb + (breakaway - Coulomb) exp(-(v / v_s)^2)) (1 +- asymmetry): the compiled
    ``_kernels.plant.friction_level`` itself.

    Parameters
    ----------
    v : array_like
        Piston velocities [m/s].
    nonlinearities : Nonlinearities
        Its friction parameters.

    Returns
    -------
    numpy.ndarray
        The friction [N], shaped as ``v`` (0 at rest and with the friction off).
    """
    from .._kernels import plant as kernel

    nl = nonlinearities.record()[0]
    if nonlinearities.coulomb_friction == 0:
        return np.zeros(np.shape(v))
    values = [math.copysign(kernel.friction_level(float(u), nl), u) if u != 0 else 0.0 for u in np.ravel(v)]
    return np.array(values).reshape(np.shape(v))
