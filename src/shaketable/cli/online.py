"""Commands of the online trackers: ``track`` and ``compare``.

Neither prints a time: a tracker's cost per sample is a benchmark's figure (benchmarks/bench_tracking.py, its
median over repeated runs against padasip), not a property of one run's result.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

from ..diagnostics import merge
from ..estimation import estimate
from ..io import Channel
from ..tracking import TRACKERS, Track, track
from ._common import _check_plot_path, _percent, _print_json, _UsageError, print_warnings, read_input
from .estimate import _estimate_table, _f0_line


def _check_f0_options(args: argparse.Namespace, command: str) -> None:
    """Refuse ``--refine`` with ``--f0 auto`` and ``--band`` without it."""
    if args.refine and args.f0 == "auto":
        raise _UsageError(f"shaketable {command}: --refine needs --f0 HZ (a nominal frequency), not --f0 auto")
    if args.band is not None and args.f0 != "auto":
        raise _UsageError(f"shaketable {command}: --band is for --f0 auto; with --refine the band is f0 +-10 %")


def _tracker_options(method: str, args: argparse.Namespace) -> dict[str, Any]:
    """The keywords of ``track`` the command line gives for tracker ``method``."""
    options: dict[str, Any] = {"offset": args.offset, "refine": args.refine, "band": args.band, "seed": args.seed}
    if getattr(args, "forgetting", None) is not None:
        if method not in ("sa", "rls"):
            raise _UsageError(f"shaketable track: --forgetting applies to sa and rls, not {method}")
        options["forgetting"] = args.forgetting
    return options


def _cmd_track(args: argparse.Namespace) -> int:
    """``shaketable track``."""
    _check_f0_options(args, "track")
    _check_plot_path(args.plot, inputs=[args.input])
    channel, part = read_input(args)
    tr = track(part, f0=args.f0, method=args.method, harmonics=args.harmonics, **_tracker_options(args.method, args))
    if args.json:
        _print_json(tr.to_dict())
        print_warnings(tr.warnings)
        if args.plot:
            tr.plot(path=args.plot)
        return 0
    tc = tr.convergence_time
    print(f"record        {channel.source}, column '{channel.name}': {part.n_samples} samples at {channel.fs:g} Hz")
    print(f"tracker       {tr.method}")
    print(f"convergence   {'never (TVE stays above 1 %)' if tc is None else f'{tc:.4f} s'}   "
          "(TVE <= 1 % against batch LS)")
    if tc is not None:
        print(f"worst amplitude error at convergence  {tr.amplitude_error_at_convergence:.4g}")
    print()
    print(_estimate_table(tr.final, f"{channel.source} (final estimate)"))
    print_warnings(tr.warnings)
    if args.plot:
        tr.plot(path=args.plot)
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    """``shaketable compare``."""
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in TRACKERS]
    if not methods or unknown:
        raise _UsageError(f"shaketable compare: unknown tracker(s) {', '.join(unknown) or '(none given)'}; "
                          f"choose from {', '.join(sorted(TRACKERS))}")
    _check_f0_options(args, "compare")
    _check_plot_path(args.plot, inputs=[args.input])
    channel, part = read_input(args)
    found = None
    if args.f0 == "auto" or args.refine:  # find f0 once, then every tracker runs at it
        found = estimate(part, f0=args.f0, refine=args.refine, band=args.band, harmonics=args.harmonics,
                         method="ls", seed=args.seed, offset=args.offset)
        args.f0, args.refine, args.band = found.f0, False, None
    tracks = [track(part, f0=args.f0, method=m, harmonics=args.harmonics, **_tracker_options(m, args))
              for m in methods]
    if found is not None:  # each tracker ran at the f0 found once: say how it was found
        tracks = [replace(tr, f0_source=found.f0_source, final=replace(
            tr.final, f0_source=found.f0_source, f0_nominal=found.f0_nominal, f0_std=found.f0_std)) for tr in tracks]
    if args.json:
        _print_json({"tracks": [tr.to_dict() for tr in tracks]})
    else:
        _compare_table(tracks, channel)
    print_warnings(merge(*(tr.warnings for tr in tracks)))
    if args.plot:
        from ..plotting import track_figure

        track_figure(tracks, path=args.plot)
    return 0


def _compare_table(tracks: list[Track], channel: Channel) -> None:
    """The trackers side by side: convergence time, amplitude error then, final THD."""
    print(f"record  {channel.source}, column '{channel.name}': {channel.n_samples} samples at {channel.fs:g} Hz")
    print(f"f0      {_f0_line(tracks[0].final)}")
    print()
    print(f"{'method':>8}  {'convergence [s]':>15}  {'amp. error':>10}  {'final THD':>9}")
    for tr in tracks:
        tc = tr.convergence_time
        err = tr.amplitude_error_at_convergence
        print(f"{tr.method:>8}  {'never' if tc is None else f'{tc:.4f}':>15}  "
              f"{'-' if err is None else f'{err:.3g}':>10}  {_percent(tr.final.thd):>9}")
