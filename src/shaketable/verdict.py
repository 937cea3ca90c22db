"""Tolerances and a verdict: a test specification (:class:`Spec`), its checks on a result, pass or fail.

A specification holds the limits a test sets on a record's harmonics: the fundamental's
amplitude within a tolerance of the expected one, THD_F (eq. 14) at most a percentage, any
harmonic at most a limit (absolute, in the signal's unit, or a percentage of A1), and the
fundamental's phase against a reference channel within a tolerance of the expected phase.
:func:`evaluate` turns it and a result into a :class:`Verdict`: one :class:`Check` per limit,
each with its measured value, limit and outcome. The rules (docs/verdict.md):

* **a limit is met with equality**: ``measured <= limit`` passes (two-sided checks:
  ``|measured - expected| <= limit``), compared exactly, in the unit the limit is written in;
* **no limits, no verdict**: an empty specification gives ``None``, never a vacuous pass;
* **a measurement that is undefined fails**: THD or a percentage of A1 without a fundamental,
  a phase without a reference phase, give ``measured=None``, ``passed=False`` and a note;
* **one setting, one place**: an option and the specification file setting the same key (for
  ``max_harmonic``, the same order) is refused, and so is an order given twice;
* **the phase** is the fundamental's against the reference's (``est.reference["phase"]``,
  positive when the signal leads), within ``phase_tolerance`` degrees of ``expect_phase``, the
  difference wrapped to [-180, 180).

Limits are in the units the specification is written in (percent, degrees, the signal's
unit), and so are the checks' numbers, each naming its unit: the one place where shaketable
reports percent and degrees rather than fractions and radians, so that a check reads against
the file that set it.
"""

from __future__ import annotations

import math
import numbers
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, TypeVar

from .errors import InvalidParameterError, InvalidTypeError, MissingFileError
from .harmonics import HarmonicEstimate

if TYPE_CHECKING:
    from .stepped import DwellResult
    from .sweeps import SweepResult

__all__ = ["Check", "Spec", "Verdict", "Measured", "checks_of", "evaluate", "from_estimate", "parse_harmonic_limit",
           "register_evaluation"]

MAX_PERCENT = 1000.0
MAX_ORDER = 10_000  # estimation.MAX_HARMONICS
MAX_PHASE_TOLERANCE = 180.0  # degrees: beyond this every phase passes
MAX_EXPECT_PHASE = 360.0

# The keys of a specification file, each with the option that sets the same limit.
OPTIONS = {
    "expect_amplitude": "--expect-amplitude",
    "amplitude_tolerance": "--amplitude-tolerance",
    "max_thd": "--max-thd",
    "max_harmonic": "--max-harmonic",
    "phase_tolerance": "--phase-tolerance",
    "expect_phase": "--expect-phase",
}
KEYS = tuple(OPTIONS) + ("name", "description")

_HARMONIC = re.compile(r"^\s*([+-]?\d+)\s*=\s*(.*?)\s*(%?)\s*$")


def _number(value: object, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidTypeError(f"{key}={value!r} is not a number")
    try:
        return float(value)
    except OverflowError:
        raise InvalidParameterError(f"{key} is too large to be a float") from None


def _limit(value: object, key: str, unit: str, maximum: float | None, what: str = "a limit") -> float:
    """A limit > 0 (and <= maximum): a zero limit is met only by a noiseless record, a negative or NaN one never."""
    value = _number(value, key)
    upper = f" and <= {maximum:g}" if maximum is not None else ""
    if not math.isfinite(value) or value <= 0.0 or (maximum is not None and value > maximum):
        option = OPTIONS.get(key) or f"--max-harmonic {key.split()[-1]}=LIMIT{'%' if unit else ''}"
        raise InvalidParameterError(f"{key}={value:g}{unit} ({option}) is out of range; {what} must be "
                                    f"finite, > 0{upper}{unit}")
    return value


def parse_harmonic_limit(text: str, where: str = "--max-harmonic") -> tuple[int, float, bool]:
    """``"N=LIMIT"`` (absolute, in the signal's unit) or ``"N=LIMIT%"`` (percent of A1) -> (order, limit, percent).

    Parameters
    ----------
    text : str
        ``"N=LIMIT"`` or ``"N=LIMIT%"``, e.g. ``"3=5%"`` (5 % of A1) or ``"5=0.1"`` (in the signal's unit).
    where : str
        Where the text came from, for the error message (default ``"--max-harmonic"``).

    Returns
    -------
    tuple of (int, float, bool)
        The harmonic order, the limit, and whether the limit is a percentage of A1.

    Raises
    ------
    InvalidTypeError
        ``text`` is not a string.
    InvalidParameterError
        ``text`` is not of the form ``N=LIMIT`` or ``N=LIMIT%``.
    """
    if not isinstance(text, str):
        raise InvalidTypeError(f"{where} {text!r} is not text; give N=LIMIT or N=LIMIT%")
    m = _HARMONIC.match(text)
    try:
        if m is None:
            raise ValueError
        order, limit = int(m.group(1)), float(m.group(2))
    except ValueError:
        raise InvalidParameterError(f"{where} {text!r} is not N=LIMIT or N=LIMIT%; e.g. 3=5% (5 % of A1) or 5=0.1 "
                                    "(in the signal's unit)") from None
    return order, limit, bool(m.group(3))


def _harmonic_value(value: object, order: object, where: str) -> tuple[float, bool]:
    """A ``max_harmonic`` table's value: a number (absolute) or a string ``"LIMIT"`` / ``"LIMIT%"``."""
    if isinstance(value, str):
        _, limit, percent = parse_harmonic_limit(f"{order}={value}", where)
        return limit, percent
    return _number(value, f"max_harmonic {order}"), False


def _order(key: object, where: str) -> int:
    if isinstance(key, bool) or not isinstance(key, (numbers.Integral, str)):
        raise InvalidTypeError(f"{where}: harmonic order {key!r} is not an integer")
    try:
        return int(key)
    except ValueError:
        raise InvalidParameterError(f"{where}: harmonic order {key!r} is not an integer; give e.g. 3 = \"5%\"") \
            from None


def _harmonic_items(value: object, where: str) -> list[tuple[int, float, bool]]:
    """``max_harmonic`` as a table ``{3 = "5%", 5 = 0.1}``, a list of ``"N=LIMIT[%]"`` or one such string."""
    if isinstance(value, str):
        value = [value]
    if isinstance(value, dict):
        return [(_order(k, where), *_harmonic_value(v, k, where)) for k, v in value.items()]
    if isinstance(value, (list, tuple)):
        return [parse_harmonic_limit(v, where) for v in value]
    raise InvalidTypeError(f"{where}: max_harmonic={value!r} must be a table (max_harmonic = {{3 = \"5%\", 5 = 0.1}}) "
                           "or a list of \"N=LIMIT[%]\"")


def _collect(items: Iterable[tuple[int, float, bool]], where: str) -> dict[int, tuple[float, bool]]:
    """Order -> (limit, percent), each order once."""
    out: dict[int, tuple[float, bool]] = {}
    for order, limit, percent in items:
        if order in out:
            raise InvalidParameterError(f"{where}: harmonic {order} is given twice; give each order once")
        out[order] = (limit, percent)
    return out


@dataclass(frozen=True)
class Spec:
    """The limits of a test (all optional; none at all means no verdict).

    Attributes
    ----------
    expect_amplitude : float or None
        The fundamental's expected peak amplitude A1, in the unit of the numbers reported.
    amplitude_tolerance : float or None
        Percent of ``expect_amplitude`` that A1 may differ by; needs ``expect_amplitude`` (and the other way round).
    max_thd : float or None
        Largest THD_F (eq. 14, ``est.thd``) [%].
    max_harmonic : mapping of int to (float, bool)
        Order n >= 2 -> (limit, is_percent_of_A1): the largest A_n, absolute (the signal's unit) or in percent of A1.
    phase_tolerance : float or None
        Degrees the fundamental's phase against the reference channel may differ from ``expect_phase`` by.
    expect_phase : float
        The expected phase of the fundamental against the reference [deg] (default 0).
    name, description : str
        What the specification is called and says (a specification file's own words; no limit).
    """

    expect_amplitude: float | None = None
    amplitude_tolerance: float | None = None
    max_thd: float | None = None
    max_harmonic: Mapping[int, tuple[float, bool]] = field(default_factory=dict)
    phase_tolerance: float | None = None
    expect_phase: float = 0.0
    name: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        if self.expect_amplitude is not None:
            object.__setattr__(self, "expect_amplitude", _limit(self.expect_amplitude, "expect_amplitude", "", None,
                                                                "the expected amplitude"))
        if self.amplitude_tolerance is not None:
            object.__setattr__(self, "amplitude_tolerance", _limit(self.amplitude_tolerance, "amplitude_tolerance",
                                                                   " %", MAX_PERCENT, "a tolerance"))
        if (self.expect_amplitude is None) != (self.amplitude_tolerance is None):
            given, missing = (("amplitude_tolerance", "expect_amplitude") if self.expect_amplitude is None
                              else ("expect_amplitude", "amplitude_tolerance"))
            raise InvalidParameterError(f"{given} ({OPTIONS[given]}) needs {missing} ({OPTIONS[missing]}): the "
                                        "amplitude is checked against an expected value within a tolerance")
        if self.max_thd is not None:
            object.__setattr__(self, "max_thd", _limit(self.max_thd, "max_thd", " %", MAX_PERCENT))
        if self.phase_tolerance is not None:
            object.__setattr__(self, "phase_tolerance", _limit(self.phase_tolerance, "phase_tolerance", " deg",
                                                               MAX_PHASE_TOLERANCE, "a tolerance"))
        phase = _number(self.expect_phase, "expect_phase")
        if not (math.isfinite(phase) and abs(phase) <= MAX_EXPECT_PHASE):
            raise InvalidParameterError(f"expect_phase={phase:g} deg (--expect-phase) is out of range; it must be "
                                        f"within +-{MAX_EXPECT_PHASE:g} deg")
        if phase != 0.0 and self.phase_tolerance is None:
            raise InvalidParameterError("expect_phase (--expect-phase) needs phase_tolerance (--phase-tolerance)")
        object.__setattr__(self, "expect_phase", phase)
        if not isinstance(self.max_harmonic, (dict, MappingProxyType)):
            raise InvalidTypeError(f"max_harmonic={self.max_harmonic!r} must be a mapping of order -> (limit, percent)")
        limits: dict[int, tuple[float, bool]] = {}
        for order, value in sorted(self.max_harmonic.items()):
            if isinstance(order, bool) or not isinstance(order, numbers.Integral):
                raise InvalidTypeError(f"max_harmonic: order {order!r} is not an integer")
            order = int(order)
            if not 2 <= order <= MAX_ORDER:
                raise InvalidParameterError(
                    f"max_harmonic: order {order} is out of range; orders run from 2 to {MAX_ORDER} (the fundamental, "
                    "order 1, is checked by expect_amplitude and amplitude_tolerance)")
            try:
                limit, percent = value
            except (TypeError, ValueError):
                raise InvalidTypeError(f"max_harmonic {order}: {value!r} must be (limit, is_percent_of_A1)") from None
            unit = " %" if percent else ""
            limits[order] = (_limit(limit, f"max_harmonic {order}", unit, MAX_PERCENT if percent else None),
                             bool(percent))
        object.__setattr__(self, "max_harmonic", MappingProxyType(limits))
        for key in ("name", "description"):
            if not isinstance(getattr(self, key), str):
                raise InvalidTypeError(f"{key}={getattr(self, key)!r} must be text")

    def __hash__(self) -> int:
        return hash((self.expect_amplitude, self.amplitude_tolerance, self.max_thd,
                     tuple(self.max_harmonic.items()), self.phase_tolerance, self.expect_phase,
                     self.name, self.description))

    @property
    def empty(self) -> bool:
        """True when it sets no limit (then :func:`evaluate` gives no verdict)."""
        return (self.expect_amplitude is None and self.max_thd is None and not self.max_harmonic
                and self.phase_tolerance is None)

    @property
    def max_order(self) -> int:
        """The highest harmonic order a limit is set on (1 when none: the fundamental)."""
        return max(self.max_harmonic, default=1)

    @property
    def needs_reference(self) -> bool:
        """True when it checks the phase (then the analysis needs a reference channel)."""
        return self.phase_tolerance is not None

    def require(self, *, harmonics: int, reference: bool) -> None:
        """Refuse, before anything is estimated, a specification the analysis cannot check.

        That is a harmonic above the ``harmonics`` estimated, a phase check without a reference channel, or a
        THD limit on an estimate of the fundamental alone.

        Parameters
        ----------
        harmonics : int
            N, the harmonics the analysis estimates.
        reference : bool
            Whether the analysis has a reference channel.

        Raises
        ------
        InvalidParameterError
            The analysis cannot check one of the limits.
        """
        if self.max_order > harmonics:
            raise InvalidParameterError(
                f"max_harmonic sets a limit on harmonic {self.max_order}, but only {harmonics} harmonics are "
                f"estimated: raise --harmonics to {self.max_order} or more (harmonics= in Python)")
        if self.needs_reference and not reference:
            raise InvalidParameterError("--phase-tolerance needs --reference CH: the phase is the fundamental's "
                                        "against a reference channel (reference= in Python)")
        if self.max_thd is not None and harmonics < 2:
            raise InvalidParameterError(
                f"max_thd needs harmonics above the fundamental; only {harmonics} harmonic is estimated, whose THD "
                "is 0 by construction: raise --harmonics (6 is the default)")

    def to_dict(self) -> dict[str, Any]:
        """The keys of a specification file that are set, as plain data, which :meth:`from_dict` reads back.

        Returns
        -------
        dict
            Key -> value; ``max_harmonic`` as ``{"3": "5%", "5": 0.1}``.
        """
        out: dict[str, Any] = {k: getattr(self, k) for k in ("expect_amplitude", "amplitude_tolerance", "max_thd",
                                                             "phase_tolerance") if getattr(self, k) is not None}
        if self.phase_tolerance is not None:
            out["expect_phase"] = self.expect_phase
        if self.max_harmonic:
            out["max_harmonic"] = {str(n): (f"{limit!r}%" if pct else limit) for n, (limit, pct) in
                                   self.max_harmonic.items()}
        out.update({k: getattr(self, k) for k in ("name", "description") if getattr(self, k)})
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "spec") -> Spec:
        """A specification from a specification file's keys (see :meth:`from_toml`); unknown keys are refused.

        Parameters
        ----------
        data : mapping
            The keys (:data:`KEYS`) and their values, as a specification file holds them.
        where : str
            Where the keys came from, for the error messages (default ``"spec"``).

        Returns
        -------
        Spec
            The specification.

        Raises
        ------
        InvalidTypeError
            ``data`` is not a mapping, or a value is of the wrong type.
        InvalidParameterError
            An unknown key, an impossible limit, or ``expect_phase`` without ``phase_tolerance``.
        """
        if not isinstance(data, dict):
            raise InvalidTypeError(f"{where}: a specification is a table of keys, not {type(data).__name__}")
        unknown = [k for k in data if k not in KEYS]
        if unknown:
            raise InvalidParameterError(f"{where}: unknown key {unknown[0]!r}; the valid keys are {', '.join(KEYS)}")
        if "expect_phase" in data and "phase_tolerance" not in data:
            raise InvalidParameterError(f"{where}: expect_phase needs phase_tolerance")
        kwargs = dict(data)
        if "max_harmonic" in kwargs:
            kwargs["max_harmonic"] = _collect(_harmonic_items(kwargs["max_harmonic"], where), where)
        try:
            return cls(**kwargs)
        except (InvalidParameterError, InvalidTypeError) as exc:
            raise type(exc)(f"{where}: {exc}") from None

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Spec:
        """Read a specification file (TOML, with :mod:`tomllib`).

        A file reads::

            name = "table acceptance, 5 Hz"
            expect_amplitude = 4.0        # A1, in the unit of the numbers reported
            amplitude_tolerance = 5       # percent
            max_thd = 10                  # percent, THD_F (eq. 14)
            max_harmonic = { 2 = "5%", 3 = 0.2 }   # percent of A1, or absolute (also ["2=5%", "3=0.2"])
            phase_tolerance = 10          # degrees, against --reference CH
            expect_phase = 0              # degrees

        Unknown keys and impossible limits are refused naming the key; a file that sets no limit too.

        Parameters
        ----------
        path : str or path-like
            The TOML file.

        Returns
        -------
        Spec
            The specification the file sets.

        Raises
        ------
        MissingFileError
            There is no such file.
        InvalidParameterError
            The file is not valid TOML, sets an unknown key or an impossible limit, or sets no limit.
        InvalidTypeError
            A value is of the wrong type.
        """
        return cls._read(path)[0]

    @classmethod
    def _read(cls, path: str | os.PathLike[str]) -> tuple[Spec, set[str]]:
        """The file's specification, and the keys it sets."""
        import tomllib  # read a specification file only when one is given

        path = os.fspath(path)
        try:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
        except FileNotFoundError:
            raise MissingFileError(f"spec {path}: no such file") from None
        except IsADirectoryError:
            raise InvalidParameterError(f"spec {path} is a directory, not a TOML file") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise InvalidParameterError(f"spec {path}: not valid TOML ({exc})") from None
        spec = cls.from_dict(data, where=f"spec {path}")
        if spec.empty:
            raise InvalidParameterError(f"spec {path} sets no limit; give at least one of expect_amplitude with "
                                        "amplitude_tolerance, max_thd, max_harmonic or phase_tolerance")
        return spec, set(data)

    @classmethod
    def from_options(cls, *, expect_amplitude: float | None = None, amplitude_tolerance: float | None = None,
                     max_thd: float | None = None,
                     max_harmonic: Mapping[Any, Any] | str | Sequence[str] | None = (),
                     phase_tolerance: float | None = None, expect_phase: float | None = None,
                     spec: Spec | str | os.PathLike[str] | None = None) -> Spec:
        """A specification from the command-line options, joined with a specification file or a :class:`Spec`.

        An option that sets a key the file sets too (for ``max_harmonic``, the same order) is refused, whatever
        the values; a file is checked on its own first (an expected value and its tolerance come together).

        Parameters
        ----------
        expect_amplitude, amplitude_tolerance, max_thd, phase_tolerance, expect_phase : float, optional
            The limits of the options of the same names (see :class:`Spec`).
        max_harmonic : sequence of str, str or mapping
            Harmonic limits as ``["3=5%", "5=0.1"]`` (or one such string, or a table as a file has it).
        spec : Spec, str or path-like, optional
            A specification file (a path) or a :class:`Spec` the options are joined with.

        Returns
        -------
        Spec
            The specification of the options and ``spec`` together.

        Raises
        ------
        InvalidParameterError
            An option sets a limit ``spec`` sets too, an order is given twice, or a limit is impossible.
        InvalidTypeError
            A value is of the wrong type.
        MissingFileError
            ``spec`` names no file.
        """
        keys: set[str]
        if spec is None:
            base, where, keys = cls(), "", set()
        elif isinstance(spec, Spec):
            base, where = spec, "the specification"
            keys = {k for k in OPTIONS if k != "max_harmonic" and getattr(spec, k) not in (None, 0.0)}
        else:
            (base, keys), where = cls._read(spec), f"spec {os.fspath(spec)}"
        given = {k: v for k, v in (("expect_amplitude", expect_amplitude), ("amplitude_tolerance", amplitude_tolerance),
                                   ("max_thd", max_thd), ("phase_tolerance", phase_tolerance),
                                   ("expect_phase", expect_phase)) if v is not None}
        for key in given:
            if key in keys:
                raise InvalidParameterError(f"{OPTIONS[key]} and {key} in {where} set the same limit; give it in one "
                                            "place")
        items: object = max_harmonic if isinstance(max_harmonic, (dict, str)) else list(max_harmonic or ())
        harmonics = _collect(_harmonic_items(items, "--max-harmonic"), "--max-harmonic")
        both = sorted(set(base.max_harmonic) & set(harmonics))
        if both:
            raise InvalidParameterError(f"--max-harmonic {both[0]}=... and max_harmonic {both[0]} in {where} set the "
                                        "same limit; give it in one place")
        if "expect_phase" in given and given.get("phase_tolerance", base.phase_tolerance) is None:
            raise InvalidParameterError("--expect-phase needs --phase-tolerance: the phase is checked against an "
                                        "expected value within a tolerance")
        kwargs: dict[str, Any] = {k: getattr(base, k) for k in KEYS if k != "max_harmonic"}
        kwargs.update(given)
        kwargs["max_harmonic"] = {**base.max_harmonic, **harmonics}
        return cls(**kwargs)


@dataclass(frozen=True)
class Check:
    """One limit against its measurement.

    ``measured``, ``expected`` and ``limit`` are in ``unit`` (the signal's, ``"%"``, ``"% of A1"``
    or ``"deg"``). A maximum passes when ``measured <= limit``; a two-sided check (``expected``
    not None: the amplitude, the phase) when ``|measured - expected| <= limit`` (for the phase,
    the difference wrapped to [-180, 180)). ``measured`` is None when the quantity is undefined
    (no fundamental, no reference phase); the check then fails and ``note`` says why.

    Attributes
    ----------
    name : str
        The quantity checked: ``"amplitude"``, ``"thd"``, ``"harmonic_N"`` or ``"phase"``.
    measured : float or None
        Its measured value, in ``unit`` (None: undefined).
    limit : float
        The largest value (or the largest difference from ``expected``) that passes, in ``unit``.
    unit : str
        The unit of the numbers.
    passed : bool
        Whether the measurement is within the limit.
    expected : float or None
        The expected value of a two-sided check (None: a maximum).
    note : str
        Why ``measured`` is undefined ("" when it is not).
    """

    name: str  # "amplitude", "thd", "harmonic_N", "phase"
    measured: float | None
    limit: float
    unit: str
    passed: bool
    expected: float | None = None
    note: str = ""

    @property
    def label(self) -> str:
        """The quantity checked, as a person reads it: ``A1``, ``THD_F``, ``A3``, ``phase``."""
        if self.name.startswith("harmonic_"):
            return "A" + self.name.removeprefix("harmonic_")
        return {"amplitude": "A1", "thd": "THD_F"}.get(self.name, self.name)

    def _unit(self, with_space: bool = True) -> str:
        if not self.unit:
            return ""
        return f" {self.unit}" if with_space else self.unit

    @property
    def measured_text(self) -> str:
        """The measured value with its unit, as a report shows it (``"undefined"`` when it is)."""
        if self.measured is None:
            return "undefined"
        if self.name == "phase":
            return f"{self.measured:+.4g}{self._unit()}"
        return f"{self.measured:.6g}{self._unit()}"

    @property
    def limit_text(self) -> str:
        """The limit with its unit, as a report shows it: ``<= 5 %`` or ``4 +- 0.2 m/s^2 (5 %)``."""
        if self.expected is None:
            return f"<= {self.limit:.6g}{self._unit()}"
        text = f"{self.expected:.6g} +- {self.limit:.6g}{self._unit()}"
        if self.name == "amplitude":
            text += f" ({100.0 * self.limit / self.expected:.4g} %)"
        return text

    @property
    def outcome(self) -> str:
        """``"pass"`` or ``"fail"``."""
        return "pass" if self.passed else "fail"

    def to_dict(self) -> dict[str, Any]:
        """The check as plain data.

        Returns
        -------
        dict
            ``name, measured, limit, unit, passed, expected, note``.
        """
        return {"name": self.name, "measured": self.measured, "limit": self.limit, "unit": self.unit,
                "passed": self.passed, "expected": self.expected, "note": self.note}


@dataclass(frozen=True)
class Verdict:
    """The checks of a specification on one result, or on each part of one; it passes when every check passes.

    Attributes
    ----------
    checks : tuple of Check
        The checks on the result itself.
    parts : tuple of Verdict
        The verdicts of its parts (the dwells of a stepped sine, the points of a sweep), each with its ``label``.
    label : str
        What this verdict is of, as a part ("" for the whole).
    """

    checks: tuple[Check, ...] = ()
    parts: tuple[Verdict, ...] = ()
    label: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "checks", tuple(self.checks))
        object.__setattr__(self, "parts", tuple(self.parts))

    @property
    def all_checks(self) -> tuple[Check, ...]:
        """Every check, the parts' included."""
        return self.checks + tuple(c for p in self.parts for c in p.all_checks)

    @property
    def failed(self) -> tuple[Check, ...]:
        """The checks that failed, the parts' included."""
        return tuple(c for c in self.all_checks if not c.passed)

    @property
    def passed(self) -> bool:
        """True when every check passes."""
        return not self.failed

    @property
    def outcome(self) -> str:
        """``"pass"`` or ``"fail"``."""
        return "pass" if self.passed else "fail"

    @property
    def summary(self) -> str:
        """One line: ``pass (4 checks)`` or ``FAIL: 2 of 4 checks failed (THD_F, A3)``."""
        total = len(self.all_checks)
        checks = f"{total} check" + ("" if total == 1 else "s")
        if self.passed:
            return f"pass ({checks})"
        names = []
        for c in self.failed:
            if c.label not in names:
                names.append(c.label)
        parts = [p.label for p in self.parts if not p.passed]
        where = f" in {len(parts)} of {len(self.parts)} parts" if self.parts else ""
        return f"FAIL: {len(self.failed)} of {checks} failed{where} ({', '.join(names)})"

    def to_dict(self) -> dict[str, Any]:
        """The verdict as plain data.

        Returns
        -------
        dict
            ``{"verdict": "pass"|"fail", "checks": [...]}`` (and ``"parts"``, each with its ``"label"``).
        """
        out: dict[str, Any] = {"verdict": self.outcome, "checks": [c.to_dict() for c in self.checks]}
        if self.parts:
            out["parts"] = [{"label": p.label, **p.to_dict()} for p in self.parts]
        return out


# -- evaluating --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Measured:
    """What the checks read from a result: one estimate, one dwell or one sweep point.

    Attributes
    ----------
    amplitudes : tuple of float
        A_1..A_N, NaN where not estimated.
    thd : float
        THD_F as a fraction, NaN when undefined.
    no_fundamental : str
        Why there is no fundamental ("" when there is one).
    phase : float or None
        The fundamental's phase against the reference [rad].
    no_phase : str
        Why there is no phase ("" when there is one).
    unit : str
        The amplitudes' unit.
    """

    amplitudes: tuple[float, ...]  # A_1..A_N, NaN where not estimated
    thd: float  # fraction, NaN when undefined
    no_fundamental: str  # why there is none ("" when there is)
    phase: float | None  # the fundamental's against the reference [rad]
    no_phase: str  # why there is no phase ("" when there is)
    unit: str


def checks_of(m: Measured, spec: Spec) -> tuple[Check, ...]:
    """One check per limit of ``spec`` on what was measured.

    Parameters
    ----------
    m : Measured
        What a result measured.
    spec : Spec
        The limits.

    Returns
    -------
    tuple of Check
        One per limit ``spec`` sets.
    """
    out = []
    a1 = m.amplitudes[0]
    if spec.expect_amplitude is not None and spec.amplitude_tolerance is not None:  # set together (__post_init__)
        half = spec.expect_amplitude * spec.amplitude_tolerance / 100.0
        out.append(Check("amplitude", float(a1), half, m.unit, bool(abs(a1 - spec.expect_amplitude) <= half),
                         expected=spec.expect_amplitude))
    if spec.max_thd is not None:
        if m.no_fundamental or not math.isfinite(m.thd):
            out.append(Check("thd", None, spec.max_thd, "%", False,
                             note=f"THD is undefined: {m.no_fundamental or 'no fundamental'}"))
        else:
            measured = 100.0 * m.thd
            out.append(Check("thd", measured, spec.max_thd, "%", bool(measured <= spec.max_thd)))
    for order, (limit, percent) in spec.max_harmonic.items():
        name, unit = f"harmonic_{order}", "% of A1" if percent else m.unit
        a = m.amplitudes[order - 1] if order <= len(m.amplitudes) else math.nan
        if not math.isfinite(a):
            out.append(Check(name, None, limit, unit, False, note=f"harmonic {order} was not estimated here (at or "
                                                                    "above Nyquist)"))
        elif percent and m.no_fundamental:
            out.append(Check(name, None, limit, unit, False,
                             note=f"a percentage of A1 is undefined: {m.no_fundamental}"))
        else:
            measured = 100.0 * a / a1 if percent else float(a)
            out.append(Check(name, measured, limit, unit, bool(measured <= limit)))
    if spec.phase_tolerance is not None:
        if m.phase is None or m.no_fundamental:
            out.append(Check("phase", None, spec.phase_tolerance, "deg", False, expected=spec.expect_phase,
                             note=m.no_phase or f"the phase is undefined: {m.no_fundamental}"))
        else:
            measured = math.degrees(m.phase)
            off = (measured - spec.expect_phase + 180.0) % 360.0 - 180.0  # wrapped to [-180, 180)
            out.append(Check("phase", measured, spec.phase_tolerance, "deg", bool(abs(off) <= spec.phase_tolerance),
                             expected=spec.expect_phase))
    return tuple(out)


def from_estimate(est: HarmonicEstimate, no_phase: str) -> Measured:
    """What the checks read from one estimate (a record's, or a dwell's).

    Parameters
    ----------
    est : HarmonicEstimate
        The estimate.
    no_phase : str
        Why there is no phase when the estimate has no reference ("" for a whole record's).

    Returns
    -------
    Measured
        Its amplitudes, THD and phase against the reference.
    """
    ref = est.reference
    return Measured(tuple(float(a) for a in est.amplitudes), float(est.thd), est.fundamental_missing,
                     None if ref is None else float(ref["phase"]), "" if ref is not None else no_phase, est.unit or "")


_Judge = TypeVar("_Judge", bound=Callable[[Any, "Spec"], "Verdict"])
# How each result type other than a HarmonicEstimate is judged: its own module registers it (stepped, sweeps),
# so this module imports neither; a result of a type exists only once its module has been imported.
_EVALUATIONS: dict[type, Callable[[Any, Spec], Verdict]] = {}


def register_evaluation(kind: type) -> Callable[[_Judge], _Judge]:
    """Register how :func:`evaluate` judges results of type ``kind``.

    Parameters
    ----------
    kind : type
        A result type (``DwellResult``, ``SweepResult``).

    Returns
    -------
    callable
        A decorator for ``judge(result, spec) -> Verdict``, which it returns unchanged.
    """

    def register(judge: _Judge) -> _Judge:
        _EVALUATIONS[kind] = judge
        return judge

    return register


def evaluate(result: HarmonicEstimate | DwellResult | SweepResult, spec: Spec) -> Verdict | None:
    """The verdict of ``spec`` on ``result``.

    Parameters
    ----------
    result : HarmonicEstimate, DwellResult or SweepResult
        A :class:`~shaketable.harmonics.HarmonicEstimate`, a :class:`~shaketable.stepped.DwellResult` (a part
        per dwell; it fails when any dwell fails) or a :class:`~shaketable.sweeps.SweepResult` (a part per
        point; the phase is ``phase_lag``, against the drive).
    spec : Spec
        The limits.

    Returns
    -------
    Verdict or None
        One check per limit (per part for a stepped sine or a sweep); ``None`` when ``spec`` sets no limit.

    Raises
    ------
    InvalidParameterError
        A harmonic order above the result's N, or a phase check on a result without a reference.
    InvalidTypeError
        ``spec`` is not a :class:`Spec`, or ``result`` is of no type above.
    """
    if not isinstance(spec, Spec):
        raise InvalidTypeError(f"spec={spec!r} is not a Spec (Spec.from_toml(path), Spec.from_options(...))")
    if spec.empty:
        return None
    if isinstance(result, HarmonicEstimate):
        spec.require(harmonics=result.harmonics, reference=result.reference is not None)
        return Verdict(checks_of(from_estimate(result, ""), spec))
    for kind, judge in _EVALUATIONS.items():
        if isinstance(result, kind):
            return judge(result, spec)
    raise InvalidTypeError(f"cannot evaluate a {type(result).__name__}; give a HarmonicEstimate, DwellResult or "
                           "SweepResult")
