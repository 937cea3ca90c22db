"""The ``dwells`` command: find the dwells of a stepped-sine record and estimate each one."""

from __future__ import annotations

import argparse
import math

from .._tables import write_table
from ..stepped import dwells
from ..verdict import evaluate
from ._common import (
    EXIT_FAIL,
    _pct,
    _print_json,
    _UsageError,
    build_spec,
    check_table_output,
    print_warnings,
    read_companion,
    read_input,
    verdict_lines,
)


def _cmd_dwells(args: argparse.Namespace) -> int:
    """``shaketable dwells``."""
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
        verdict = evaluate(result, spec)  # a part per dwell, in order
    if args.output is not None:
        frame = result.to_dataframe()
        if verdict is not None:
            frame.insert(frame.columns.get_loc("distortion") + 1, "verdict", [p.outcome for p in verdict.parts])
            write_table(frame, args.output)
        else:
            result.write(args.output)
    if args.json:
        out = result.to_dict()
        if verdict is not None:
            out["verdict"] = verdict.outcome
            for d, dwell_verdict in zip(out["dwells"], verdict.parts):
                d.update(dwell_verdict.to_dict())
        _print_json(out)
    else:
        unit = result.unit or ""
        print(f"{channel.source}, channel '{channel.name}': {len(result.dwells)} dwells")
        shown = min(result.harmonics, 6)
        print(f"{'start [s]':>9}  {'end [s]':>8}  {'f0 [Hz]':>10}  "
              + "  ".join(f"{f'A{n + 1}':>9}" for n in range(shown))
              + f"  {'THD_F':>8}  {'distortion':>10}" + (f"  {'gain':>8}  {'phase [deg]':>11}" if reference else "")
              + (f"   (amplitudes in {unit})" if unit else ""))
        for d in result.dwells:
            e = d.estimate
            ref = (f"  {e.reference['gain']:>8.4g}  {math.degrees(e.reference['phase']):>11.3f}" if e.reference
                   else (f"  {'-':>8}  {'-':>11}" if reference else ""))
            print(f"{d.start:>9.3f}  {d.end:>8.3f}  {e.f0:>10.5f}  "
                  + "  ".join(f"{a:>9.4g}" for a in e.amplitudes[:shown])
                  + f"  {_pct(e.thd):>8}  {_pct(e.distortion):>10}" + ref)
        if verdict is not None:
            print("\n" + "\n".join(verdict_lines(verdict)))
        if args.output is not None:
            print(f"dwell table written to {args.output}")
    print_warnings(result.warnings)
    for d in result.dwells:
        print_warnings(d.estimate.warnings)
    return EXIT_FAIL if verdict is not None and not verdict.passed else 0
