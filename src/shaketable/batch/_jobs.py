"""What a worker runs: a chunk of jobs in, a list of rows per job out.

A job is plain data (a file's path, size and modification time, or a grid point) and the
settings are a dictionary of numbers and strings: nothing of the user's is pickled, and a
Dask worker on another machine needs only shaketable and the same file system. Every job
gives at least one row; a job that fails gives one row whose ``status`` is the error.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from ..diagnostics import WarningCode, as_text, codes
from ..errors import InvalidParameterError, ShaketableError
from ..estimation import estimate
from ..harmonics import HarmonicEstimate
from ..io import Channel, list_channels, read_signal
from ..plant import Nonlinearities, Sine, simulate
from ..records import check_record
from ..verdict import Spec, evaluate

NAN = float("nan")

# A job (a file's path, size and modification time, or a grid point), the settings and a result row are plain
# data: they cross to worker processes and into the table as they are.
Job = dict[str, Any]
Params = dict[str, Any]
Row = dict[str, Any]
Key = tuple[Any, ...]
# Called in the batch's process as chunks finish: (the chunk's jobs, each job's rows).
Done = Callable[[list[Job], list[list[Row]]], None]


def config_hash(params: dict) -> str:
    """A short stable hash of the settings: rows computed with other settings are not reused."""
    text = json.dumps(params, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def harmonic_columns(n: int) -> list[str]:
    return [f"A{k}" for k in range(1, n + 1)] + [f"phi{k}" for k in range(1, n + 1)]


TABLE_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")  # the readers that take skip_rows
TIME_SUFFIXES = TABLE_SUFFIXES + (".mat", ".lvm")  # ... and time_column

FILE_COLUMNS = ["file", "channel", "f0", "fs", "n_samples", "thd", "thd_r", "status"]
FILE_EXTRA = ["unit", "offset", "residual_rms", "f0_source", "warnings", "size", "mtime_ns", "config"]
FILE_KEY = ["file", "size", "mtime_ns", "config"]
FILE_VERDICT = ["verdict"]  # after status: "pass", "fail", or empty (no limits given, or an error row)
FILE_REFERENCE = ["reference_gain", "reference_phase"]  # after the harmonics: A1 against --reference CH's
# After the reference: the standard uncertainties (k = 1) and the IEEE 1241 measures (docs/conventions.md).
FILE_MEASURES = ["f0_u", "thd_u", "thd_dbc", "sinad_db", "snr_db", "sfdr_db", "enob"]


def uncertainty_columns(n: int) -> list[str]:
    return [f"A{k}_u" for k in range(1, n + 1)] + [f"phi{k}_u" for k in range(1, n + 1)]


def _measures(row: Row, n: int, est: HarmonicEstimate | None = None) -> Row:
    """The measures and uncertainties of ``est`` (NaN for an error row)."""
    for c in FILE_MEASURES:
        row[c] = NAN
    for c in uncertainty_columns(n):
        row[c] = NAN
    if est is None:
        return row
    for c in ("thd_dbc", "sinad_db", "snr_db", "sfdr_db", "enob"):  # the measures the estimate carries as such
        row[c] = float(getattr(est, c))
    u = est.uncertainty
    if u is not None:  # what est.f0_u, est.thd_u, est.amplitude_u, est.phase_u give
        row["f0_u"], row["thd_u"] = float(u.f0), float(u.thd)
        for k in range(n):
            row[f"A{k + 1}_u"] = float(u.amplitude[k])
            row[f"phi{k + 1}_u"] = float(u.phase[k])
    return row

MAP_COLUMNS = ["f0", "amplitude", "thd", "thd_r", "status"]
MAP_EXTRA = ["saturated", "flags", "warnings", "config"]
MAP_KEY = ["f0", "amplitude", "config"]


def one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return (text[0] if text else type(exc).__name__)[:500]


def _harmonics(row: Row, n: int, amplitudes: np.ndarray | None = None, phases: np.ndarray | None = None) -> Row:
    for k in range(n):
        row[f"A{k + 1}"] = NAN if amplitudes is None else float(amplitudes[k])
        row[f"phi{k + 1}"] = NAN if phases is None else float(phases[k])
    return row


# -- recordings --------------------------------------------------------------------------------


def file_error_row(job: dict, params: dict, message: str, channel: str = "", warnings: str = "") -> dict:
    row = {"file": job.get("name", job["path"]), "channel": channel, "f0": NAN, "fs": NAN, "n_samples": None,
           "thd": NAN, "thd_r": NAN, "status": message, "verdict": "", "reference_gain": NAN, "reference_phase": NAN,
           "unit": "",
           "offset": NAN, "residual_rms": NAN, "f0_source": "", "warnings": warnings, "size": job["size"],
           "mtime_ns": job["mtime_ns"], "config": params["config"]}
    return _measures(_harmonics(row, params["harmonics"]), params["harmonics"])


def _channels(path: str, selected: str | int | None, params: Params) -> list[str | int]:
    is_table = os.path.splitext(path)[1].lower() in TABLE_SUFFIXES
    timed = os.path.splitext(path)[1].lower() in TIME_SUFFIXES
    names = [c["name"] for c in list_channels(path, time_column=params["time_column"] if timed else None,
                                              skip_rows=params.get("skip_rows") if is_table else None)]
    if selected is None:
        return names
    if isinstance(selected, int) or (isinstance(selected, str) and selected.lstrip("-").isdigit()):
        return [int(selected)]
    return [selected]


def analyse_file(job: dict, params: dict) -> list[dict]:
    """Rows for every (or the chosen) channel of one recording."""
    path = job["path"]
    if "error" in job:  # found unreadable while the batch listed its inputs
        return [file_error_row(job, params, job["error"])]
    try:
        st = os.stat(path)
        if (st.st_size, st.st_mtime_ns) != (job["size"], job["mtime_ns"]):
            return [file_error_row(job, params, f"{path}: the file changed after the batch listed it; run again")]
        channels = _channels(path, params["channel"], params)
    except (ShaketableError, ValueError, MemoryError) as exc:
        return [file_error_row(job, params, one_line(exc))]
    except OSError as exc:  # said as the readers say it, not as Python's "[Errno 2] ..."
        what = "a broken symbolic link" if os.path.islink(path) and not os.path.exists(path) else \
            f"cannot be read ({exc.strerror or type(exc).__name__})"
        return [file_error_row(job, params, f"{job.get('name', path)}: {what}")]
    reference = None
    if params.get("reference") is not None:
        try:
            reference = _read(path, params["reference"], params, convert=False)
        except (ShaketableError, ValueError, OverflowError, MemoryError, OSError) as exc:
            # a file without the reference: each of its channels says so (nothing to measure against)
            message = f"reference channel {params['reference']!r}: {one_line(exc)}"
            return [file_error_row(job, params, message, channel=str(c)) for c in channels]
        if params["channel"] is None:
            channels = [c for c in channels if c != reference.name]  # the reference is not a row against itself
            if not channels:
                return [file_error_row(job, params, f"{job.get('name', path)}: the file holds only the reference "
                                                    f"channel {reference.name!r}: nothing to analyse against it",
                                       channel=reference.name)]
    rows = [_analyse_channel(job, params, c, reference) for c in channels]
    try:
        st = os.stat(path)
        changed = (st.st_size, st.st_mtime_ns) != (job["size"], job["mtime_ns"])
    except OSError:
        changed = True
    if changed:
        return [file_error_row(job, params, f"{path}: the file changed while it was read; run again")]
    return rows


def _read(path: str, column: str | int | None, params: Params, *, convert: bool = True) -> Channel:
    """One channel of ``path`` as the settings say.

    ``convert=False`` (a reference channel, as ``--reference`` reads it in ``estimate``) leaves its unit alone.
    """
    is_wav = path.lower().endswith(".wav")
    is_table = os.path.splitext(path)[1].lower() in TABLE_SUFFIXES
    timed = os.path.splitext(path)[1].lower() in TIME_SUFFIXES
    # scale is for WAV files and skip_rows for tables: a batch over mixed folders applies each where it belongs
    return read_signal(path, column=column, fs=params["fs"], unit=params["unit"] if convert else None,
                       scale=params["scale"] if is_wav else None,
                       time_column=params["time_column"] if timed else None,
                       output_unit=params.get("output_unit") if convert else None,
                       skip_rows=params.get("skip_rows") if is_table else None)


def _analyse_channel(job: Job, params: Params, column: str | int, reference: Channel | None = None) -> Row:
    name, ch = str(column), None
    path = job["path"]
    try:
        ch = _read(path, column, params)
        name = ch.name
        if reference is not None and ch.name == reference.name:
            raise InvalidParameterError(f"channel {ch.name!r} is the reference channel: it is not analysed against "
                                        "itself")
        found = check_record(ch.values, allow_clipped=params["allow_clipped"])
        if found:
            ch = replace(ch, warnings=ch.warnings + found)
        est = estimate(ch, f0=params["f0"], harmonics=params["harmonics"], method=params["method"],
                       seed=params["seed"], offset=params["offset"], refine=params["refine"],
                       detrend=params["detrend"], band=params["band"], reference=reference)
    except (ShaketableError, ValueError, OverflowError, MemoryError, OSError) as exc:
        message, notes = one_line(exc), ""
        if ch is not None and ch.warnings:
            notes = as_text(ch.warnings)
            if WarningCode.TRUNCATED in codes(ch.warnings):  # what failed may be the cut's doing: say so
                message = f"truncated file: {message}"
        return file_error_row(job, params, message, channel=name, warnings=notes)
    # A file cut short is analysed, but its row does not say "ok": the numbers are of what it held.
    status = "truncated" if WarningCode.TRUNCATED in codes(est.warnings) else "ok"
    row = {"file": job.get("name", path), "channel": name, "f0": float(est.f0), "fs": float(est.fs),
           "n_samples": int(est.n_samples), "thd": float(est.thd), "thd_r": float(est.thd_r), "status": status,
           "unit": est.unit, "offset": float(est.offset), "residual_rms": float(est.residual_rms),
           "f0_source": est.f0_source, "warnings": as_text(est.warnings), "size": job["size"],
           "mtime_ns": job["mtime_ns"], "config": params["config"], "verdict": "",
           "reference_gain": NAN if est.reference is None else float(est.reference["gain"]),
           "reference_phase": NAN if est.reference is None else float(est.reference["phase"])}
    if params.get("spec") is not None:
        verdict = evaluate(est, Spec.from_dict(params["spec"]))
        assert verdict is not None  # the batch keeps a spec only when it sets a limit
        row["verdict"] = verdict.outcome
    return _measures(_harmonics(row, params["harmonics"], est.amplitudes, est.phases), params["harmonics"], est)


# -- the simulator over a grid -------------------------------------------------------------------


def map_error_row(job: dict, params: dict, message: str) -> dict:
    row = {"f0": job["f0"], "amplitude": job["amplitude"], "thd": NAN, "thd_r": NAN, "status": message,
           "saturated": None, "flags": "", "warnings": "", "config": params["config"]}
    return _harmonics(row, params["harmonics"])


def map_point(job: dict, params: dict) -> list[dict]:
    """The simulated table's steady-state harmonics at one (f0, amplitude)."""
    f0, amplitude = job["f0"], job["amplitude"]
    try:
        nonlinearities = Nonlinearities(**params["nonlinearities"])
        periods = max(params["periods"], math.ceil(params["window"] * f0))
        settle = params["settle"]
        duration = settle + periods / f0
        result = simulate(Sine(amplitude, f0), duration, nonlinearities=nonlinearities, seed=params["seed"])
        start = int(round(settle * result.fs))
        n = int(round(periods * result.fs / f0))
        window = result.acceleration[start:start + n]
        est = estimate(window, result.fs, f0=f0, harmonics=params["harmonics"], method="ls")
    except (ShaketableError, ValueError, OverflowError, MemoryError) as exc:
        return [map_error_row(job, params, one_line(exc))]
    flags = ",".join(k for k, v in result.flags.items() if v)
    row = {"f0": f0, "amplitude": amplitude, "thd": float(est.thd), "thd_r": float(est.thd_r), "status": "ok",
           "saturated": bool(result.saturated), "flags": flags, "warnings": as_text(result.warnings),
           "config": params["config"]}
    return [_harmonics(row, params["harmonics"], est.amplitudes, est.phases)]


KINDS = {"file": (analyse_file, file_error_row), "map": (map_point, map_error_row)}


def run_chunk(kind: str, jobs: list[dict], params: dict) -> list[list[dict]]:
    """Run ``jobs`` one after another; an unexpected exception becomes that job's error row."""
    from threadpoolctl import threadpool_limits

    work, error_row = KINDS[kind]
    out = []
    # One worker is one thread (in this process, a pool worker or a Dask worker): numpy's BLAS
    # would otherwise start a thread per core in every worker and oversubscribe the machine.
    with threadpool_limits(limits=1):
        for job in jobs:
            try:
                out.append(work(job, params))
            except Exception as exc:  # a bug must not stop the batch; the row names it
                out.append([error_row(job, params, f"internal error ({type(exc).__name__}): {one_line(exc)}")])
    return out
