"""Command line: ``shaketable estimate | sweep | dwells | trend | batch | track | compare | simulate | map | calibrate | cancel | generate | reproduce``.

A thin layer over the public API: parse, call, print. ``main(argv) -> int``;
errors are one line on stderr and exit status 2. Heavy modules (numba, the
estimators, matplotlib) are imported only inside the commands, so ``--help``
is fast.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys

from ._common import (EXIT_USAGE, _UsageError, add_channel_options, add_input_arguments, add_test_arguments,
                      add_verdict_arguments)
from .analysis import _cmd_channels, _cmd_estimate, _cmd_generate, _cmd_report, _cmd_reproduce, _f0_value
from .campaign import _cmd_batch, _cmd_map, add_execution_arguments
from .online import _add_track_arguments, _cmd_compare, _cmd_track
from .simulator import _cmd_calibrate, _cmd_cancel, _cmd_simulate
from .long import add_trend_parser
from .sweeps import add_dwells_parser, add_sweep_parser

__all__ = ["main", "main_entry"]

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised instead of exiting."""

    def error(self, message):
        raise _UsageError(f"{self.prog}: {message}")


class _Unbuilt:
    """The parser of a command the command line does not name: whatever is asked of it, nothing is built."""

    def __getattr__(self, name):
        return lambda *args, **kwargs: self


class _OneCommand:
    """The commands as their builders see them when the command line names ``name``: only its parser is
    built (all of them cost argparse some 20 ms, a tenth of a small estimate's whole process)."""

    def __init__(self, commands, name: str):
        self._commands, self._name, self.built = commands, name, False

    def add_parser(self, name, **kwargs):
        if name != self._name:
            return _Unbuilt()
        self.built = True
        return self._commands.add_parser(name, **kwargs)


def _build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser: every command, or only ``command``'s when it names one (any other
    name, or none, builds them all, for the usage and the error that lists them)."""
    from .. import __version__

    parser = _Parser(
        prog="shaketable",
        description="Harmonic distortion of hydraulic servo shaking tables.",
    )
    parser.add_argument("--version", action="version", version=f"shaketable {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True
    if command is not None:
        only = _OneCommand(commands, command)
        _add_commands(only)
        return parser if only.built else _build_parser()
    _add_commands(commands)
    return parser


def _add_commands(commands) -> None:
    """Every command's parser, added to ``commands`` (the subparsers action, or a ``_OneCommand``)."""
    est = commands.add_parser(
        "estimate",
        help="amplitude and phase of every harmonic in a recording",
        description="Estimate the harmonics of f0 in one channel of a CSV or .npy file.",
    )
    add_input_arguments(est)
    est.add_argument("--f0", type=_f0_value, required=True, metavar="HZ|auto",
                     help="fundamental frequency [Hz], or 'auto' to search the whole band")
    est.add_argument("--refine", action="store_true", help="take --f0 as nominal and search within +-10 %% of it")
    est.add_argument("--band", type=float, nargs=2, metavar=("LO", "HI"), help="with --f0 auto: band to search [Hz]")
    est.add_argument("--detrend", action="store_true", help="estimate a linear trend alongside the harmonics")
    est.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    est.add_argument("--method", default="sa", metavar="NAME", help="estimator: sa (default), ls or fft")
    est.add_argument("--seed", type=int, metavar="S", help="seed of a stochastic method (default: fresh entropy)")
    est.add_argument("--no-offset", dest="offset", action="store_false", help="do not estimate an offset (DC) term")
    est.add_argument("--reference", metavar="NAME|INDEX",
                     help="a reference channel of the same file: the fundamental's gain and phase against its own")
    est.add_argument("--robust", nargs="?", const="hampel", choices=("huber", "hampel"), metavar="huber|hampel",
                     help="an M-estimator for records with spikes (default with the flag: hampel)")
    est.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    est.add_argument("--plot", metavar="FILE.png", help="write a figure: record, reconstruction, harmonics, spectrum")
    est.add_argument("--table", metavar="FILE.csv", help="write the harmonic table (.csv or .parquet): order, "
                                                         "frequency, amplitude, %% of A1, dBc, phase, relative phase")
    long = est.add_argument_group("long records (read a chunk at a time; see README 'Long records')")
    long.add_argument("--dtype", metavar="TYPE", help="a raw binary file's sample type (float64, <f4, int16 ...); "
                                                      "needs --fs")
    long.add_argument("--header-bytes", type=int, default=0, metavar="B", help="raw binary: bytes to skip first")
    long.add_argument("--stream", dest="stream", action="store_const", const=True, default=None,
                      help="read a .npy, raw, HDF5 or TDMS file a chunk at a time (default: beyond 4,194,304 "
                           "samples)")
    long.add_argument("--no-stream", dest="stream", action="store_const", const=False, help="read the file whole")
    long.add_argument("--scheduler", metavar="ADDRESS", help="read and reduce the record's chunks on a Dask cluster: "
                                                            "tcp://HOST:PORT (the file at the same path there)")
    long.add_argument("--timeout", type=float, default=10.0, metavar="S",
                      help="seconds to wait for the scheduler (default 10)")
    long.add_argument("--quiet", action="store_true", help="no progress bar (none when stderr is not a terminal)")
    add_verdict_arguments(est)
    est.set_defaults(handler=_cmd_estimate)

    add_sweep_parser(commands, add_input_arguments, add_test_arguments)
    add_dwells_parser(commands, add_input_arguments)
    add_trend_parser(commands, add_input_arguments, _f0_value)

    bat = commands.add_parser(
        "batch",
        help="estimate every channel of many recordings into one table",
        description="Estimate the harmonics of every channel of every file named (files, folders searched "
                    "recursively, glob patterns) and write one row per channel to a Parquet or CSV table. Runs on "
                    "local processes, or on a Dask cluster with --scheduler; a rerun skips what is done.",
    )
    bat.add_argument("inputs", nargs="+", metavar="INPUT", help="files, folders or glob patterns ('data/**/*.tdms')")
    bat.add_argument("--f0", type=_f0_value, default="auto", metavar="HZ|auto",
                     help="fundamental [Hz], or 'auto' to find it in each channel (default auto)")
    bat.add_argument("--refine", action="store_true", help="take --f0 as nominal and search within +-10 %%")
    bat.add_argument("--band", type=float, nargs=2, metavar=("LO", "HI"), help="with --f0 auto: band to search [Hz]")
    bat.add_argument("--detrend", action="store_true", help="estimate a linear trend alongside the harmonics")
    bat.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    bat.add_argument("--method", default="sa", metavar="NAME", help="estimator: sa (default), ls or fft")
    bat.add_argument("--seed", type=int, default=0, metavar="S", help="seed of a stochastic method (default 0)")
    bat.add_argument("--no-offset", dest="offset", action="store_false", help="do not estimate an offset (DC) term")
    add_channel_options(bat, column_help="analyse only this channel of each file (default: every channel)",
                        clipped_help="analyse channels that look clipped (otherwise error rows, as constant "
                                     "channels are)")
    bat.add_argument("--reference", metavar="NAME|INDEX",
                     help="each file's channel of this name is the reference of its other channels (reference_gain, "
                          "reference_phase); it is not a row itself")
    add_execution_arguments(bat)
    add_verdict_arguments(bat)
    bat.set_defaults(handler=_cmd_batch)

    trk = commands.add_parser(
        "track",
        help="follow the harmonics sample by sample (online trackers)",
        description="Run an online tracker over a recording; convergence is measured against the batch "
                    "least-squares estimate of the whole record (TVE within 1 %%).",
    )
    _add_track_arguments(trk)
    trk.add_argument("--method", default="sa", metavar="NAME", help="tracker: sa (default), rls, nlms or kalman")
    trk.add_argument("--forgetting", type=float, metavar="F", help="forgetting factor in (0, 1] (sa, rls)")
    trk.set_defaults(handler=_cmd_track)

    cmp_ = commands.add_parser(
        "compare",
        help="trackers side by side: convergence time and cost per sample",
        description="Run several trackers over one recording, as the paper's Figures 11-12.",
    )
    _add_track_arguments(cmp_)
    cmp_.add_argument("--methods", default="sa,rls,nlms,kalman", metavar="LIST", help="comma-separated trackers")
    cmp_.set_defaults(handler=_cmd_compare)

    sim = commands.add_parser(
        "simulate",
        help="simulate the shaking table driven by a sine acceleration command",
        description="Simulate the table (valve, cylinder, three-variable controller, nonlinearities) and write "
                    "its response to a CSV file with time, acceleration and every other signal.",
    )
    sim.add_argument("--f0", type=float, required=True, metavar="HZ", help="command frequency [Hz]")
    sim.add_argument("--amplitude", type=float, required=True, metavar="A", help="command amplitude [m/s^2]")
    sim.add_argument("--duration", type=float, default=3.0, metavar="S", help="length [s] (default 3)")
    sim.add_argument("--fs", type=float, metavar="HZ", help="output sampling [Hz] (default: the 1 kHz control rate)")
    sim.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise")
    sim.add_argument("--plant", metavar="FILE", help="plant file from 'shaketable calibrate' (default: built-in model)")
    sim.add_argument("--linear", action="store_true", help="switch every nonlinearity off")
    sim.add_argument("--allow-out-of-range", action="store_true",
                     help="permit a frequency above the table's 50 Hz, or a plant file beyond its documented ranges")
    sim.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="where to write the response")
    sim.add_argument("--plot", metavar="FILE.png", help="write the response in time and frequency")
    sim.add_argument("--json", action="store_true", help="print a JSON summary")
    sim.set_defaults(handler=_cmd_simulate)

    mp = commands.add_parser(
        "map",
        help="the simulated table's THD over a grid of frequency x amplitude",
        description="Simulate the table at every (f0, amplitude) of the grid and write THD_F, THD_R and each "
                    "harmonic to a Parquet or CSV table, with a heat map. GRID is START:STOP:COUNT, A,B,C or one value.",
    )
    mp.add_argument("--f0", required=True, metavar="GRID", help="command frequencies [Hz], e.g. 1:50:50")
    mp.add_argument("--amplitude", required=True, metavar="GRID", help="command amplitudes [m/s^2], e.g. 0.5:10:20")
    mp.add_argument("--plant", metavar="FILE", help="plant file from 'shaketable calibrate' (default: Table 3 model)")
    mp.add_argument("--linear", action="store_true", help="switch every nonlinearity off")
    mp.add_argument("--harmonics", type=int, default=6, metavar="N", help="harmonics per point (default 6)")
    mp.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the measurement noise (default 0)")
    mp.add_argument("--plot", metavar="FILE.png", help="write the heat map")
    add_execution_arguments(mp)
    mp.set_defaults(handler=_cmd_map)

    cal = commands.add_parser(
        "calibrate",
        help="fit the nonlinearities so the simulated spectrum matches a measured one",
        description="Anneal the dead zone, friction, backlash and flow asymmetry until the simulated response's "
                    "A1..AN match the target (default: the paper's Table 3).",
    )
    cal.add_argument("--target", metavar="A1,A2,...", help="target amplitudes [m/s^2] (default Table 3)")
    cal.add_argument("--f0", type=float, default=5.0, metavar="HZ", help="command frequency (default 5)")
    cal.add_argument("--amplitude", type=float, default=4.0, metavar="A", help="command amplitude (default 4)")
    cal.add_argument("--evaluations", type=int, default=300, metavar="N", help="simulations to spend (default 300)")
    cal.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    cal.add_argument("-o", "--output", default="build/calibrated-plant.json", metavar="FILE",
                     help="plant file to write (default build/calibrated-plant.json)")
    cal.add_argument("--json", action="store_true", help="print the fitted parameters and amplitudes as JSON")
    cal.add_argument("--quiet", action="store_true", help="no progress bar (there is none when stderr is not a terminal)")
    cal.set_defaults(handler=_cmd_calibrate)

    can = commands.add_parser(
        "cancel",
        help="cancel the table's harmonics in closed loop (simulated)",
        description="Run the simulated table with the harmonic canceller: counter-harmonics are injected into "
                    "the command until the response is a clean sine of the commanded amplitude and phase.",
    )
    can.add_argument("--f0", type=float, required=True, metavar="HZ", help="command frequency [Hz]")
    can.add_argument("--amplitude", type=float, required=True, metavar="A", help="command amplitude [m/s^2]")
    can.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time [s] (default 10)")
    can.add_argument("--harmonics", type=int, metavar="N",
                     help="the highest harmonic to drive (default: every one up to the loop's bandwidth)")
    can.add_argument("--limit", type=float, metavar="HZ",
                     help="the highest frequency to drive (default: the loop's -3 dB bandwidth)")
    can.add_argument("--target", type=float, default=3.0, metavar="PCT",
                     help="total distortion [%%] the settling time is measured against (default 3)")
    can.add_argument("--mu", type=float, default=0.7, help="adaptation gain per fundamental period, (0, 1] (default 0.7)")
    can.add_argument("--plant", metavar="FILE", help="plant file (default: the Table 3 calibration)")
    can.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise")
    can.add_argument("--json", action="store_true", help="print a JSON summary")
    can.add_argument("--plot", metavar="FILE.png", help="waveform, spectrum and harmonics before and after")
    can.add_argument("-o", "--output", metavar="FILE.csv", help="write time, command, drive and acceleration")
    can.add_argument("--allow-out-of-range", action="store_true",
                     help="permit a frequency above the table's 50 Hz, or a plant file beyond its documented ranges")
    can.set_defaults(handler=_cmd_cancel)

    rpt = commands.add_parser(
        "report",
        help="write a self-contained HTML test report",
        description="Estimate, track and plot one channel, and write everything into one HTML file.",
    )
    add_input_arguments(rpt)
    rpt.add_argument("--f0", type=_f0_value, required=True, metavar="HZ|auto", help="fundamental [Hz] or 'auto'")
    rpt.add_argument("--refine", action="store_true", help="take --f0 as nominal and search within +-10 %%")
    rpt.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    rpt.add_argument("--method", default="sa", metavar="NAME", help="estimator: sa (default), ls or fft")
    rpt.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    rpt.add_argument("--reference", metavar="NAME|INDEX",
                     help="a reference channel of the same file: the fundamental's gain and phase against its own")
    add_test_arguments(rpt)
    rpt.add_argument("-o", "--output", default="report.html", metavar="FILE.html", help="report file (default report.html)")
    rpt.add_argument("--table", metavar="FILE.csv", help="also write the harmonic table (.csv or .parquet)")
    rpt.add_argument("--figures", metavar="DIR", help="also write every figure as PNG into DIR")
    rpt.add_argument("--quiet", action="store_true", help="no progress bar (there is none when stderr is not a terminal)")
    add_verdict_arguments(rpt)
    rpt.set_defaults(handler=_cmd_report)

    chs = commands.add_parser(
        "channels",
        help="list the channels of a file with their fs, length and unit",
        description="List every numeric channel of a CSV, .npy, .npz, .mat, HDF5, TDMS, UFF, LVM or WAV file.",
    )
    chs.add_argument("input", metavar="FILE")
    chs.add_argument("--time-column", metavar="NAME", help="the time column or channel (not listed as a channel)")
    chs.add_argument("--skip-rows", type=int, metavar="N", help="tables: lines to skip before the header")
    chs.add_argument("--json", action="store_true", help="print JSON")
    chs.set_defaults(handler=_cmd_channels)

    gen = commands.add_parser(
        "generate",
        help="write a test signal (the paper's, or any harmonic set) to a file",
        description="Write offset + trend t + sum A_n sin(2 pi n f0 t + phi_n) + noise to a CSV (time,accel) or .npy file.",
    )
    gen.add_argument("output", metavar="OUTPUT", help="file to write: .csv (with a time column) or .npy")
    gen.add_argument("--amplitudes", type=float, nargs="+", metavar="A",
                     help="peak amplitudes A_1..A_N (default: the paper's section-5 signal)")
    gen.add_argument("--phases", type=float, nargs="+", metavar="PHI", help="phases [rad] (default 0)")
    gen.add_argument("--f0", type=float, default=5.0, metavar="HZ", help="fundamental [Hz] (default 5)")
    gen.add_argument("--fs", type=float, default=1000.0, metavar="HZ", help="sampling frequency [Hz] (default 1000)")
    gen.add_argument("--duration", type=float, default=1.0, metavar="S", help="length [s] (default 1)")
    gen.add_argument("--offset", type=float, default=0.0, help="constant offset (default 0)")
    gen.add_argument("--trend", type=float, default=0.0, help="linear trend per second (default 0)")
    noise = gen.add_mutually_exclusive_group()
    noise.add_argument("--snr", type=float, metavar="DB", help="signal-to-noise ratio of white Gaussian noise [dB]")
    noise.add_argument("--noise-rms", type=float, default=0.0, metavar="RMS", help="RMS of white Gaussian noise")
    gen.add_argument("--seed", type=int, metavar="S", help="seed of the noise")
    gen.add_argument("--unit", default="m/s^2", metavar="UNIT",
                     help="CSV: the unit written in the header, accel [UNIT] (default m/s^2; empty for none)")
    gen.set_defaults(handler=_cmd_generate)

    rep = commands.add_parser(
        "reproduce",
        help="reproduce a table of the paper",
        description="Reproduce the paper's Table 2 (simulation), Table 3 (THD of the experiment) or "
                    "Figures 6-8 and 11-13 (tracking over time).",
    )
    rep.add_argument("table", choices=("table2", "table3", "figures", "experiment", "cancellation", "crb"),
                     help="which table, the figures, or the experiment of section 6 in simulation")
    rep.add_argument("--plant", metavar="FILE",
                     help="experiment, cancellation: plant file (default: the shipped Table 3 calibration)")
    rep.add_argument("--out", default="build/figures", metavar="DIR", help="figures: output folder (default build/figures)")
    rep.add_argument("--method", default="sa", metavar="NAME", help="estimator for table2 (default sa)")
    rep.add_argument("--seed", type=int, default=0, metavar="S", help="seed for table2 (default 0)")
    rep.add_argument("--trials", type=int, metavar="N", help="crb: noisy records per SNR (default 1000)")
    rep.add_argument("--quiet", action="store_true", help="crb: no progress bar")
    rep.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    rep.set_defaults(handler=_cmd_reproduce)


def main(argv=None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    from ..errors import ShaketableError

    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        parser = _build_parser(argv[0] if argv and not argv[0].startswith("-") else None)
        args = parser.parse_args(argv)
        args.argv = argv  # the command line as given, for the reports' metadata
        return args.handler(args)
    except KeyboardInterrupt:  # Ctrl-C: what batch finished is in its journal; a rerun resumes
        print("shaketable: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    except _UsageError as exc:
        print(f"{exc} (see 'shaketable --help')", file=sys.stderr)
        return EXIT_USAGE
    except (ShaketableError, ValueError, OverflowError, csv.Error) as exc:
        # User errors; a TypeError from a bug still shows its traceback.
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"shaketable: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print("shaketable: error: out of memory: use a shorter record or duration, or fewer harmonics", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # stdout closed by the reader (`| head`): main_entry handles it
        raise
    except OSError as exc:
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"shaketable: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE


def main_entry() -> None:
    """Console-script entry point."""
    try:
        code = main()
        sys.stdout.flush()
    except KeyboardInterrupt:  # between main's own handler and the exit
        print("shaketable: interrupted", file=sys.stderr)
        code = EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. piped into `head`: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    sys.exit(code)
