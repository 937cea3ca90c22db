"""Online tracking: one update per sample, as a controller needs it.

``tracker(method, fs=..., f0=..., harmonics=6, **options)`` makes a tracker whose
``update(samples)`` takes one sample or a block and returns the current
:class:`~shaketable.harmonics.HarmonicEstimate`; ``track(signal, fs, f0=...,
method=...)`` runs a whole record and returns a :class:`Track` with the history.
A tracker's options are its class's keyword parameters (``tracker_options(cls)``); an
option it does not declare is refused by name, with the ones it does.
"""

from __future__ import annotations

from ._base import Tracker, forgetting_factor
from ._registry import TRACKERS, tracker, tracker_options
from .history import Track, convergence_time, total_vector_error, track
from .kalman import KalmanTracker
from .nlms import NLMSTracker
from .rls import RLSTracker
from .sa import SATracker

__all__ = [
    "tracker",
    "track",
    "Track",
    "Tracker",
    "TRACKERS",
    "tracker_options",
    "convergence_time",
    "total_vector_error",
    "forgetting_factor",
    "SATracker",
    "RLSTracker",
    "NLMSTracker",
    "KalmanTracker",
]
