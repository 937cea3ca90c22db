"""The options several commands share: argparse only, so that building the parser loads nothing else."""

from __future__ import annotations

import argparse

EXIT_FAIL = 1  # a limit of the verdict options (or --spec) was not met
EXIT_USAGE = 2


class _UsageError(Exception):
    """A command line the commands refuse: one line on stderr and exit status 2."""


def add_input_arguments(p: argparse.ArgumentParser) -> None:
    """INPUT and the options every command that reads a file takes: channel, sampling, unit, segment."""
    p.add_argument("input", metavar="INPUT", help="a recording: CSV/TSV/text, .npy, .npz, .mat, HDF5, TDMS or WAV "
                                                   "(see 'shaketable channels')")
    add_channel_options(p, column_help="signal column or channel (default: the first non-time one)",
                        clipped_help="analyse a record that looks clipped (more than 2 %% of its samples at its max "
                                     "or min)")
    p.add_argument("--start", type=float, metavar="S", help="segment start, seconds from the first sample")
    p.add_argument("--end", type=float, metavar="S", help="segment end, seconds from the first sample")


def add_channel_options(p: argparse.ArgumentParser, *, column_help: str, clipped_help: str) -> None:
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


def add_test_arguments(p: argparse.ArgumentParser) -> None:
    """The test's metadata a report shows."""
    p.add_argument("--test-id", metavar="ID", help="the test's identifier, shown in the report")
    p.add_argument("--operator", metavar="NAME", help="who ran the test, shown in the report")
    p.add_argument("--notes", metavar="TEXT", help="free text shown in the report (newlines kept)")


def add_verdict_arguments(p: argparse.ArgumentParser) -> None:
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


def add_execution_arguments(p: argparse.ArgumentParser) -> None:
    """Where the jobs run and how the run reports itself; shared by ``batch`` and ``map``."""
    p.add_argument("-o", "--output", required=True, metavar="FILE.parquet|FILE.csv",
                   help="the result table; rerunning the same command completes it")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster: tcp://HOST:PORT or tls://HOST:PORT")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for the scheduler (default 10)")
    p.add_argument("--tls-ca-file", metavar="FILE", help="tls://: certificate authority of the cluster")
    p.add_argument("--tls-cert", metavar="FILE", help="tls://: this client's certificate")
    p.add_argument("--tls-key", metavar="FILE", help="tls://: this client's private key")
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none when stderr is not a terminal)")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of a table")


def f0_value(text: str) -> str | float:
    """``--f0``: a frequency [Hz], or ``auto``."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid f0 {text!r}: give a frequency in Hz or 'auto'") from None


def add_track_arguments(p: argparse.ArgumentParser) -> None:
    """INPUT and the options of ``track`` and ``compare``."""
    add_input_arguments(p)
    p.add_argument("--f0", type=f0_value, required=True, metavar="HZ|auto",
                   help="fundamental frequency [Hz], or 'auto' to find it first (as estimate does)")
    p.add_argument("--refine", action="store_true", help="take --f0 as nominal and find it within +-10 %% first")
    p.add_argument("--band", type=float, nargs=2, metavar=("LO", "HI"), help="with --f0 auto: band to search [Hz]")
    p.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    p.add_argument("--seed", type=int, metavar="S", help="seed of the sa tracker")
    p.add_argument("--no-offset", dest="offset", action="store_false", help="do not track an offset (DC) term")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", help="write amplitudes, phases, TVE and error against time")

