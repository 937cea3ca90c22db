"""The command line's parser: every command's options, built without importing any command's module."""

from __future__ import annotations

import argparse
from typing import Any, Union

from .. import __version__
from ._arguments import (
    _UsageError,
    add_channel_options,
    add_execution_arguments,
    add_input_arguments,
    add_test_arguments,
    add_track_arguments,
    add_verdict_arguments,
    f0_value,
)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised instead of exiting."""

    def error(self, message: str) -> Any:  # argparse declares NoReturn; this raises
        raise _UsageError(f"{self.prog}: {message}")


class _Unbuilt:
    """The parser of a command the command line does not name: whatever is asked of it, nothing is built."""

    def __getattr__(self, name: str) -> Any:  # stands in for any argparse method
        return lambda *args, **kwargs: self


class _OneCommand:
    """The commands as their builders see them when the command line names ``name``.

    Only its parser is built (all of them cost argparse some 20 ms, a tenth of a small estimate's whole
    process).
    """

    def __init__(self, commands: argparse._SubParsersAction, name: str) -> None:
        self._commands, self._name, self.built = commands, name, False

    def add_parser(self, name: str, **kwargs: Any) -> Any:  # a parser, or an _Unbuilt
        if name != self._name:
            return _Unbuilt()
        self.built = True
        return self._commands.add_parser(name, **kwargs)


# What the command builders add their parsers to: the subparsers action, or a _OneCommand.
_Commands = Union["argparse._SubParsersAction[_Parser]", _OneCommand]


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser: every command, or only ``command``'s when it names one.

    Any other name, or none, builds them all, for the usage and the error that lists them.

    Parameters
    ----------
    command : str, optional
        The command the command line names (its first word).

    Returns
    -------
    argparse.ArgumentParser
        The parser; its ``parse_args`` leaves the command's name in ``command``.
    """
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
        return parser if only.built else build_parser()
    _add_commands(commands)
    return parser


def _add_commands(commands: _Commands) -> None:
    """Every command's parser, added to ``commands`` (the subparsers action, or a ``_OneCommand``)."""
    est = commands.add_parser(
        "estimate",
        help="amplitude and phase of every harmonic in a recording",
        description="Estimate the harmonics of f0 in one channel of a CSV or .npy file.",
    )
    add_input_arguments(est)
    est.add_argument("--f0", type=f0_value, required=True, metavar="HZ|auto",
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

    _add_sweep_parser(commands)
    _add_dwells_parser(commands)
    _add_trend_parser(commands)

    bat = commands.add_parser(
        "batch",
        help="estimate every channel of many recordings into one table",
        description="Estimate the harmonics of every channel of every file named (files, folders searched "
                    "recursively, glob patterns) and write one row per channel to a Parquet or CSV table. Runs on "
                    "local processes, or on a Dask cluster with --scheduler; a rerun skips what is done.",
    )
    bat.add_argument("inputs", nargs="+", metavar="INPUT", help="files, folders or glob patterns ('data/**/*.tdms')")
    bat.add_argument("--f0", type=f0_value, default="auto", metavar="HZ|auto",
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

    trk = commands.add_parser(
        "track",
        help="follow the harmonics sample by sample (online trackers)",
        description="Run an online tracker over a recording; convergence is measured against the batch "
                    "least-squares estimate of the whole record (TVE within 1 %%).",
    )
    add_track_arguments(trk)
    trk.add_argument("--method", default="sa", metavar="NAME", help="tracker: sa (default), rls, nlms or kalman")
    trk.add_argument("--forgetting", type=float, metavar="F", help="forgetting factor in (0, 1] (sa, rls)")

    cmp_ = commands.add_parser(
        "compare",
        help="trackers side by side: convergence time, amplitude error and final THD",
        description="Run several trackers over one recording, as the paper's Figures 11-12.",
    )
    add_track_arguments(cmp_)
    cmp_.add_argument("--methods", default="sa,rls,nlms,kalman", metavar="LIST", help="comma-separated trackers")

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

    mp = commands.add_parser(
        "map",
        help="the simulated table's THD over a grid of frequency x amplitude",
        description="Simulate the table at every (f0, amplitude) of the grid and write THD_F, THD_R and each "
                    "harmonic to a Parquet or CSV table, with a heat map. GRID is START:STOP:COUNT, A,B,C or one "
                    "value.",
    )
    mp.add_argument("--f0", required=True, metavar="GRID", help="command frequencies [Hz], e.g. 1:50:50")
    mp.add_argument("--amplitude", required=True, metavar="GRID", help="command amplitudes [m/s^2], e.g. 0.5:10:20")
    mp.add_argument("--plant", metavar="FILE", help="plant file from 'shaketable calibrate' (default: Table 3 model)")
    mp.add_argument("--linear", action="store_true", help="switch every nonlinearity off")
    mp.add_argument("--harmonics", type=int, default=6, metavar="N", help="harmonics per point (default 6)")
    mp.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the measurement noise (default 0)")
    mp.add_argument("--plot", metavar="FILE.png", help="write the heat map")
    add_execution_arguments(mp)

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
    cal.add_argument("--quiet", action="store_true",
                     help="no progress bar (there is none when stderr is not a terminal)")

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
    can.add_argument("--mu", type=float, default=0.7,
                     help="adaptation gain per fundamental period, (0, 1] (default 0.7)")
    can.add_argument("--plant", metavar="FILE", help="plant file (default: the Table 3 calibration)")
    can.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise")
    can.add_argument("--json", action="store_true", help="print a JSON summary")
    can.add_argument("--plot", metavar="FILE.png", help="waveform, spectrum and harmonics before and after")
    can.add_argument("-o", "--output", metavar="FILE.csv", help="write time, command, drive and acceleration")
    can.add_argument("--allow-out-of-range", action="store_true",
                     help="permit a frequency above the table's 50 Hz, or a plant file beyond its documented ranges")

    rpt = commands.add_parser(
        "report",
        help="write a self-contained HTML test report",
        description="Estimate, track and plot one channel, and write everything into one HTML file.",
    )
    add_input_arguments(rpt)
    rpt.add_argument("--f0", type=f0_value, required=True, metavar="HZ|auto", help="fundamental [Hz] or 'auto'")
    rpt.add_argument("--refine", action="store_true", help="take --f0 as nominal and search within +-10 %%")
    rpt.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    rpt.add_argument("--method", default="sa", metavar="NAME", help="estimator: sa (default), ls or fft")
    rpt.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    rpt.add_argument("--reference", metavar="NAME|INDEX",
                     help="a reference channel of the same file: the fundamental's gain and phase against its own")
    add_test_arguments(rpt)
    rpt.add_argument("-o", "--output", default="report.html", metavar="FILE.html",
                     help="report file (default report.html)")
    rpt.add_argument("--table", metavar="FILE.csv", help="also write the harmonic table (.csv or .parquet)")
    rpt.add_argument("--figures", metavar="DIR", help="also write every figure as PNG into DIR")
    rpt.add_argument("--quiet", action="store_true",
                     help="no progress bar (there is none when stderr is not a terminal)")
    add_verdict_arguments(rpt)

    chs = commands.add_parser(
        "channels",
        help="list the channels of a file with their fs, length and unit",
        description="List every numeric channel of a CSV, .npy, .npz, .mat, HDF5, TDMS, UFF, LVM or WAV file.",
    )
    chs.add_argument("input", metavar="FILE")
    chs.add_argument("--time-column", metavar="NAME", help="the time column or channel (not listed as a channel)")
    chs.add_argument("--skip-rows", type=int, metavar="N", help="tables: lines to skip before the header")
    chs.add_argument("--json", action="store_true", help="print JSON")

    gen = commands.add_parser(
        "generate",
        help="write a test signal (the paper's, or any harmonic set) to a file",
        description="Write offset + trend t + sum A_n sin(2 pi n f0 t + phi_n) + noise to a CSV (time,accel) or .npy "
                    "file.",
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
    rep.add_argument("--out", default="build/figures", metavar="DIR",
                     help="figures: output folder (default build/figures)")
    rep.add_argument("--method", default="sa", metavar="NAME", help="estimator for table2 (default sa)")
    rep.add_argument("--seed", type=int, default=0, metavar="S", help="seed for table2 (default 0)")
    rep.add_argument("--trials", type=int, metavar="N", help="crb: noisy records per SNR (default 1000)")
    rep.add_argument("--quiet", action="store_true", help="crb: no progress bar")
    rep.add_argument("--json", action="store_true", help="print one JSON object instead of a table")



def _add_sweep_parser(commands: _Commands) -> None:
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


def _add_dwells_parser(commands: _Commands) -> None:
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


def _add_trend_parser(commands: _Commands) -> None:
    p = commands.add_parser(
        "trend",
        help="THD and every harmonic over time, window by window (endurance runs, long dwells)",
        description="Fit f0 and harmonics 1..N in every window of a long record (f0 followed from window to "
                    "window) and write THD_F, the distortion and each harmonic against time. A .npy file (with "
                    "--fs) or an HDF5 dataset (with --channel and --fs) is read a chunk at a time, by local worker "
                    "processes (--workers) or by the workers of a Dask cluster (--scheduler). With -o, the windows "
                    "done are journalled: after Ctrl-C the same command continues.",
    )
    add_input_arguments(p)
    p.add_argument("--f0", type=f0_value, required=True, metavar="HZ|auto",
                   help="the fundamental where the record starts [Hz], or 'auto' to find it in the first 10 s")
    p.add_argument("--window", type=float, default=1.0, metavar="S", help="window length [s] (default 1)")
    p.add_argument("--hop", type=float, metavar="S", help="step between windows [s] (default: the window)")
    p.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    p.add_argument("--fixed-f0", action="store_true", help="keep f0 as given instead of following it")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the f0 search of --f0 auto")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("-o", "--output", metavar="FILE", help="write the window table (.csv or .parquet)")
    p.add_argument("--plot", metavar="FILE.png", help="THD, each harmonic and f0 against time")
    p.add_argument("--workers", type=int, metavar="N",
                   help="processes that fit the windows, each a contiguous range of them (default 1: this process "
                        "alone; --workers 2 on a 2-core machine: 1.7x as fast, about 100 MB more; a record of fewer "
                        "than 4 chunks of 2^21 samples a process has fewer)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="fit on a Dask cluster: tcp://HOST:PORT or tls://HOST:PORT; its workers read their own chunks "
                        "of INPUT (a .npy with --fs, or HDF5 with --channel and --fs, at the same path there)")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for the scheduler (default 10)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none when stderr is not a terminal)")

