"""Warnings as values: what may make a result wrong, as a code and a message.

Every result (a channel read from a file, an estimate, a track, a simulation, a
cancellation, a batch) carries ``warnings``: a tuple of :class:`Diagnostic`, each an
enumerated :class:`WarningCode` and a message for a person. Code that reacts to a
condition tests the code (``WarningCode.F0_OFF in codes(est.warnings)``), never the
text; the CLI prints the messages, ``--json`` gives both. The README lists every code.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["WarningCode", "Diagnostic", "codes", "as_json", "as_text", "merge"]


class WarningCode(enum.StrEnum):
    """What went wrong, one value per condition (the value is what JSON and tables show)."""

    # reading a file
    TRUNCATED = "truncated"  # the file holds fewer samples than its header promised
    TIME_STEP_MISMATCH = "time_step_mismatch"  # a time channel's step disagrees with the declared sampling
    UNIT_ASSUMED = "unit_assumed"  # --unit overrides what the file declares (V, nothing)
    UNIT_CONVERTED = "unit_converted"  # the samples were converted to another unit
    READER_WARNING = "reader_warning"  # a library warned while reading the file
    # estimating harmonics
    F0_OFF = "f0_off"  # the given f0 is not the record's fundamental
    HARMONICS_BEYOND_N = "harmonics_beyond_n"  # the residual holds harmonics above N
    FUNDAMENTAL_MISSING = "fundamental_missing"  # A1 is at the noise or far below a harmonic: THD undefined
    RESIDUAL_TONE = "residual_tone"  # a tone left in the residual after a frequency search
    DRIFT = "drift"  # the residual holds a linear drift the model has no trend for
    SHORT_RECORD = "short_record"  # under one period of f0
    ILL_CONDITIONED = "ill_conditioned"  # the regressor is nearly singular
    LEAKAGE = "leakage"  # fft on a record that is not whole periods
    FFT_TREND = "fft_trend"  # fft removed a trend by a line fit first
    NOT_CONVERGED = "not_converged"  # an iterative method stopped on its budget
    CLIPPED = "clipped"  # the record looks clipped and was analysed anyway
    OUTLIERS = "outliers"  # samples far outside the fit (spikes) hold much of the residual: try robust=
    # tracking
    TRACK_NOT_CONVERGED = "track_not_converged"  # the tracker never came within 1 % TVE
    # simulating the table
    VELOCITY_LIMIT = "velocity_limit"  # the command needs more velocity than the valve gives
    DISPLACEMENT_LIMIT = "displacement_limit"  # the command needs more than the stroke
    ACCELERATION_LIMIT = "acceleration_limit"  # the command exceeds Table 1's maximum acceleration
    UNSTABLE = "unstable"  # the linear closed loop is unstable
    OUT_OF_RANGE = "out_of_range"  # a plant's parameters outside their documented ranges (allowed explicitly)
    STROKE_REACHED = "stroke_reached"  # the piston hit the end of its stroke
    COMMAND_CLIPPED = "command_clipped"  # the valve command was clipped at the D/A range
    SPOOL_LIMIT = "spool_limit"  # the spool reached its stroke
    SENSOR_CLIPPED = "sensor_clipped"  # a sensor exceeded its A/D range
    # cancelling harmonics
    HARMONIC_ABOVE_NYQUIST = "harmonic_above_nyquist"  # a harmonic at or above Nyquist: left alone
    HARMONIC_OUT_OF_BAND = "harmonic_out_of_band"  # a harmonic above the table's range: left alone
    MODEL_IMPLAUSIBLE = "model_implausible"  # an identified gain was not trusted
    RUNAWAY = "runaway"  # the canceller's drive grew without bound
    NOT_CANCELLED = "not_cancelled"  # THD after is above THD before
    # swept sine
    SWEEP_OUTSIDE_RECORD = "sweep_outside_record"  # the sweep law starts before or ends after the record
    POINTS_LEFT_OUT = "points_left_out"  # output points whose window does not fit in the record
    # batch
    POOL_FALLBACK = "pool_fallback"  # no worker pool started: the batch ran in its own process
    JOURNAL_LINE_IGNORED = "journal_line_ignored"  # a journal line of the wrong shape was skipped


@dataclass(frozen=True)
class Diagnostic:
    """One warning: an enumerated ``code`` and a ``message`` that says what is wrong and what to do.

    Attributes
    ----------
    code : WarningCode
        The condition (a code's value, such as ``"f0_off"``, is turned into the member).
    message : str
        What is wrong and what to do, for a person.
    """

    code: WarningCode
    message: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "code", WarningCode(self.code))

    def __str__(self) -> str:
        return self.message

    def to_dict(self) -> dict[str, str]:
        """``{"code", "message"}``, for JSON.

        Returns
        -------
        dict
            The code's value and the message.
        """
        return {"code": self.code.value, "message": self.message}


def codes(warnings: Iterable[Diagnostic]) -> set[WarningCode]:
    """The codes among ``warnings``.

    Parameters
    ----------
    warnings : iterable of Diagnostic
        The warnings.

    Returns
    -------
    set of WarningCode
        Their codes.
    """
    return {w.code for w in warnings}


def merge(*groups: Iterable[Diagnostic]) -> tuple[Diagnostic, ...]:
    """The warnings of several groups, in order, each once.

    Parameters
    ----------
    *groups : iterable of Diagnostic
        The groups of warnings.

    Returns
    -------
    tuple of Diagnostic
        Every warning of the groups, in their order, a repeated one only at its first place.
    """
    out: list[Diagnostic] = []
    for group in groups:
        for w in group:
            if w not in out:
                out.append(w)
    return tuple(out)


def as_json(warnings: Iterable[Diagnostic]) -> list[dict[str, str]]:
    """``[{"code", "message"}, ...]`` for ``--json``.

    Parameters
    ----------
    warnings : iterable of Diagnostic
        The warnings.

    Returns
    -------
    list of dict
        Each warning's :meth:`Diagnostic.to_dict`.
    """
    return [w.to_dict() for w in warnings]


def as_text(warnings: Iterable[Diagnostic]) -> str:
    """One cell of a table (batch's ``warnings`` column): ``code: message; code: message``.

    Parameters
    ----------
    warnings : iterable of Diagnostic
        The warnings.

    Returns
    -------
    str
        The warnings joined by ``"; "`` (``""`` for none).
    """
    return "; ".join(f"{w.code.value}: {w.message}" for w in warnings)
