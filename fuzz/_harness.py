"""What every reader harness shares: the contract check, the seed corpus, the libFuzzer set-up.

A harness module builds a :class:`Harness` and calls :func:`main` with it. :func:`main`
imports the reader and its libraries, instruments the Python code of the modules the
harness names (coverage feedback for libFuzzer), writes the seed corpus (valid files
of the format, made by the format's own library) to a tmpfs folder, and hands over to
``atheris.Fuzz()``. Each input is written to one file with the format's extension in
that folder and read with ``read_signal`` and ``list_channels``.

The contract (see ``fuzz/run.py``): a call returns a well-formed Channel / channel list
or raises a ``ShaketableError`` whose message is one line naming the file. Anything
else is raised out of the target, which makes libFuzzer write the input to
``fuzz/crashes/<harness>-crash-<sha1>`` and stop. With ``SHAKETABLE_FUZZ_KEEP_GOING=1``
the harness instead saves the first input of each distinct failure (exception type and
place) as ``fuzz/crashes/<harness>-<Exception>-<sha1 prefix><ext>``, appends a JSON
line to ``$SHAKETABLE_FUZZ_REPORT`` and goes on fuzzing.
"""

from __future__ import annotations

import gc
import hashlib
import json
import math
import os
import shutil
import sys
import traceback
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

FUZZ_DIR = Path(__file__).resolve().parent
CRASH_DIR = FUZZ_DIR / "crashes"
sys.path.insert(0, str(FUZZ_DIR.parent / "src"))  # run from a checkout without installing

# Distinct failures kept per harness in keep-going mode (the rest are only counted).
MAX_KEPT = 20


@dataclass
class Harness:
    name: str
    suffix: str
    # seeds(folder) writes valid files of the format into ``folder`` (any names).
    seeds: Callable[[Path], None]
    # Modules (prefixes of ``__module__``) whose Python functions get coverage instrumentation.
    instrument: tuple[str, ...] = ()
    max_len: int = 4096
    # calls(path, options) -> the reads to make, as (label, thunk) pairs; default: read_signal
    # as the CLI would, with an explicit column and fs, and list_channels.
    calls: Callable | None = None
    # Split the fuzzer input into (options, file content); default: all of it is the file.
    split: Callable[[bytes], tuple[object, bytes]] | None = None
    read_kwargs: dict = field(default_factory=dict)


class ContractViolation(AssertionError):
    """A reader returned something malformed, or raised a ShaketableError with a bad message."""


def check_channel(ch, path: Path):
    import numpy as np

    from shaketable.io import Channel

    if not isinstance(ch, Channel):
        raise ContractViolation(f"read_signal returned {type(ch).__name__}, not a Channel")
    v = ch.values
    if not (isinstance(v, np.ndarray) and v.dtype == np.float64 and v.ndim == 1 and v.size >= 1):
        raise ContractViolation(f"Channel.values is {type(v).__name__} {getattr(v, 'dtype', '')} "
                                f"shape {getattr(v, 'shape', '')}")
    if not np.isfinite(v).all():
        raise ContractViolation("Channel.values holds non-finite samples")
    if not (isinstance(ch.fs, float) and math.isfinite(ch.fs) and ch.fs > 0):
        raise ContractViolation(f"Channel.fs = {ch.fs!r} is not a finite float > 0")
    if not (isinstance(ch.t0, float) and math.isfinite(ch.t0)):
        raise ContractViolation(f"Channel.t0 = {ch.t0!r} is not a finite float")
    for attr in ("name", "unit_str", "source"):
        if not isinstance(getattr(ch, attr), str):
            raise ContractViolation(f"Channel.{attr} = {getattr(ch, attr)!r} is not a str")


def check_listing(listing, path: Path):
    if not isinstance(listing, list) or not listing:
        raise ContractViolation(f"list_channels returned {listing!r:.200}, not a non-empty list")
    for entry in listing:
        if not isinstance(entry, dict) or set(entry) != {"name", "fs", "samples", "unit"}:
            raise ContractViolation(f"list_channels entry {entry!r:.200} is malformed")
        fs = entry["fs"]
        if fs is not None and not (isinstance(fs, float) and math.isfinite(fs) and fs > 0):
            raise ContractViolation(f"list_channels entry {entry['name']!r} has fs={fs!r}")
        if not isinstance(entry["name"], str) or not isinstance(entry["unit"], str):
            raise ContractViolation(f"list_channels entry {entry!r:.200} has a non-str name or unit")
        if not isinstance(entry["samples"], int) or entry["samples"] < 0:
            raise ContractViolation(f"list_channels entry {entry['name']!r} has samples={entry['samples']!r}")


def check_error(exc, path: Path):
    message = str(exc)
    if len(message.splitlines()) != 1:
        raise ContractViolation(f"{type(exc).__name__} message is not one line: {message!r:.300}")
    if str(path) not in message:
        raise ContractViolation(f"{type(exc).__name__} message does not name the file: {message!r:.300}")


def default_calls(harness: Harness):
    from shaketable.io import list_channels, read_signal

    def calls(path: Path, options):
        kw = harness.read_kwargs
        return [
            ("read_signal", lambda: check_channel(read_signal(path, **kw), path)),
            ("read_signal(column=1, fs=1000)",
             lambda: check_channel(read_signal(path, column=1, fs=1000.0, **kw), path)),
            ("list_channels", lambda: check_listing(list_channels(path), path)),
        ]

    return calls


def instrument_modules(prefixes: Iterable[str]) -> int:
    """Add atheris coverage instrumentation to every Python function already imported from the
    modules named by ``prefixes`` (``"nptdms"`` takes ``nptdms.reader`` too)."""
    import atheris

    prefixes = tuple(prefixes)
    done = 0
    for obj in gc.get_objects():
        if not isinstance(obj, types.FunctionType):
            continue
        module = getattr(obj, "__module__", None) or ""
        if not any(module == p or module.startswith(p + ".") for p in prefixes):
            continue
        try:
            atheris.instrument_func(obj)
        except Exception:  # a few code objects (odd generators) cannot be patched; skip them
            continue
        done += 1
    return done


def _signature(exc: BaseException) -> str:
    """Where a failure comes from: its type, the innermost frame, and the last shaketable frame."""
    frames = traceback.extract_tb(exc.__traceback__)
    inner = frames[-1] if frames else None
    ours = [f for f in frames if "/shaketable/" in f.filename]
    where = f"{Path(inner.filename).name}:{inner.lineno}" if inner else "?"
    reader = f"{Path(ours[-1].filename).name}:{ours[-1].lineno}" if ours else "?"
    return f"{type(exc).__name__}@{where}<{reader}"


def main(harness: Harness) -> None:
    import warnings

    import atheris

    warnings.simplefilter("ignore")  # library warnings on odd files are not failures; keep the log readable
    work = Path(os.environ.get("SHAKETABLE_FUZZ_DIR") or f"/dev/shm/shaketable-fuzz-{os.getuid()}-{harness.name}")
    shutil.rmtree(work, ignore_errors=True)
    corpus = work / "corpus"
    corpus.mkdir(parents=True)
    seeds = work / "seeds"
    seeds.mkdir()
    harness.seeds(seeds)
    for p in sorted(seeds.iterdir()):
        data = p.read_bytes()
        if len(data) > harness.max_len:
            raise SystemExit(f"seed {p.name} is {len(data)} bytes, over max_len={harness.max_len}")
        (corpus / p.name).write_bytes(data)
    shutil.rmtree(seeds)

    import shaketable.io  # noqa: F401  (imports every reader module; their libraries are lazy)

    n = instrument_modules(("shaketable.io",) + harness.instrument)
    print(f"INFO: {harness.name}: instrumented {n} Python functions; seeds: {len(list(corpus.iterdir()))}",
          file=sys.stderr)

    from shaketable.errors import ShaketableError

    target = work / f"input{harness.suffix}"
    calls = (harness.calls or default_calls(harness))
    keep_going = os.environ.get("SHAKETABLE_FUZZ_KEEP_GOING") == "1"
    report = os.environ.get("SHAKETABLE_FUZZ_REPORT")
    seen: dict[str, int] = {}

    def one_input(data: bytes) -> None:
        options, content = harness.split(data) if harness.split else (None, data)
        with open(target, "wb") as f:
            f.write(content)
        try:
            for _label, call in calls(target, options):
                try:
                    call()
                except ShaketableError as exc:
                    check_error(exc, target)
        except Exception as exc:
            if not keep_going:
                raise
            sig = _signature(exc)
            seen[sig] = seen.get(sig, 0) + 1
            if seen[sig] > 1:
                return
            digest = hashlib.sha1(data).hexdigest()[:12]
            saved = None
            if len(seen) <= MAX_KEPT:
                CRASH_DIR.mkdir(exist_ok=True)
                saved = CRASH_DIR / f"{harness.name}-{type(exc).__name__}-{digest}{harness.suffix}"
                saved.write_bytes(data)
            text = "".join(traceback.format_exception(exc))
            print(f"\n=== {harness.name}: new failure {sig} (input saved to {saved})\n{text}", file=sys.stderr)
            if report:
                with open(report, "a") as f:
                    f.write(json.dumps({"harness": harness.name, "signature": sig, "exception": type(exc).__name__,
                                        "message": str(exc)[:500], "input": str(saved) if saved else None,
                                        "traceback": text[-4000:]}) + "\n")

    argv = list(sys.argv)
    flags = {a.split("=")[0] for a in argv[1:] if a.startswith("-")}
    defaults = {"-max_len": harness.max_len, "-timeout": 10, "-print_final_stats": 1,
                "-artifact_prefix": f"{CRASH_DIR}/{harness.name}-"}
    argv += [f"{k}={v}" for k, v in defaults.items() if k not in flags]
    if not any(not a.startswith("-") for a in argv[1:]):
        argv.append(str(corpus))  # no input files given: fuzz, starting from the seeds
    CRASH_DIR.mkdir(exist_ok=True)
    atheris.Setup(argv, one_input)
    atheris.Fuzz()
