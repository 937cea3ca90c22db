"""Harmonic estimators behind one protocol, found by name in a registry.

``ls`` (exact least squares), ``sa`` (the paper's simulated annealing) and
``fft`` (spectral bins). Each is a small frozen dataclass with a ``fit(problem,
seed)`` method; :func:`shaketable.estimate` validates the input and calls it.
"""

from ._base import Estimator, Fit, Problem, available_methods, get_estimator, register
from .fft import FourierBins
from .ls import LeastSquares
from .sa import AnnealingInfo, SimulatedAnnealing

register(LeastSquares())
register(SimulatedAnnealing())
register(FourierBins())

__all__ = [
    "Estimator",
    "Fit",
    "Problem",
    "available_methods",
    "get_estimator",
    "register",
    "LeastSquares",
    "SimulatedAnnealing",
    "AnnealingInfo",
    "FourierBins",
]
