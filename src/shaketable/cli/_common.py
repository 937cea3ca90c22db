"""Shared pieces of the CLI: the usage error, printing, and early checks of output paths."""

from __future__ import annotations

import json
import math
import os
import sys

EXIT_FAIL = 1  # a limit of the verdict options (or --spec) was not met
EXIT_USAGE = 2


def add_input_arguments(p) -> None:
    """INPUT and the options every command that reads a file takes: channel, sampling, unit, segment."""
    p.add_argument("input", metavar="INPUT", help="a recording: CSV/TSV/text, .npy, .npz, .mat, HDF5, TDMS or WAV "
                                                   "(see 'shaketable channels')")
    add_channel_options(p, column_help="signal column or channel (default: the first non-time one)",
                        clipped_help="analyse a record that looks clipped (more than 2 %% of its samples at its max "
                                     "or min)")
    p.add_argument("--start", type=float, metavar="S", help="segment start, seconds from the first sample")
    p.add_argument("--end", type=float, metavar="S", help="segment end, seconds from the first sample")


def add_channel_options(p, *, column_help: str, clipped_help: str) -> None:
    """How a channel is picked and read from a file: for one INPUT and for a batch alike."""
    p.add_argument("--column", "--channel", dest="column", metavar="NAME|INDEX", help=column_help)
    p.add_argument("--time-column", metavar="NAME|INDEX",
                   help="tables, MATLAB .mat and LabVIEW .lvm files: the column, variable or channel holding the time")
    p.add_argument("--fs", type=float, metavar="HZ", help="sampling frequency [Hz] when the file gives none")
    p.add_argument("--unit", choices=("g", "m/s^2", "mm/s^2"),
                   help="the unit the samples are in, when the file declares none (or V); converted to m/s^2 unless "
                        "--output-unit; refused if the file declares another acceleration unit")
    p.add_argument("--output-unit", choices=("g", "m/s^2", "mm/s^2"),
                   help="the unit of the numbers reported (default: the file's)")
    p.add_argument("--scale", type=float, metavar="X", help="WAV files only: digital full scale in physical units")
    p.add_argument("--skip-rows", type=int, metavar="N",
                   help="tables: lines to skip before the header (a preamble is found automatically)")
    p.add_argument("--allow-clipped", action="store_true", help=clipped_help)


def add_test_arguments(p) -> None:
    """The test's metadata a report shows."""
    p.add_argument("--test-id", metavar="ID", help="the test's identifier, shown in the report")
    p.add_argument("--operator", metavar="NAME", help="who ran the test, shown in the report")
    p.add_argument("--notes", metavar="TEXT", help="free text shown in the report (newlines kept)")


def add_verdict_arguments(p) -> None:
    """The limits of a test (``shaketable.verdict.Spec``): each is a check, and the exit status is 1 when one fails."""
    g = p.add_argument_group("tolerances and a verdict",
                             "each limit given is a check (measured value, limit, pass or fail); the exit status is 0 "
                             "when all pass, 1 when one fails, 2 on bad input (docs/verdict.md)")
    g.add_argument("--spec", metavar="FILE.toml",
                   help="a test specification: the keys expect_amplitude, amplitude_tolerance, max_thd, max_harmonic, "
                        "phase_tolerance, expect_phase (an option may not set a key the file sets)")
    g.add_argument("--expect-amplitude", type=float, metavar="A",
                   help="expected A1, in the unit of the numbers reported (with --amplitude-tolerance)")
    g.add_argument("--amplitude-tolerance", type=float, metavar="PCT", help="A1 within PCT %% of --expect-amplitude")
    g.add_argument("--max-thd", type=float, metavar="PCT", help="THD_F (eq. 14) at most PCT %%")
    g.add_argument("--max-harmonic", action="append", metavar="N=LIMIT[%]",
                   help="harmonic N at most LIMIT (in the signal's unit) or LIMIT %% of A1; repeatable")
    g.add_argument("--phase-tolerance", type=float, metavar="DEG",
                   help="the fundamental's phase against --reference CH within DEG degrees of --expect-phase")
    g.add_argument("--expect-phase", type=float, metavar="DEG",
                   help="the expected phase against the reference [deg] (default 0)")


def build_spec(args, *, reference: bool | None = None):
    """The Spec of ``add_verdict_arguments``' options, or None when none is given; checked before any work (a
    harmonic above --harmonics, a phase without --reference, a spec file that an output would replace)."""
    if args.spec is None and not args.max_harmonic and all(
            v is None for v in (args.expect_amplitude, args.amplitude_tolerance, args.max_thd, args.phase_tolerance,
                                args.expect_phase)):
        return None  # no limit given (what Spec.from_options would find, without importing the verdict)
    from ..verdict import Spec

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


def verdict_lines(verdict) -> list[str]:
    """Every check (measured value, limit, outcome; a part's under its label) and the verdict line."""
    def rows(checks, indent):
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


def read_input(args):
    """The channel named by ``add_input_arguments``' options, and its chosen segment (a Channel too)."""
    from ..io import read_signal
    from ..records import check_record

    channel = getattr(args, "raw_channel", None)  # a raw binary file estimate has read already (--dtype)
    if channel is None:
        channel = read_signal(args.input, column=args.column, fs=args.fs, scale=args.scale,
                              time_column=args.time_column, unit=args.unit, output_unit=args.output_unit,
                              skip_rows=args.skip_rows)
    part = channel.segment(args.start, args.end)
    found = check_record(part.values, allow_clipped=args.allow_clipped)
    if found:
        from dataclasses import replace

        part = replace(part, warnings=part.warnings + found)
    return channel, part


def read_companion(args, name, part, option, *, segment=True):
    """Another channel of INPUT (a drive or a reference, named by ``option``), read with the same options and
    (unless ``segment=False``: the whole record, for a caller that cuts it) segment as the analysed channel
    ``part``; refused when it names ``part`` itself."""
    from ..io import read_signal

    other = read_signal(args.input, column=name, fs=args.fs, scale=args.scale, time_column=args.time_column,
                        skip_rows=args.skip_rows)
    if segment:
        other = other.segment(args.start, args.end)
    if other.name == part.name:
        raise _UsageError(f"shaketable {args.command}: {option} names the analysed channel itself ({part.name!r})")
    return other


def check_table_output(args, dest="output") -> None:
    """Fail before any work unless ``args.<dest>`` (``-o``, or ``--table``; when given) is a .csv or .parquet file
    that can be written."""
    path = getattr(args, dest)
    if path is None:
        return
    from pathlib import Path

    from .._tables import SUFFIXES
    from ..errors import InvalidParameterError

    option = "output" if dest == "output" else f"--{dest}"
    if Path(path).suffix.lower() not in SUFFIXES:
        raise _UsageError(f"shaketable {args.command}: {option} {path}: give a .csv or .parquet file name")
    if Path(path).is_dir():
        raise InvalidParameterError(f"output {path} is a directory")
    _check_output_parent(path, inputs=[args.input])


def check_distinct_outputs(args, outputs: dict) -> None:
    """Fail before any work if two of the ``outputs`` (option -> path, None when not given) are one file."""
    from pathlib import Path

    seen = {}
    for option, path in outputs.items():
        if path is None:
            continue
        key = Path(path).resolve()
        if key in seen:
            raise _UsageError(f"shaketable {args.command}: {seen[key]} and {option} name the same file {path}; give "
                              "each output its own name")
        seen[key] = option


def command_line(args) -> str:
    """The command line as given (``main`` keeps its argv on ``args``), quoted for a shell."""
    import shlex

    return shlex.join(["shaketable", *map(str, getattr(args, "argv", None) or [])])


def print_warnings(warnings) -> None:
    """Each warning on stderr as one line: its message and its code."""
    for w in warnings:
        print(f"shaketable: warning: {w.message} [{w.code.value}]", file=sys.stderr)


class _UsageError(Exception):
    pass


def _percent(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:.2f} %"


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _plant_file(path):
    if path is None:
        return None
    from ..plant.calibration import load

    return load(path)


def check_not_input(path, inputs) -> None:
    """Fail before any work if the output ``path`` is one of the command's ``inputs`` (the same file by
    another name or link included): writing it would replace the user's recording or plant file."""
    from pathlib import Path

    from ..errors import InvalidParameterError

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


def _check_plot_path(path, inputs=()) -> None:
    """Fail before any work if a figure could not be written to ``path`` (or would replace an input)."""
    from pathlib import Path

    from ..errors import InvalidParameterError

    if path is None:
        return
    path = Path(path)
    formats = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp", "pgf", "raw", "rgba", "svgz")
    if path.suffix.lstrip(".").lower() not in formats:
        raise InvalidParameterError(f"plot file {path}: format {path.suffix or '(none)'!r} is not one of {', '.join(formats)}")
    if path.is_dir():
        raise InvalidParameterError(f"plot file {path} is a directory")
    _check_output_parent(path, inputs)


def _check_output_parent(path, inputs=()) -> None:
    """Fail before any work if no file can be created at ``path`` (or it would replace an input)."""
    from pathlib import Path

    from ..errors import InvalidParameterError

    check_not_input(path, inputs)
    for parent in Path(path).parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidParameterError(f"output {path}: {parent} is a file, not a directory")
            if not os.access(parent, os.W_OK):
                raise InvalidParameterError(f"output {path}: {parent} is not writable")
            return
