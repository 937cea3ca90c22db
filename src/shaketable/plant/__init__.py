"""The shaking-table simulator: valve-controlled cylinder (eqs. 1-4, Table 1), the
three-variable controller (section 2.2) and the nonlinearities that distort the response."""

from .controller import ControllerParameters, closed_loop_poles, closed_loop_response, linear_plant
from .nonlinearities import Nonlinearities, backlash_force, dead_zone, friction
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
    "dead_zone",
    "friction",
    "backlash_force",
]
