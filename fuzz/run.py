"""Fuzz every shaketable reader with atheris (libFuzzer), one harness at a time.

Usage (from the repository root; ``make fuzz`` runs the first line)::

    .venv/bin/python fuzz/run.py --runs 100000          # every harness, 100000 executions each
    .venv/bin/python fuzz/run.py --runs 5000 --only wav --only npy
    .venv/bin/python fuzz/run.py --runs 20000 --keep-going --jobs 2   # collect distinct failures
    .venv/bin/python fuzz/fuzz_wav.py fuzz/crashes/wav-crash-<sha1>  # replay one input

Harnesses (``fuzz/fuzz_<name>.py``): csv, csv_options (column / time_column / fs chosen
by the input), npy, npz, mat (v4-v7, scipy.io), mat73 (v7.3, HDF5), hdf5, tdms, wav
(scale=1.0), uff, lvm. Each is seeded with valid files of its format, writes every
input to a file with the format's extension under /dev/shm, and calls ``read_signal``
(defaults, and ``column=1, fs=1000``) and ``list_channels`` on it. Each runs in its own
subprocess (atheris takes the process over), bounded by ``-max_len`` (4096 bytes, 8192
for HDF5 inputs) and ``-timeout=10`` seconds per input.

What counts as a failure (the readers' contract): for any file content a call must
either return a Channel (1-D float64 finite values, finite fs > 0, finite t0, str
name/unit) or a non-empty list of well-formed channel entries (fs None or > 0), or raise
a ``shaketable.errors.ShaketableError`` whose message is one line and names the file.
Any other exception (KeyError, struct.error, OSError, UnicodeError, RecursionError,
MemoryError, errors of numpy/h5py/npTDMS/pyuff/lvm_read...), a malformed result or
message (``ContractViolation``), an input running over the timeout, running out of
memory (libFuzzer's -rss_limit_mb, 2048 MB) or an interpreter crash is a failure.

Crash inputs go to ``fuzz/crashes/``: ``<name>-crash-<sha1>`` (libFuzzer stops at the
first failure; also ``-timeout-``/``-oom-``), or with ``--keep-going`` the first input of
each distinct failure as ``<name>-<Exception>-<sha1 prefix><ext>`` (at most 20 per
harness); the log of a failed harness is kept as ``fuzz/crashes/<name>.log``.

Per harness it prints the executions done, the time and PASS/FAIL; the exit status is
1 if any harness failed, 0 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

FUZZ_DIR = Path(__file__).resolve().parent
CRASH_DIR = FUZZ_DIR / "crashes"
HARNESSES = ["csv", "csv_options", "npy", "npz", "mat", "mat73", "hdf5", "tdms", "wav", "uff", "lvm"]
_print_lock = threading.Lock()


def _say(text: str) -> None:
    with _print_lock:
        print(text, flush=True)


def run_one(name: str, args, extra: list[str]) -> dict:
    work = Path(tempfile.mkdtemp(prefix=f"shaketable-fuzz-{name}-",
                                 dir="/dev/shm" if Path("/dev/shm").is_dir() else None))
    log = work / "log.txt"
    report = work / "report.jsonl"
    env = dict(os.environ, SHAKETABLE_FUZZ_DIR=str(work / "run"), SHAKETABLE_FUZZ_REPORT=str(report),
               SHAKETABLE_FUZZ_KEEP_GOING="1" if args.keep_going else "0", PYTHONHASHSEED="0")
    cmd = [sys.executable, str(FUZZ_DIR / f"fuzz_{name}.py"), f"-runs={args.runs}"]
    if args.max_time:
        cmd.append(f"-max_total_time={args.max_time}")
    if args.seed is not None:
        cmd.append(f"-seed={args.seed}")
    cmd += extra
    start = time.monotonic()
    with open(log, "wb") as out:
        rc = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT, env=env, cwd=FUZZ_DIR.parent).returncode
    elapsed = time.monotonic() - start
    text = log.read_text(errors="replace")
    failures = [json.loads(ln) for ln in report.read_text().splitlines()] if report.exists() else []
    execs = _executions(text)
    failed = rc != 0 or bool(failures)
    result = {"name": name, "rc": rc, "execs": execs, "seconds": elapsed, "failed": failed, "failures": failures,
              "timed_out": execs is not None and execs < args.runs and rc == 0}
    lines = [_summary(result)]
    if failed:
        CRASH_DIR.mkdir(exist_ok=True)
        kept = CRASH_DIR / f"{name}.log"
        shutil.copyfile(log, kept)
        lines += _explain(text, failures, kept)
    _say("\n".join(lines))
    shutil.rmtree(work, ignore_errors=True)
    return result


def _executions(text: str):
    m = re.findall(r"stat::number_of_executed_units:\s*(\d+)", text)
    if m:
        return int(m[-1])
    m = re.findall(r"^#(\d+)\s", text, flags=re.M)
    return int(m[-1]) if m else None


def _summary(r: dict) -> str:
    execs = "?" if r["execs"] is None else f"{r['execs']}"
    rate = f"{r['execs'] / r['seconds']:.0f}/s" if r["execs"] and r["seconds"] > 0 else "-"
    verdict = "FAIL" if r["failed"] else "PASS"
    note = " (stopped at --max-time)" if r["timed_out"] else ""
    if r["failed"]:
        note += f" (exit {r['rc']}" + (f", {len(r['failures'])} distinct failure(s)" if r["failures"] else "") + ")"
    return f"{r['name']:<12} {execs:>9} executions {r['seconds']:9.1f} s {rate:>8}  {verdict}{note}"


def _explain(text: str, failures: list[dict], kept: Path) -> list[str]:
    out = []
    for f in failures:
        out.append(f"    {f['signature']}: {f['message'][:200]!r} -> {f['input']}")
    m = re.search(r"=== Uncaught Python exception: ===\n(.*?)(?:\n==\d+== ERROR)", text, flags=re.S)
    if m:
        out += ["    " + ln for ln in m.group(1).splitlines()[-12:]]
    for pattern in (r"ERROR: libFuzzer: [^\n]*", r"Test unit written to [^\n]*"):
        out += ["    " + s for s in re.findall(pattern, text)]
    out.append(f"    log: {kept}")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="Arguments after -- go to libFuzzer (e.g. -- -max_len=1024).")
    parser.add_argument("--runs", type=int, default=100000, help="executions per harness (libFuzzer -runs)")
    parser.add_argument("--only", action="append", choices=HARNESSES, metavar="NAME",
                        help=f"run only this harness (repeatable): {', '.join(HARNESSES)}")
    parser.add_argument("--keep-going", action="store_true",
                        help="do not stop at the first failure: save one input per distinct failure and go on")
    parser.add_argument("--max-time", type=int, default=None, metavar="SECONDS",
                        help="stop a harness after this many seconds even if --runs is not reached")
    parser.add_argument("--jobs", type=int, default=1, help="harnesses run at the same time (default 1)")
    parser.add_argument("--seed", type=int, default=None, help="libFuzzer -seed (default: random)")
    own, extra = (argv or sys.argv[1:]), []
    if "--" in own:
        i = own.index("--")
        own, extra = own[:i], own[i + 1:]
    args = parser.parse_args(own)
    names = args.only or HARNESSES
    results: dict[str, dict] = {}
    pending = list(names)
    lock = threading.Lock()

    def worker():
        while True:
            with lock:
                if not pending:
                    return
                name = pending.pop(0)
            results[name] = run_one(name, args, extra)

    threads = [threading.Thread(target=worker) for _ in range(max(1, min(args.jobs, len(names))))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    failed = [n for n in names if results[n]["failed"]]
    total = sum(r["seconds"] for r in results.values())
    print(f"\n{len(names) - len(failed)}/{len(names)} harnesses passed ({total:.0f} s of fuzzing)"
          + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
