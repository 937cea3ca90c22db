"""Command line: ``shaketable estimate`` and ``shaketable reproduce``.

A thin layer over the public API: parse, call, print. ``main(argv) -> int``;
errors are one line on stderr and exit status 2. Heavy modules (numba, the
estimators, matplotlib) are imported only inside the commands, so ``--help``
is fast.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

__all__ = ["main"]

EXIT_USAGE = 2


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised instead of exiting."""

    def error(self, message):
        raise _UsageError(f"{self.prog}: {message}")


def _build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(
        prog="shaketable",
        description="Harmonic distortion of hydraulic servo shaking tables.",
    )
    parser.add_argument("--version", action="version", version=f"shaketable {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    est = commands.add_parser(
        "estimate",
        help="amplitude and phase of every harmonic in a recording",
        description="Estimate the harmonics of f0 in one channel of a CSV or .npy file.",
    )
    est.add_argument("input", metavar="INPUT", help="CSV file (header row; 'time'/'t' column) or .npy file")
    est.add_argument("--f0", type=float, required=True, metavar="HZ", help="fundamental frequency [Hz]")
    est.add_argument("--fs", type=float, metavar="HZ", help="sampling frequency [Hz] (when the file has no time column)")
    est.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    est.add_argument("--method", default="sa", metavar="NAME", help="estimator: sa (default), ls or fft")
    est.add_argument("--column", metavar="NAME|INDEX", help="signal column (default: first non-time column)")
    est.add_argument("--seed", type=int, metavar="S", help="seed of a stochastic method (default: fresh entropy)")
    est.add_argument("--no-offset", dest="offset", action="store_false", help="do not estimate an offset (DC) term")
    est.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    est.add_argument("--plot", metavar="FILE.png", help="write a figure: record, reconstruction, harmonics, spectrum")
    est.set_defaults(handler=_cmd_estimate)

    rep = commands.add_parser(
        "reproduce",
        help="reproduce a table of the paper",
        description="Reproduce the paper's Table 2 (simulation) or Table 3 (THD of the experiment).",
    )
    rep.add_argument("table", choices=("table2", "table3"), help="which table")
    rep.add_argument("--method", default="sa", metavar="NAME", help="estimator for table2 (default sa)")
    rep.add_argument("--seed", type=int, default=0, metavar="S", help="seed for table2 (default 0)")
    rep.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    rep.set_defaults(handler=_cmd_reproduce)
    return parser


def _percent(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:.2f} %"


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _estimate_table(est, source: str) -> str:
    lines = [
        f"record        {source}: {est.n_samples} samples at {est.fs:g} Hz ({est.duration:g} s)",
        f"method        {est.method}" + (f" (seed {est.seed})" if est.seed is not None else ""),
        f"f0            {est.f0:g} Hz (given)",
        f"offset        {est.offset:.6g}",
        "",
        f"{'order':>5}  {'frequency [Hz]':>14}  {'amplitude':>12}  {'phase [rad]':>11}",
    ]
    for n, f, a, p in zip(est.orders, est.frequencies, est.amplitudes, est.phases):
        lines.append(f"{n:>5}  {f:>14.4f}  {a:>12.6f}  {p:>11.6f}")
    lines += [
        "",
        f"THD_F (eq. 14)  {_percent(est.thd)}",
        f"THD_R           {_percent(est.thd_r)}",
        f"distortion      {_percent(est.distortion)}  (incl. noise)",
        f"residual RMS    {est.residual_rms:.6g}",
    ]
    return "\n".join(lines)


def _cmd_estimate(args) -> int:
    from .estimation import estimate
    from .io import read_signal

    channel = read_signal(args.input, column=args.column, fs=args.fs)
    est = estimate(
        channel.values, channel.fs, f0=args.f0, harmonics=args.harmonics,
        method=args.method, seed=args.seed, offset=args.offset,
    )
    if args.plot:
        from .plotting import save_estimate_figure

        save_estimate_figure(est, channel.values, args.plot)
    if args.json:
        _print_json(est.to_dict())
    else:
        print(_estimate_table(est, f"{channel.source}, column '{channel.name}'"))
    for warning in est.warnings:
        print(f"shaketable: warning: {warning}", file=sys.stderr)
    return 0


def _table2_text(result) -> str:
    e = result.estimate
    head = (
        f"Table 2: section-5 signal, {e.n_samples} samples at {e.fs:g} Hz, "
        f"method {e.method}" + (f" (seed {e.seed})" if e.seed is not None else "")
    )
    lines = [
        head,
        "",
        f"{'order':>5}  {'given A':>8}  {'given phi':>9}  {'paper A':>9}  {'paper phi':>9}  "
        f"{'ours A':>14}  {'ours phi':>14}  {'|dA|':>8}  {'|dphi|':>8}",
    ]
    rows = zip(e.orders, result.given_amplitudes, result.given_phases, result.paper_amplitudes,
               result.paper_phases, e.amplitudes, e.phases, result.amplitude_errors, result.phase_errors)
    for n, ga, gp, pa, pp, a, p, da, dp in rows:
        lines.append(
            f"{n:>5}  {ga:>8g}  {gp:>9g}  {pa:>9.6f}  {pp:>9.6f}  {a:>14.10f}  {p:>14.10f}  {da:>8.1e}  {dp:>8.1e}"
        )
    lines += [
        "",
        f"max amplitude error  ours {result.amplitude_errors.max():.2e}   paper {result.paper_amplitude_errors.max():.2e}",
        f"max phase error      ours {result.phase_errors.max():.2e}   paper {result.paper_phase_errors.max():.2e} rad",
    ]
    return "\n".join(lines)


def _table3_text(result) -> str:
    lines = [
        f"Table 3: THD of the response to 4 sin(2 pi {result.f0:g} t) m/s^2 (paper's A1..A6)",
        "",
        f"{'order':>5}  {'frequency [Hz]':>14}  {'amplitude [m/s^2]':>17}",
    ]
    for n, a in enumerate(result.amplitudes, start=1):
        lines.append(f"{n:>5}  {n * result.f0:>14.1f}  {a:>17.4f}")
    lines += [
        "",
        f"THD_F (eq. 14)  {100 * result.thd:.3f} %   (paper prints {_percent(result.paper_thd)}: it truncates)",
        f"THD_R           {_percent(result.thd_r)}",
    ]
    return "\n".join(lines)


def _cmd_reproduce(args) -> int:
    from . import reproduce

    if args.table == "table2":
        result = reproduce.table2(method=args.method, seed=args.seed)
        text = _table2_text
    else:
        result = reproduce.table3()
        text = _table3_text
    if args.json:
        _print_json(result.to_dict())
    else:
        print(text(result))
    return 0


def main(argv=None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    from .errors import ShaketableError

    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        return args.handler(args)
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    except _UsageError as exc:
        print(f"{exc} (see 'shaketable --help')", file=sys.stderr)
        return EXIT_USAGE
    except (ShaketableError, ValueError, TypeError) as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"shaketable: error: {message}", file=sys.stderr)
        return EXIT_USAGE


def main_entry() -> None:
    """Console-script entry point."""
    sys.exit(main())
