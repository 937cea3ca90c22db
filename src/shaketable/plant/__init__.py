"""The shaking-table simulator.

The valve-controlled cylinder (eqs. 1-4, Table 1), the three-variable controller (section 2.2)
and the nonlinearities that distort the response. Calibrating the nonlinearities to a measured
spectrum is :mod:`shaketable.calibration` (above the analysis; the plant knows only the table
file it leaves, :mod:`shaketable.plant.calibration`).
"""

from .controller import ControllerParameters, closed_loop_poles, closed_loop_response, linear_plant
from .loop import ClosedLoop
from .nonlinearities import RANGES, Nonlinearities, opening, steady_friction
from .parameters import PlantParameters
from .simulation import SIGNALS, SimulationResult, Sine, simulate

__all__ = [
    "PlantParameters",
    "ControllerParameters",
    "Nonlinearities",
    "Sine",
    "simulate",
    "SimulationResult",
    "SIGNALS",
    "closed_loop_response",
    "closed_loop_poles",
    "linear_plant",
    "ClosedLoop",
    "RANGES",
    "opening",
    "steady_friction",
]
