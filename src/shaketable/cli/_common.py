"""Shared pieces of the commands: the verdict options' Spec, reading INPUT, printing, and early checks of output paths.

The options themselves are :mod:`._arguments`' (re-exported here: ``add_verdict_arguments`` and ``build_spec`` are
documented together in docs/verdict.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._tables import SUFFIXES
from ..diagnostics import Diagnostic
from ..errors import InvalidParameterError
from ..io import Channel, read_signal
from ..records import check_record
from ._arguments import (
    EXIT_FAIL,
    EXIT_USAGE,
    _UsageError,
    add_channel_options,
    add_input_arguments,
    add_test_arguments,
    add_verdict_arguments,
)

if TYPE_CHECKING:
    from ..verdict import Spec, Verdict

__all__ = [
    "EXIT_FAIL", "EXIT_USAGE", "_UsageError", "add_channel_options", "add_input_arguments",
    "add_test_arguments", "add_verdict_arguments", "build_spec", "verdict_lines", "read_input", "read_companion",
    "check_table_output", "check_distinct_outputs", "command_line", "print_warnings", "check_not_input",
]


def build_spec(args: argparse.Namespace, *, reference: bool | None = None) -> Spec | None:
    """The Spec of ``add_verdict_arguments``' options, or None when none is given.

    It is checked before any work: a harmonic above --harmonics, a phase without --reference, a spec file that an
    output would replace.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (with ``add_verdict_arguments``' options and ``harmonics``).
    reference : bool, optional
        Whether a reference phase is measured (default: whether ``args.reference`` is given).

    Returns
    -------
    Spec or None
        The limits, or None when no limit is given.

    Raises
    ------
    InvalidParameterError
        A limit the command cannot check, or an output that is the spec file.
    """
    if args.spec is None and not args.max_harmonic and all(
            v is None for v in (args.expect_amplitude, args.amplitude_tolerance, args.max_thd, args.phase_tolerance,
                                args.expect_phase)):
        return None  # no limit given (what Spec.from_options would find)
    from ..verdict import Spec  # judged only when a limit is given (docs/architecture.md)

    spec = Spec.from_options(expect_amplitude=args.expect_amplitude, amplitude_tolerance=args.amplitude_tolerance,
                             max_thd=args.max_thd, max_harmonic=args.max_harmonic or (),
                             phase_tolerance=args.phase_tolerance, expect_phase=args.expect_phase, spec=args.spec)
    if spec.empty:
        return None
    if reference is None:
        reference = getattr(args, "reference", None) is not None
    spec.require(harmonics=args.harmonics, reference=reference)
    for name in ("output", "plot", "table", "report"):
        check_not_input(getattr(args, name, None), [args.spec])
    return spec


def verdict_lines(verdict: Verdict) -> list[str]:
    """Every check (measured value, limit, outcome; a part's under its label) and the verdict line.

    Parameters
    ----------
    verdict : Verdict
        What ``shaketable.verdict.evaluate`` found.

    Returns
    -------
    list of str
        The lines to print, the verdict's last.
    """

    def rows(checks: Iterable[Any], indent: str) -> list[str]:
        out = []
        for c in checks:
            note = f"  ({c.note})" if c.note else ""
            out.append(f"{indent}{c.label:<8}  {c.measured_text:>20}  {c.limit_text:<30}  "
                       f"{'pass' if c.passed else 'FAIL'}{note}")
        return out

    lines = [f"{'check':<8}  {'measured':>20}  {'limit':<30}  outcome"]
    lines += rows(verdict.checks, "")
    for part in verdict.parts:
        lines.append(f"{part.label}: {part.outcome if part.passed else 'FAIL'}")
        lines += rows(part.checks, "  ")
    lines.append(f"verdict   {verdict.summary}")
    return lines


def read_input(args: argparse.Namespace) -> tuple[Channel, Channel]:
    """The channel named by ``add_input_arguments``' options, and its chosen segment (a Channel too).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (INPUT and ``add_input_arguments``' options).

    Returns
    -------
    channel : Channel
        The whole channel read.
    part : Channel
        Its segment ``--start`` .. ``--end``, with what checking it found among its warnings.
    """
    channel = getattr(args, "raw_channel", None)  # a raw binary file estimate has read already (--dtype)
    if channel is None:
        channel = read_signal(args.input, column=args.column, fs=args.fs, scale=args.scale,
                              time_column=args.time_column, unit=args.unit, output_unit=args.output_unit,
                              skip_rows=args.skip_rows)
    part = channel.segment(args.start, args.end)
    found = check_record(part.values, allow_clipped=args.allow_clipped)
    if found:
        part = replace(part, warnings=part.warnings + found)
    return channel, part


def read_companion(args: argparse.Namespace, name: str, part: Channel, option: str, *,
                   segment: bool = True) -> Channel:
    """Another channel of INPUT (a drive or a reference, named by ``option``), read as the analysed channel.

    It is read with the same options and (unless ``segment=False``: the whole record, for a caller that cuts it)
    segment as the analysed channel ``part``; refused when it names ``part`` itself.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    name : str
        The other channel's name or index.
    part : Channel
        The analysed channel.
    option : str
        The option that named it (``--drive``, ``--reference``), for the error.
    segment : bool, optional
        Cut the same segment as ``part`` (default True).

    Returns
    -------
    Channel
        The other channel.
    """
    other = read_signal(args.input, column=name, fs=args.fs, scale=args.scale, time_column=args.time_column,
                        skip_rows=args.skip_rows)
    if segment:
        other = other.segment(args.start, args.end)
    if other.name == part.name:
        raise _UsageError(f"shaketable {args.command}: {option} names the analysed channel itself ({part.name!r})")
    return other


def check_table_output(args: argparse.Namespace, dest: str = "output") -> None:
    """Fail before any work unless ``args.<dest>`` (when given) is a .csv or .parquet file that can be written.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    dest : str, optional
        The option's attribute: ``output`` (``-o``, the default) or ``table`` (``--table``).

    Raises
    ------
    InvalidParameterError
        The path is a directory, or no file can be created there.
    """
    path = getattr(args, dest)
    if path is None:
        return
    option = "output" if dest == "output" else f"--{dest}"
    if Path(path).suffix.lower() not in SUFFIXES:
        raise _UsageError(f"shaketable {args.command}: {option} {path}: give a .csv or .parquet file name")
    if Path(path).is_dir():
        raise InvalidParameterError(f"output {path} is a directory")
    _check_output_parent(path, inputs=[args.input])


def check_distinct_outputs(args: argparse.Namespace, outputs: Mapping[str, str | None]) -> None:
    """Fail before any work if two of the ``outputs`` are one file.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    outputs : mapping of str to str or None
        Option -> path (None when not given).
    """
    seen: dict[Path, str] = {}
    for option, path in outputs.items():
        if path is None:
            continue
        key = Path(path).resolve()
        if key in seen:
            raise _UsageError(f"shaketable {args.command}: {seen[key]} and {option} name the same file {path}; give "
                              "each output its own name")
        seen[key] = option


def command_line(args: argparse.Namespace) -> str:
    """The command line as given (``main`` keeps its argv on ``args``), quoted for a shell.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    str
        ``shaketable ...`` as a shell would take it.
    """
    return shlex.join(["shaketable", *map(str, getattr(args, "argv", None) or [])])


def print_warnings(warnings: Iterable[Diagnostic]) -> None:
    """Each warning on stderr as one line: its message and its code.

    Parameters
    ----------
    warnings : iterable of Diagnostic
        What a result carries.
    """
    for w in warnings:
        print(f"shaketable: warning: {w.message} [{w.code.value}]", file=sys.stderr)


def _percent(value: float) -> str:
    """A fraction as a percentage with two decimals, ``n/a`` when not finite."""
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:.2f} %"


def _pct(value: float | None) -> str:
    """A fraction as a percentage with three decimals (trend, sweep, dwells); ``n/a`` when None or not finite."""
    return "n/a" if value is None or not math.isfinite(value) else f"{100 * value:.3f} %"


def _print_json(obj: object) -> None:
    """``obj`` as indented JSON on stdout (no NaN: the results give None instead)."""
    print(json.dumps(obj, indent=2, allow_nan=False))


def check_not_input(path: str | os.PathLike[str] | None, inputs: Iterable[str | os.PathLike[str] | None]) -> None:
    """Fail before any work if the output ``path`` is one of the command's ``inputs``.

    The same file by another name or link counts: writing it would replace the user's recording or plant file.

    Parameters
    ----------
    path : str or path-like, optional
        The output (nothing is checked when None).
    inputs : iterable of str or path-like or None
        The command's input files (None entries are skipped).

    Raises
    ------
    InvalidParameterError
        ``path`` is one of ``inputs``.
    """
    if path is None:
        return
    out = Path(path)
    for given in inputs:
        if given is None:
            continue
        src = Path(given)
        try:
            same = out.resolve() == src.resolve() or (out.exists() and src.exists() and os.path.samefile(out, src))
        except (OSError, RuntimeError):  # a looping link: the reader names it
            same = False
        if same:
            raise InvalidParameterError(f"output {path} is the input {given}: writing it would replace that file; "
                                        "choose another output name")


def _check_plot_path(path: str | os.PathLike[str] | None,
                     inputs: Iterable[str | os.PathLike[str] | None] = ()) -> None:
    """Fail before any work if a figure could not be written to ``path`` (or would replace an input)."""
    if path is None:
        return
    path = Path(path)
    formats = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp", "pgf", "raw", "rgba", "svgz")
    if path.suffix.lstrip(".").lower() not in formats:
        raise InvalidParameterError(f"plot file {path}: format {path.suffix or '(none)'!r} is not one of "
                                    f"{', '.join(formats)}")
    if path.is_dir():
        raise InvalidParameterError(f"plot file {path} is a directory")
    _check_output_parent(path, inputs)


def _check_output_parent(path: str | os.PathLike[str],
                         inputs: Iterable[str | os.PathLike[str] | None] = ()) -> None:
    """Fail before any work if no file can be created at ``path`` (or it would replace an input)."""
    check_not_input(path, inputs)
    for parent in Path(path).parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidParameterError(f"output {path}: {parent} is a file, not a directory")
            if not os.access(parent, os.W_OK):
                raise InvalidParameterError(f"output {path}: {parent} is not writable")
            return
