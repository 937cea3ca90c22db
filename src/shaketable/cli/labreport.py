"""The ``report`` command: one channel estimated, tracked and plotted into one HTML file."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from ..errors import InvalidParameterError
from ..progress import Progress
from ..report import write_lab_report
from ..verdict import Verdict
from ._common import (
    EXIT_FAIL,
    _check_output_parent,
    _UsageError,
    build_spec,
    check_distinct_outputs,
    check_table_output,
    command_line,
    read_companion,
    read_input,
    verdict_lines,
)


def _cmd_report(args: argparse.Namespace) -> int:
    """``shaketable report``."""
    if args.refine and args.f0 == "auto":
        raise _UsageError("shaketable report: --refine needs --f0 HZ (a nominal frequency), not --f0 auto")
    spec = build_spec(args)  # a bad limit is refused before anything is read or written

    if Path(args.output).is_dir():  # refused now, not after the figures and the table are written
        raise InvalidParameterError(f"output {args.output} is a directory")
    _check_output_parent(args.output, inputs=[args.input])
    check_table_output(args, "table")
    check_distinct_outputs(args, {"-o": args.output, "--table": args.table})
    if args.figures is not None:
        if Path(args.figures).exists() and not Path(args.figures).is_dir():
            raise _UsageError(f"shaketable report: --figures {args.figures} is a file, not a directory")
        from ..plotting import REPORT_FIGURES

        for name in REPORT_FIGURES:
            _check_output_parent(Path(args.figures) / f"{name}.png", inputs=[args.input])

    channel, part = read_input(args)  # the report cuts the segment itself, and says so
    if part.warnings != channel.warnings:  # what checking the segment found (a clipped record allowed)

        channel = replace(channel, warnings=part.warnings)
    # The whole reference channel: the report cuts it as it cuts the record.
    reference = (None if args.reference is None
                 else read_companion(args, args.reference, channel, "--reference", segment=False))
    made = write_lab_report(channel, args.output, table=args.table, f0=args.f0, refine=args.refine,
                            harmonics=args.harmonics, method=args.method, seed=args.seed, start=args.start,
                            end=args.end, reference=reference, test_id=args.test_id, operator=args.operator,
                            notes=args.notes, command=command_line(args), spec=spec, figures_dir=args.figures,
                            progress=Progress(5, quiet=args.quiet))
    print(f"report written to {made.path}")
    if args.table:
        print(f"harmonic table written to {args.table}")
    if made.verdict is not None:
        # the report gives back the verdict it was given or made; here always spec's Verdict
        assert isinstance(made.verdict, Verdict)
        print("\n".join(verdict_lines(made.verdict)))
        return 0 if made.verdict.passed else EXIT_FAIL
    return 0

