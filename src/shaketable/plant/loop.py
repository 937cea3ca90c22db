"""One closed-loop session of the table: validated once, run by ``simulate`` and by ``cancel`` alike.

:class:`ClosedLoop` holds the plant, controller and nonlinearities, builds the kernels'
records once, starts the table where a table controller starts it (at rest at its
equilibrium: weight held, displacement centred up to the loop's static error, no
velocity) and runs the compiled loop (``_kernels.plant.run``) with an in-loop command: samples
given in advance (``layout.SamplesCommand``) or the canceller (``layout.CancellerState``). Each
period's record comes back as named fields (``layout.SAMPLE``), what the run reports as a
:class:`~shaketable._kernels.layout.Status` decoded once into :class:`LoopRun`, and into warnings
in one place (:meth:`LoopRun.warnings`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate
from .._kernels.layout import N_CONTROL, N_STATES, CancellerState, SamplesCommand, Status
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InvalidParameterError
from .controller import ControllerParameters, closed_loop_poles
from .nonlinearities import Nonlinearities
from .parameters import PlantParameters

__all__ = ["ClosedLoop", "LoopRun", "SUBSTEPS", "MAX_PERIODS"]

# RK4 steps per control period (83 us at 1 kHz): docs/plant.md, "Integration".
SUBSTEPS = 12
# At most this many control periods in one run (about 3 hours at 1 kHz; memory of its record).
MAX_PERIODS = 10_000_000


@dataclass(frozen=True, eq=False)
class LoopRun:
    """What one run of the loop recorded.

    Attributes
    ----------
    samples : numpy.ndarray
        (n,) records of ``_kernels.layout.SAMPLE``, one per control period: ``samples["acceleration"]``
        is the recorded acceleration, and so on for every signal of ``layout.COLUMNS``.
    status : Status
        What happened (end stops, clipping, divergence).
    diverged_at : int
        The control period where a diverged run stopped.
    valve_command : float
        The valve command held at the end (the next run may start from it).
    """

    samples: NDArray[Any]
    status: Status
    diverged_at: int
    valve_command: float

    def warnings(self, loop: ClosedLoop) -> tuple[Diagnostic, ...]:
        """The status as warnings, the one place their words are written.

        Parameters
        ----------
        loop : ClosedLoop
            The loop that ran (its limits are quoted).

        Returns
        -------
        tuple of Diagnostic
            One warning per condition met.
        """
        plant, controller = loop.plant, loop.controller
        found = []
        if Status.STROKE in self.status:
            found.append(Diagnostic(WarningCode.STROKE_REACHED, "the table saturated: the piston reached the end "
                                    f"of its stroke (+-{1e3 * plant.stroke / 2:g} mm)"))
        if Status.COMMAND_CLIPPED in self.status:
            found.append(Diagnostic(WarningCode.COMMAND_CLIPPED,
                                    "the table saturated: the valve command was clipped at the D/A range (+-1)"))
        if Status.SPOOL_LIMIT in self.status:
            found.append(Diagnostic(WarningCode.SPOOL_LIMIT, "the table saturated: the spool reached its stroke "
                                    "(full flow)"))
        if Status.SENSOR_CLIPPED in self.status:
            found.append(Diagnostic(
                WarningCode.SENSOR_CLIPPED,
                f"a sensor saturated: the acceleration or displacement exceeded its A/D range "
                f"(+-{controller.acceleration_range:g} m/s^2, +-{1e3 * controller.displacement_range:g} mm) "
                "and was clipped"))
        return tuple(found)


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """The table in its control loop, ready to run (every parameter checked here, once).

    Attributes
    ----------
    plant : PlantParameters
        The table.
    controller : ControllerParameters
        Its three-variable controller.
    nonlinearities : Nonlinearities
        What distorts it.
    substeps : int
        RK4 steps per control period (1..1000).
    """

    plant: PlantParameters = field(default_factory=PlantParameters)
    controller: ControllerParameters = field(default_factory=ControllerParameters)
    nonlinearities: Nonlinearities = field(default_factory=Nonlinearities)
    substeps: int = SUBSTEPS

    def __post_init__(self) -> None:
        for value, cls in ((self.plant, PlantParameters), (self.controller, ControllerParameters),
                           (self.nonlinearities, Nonlinearities)):
            if not isinstance(value, cls):
                raise InvalidParameterError(f"{value!r} is not a {cls.__name__}")
        object.__setattr__(self, "substeps", _validate.integer(self.substeps, "substeps", minimum=1, maximum=1000))

    @property
    def rate(self) -> float:
        """The control rate [Hz]."""
        return self.controller.rate

    @cached_property
    def records(self) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
        """(PLANT, NONLINEAR, CONTROL) records of the kernels."""
        return self.plant.record(), self.nonlinearities.record(), self.controller.record(self.plant)

    @cached_property
    def unstable(self) -> float | None:
        """The largest pole radius of the linear closed loop when it is >= 1 (unstable), else None."""
        radius = float(np.abs(closed_loop_poles(self.plant, self.controller)).max())
        return radius if radius >= 1.0 else None

    def equilibrium(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """The state at rest with a zero command.

        A vertical table holds its weight: the load pressure carries it, the spool supplies the
        leakage, and the displacement sits at the position error that commands that spool opening.

        Returns
        -------
        x : numpy.ndarray
            The plant's state (``layout.N_STATES``).
        ctrl : numpy.ndarray
            The controller's state (``layout.N_CONTROL``).
        u : float
            The held valve command.

        Raises
        ------
        InvalidParameterError
            When the supply cannot hold the table's weight.
        """
        p, nl, c = self.plant, self.nonlinearities, self.controller
        x = np.zeros(N_STATES)
        ctrl = np.zeros(N_CONTROL)
        pl = p.static_load_pressure
        if pl == 0.0:
            return x, ctrl, 0.0
        if pl >= p.supply_pressure - p.return_pressure:
            raise InvalidParameterError(
                f"the table's load ({p.total_mass:g} kg at g = {p.gravity:g} m/s^2) needs {pl / 1e6:.3g} MPa, more "
                f"than the supply ({p.supply_pressure / 1e6:g} MPa) can hold"
            )
        flow = (p.flow_pressure_coefficient + p.leakage) * pl  # what the valve must supply at rest
        drop = p.supply_pressure - p.return_pressure
        head = math.sqrt((drop - pl) / drop) if nl.orifice else 1.0
        needed = flow / (p.rated_flow * (1.0 + 0.5 * nl.flow_asymmetry) * head)  # the opening that supplies it
        from .._kernels import plant as kernel

        nrec = self.records[1][0]
        lo, hi = 0.0, 1.0
        for _ in range(80):  # the spool position of that opening (the opening is monotonic)
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if kernel.opening(mid, nrec) < needed else (lo, mid)
        u = 0.5 * (lo + hi)
        kdf = c.gains(p)[3]
        d = -u / kdf  # u = -Kdf d at rest (no reference, no velocity, no acceleration)
        joint = (p.table_mass + p.specimen_mass) * p.gravity / nl.contact_stiffness
        x[0], x[1] = u, pl
        x[4] = d
        x[2] = d + joint + (nl.backlash if nl.backlash > 0 else 0.0)
        x[7] = d - (p.specimen_mass * p.gravity / p.specimen_stiffness if p.specimen_mass > 0 else 0.0)
        ctrl[3] = -2.0 * math.pi * c.velocity_crossover * d  # v_f = w + w_c d = 0
        return x, ctrl, u

    def run(self, n_periods: int, command: SamplesCommand | CancellerState, *, noise: ArrayLike | None = None,
            open_loop: bool = False,
            start: tuple[ArrayLike, ArrayLike, float] | Sequence[Any] | None = None) -> LoopRun:
        """Run ``n_periods`` control periods from the equilibrium (or ``start``).

        Parameters
        ----------
        n_periods : int
            Control periods to run.
        command : SamplesCommand or CancellerState
            Where each period's command comes from (``_kernels.layout``): samples given in advance, or the
            in-loop canceller's state (updated in place).
        noise : array_like, optional
            (n_periods,) accelerometer noise [m/s^2]; default none.
        open_loop : bool
            The command is the valve command itself.
        start : (x, ctrl, u), optional
            The plant's state, the controller's state and the held valve command to start from.

        Returns
        -------
        LoopRun
            Every period's record and what the run reports.

        Raises
        ------
        InvalidParameterError
            For a number of periods out of range or noise of the wrong shape.
        """
        from .._kernels import plant as kernel

        n = _validate.integer(n_periods, "n_periods", minimum=1, maximum=MAX_PERIODS)
        noise = np.zeros(n) if noise is None else np.ascontiguousarray(noise, dtype=np.float64)
        if noise.shape != (n,):
            raise InvalidParameterError(f"noise has shape {noise.shape}; it must be ({n},)")
        x, ctrl, u = self.equilibrium() if start is None else (np.array(start[0], dtype=float),
                                                               np.array(start[1], dtype=float), float(start[2]))
        p, nl, c = self.records
        result = kernel.run(periods=n, plant=p, nonlinear=nl, control=c, noise=noise, substeps=self.substeps,
                            open_loop=bool(open_loop), state=x, controller_state=ctrl, valve_command=u,
                            command=command)
        return LoopRun(samples=result.samples, status=Status.decode(result.status),
                       diverged_at=int(result.status[0]["diverged_at"]), valve_command=result.valve_command)
