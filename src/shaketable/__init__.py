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

import importlib
from typing import TYPE_CHECKING

from . import paper
from .diagnostics import Diagnostic, WarningCode
from .distortion import sine_distortion, thd_f, thd_r
from .errors import (
    InputFileError,
    InvalidParameterError,
    InvalidSignalError,
    InvalidTypeError,
    MissingFileError,
    ShaketableError,
)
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

if TYPE_CHECKING:  # what __getattr__ serves, for type checkers and editors (never executed; "x as x": a re-export)
    from . import accuracy as accuracy
    from . import batch as batch
    from . import checks as checks
    from . import estimators as estimators
    from . import frequency as frequency
    from . import harmonics as harmonics
    from . import io as io
    from . import plant as plant
    from . import plotting as plotting
    from . import records as records
    from . import report as report
    from . import reproduce as reproduce
    from . import robust as robust
    from . import signals as signals
    from . import stepped as stepped
    from . import sweeps as sweeps
    from . import tracking as tracking
    from . import trends as trends
    from . import uncertainty as uncertainty
    from . import units as units
    from . import verdict as verdict
    from .cancellation import CancellationResult, cancel
    from .io import read_signal
    from .plant import SimulationResult, Sine, simulate
    from .stepped import DwellResult, dwells
    from .sweeps import SweepResult, sweep
    from .tracking import Track, track, tracker
    from .trends import TrendResult, trend
    from .verdict import Check, Spec, Verdict, evaluate

__version__ = "0.1.0"

# Sub-packages a notebook reaches as attributes (shaketable.io.read_signal, shaketable.batch.batch, ...),
# imported on first use so that ``import shaketable`` stays light (numba loads only when a kernel runs).
_SUBMODULES: tuple[str, ...] = (
    "accuracy", "batch", "checks", "diagnostics", "distortion", "estimators", "frequency", "harmonics", "io", "plant",
    "plotting", "records", "report", "reproduce", "robust", "signals", "stepped", "sweeps", "tracking", "trends",
    "uncertainty", "units", "verdict",
)
# The API of the other analyses, imported on first use too: a fresh `shaketable estimate` (issue 16's
# start-up target) does not execute the simulator, the sweeps, the trackers, ... (about 30 ms).
_LAZY: dict[str, str] = {
    "cancel": "cancellation", "CancellationResult": "cancellation",
    "simulate": "plant", "Sine": "plant", "SimulationResult": "plant",
    "sweep": "sweeps", "SweepResult": "sweeps",
    "dwells": "stepped", "DwellResult": "stepped",
    "track": "tracking", "tracker": "tracking", "Track": "tracking",
    "trend": "trends", "TrendResult": "trends",
    "evaluate": "verdict", "Spec": "verdict", "Check": "verdict", "Verdict": "verdict",
    "read_signal": "io",
}


def __getattr__(name: str) -> object:
    """A sub-package (``_SUBMODULES``) or a name of the other analyses (``_LAZY``), imported on first use."""
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The package's names, the lazily imported ones included."""
    return sorted(set(globals()) | set(_SUBMODULES) | set(_LAZY))


__all__ = [
    "paper",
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
