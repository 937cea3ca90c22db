"""The ``trend`` command: THD over time, window by window, for records of hours."""

from __future__ import annotations

import argparse
import os
import sys

from .._cluster import SchedulerError
from ..progress import JobProgress
from ..trends import trend
from ._common import (
    _check_plot_path,
    _pct,
    _print_json,
    _UsageError,
    check_distinct_outputs,
    check_table_output,
    print_warnings,
    read_input,
)


def _streamable(args: argparse.Namespace) -> bool:
    """Whether the input can be read a chunk at a time (nothing asked that needs the whole record)."""
    suffix = str(args.input).lower()
    whole = (args.start, args.end, args.unit, args.output_unit, args.scale, args.time_column, args.skip_rows)
    if any(v is not None for v in whole) or args.allow_clipped:
        return False
    if suffix.endswith(".npy"):
        return args.fs is not None
    return suffix.endswith((".h5", ".hdf5")) and args.fs is not None and args.column is not None


def _cmd_trend(args: argparse.Namespace) -> int:
    """``shaketable trend``."""
    if args.scheduler is not None:
        if args.workers is not None:
            raise _UsageError("shaketable: --workers is for the local pool; a Dask cluster has its own workers")
        if not _streamable(args):
            raise _UsageError("shaketable trend: --scheduler needs INPUT the workers read a chunk at a time: a .npy "
                              "with --fs, or an HDF5 dataset with --channel and --fs (and no --start/--end, --unit, "
                              "--output-unit, --scale, --time-column, --skip-rows, --allow-clipped)")
    check_table_output(args)
    _check_plot_path(args.plot, inputs=[args.input, args.output] if args.output else [args.input])
    check_distinct_outputs(args, {"-o": args.output, "--plot": args.plot})
    if _streamable(args):
        source, fs, channel = args.input, args.fs, args.column
    else:
        _, source = read_input(args)
        fs = channel = None
    bar = JobProgress(unit="windows", quiet=args.quiet)

    def progress(done: int, total: int) -> None:
        if bar.total != total:
            bar.start(total)
        bar.advance(done - bar.done)

    journal = None if args.output is None else f"{args.output}.journal"
    resumed = journal is not None and os.path.exists(journal)
    if journal is not None:
        os.makedirs(os.path.dirname(os.path.abspath(journal)), exist_ok=True)
    try:
        result = trend(source, fs, channel=channel, f0=args.f0, window=args.window, hop=args.hop,
                       harmonics=args.harmonics, follow=not args.fixed_f0, seed=args.seed, progress=progress,
                       journal=journal, workers=args.workers, scheduler=args.scheduler, timeout=args.timeout)
    except KeyboardInterrupt:
        if journal is not None and os.path.exists(journal):
            print(f"shaketable: the windows done are kept in {journal}; the same command again finishes the run",
                  file=sys.stderr)
        raise
    except SchedulerError:  # the cluster, not the record: what it finished stays journalled for a rerun
        raise
    except Exception:  # bad input found part-way (a NaN in a later chunk): this run leaves nothing behind
        if journal is not None and not resumed and os.path.exists(journal):
            os.remove(journal)
        raise
    if args.output is not None and journal is not None:
        result.write(args.output)
        os.remove(journal)
    if args.json:
        _print_json(result.to_dict())
    else:
        print(f"{result.file or 'record'}, channel '{result.channel}': {len(result)} windows of {result.window:g} s "
              f"every {result.hop:g} s, f0 from {result.f0_nominal:g} Hz"
              + (" (followed)" if not args.fixed_f0 else ""))
        shown = min(result.harmonics, 6)
        head = f"{'start [s]':>10}  {'f0 [Hz]':>10}  " + "  ".join(f"{'A' + str(n + 1):>9}" for n in range(shown))
        print(head + f"  {'THD_F':>8}  {'distortion':>10}"
              + (f"   (amplitudes in {result.unit})" if result.unit else ""))
        rows: list[int | None] = list(range(len(result)))
        if len(result) > 40:  # the first and last 20; the whole table is -o's
            rows = list(range(20)) + [None] + list(range(len(result) - 20, len(result)))
        for i in rows:
            if i is None:
                print(f"{'...':>10}")
                continue
            print(f"{result.start[i]:>10.6g}  {result.f0[i]:>10.6f}  "
                  + "  ".join(f"{a:>9.4g}" for a in result.amplitudes[i, :shown])
                  + f"  {_pct(result.thd[i]):>8}  {_pct(result.distortion[i]):>10}")
        if args.output is not None:
            print(f"window table written to {args.output}")
    print_warnings(result.warnings)
    if args.plot:
        result.plot(path=args.plot)
    return 0
