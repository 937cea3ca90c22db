"""shaketable: harmonic distortion of hydraulic servo shaking tables.

Estimate the amplitude and phase of every harmonic of a shaking table's
acceleration (Yao, Wan and Fu, "Acceleration Harmonic Estimation for Hydraulic
Servo Shaking Table by Using Simulated Annealing Algorithm").

>>> import numpy as np, shaketable
>>> t = np.arange(1000) / 1000.0
>>> a = 4 * np.sin(2 * np.pi * 5 * t) + 0.5 * np.sin(2 * np.pi * 15 * t + 0.3)
>>> est = shaketable.estimate(a, 1000.0, f0=5.0, method="ls")
>>> round(est.thd, 4)
0.125
"""

from . import paper
from .distortion import sine_distortion, thd_f, thd_r
from .errors import (
    InputFileError,
    InvalidParameterError,
    InvalidSignalError,
    InvalidTypeError,
    MissingFileError,
    ShaketableError,
)
from .cancellation import CancellationResult, cancel
from .estimation import estimate
from .estimators import available_methods, get_estimator, register
from .harmonics import (
    HarmonicEstimate,
    amplitude_phase_to_weights,
    regressor,
    synthesize,
    weights_to_amplitude_phase,
    wrap_phase,
)

from .diagnostics import Diagnostic, WarningCode
from .plant import SimulationResult, Sine, simulate
from .sweeps import SweepResult, sweep
from .stepped import DwellResult, dwells
from .tracking import Track, track, tracker
from .trends import TrendResult, trend
from .verdict import Check, Spec, Verdict, evaluate

__version__ = "0.1.0"

# Sub-packages a notebook reaches as attributes (shaketable.io.read_signal, shaketable.batch.batch, ...),
# imported on first use so that ``import shaketable`` stays light (numba loads only when a kernel runs).
_SUBMODULES = ("accuracy", "batch", "checks", "diagnostics", "distortion", "estimators", "frequency", "harmonics",
               "io", "plant", "plotting", "records", "report", "reproduce", "robust", "signals", "stepped", "sweeps",
               "tracking", "trends", "uncertainty", "units", "verdict")


def __getattr__(name):
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    if name == "read_signal":
        from .io import read_signal

        return read_signal
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_SUBMODULES) | {"read_signal"})

__all__ = [
    "estimate",
    "tracker",
    "track",
    "Track",
    "simulate",
    "Sine",
    "SimulationResult",
    "cancel",
    "CancellationResult",
    "sweep",
    "SweepResult",
    "dwells",
    "DwellResult",
    "trend",
    "TrendResult",
    "Spec",
    "Check",
    "Verdict",
    "evaluate",
    "read_signal",
    "Diagnostic",
    "WarningCode",
    "HarmonicEstimate",
    "regressor",
    "synthesize",
    "weights_to_amplitude_phase",
    "amplitude_phase_to_weights",
    "wrap_phase",
    "thd_f",
    "thd_r",
    "sine_distortion",
    "available_methods",
    "get_estimator",
    "register",
    "ShaketableError",
    "InvalidParameterError",
    "InvalidSignalError",
    "InvalidTypeError",
    "InputFileError",
    "MissingFileError",
    "__version__",
]
