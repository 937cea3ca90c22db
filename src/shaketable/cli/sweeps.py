"""The ``sweep`` and ``dwells`` commands: the harmonics through a swept sine, and those of each dwell of a stepped one."""

from __future__ import annotations

import math

from ._common import (
    EXIT_FAIL,
    _UsageError,
    _check_output_parent,
    _check_plot_path,
    _print_json,
    add_verdict_arguments,
    build_spec,
    check_distinct_outputs,
    check_table_output,
    command_line,
    print_warnings,
    read_companion,
    read_input,
    verdict_lines,
)


def add_sweep_parser(commands, add_input_arguments, add_test_arguments) -> None:
    p = commands.add_parser(
        "sweep",
        help="amplitude and phase of every harmonic through a swept sine",
        description="Estimate harmonics 1..N point by point through a swept-sine record, the fundamental's phase "
                    "from a drive channel or from the sweep law (start and end frequency, rate).",
    )
    add_input_arguments(p)
    p.add_argument("--drive", metavar="NAME|INDEX", help="the drive channel of the same file: the sweep's phase, "
                                                          "and the gain and phase of A1 against it")
    p.add_argument("--from", dest="f_start", type=float, metavar="HZ", help="sweep law: start frequency [Hz]")
    p.add_argument("--to", dest="f_end", type=float, metavar="HZ", help="sweep law: end frequency [Hz]")
    p.add_argument("--rate", type=float, metavar="R", help="sweep law: octaves/min (log) or Hz/s (linear)")
    p.add_argument("--law", choices=("log", "linear"), default="log", help="sweep law (default log)")
    p.add_argument("--sweep-start", type=float, metavar="S",
                   help="when the sweep law starts [s from the first sample] (default: found from the record)")
    p.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    p.add_argument("--points", type=int, metavar="N", help="output points (default 50, spaced as the law)")
    p.add_argument("--step", type=float, metavar="HZ", help="one output point every HZ instead of --points")
    p.add_argument("--periods", type=float, default=8.0, metavar="P",
                   help="window length in periods of the local fundamental (default 8, at least 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("-o", "--output", metavar="FILE", help="write the point table (.csv or .parquet)")
    p.add_argument("--plot", metavar="FILE.png", help="amplitudes and THD against frequency")
    p.add_argument("--report", metavar="FILE.html", help="write a self-contained HTML lab report: metadata, the "
                                                         "plot and the point table")
    add_test_arguments(p)
    add_verdict_arguments(p)
    p.set_defaults(handler=_cmd_sweep)


def _cmd_sweep(args) -> int:
    from ..sweeps import sweep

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
        from pathlib import Path

        from ..errors import InvalidParameterError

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
        from ..verdict import evaluate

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
                row += f"  {p.gain:>8.4g}  {math.degrees(p.phase_lag):>9.2f}"
            print(row)
        if args.output is not None:
            print(f"point table written to {args.output}")
    print_warnings(result.warnings)
    if args.plot:
        result.plot(path=args.plot)
    if args.report:
        from ..report import write_sweep_report

        write_sweep_report(result, args.report, test_id=args.test_id, operator=args.operator, notes=args.notes,
                           command=command_line(args), verdict=verdict)
        if not args.json:
            print(f"report written to {args.report}")
    if verdict is None:
        return 0
    if not args.json:
        print("\n".join(verdict_lines(verdict)))
    return 0 if verdict.passed else EXIT_FAIL


def _pct(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.3f} %"


def add_dwells_parser(commands, add_input_arguments) -> None:
    p = commands.add_parser(
        "dwells",
        help="find the dwells of a stepped-sine record and estimate each one",
        description="Find the dwells (frequency steps) of a record from its frequency track, skip the settling "
                    "after each step, and estimate each dwell's harmonics as 'estimate --refine' does.",
    )
    add_input_arguments(p)
    p.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    p.add_argument("--method", default="ls", metavar="NAME", help="estimator: ls (default), sa or fft")
    p.add_argument("--frame", type=float, metavar="S", help="seconds per frame of the frequency track (default 1)")
    p.add_argument("--tolerance", type=float, default=1.0, metavar="PCT",
                   help="frequency change that starts a new dwell, in %% (default 1)")
    p.add_argument("--settle", type=float, metavar="S",
                   help="seconds skipped after each step (default: the larger of 0.5 s and 5 periods)")
    p.add_argument("--min-dwell", type=float, metavar="S",
                   help="shortest dwell kept after settling (default: the larger of 0.5 s and 5 periods)")
    p.add_argument("--reference", metavar="NAME|INDEX",
                   help="a reference channel of the same file: each dwell's gain and phase against it")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of a stochastic method (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("-o", "--output", metavar="FILE", help="write the dwell table (.csv or .parquet)")
    add_verdict_arguments(p)
    p.set_defaults(handler=_cmd_dwells)


def _cmd_dwells(args) -> int:
    from ..stepped import dwells

    check_table_output(args)
    if not (math.isfinite(args.tolerance) and 0 < args.tolerance < 50):
        raise _UsageError(f"shaketable dwells: --tolerance {args.tolerance:g} must be a percentage in (0, 50)")
    spec = build_spec(args)  # a bad limit is refused before anything is read or written
    channel, part = read_input(args)
    reference = None if args.reference is None else read_companion(args, args.reference, part, "--reference")
    result = dwells(part, harmonics=args.harmonics, method=args.method, frame=args.frame,
                    tolerance=args.tolerance / 100.0, settle=args.settle, min_dwell=args.min_dwell, seed=args.seed,
                    reference=reference)
    verdict = None
    if spec is not None:
        from ..verdict import evaluate

        verdict = evaluate(result, spec)  # a part per dwell, in order
    if args.output is not None:
        frame = result.to_dataframe()
        if verdict is not None:
            from .._tables import write_table

            frame.insert(frame.columns.get_loc("distortion") + 1, "verdict", [p.outcome for p in verdict.parts])
            write_table(frame, args.output)
        else:
            result.write(args.output)
    if args.json:
        out = result.to_dict()
        if verdict is not None:
            out["verdict"] = verdict.outcome
            for d, part in zip(out["dwells"], verdict.parts):
                d.update(part.to_dict())
        _print_json(out)
    else:
        unit = result.unit or ""
        print(f"{channel.source}, channel '{channel.name}': {len(result.dwells)} dwells")
        shown = min(result.harmonics, 6)
        print(f"{'start [s]':>9}  {'end [s]':>8}  {'f0 [Hz]':>10}  " + "  ".join(f"{f'A{n + 1}':>9}" for n in range(shown))
              + f"  {'THD_F':>8}  {'distortion':>10}" + (f"  {'gain':>8}  {'phase [deg]':>11}" if reference else "")
              + (f"   (amplitudes in {unit})" if unit else ""))
        for d in result.dwells:
            e = d.estimate
            ref = (f"  {e.reference['gain']:>8.4g}  {math.degrees(e.reference['phase']):>11.3f}" if e.reference
                   else (f"  {'-':>8}  {'-':>11}" if reference else ""))
            print(f"{d.start:>9.3f}  {d.end:>8.3f}  {e.f0:>10.5f}  " + "  ".join(f"{a:>9.4g}" for a in e.amplitudes[:shown])
                  + f"  {_pct(e.thd):>8}  {_pct(e.distortion):>10}" + ref)
        if verdict is not None:
            print("\n" + "\n".join(verdict_lines(verdict)))
        if args.output is not None:
            print(f"dwell table written to {args.output}")
    print_warnings(result.warnings)
    for d in result.dwells:
        print_warnings(d.estimate.warnings)
    return EXIT_FAIL if verdict is not None and not verdict.passed else 0
