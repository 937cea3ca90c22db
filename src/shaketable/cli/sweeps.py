"""The ``sweep`` command: the harmonics point by point through a swept sine."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..errors import InvalidParameterError
from ..report import write_sweep_report
from ..sweeps import sweep
from ..verdict import evaluate
from ._common import (
    EXIT_FAIL,
    _check_output_parent,
    _check_plot_path,
    _pct,
    _print_json,
    _UsageError,
    build_spec,
    check_distinct_outputs,
    check_table_output,
    command_line,
    print_warnings,
    read_companion,
    read_input,
    verdict_lines,
)


def _cmd_sweep(args: argparse.Namespace) -> int:
    """``shaketable sweep``."""
    law_given = [v is not None for v in (args.f_start, args.f_end, args.rate)]
    if args.drive is not None and any(law_given):
        raise _UsageError("shaketable sweep: --drive gives the sweep's phase; leave out --from/--to/--rate")
    if args.drive is None and not all(law_given):
        raise _UsageError("shaketable sweep: give --drive CH, or the sweep law --from HZ --to HZ --rate R")
    if args.points is not None and args.step is not None:
        raise _UsageError("shaketable sweep: give --points or --step, not both")
    if args.drive is not None and args.sweep_start is not None:
        raise _UsageError("shaketable sweep: --sweep-start is for a sweep law, not --drive")
    check_table_output(args)
    _check_plot_path(args.plot, inputs=[args.input, args.output] if args.output else [args.input])
    if args.report is not None:
        if Path(args.report).is_dir():
            raise InvalidParameterError(f"output {args.report} is a directory")
        _check_output_parent(args.report, inputs=[args.input])
    elif any(v is not None for v in (args.test_id, args.operator, args.notes)):
        raise _UsageError("shaketable sweep: --test-id, --operator and --notes are for --report FILE.html")
    check_distinct_outputs(args, {"-o": args.output, "--plot": args.plot, "--report": args.report})
    spec = build_spec(args, reference=args.drive is not None)  # the phase limit is against the drive
    channel, part = read_input(args)
    drive = None if args.drive is None else read_companion(args, args.drive, part, "--drive")
    result = sweep(part, drive=drive, f_start=args.f_start, f_end=args.f_end, rate=args.rate, law=args.law,
                   harmonics=args.harmonics, points=args.points, step=args.step, periods=args.periods,
                   start_time=args.sweep_start)
    verdict = None
    if spec is not None:
        verdict = evaluate(result, spec)
    if args.output is not None:
        result.write(args.output)
    if args.json:
        out = result.to_dict()
        if verdict is not None:
            out.update(verdict.to_dict())
        _print_json(out)
    else:
        unit = result.unit or ""
        how = (f"phase from the drive '{result.drive_channel}'" if result.source == "drive" else
               f"{result.law} sweep {result.f_start:g} -> {result.f_end:g} Hz at {result.rate:g} "
               f"{'oct/min' if result.law == 'log' else 'Hz/s'}, starting at {result.start_time:.6g} s")
        print(f"{channel.source}, channel '{channel.name}': {len(result.points)} points, {how}")
        shown = min(result.harmonics, 6)
        head = f"{'time [s]':>9}  {'f0 [Hz]':>8}  " + "  ".join(f"{f'A{n + 1}':>9}" for n in range(shown))
        head += f"  {'THD_F':>8}  {'distortion':>10}"
        if result.source == "drive":
            head += f"  {'gain':>8}  {'lag [deg]':>9}"
        print(head + (f"   (amplitudes in {unit})" if unit else ""))
        for p in result.points:
            row = f"{p.time:>9.3f}  {p.f0:>8.3f}  " + "  ".join(
                f"{a:>9.4g}" if math.isfinite(a) else f"{'-':>9}" for a in p.amplitudes[:shown])
            row += f"  {_pct(p.thd):>8}  {_pct(p.distortion):>10}"
            if result.source == "drive":
                assert p.gain is not None and p.phase_lag is not None  # a drive sweep measures both at every point
                row += f"  {p.gain:>8.4g}  {math.degrees(p.phase_lag):>9.2f}"
            print(row)
        if args.output is not None:
            print(f"point table written to {args.output}")
    print_warnings(result.warnings)
    if args.plot:
        result.plot(path=args.plot)
    if args.report:
        write_sweep_report(result, args.report, test_id=args.test_id, operator=args.operator, notes=args.notes,
                           command=command_line(args), verdict=verdict)
        if not args.json:
            print(f"report written to {args.report}")
    if verdict is None:
        return 0
    if not args.json:
        print("\n".join(verdict_lines(verdict)))
    return 0 if verdict.passed else EXIT_FAIL
