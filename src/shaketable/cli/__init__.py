"""Command line: ``shaketable COMMAND``, one module of this package per command (``COMMANDS``).

The commands: estimate, sweep, dwells, trend, batch, track, compare, simulate, map, calibrate, cancel, report,
channels, generate, reproduce. A new command is its parser in ``_parser`` and a ``_cmd_<name>`` in the module
``COMMANDS`` names.

A thin layer over the public API: parse, call, print. ``main(argv) -> int``; errors are one line on stderr and
exit status 2. The parser (``_parser``) imports argparse only; each command lives in a module of its own
(``COMMANDS``), which imports what the command needs at its top and is imported only when that command runs:
``--help`` loads no estimator, ``estimate`` no simulator, tracker or report.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import os
import sys
from collections.abc import Sequence

from ..errors import ShaketableError
from ._arguments import EXIT_USAGE, _UsageError
from ._parser import build_parser

__all__ = ["main", "main_entry", "COMMANDS"]

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it

# Each command -> the module of shaketable.cli that runs it, as ``_cmd_<command>(args) -> int``.
COMMANDS: dict[str, str] = {
    "estimate": "estimate",
    "sweep": "sweeps",
    "dwells": "dwells",
    "trend": "long",
    "batch": "campaign",
    "map": "campaign",
    "track": "online",
    "compare": "online",
    "simulate": "simulator",
    "calibrate": "simulator",
    "cancel": "simulator",
    "report": "labreport",
    "channels": "analysis",
    "generate": "analysis",
    "reproduce": "reproduction",
}


def _run(args: argparse.Namespace) -> int:
    """Run the command ``args`` name: its module is imported now, not before."""
    command: str = args.command
    module = importlib.import_module(f"{__name__}.{COMMANDS[command]}")
    handler = getattr(module, f"_cmd_{command}")
    return int(handler(args))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program's name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 1 a limit of the verdict options not met, 2 a usage or input error, 130
        interrupted.
    """
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        parser = build_parser(argv[0] if argv and not argv[0].startswith("-") else None)
        args = parser.parse_args(argv)
        args.argv = argv  # the command line as given, for the reports' metadata
        return _run(args)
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
