"""The trackers by name, and the options each one declares (its class's keyword parameters)."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

from ..errors import InvalidParameterError, InvalidTypeError
from ._base import Tracker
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

# What every tracker takes from ``tracker()``'s own parameters: not an option.
_COMMON = ("fs", "f0", "harmonics")


def tracker_class(method: str) -> type[Tracker]:
    """The class of tracker ``method``.

    Parameters
    ----------
    method : str
        ``sa``, ``rls``, ``nlms`` or ``kalman``.

    Returns
    -------
    type
        Its :class:`~shaketable.tracking.Tracker` subclass.

    Raises
    ------
    InvalidTypeError
        ``method`` is not a string.
    InvalidParameterError
        ``method`` names no tracker.
    """
    if not isinstance(method, str):
        raise InvalidTypeError(f"method={method!r} must be a tracker name")
    try:
        return TRACKERS[method]
    except KeyError:
        raise InvalidParameterError(
            f"method={method!r} is not a tracker; choose one of {', '.join(sorted(TRACKERS))}"
        ) from None


def tracker_options(cls: type[Tracker]) -> tuple[str, ...]:
    """The options ``cls`` declares: the keyword parameters of its constructor but fs, f0 and harmonics.

    Parameters
    ----------
    cls : type
        A :class:`~shaketable.tracking.Tracker` subclass.

    Returns
    -------
    tuple of str
        The options' names, in the constructor's order.
    """
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(name for name, p in inspect.signature(cls).parameters.items()
                 if p.kind in kinds and name not in _COMMON)


def check_options(method: str, options: Mapping[str, Any]) -> type[Tracker]:
    """Refuse an option tracker ``method`` does not declare, before anything is built or run.

    Parameters
    ----------
    method : str
        The tracker's name.
    options : mapping of str to object
        The options given for it.

    Returns
    -------
    type
        The tracker's class.

    Raises
    ------
    InvalidParameterError
        ``method`` names no tracker, or an option is not one of its class's.
    """
    cls = tracker_class(method)
    known = tracker_options(cls)
    unknown = [name for name in options if name not in known]
    if unknown:
        raise InvalidParameterError(
            f"tracker {method!r} has no option {', '.join(map(repr, unknown))}; its options are {', '.join(known)}")
    return cls


def tracker(method: str = "sa", *, fs: float, f0: float, harmonics: int = 6, **options: Any) -> Tracker:
    """A new tracker by name; ``options`` go to its class.

    Parameters
    ----------
    method : str, optional
        ``sa`` (default), ``rls``, ``nlms`` or ``kalman``.
    fs : float
        Sampling frequency [Hz].
    f0 : float
        The fundamental [Hz].
    harmonics : int, optional
        Harmonics tracked, 1..N (default 6).
    **options
        The options the tracker's class declares (e.g. ``offset``, ``forgetting``, ``seed`` for ``sa``); see
        :class:`SATracker`, :class:`RLSTracker`, :class:`NLMSTracker` and :class:`KalmanTracker`.

    Returns
    -------
    Tracker
        The tracker, with no sample seen yet.

    Raises
    ------
    InvalidParameterError
        ``method`` names no tracker, an option is not one of its class's, or a value is out of range.
    """
    cls = check_options(method, options)
    return cls(fs=fs, f0=f0, harmonics=harmonics, **options)
