"""Online tracking: one update per sample, as a controller needs it.

``tracker(method, fs=..., f0=..., harmonics=6, **options)`` makes a tracker whose
``update(samples)`` takes one sample or a block and returns the current
:class:`~shaketable.harmonics.HarmonicEstimate`; ``track(signal, fs, f0=...,
method=...)`` runs a whole record and returns a :class:`Track` with the history.
"""

from __future__ import annotations

from ..errors import InvalidParameterError, InvalidTypeError
from ._base import Tracker, forgetting_factor
from .history import Track, convergence_time, total_vector_error, track
from .kalman import KalmanTracker
from .nlms import NLMSTracker
from .rls import RLSTracker
from .sa import SATracker

TRACKERS: dict[str, type[Tracker]] = {
    "sa": SATracker,
    "rls": RLSTracker,
    "nlms": NLMSTracker,
    "kalman": KalmanTracker,
}


def tracker(method="sa", *, fs, f0, harmonics=6, **options) -> Tracker:
    """A new tracker by name: ``sa``, ``rls``, ``nlms`` or ``kalman``; options go to its class."""
    if not isinstance(method, str):
        raise InvalidTypeError(f"method={method!r} must be a tracker name")
    try:
        cls = TRACKERS[method]
    except KeyError:
        raise InvalidParameterError(
            f"method={method!r} is not a tracker; choose one of {', '.join(sorted(TRACKERS))}"
        ) from None
    try:
        return cls(fs=fs, f0=f0, harmonics=harmonics, **options)
    except TypeError as exc:
        if "unexpected keyword" in str(exc):
            raise InvalidParameterError(f"tracker {method!r}: {exc}".replace("__init__() ", "")) from None
        raise


__all__ = [
    "tracker",
    "track",
    "Track",
    "Tracker",
    "TRACKERS",
    "convergence_time",
    "total_vector_error",
    "forgetting_factor",
    "SATracker",
    "RLSTracker",
    "NLMSTracker",
    "KalmanTracker",
]
