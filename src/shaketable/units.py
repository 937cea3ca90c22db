"""Units of a channel: the spellings files use, and conversion between acceleration units.

Files write one unit many ways (``m/s^2``, ``m/s²``, ``m/s2``, ``m s^-2``, ``g``, ``gn``);
:func:`canonical` maps each acceleration spelling to one name (``m/s^2``, ``mm/s^2``,
``cm/s^2``, ``g``, ``ft/s^2``, ``in/s^2``) and leaves any other unit (``V``, ``mV/g``) as
written. SI inside: a channel read with ``unit="g"`` is converted to m/s^2 unless an
output unit is asked for (``docs/conventions.md``).
"""

from __future__ import annotations

import re

__all__ = ["STANDARD_GRAVITY", "ACCELERATION_UNITS", "canonical", "is_acceleration", "factor", "label"]

STANDARD_GRAVITY = 9.80665  # m/s^2 per g (CGPM 1901)

# Metres per second squared in one of each unit.
ACCELERATION_UNITS = {
    "m/s^2": 1.0,
    "mm/s^2": 1e-3,
    "cm/s^2": 1e-2,
    "g": STANDARD_GRAVITY,
    "ft/s^2": 0.3048,
    "in/s^2": 0.0254,
}

_G = {"g", "gn", "g0", "g_n", "gs"}
_GAL = {"gal", "galileo"}


def _squeeze(unit: str) -> str:
    u = unit.strip().replace("²", "^2").replace("**", "^").replace("·", "*").replace(" ", "")
    u = u.replace("sec", "s").replace("/s/s", "/s^2")
    u = re.sub(r"s\^?2$", "s^2", u)  # m/s2 -> m/s^2
    u = re.sub(r"^(\w+)[*.]?s\^?-2$", r"\1/s^2", u)  # m*s^-2, m.s-2, ms^-2 -> m/s^2
    return u


def canonical(unit: str | None) -> str:
    """The canonical name of a unit.

    The canonical name of an acceleration unit (``"m/s²"`` -> ``"m/s^2"``, ``"gn"`` -> ``"g"``);
    any other unit stripped, as written; ``""`` for no unit.

    Parameters
    ----------
    unit : str or None
        The unit as a file or a user writes it.

    Returns
    -------
    str
        A key of :data:`ACCELERATION_UNITS`, the other unit as written (stripped), or ``""``.
    """
    if unit is None:
        return ""
    text = str(unit).strip()
    if not text:
        return ""
    u = _squeeze(text)
    if u.lower() in _G:
        return "g"
    if u.lower() in _GAL:
        return "cm/s^2"
    for name in ACCELERATION_UNITS:
        if u.lower() == name:
            return name
    return text


def is_acceleration(unit: str | None) -> bool:
    """Whether ``unit`` is one of the acceleration units (any spelling).

    Parameters
    ----------
    unit : str or None
        The unit.

    Returns
    -------
    bool
        True when its :func:`canonical` name is in :data:`ACCELERATION_UNITS`.
    """
    return canonical(unit) in ACCELERATION_UNITS


def factor(source: str | None, target: str | None) -> float:
    """The number that turns samples in ``source`` into samples in ``target`` (both acceleration units).

    Parameters
    ----------
    source, target : str or None
        Acceleration units, in any spelling :func:`canonical` knows.

    Returns
    -------
    float
        The factor: samples in ``target`` are samples in ``source`` times it.
    """
    return ACCELERATION_UNITS[canonical(source)] / ACCELERATION_UNITS[canonical(target)]


def label(unit: str | None) -> str:
    """A unit for an axis label or a column header: ``" [m/s^2]"``, or ``""`` when there is none.

    Parameters
    ----------
    unit : str or None
        The unit.

    Returns
    -------
    str
        Its :func:`canonical` name in brackets after a space, or ``""``.
    """
    u = canonical(unit)
    return f" [{u}]" if u else ""
