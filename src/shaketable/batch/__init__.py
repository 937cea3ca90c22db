"""Many independent jobs, one table: recordings (:func:`batch`) and the simulator's THD map (:func:`thd_map`).

Both run on a local process pool by default, or on an existing Dask cluster
(``scheduler="tcp://HOST:PORT"``), with the same results either way. Results are
journalled job by job and the output file is replaced atomically, so a killed run
loses nothing and a rerun of the same call completes what is missing (see
:mod:`shaketable.batch._store`).
"""

from __future__ import annotations

import glob
import numbers
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from .. import _validate
from .._cluster import SchedulerError, check_address, connect, default_workers
from ..diagnostics import Diagnostic, as_json
from ..errors import InputFileError, InvalidParameterError, InvalidTypeError, MissingFileError
from ..estimators import get_estimator
from ..io import READERS, UNITS
from ..plant import ControllerParameters, Nonlinearities, PlantParameters
from ..plant.calibration import table3_model
from ..plant.simulation import MAX_OVERDRIVE
from ..verdict import Spec
from . import _execute, _jobs
from ._jobs import Job, Key, Params, Row
from ._store import ResultStore

if TYPE_CHECKING:
    import pandas


# What names inputs: a path or glob pattern, or a sequence of them.
Inputs = str | os.PathLike[str] | Iterable[str | os.PathLike[str]]
# A grid: "START:STOP:COUNT", "A,B,C", one number or a sequence of them.
GridSpec = str | float | Iterable[float]


class _Progress(Protocol):
    """What a batch tells of its progress (:class:`shaketable.progress` bars have this shape)."""

    def start(self, total: int, already: int = 0) -> None:
        """The run begins.

        Parameters
        ----------
        total : int
            Jobs in all.
        already : int
            Jobs done by an earlier run.
        """

    def advance(self, n: int) -> None:
        """``n`` more jobs are done.

        Parameters
        ----------
        n : int
            Jobs just finished.
        """

__all__ = ["batch", "thd_map", "BatchResult", "discover", "grid", "SchedulerError", "default_workers"]

MAX_HARMONICS = 200  # two columns each
CHECKPOINT_SECONDS = 5.0


@dataclass(frozen=True)
class BatchResult:
    """The table written, and what this run did.

    Attributes
    ----------
    table : pandas.DataFrame
        The table, one row per channel (a batch) or grid point (a map), as written.
    path : Path
        Where it was written.
    computed : int
        Jobs run now.
    reused : int
        Jobs found done by an earlier run.
    seconds : float
        The run's wall time [s].
    warnings : tuple of Diagnostic
        What the run found (journal lines ignored, a pool that could not start, ...).
    """

    table: pandas.DataFrame
    path: Path
    computed: int
    reused: int
    seconds: float
    warnings: tuple[Diagnostic, ...] = ()

    @property
    def errors(self) -> int:
        """The number of rows whose status is not ``ok``."""
        return int((self.table["status"] != "ok").sum())

    @property
    def rows(self) -> int:
        """The number of rows."""
        return len(self.table)

    def __repr__(self) -> str:
        return (f"BatchResult: {self.path}, {self.rows} rows ({self.rows - self.errors} ok, {self.errors} not), "
                f"computed {self.computed}, reused {self.reused}, {self.seconds:.3g} s, "
                f"{len(self.warnings)} warning(s)")

    def to_dataframe(self) -> pandas.DataFrame:
        """The table (one row per channel or grid point), as written.

        Returns
        -------
        pandas.DataFrame
            ``table``.
        """
        return self.table

    def plot(self, *, path: str | os.PathLike[str] | None = None) -> Any:
        """THD of every ok row (a batch: per file and channel; a map: the heat map over f0 x amplitude).

        Parameters
        ----------
        path : str or PathLike, optional
            Save the figure there instead of returning it.

        Returns
        -------
        matplotlib.figure.Figure or Path
            The figure, or where it was saved.
        """
        from .. import plotting

        if "amplitude" in self.table.columns and "file" not in self.table.columns:
            fig = plotting.thd_map_figure(self.table)
            return plotting.save_figure(fig, path) if path is not None else fig
        return plotting.batch_figure(self.table, path=path)

    @property
    def verdict(self) -> str | None:
        """The batch's verdict: ``"fail"``, ``"pass"`` or None.

        ``"fail"`` when any row's verdict fails, ``"pass"`` when some pass and none fails, None without
        limits (error rows have none: they are counted in ``errors``).
        """
        if "verdict" not in self.table.columns:
            return None
        given = self.table["verdict"][self.table["verdict"] != ""]
        return None if given.empty else ("fail" if (given == "fail").any() else "pass")

    def to_dict(self) -> dict[str, Any]:
        """What the run did, as the CLI's JSON output gives it.

        Returns
        -------
        dict
            ``output``, ``rows``, ``ok``, ``errors``, ``computed``, ``reused``, ``seconds``, ``warnings``
            and, with limits, ``verdict``, ``passed``, ``failed``.
        """
        out = {"output": str(self.path), "rows": self.rows, "ok": self.rows - self.errors, "errors": self.errors,
               "computed": self.computed, "reused": self.reused, "seconds": self.seconds,
               "warnings": as_json(self.warnings)}
        if self.verdict is not None:
            v = self.table["verdict"]
            out.update({"verdict": self.verdict, "passed": int((v == "pass").sum()),
                        "failed": int((v == "fail").sum())})
        return out


# -- inputs ------------------------------------------------------------------------------------


def discover(inputs: Inputs, *, exclude: Iterable[str | os.PathLike[str]] = (),
             unreadable: list[tuple[str, str]] | None = None) -> list[Path]:
    """Files named by ``inputs`` (files, folders searched recursively, glob patterns), in order, once each.

    Folders give only files of a readable type (hidden files skipped, symbolic links to
    folders not followed, so a link loop cannot trap the walk); a file named directly is
    taken whatever its type, and is reported as an error row if it cannot be read. Folders
    that cannot be listed are appended to ``unreadable`` (a list) as ``(path, reason)``.

    Parameters
    ----------
    inputs : path, glob pattern, or an iterable of them
        What to look for.
    exclude : iterable of path
        Files never taken (the output and its journal).
    unreadable : list, optional
        Filled with ``(folder, reason)`` for folders that cannot be listed.

    Returns
    -------
    list of Path
        Absolute paths, in order, once each.

    Raises
    ------
    InvalidParameterError
        When ``inputs`` is empty.
    InvalidTypeError
        When an input is not a path.
    MissingFileError
        When an input names nothing.
    InputFileError
        When a folder holds no readable recording or a pattern matches no file.
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    inputs = list(inputs)
    if not inputs:
        raise InvalidParameterError("no INPUT given: name files, folders or glob patterns")
    suffixes = set(READERS)
    skip = {os.path.abspath(p) for p in exclude}
    seen, out = set(), []

    def add(path: str) -> None:
        full = os.path.abspath(path)
        if full not in seen and full not in skip:
            seen.add(full)
            out.append(Path(full))

    for item in inputs:
        if not isinstance(item, (str, os.PathLike)):
            raise InvalidTypeError(f"INPUT {item!r} is not a path")
        text = os.fspath(item)
        if os.path.isdir(text):
            found = _walk(text, suffixes, unreadable)
            if not found:
                raise InputFileError(f"INPUT {text!r}: the folder holds no readable recording "
                                     f"({', '.join(sorted(suffixes))})")
            for path in found:
                add(path)
        elif os.path.lexists(text):
            add(text)
        elif glob.has_magic(text):
            matches = sorted(glob.glob(text, recursive=True))
            files = []
            for m in matches:
                files.extend(_walk(m, suffixes, unreadable) if os.path.isdir(m) else [m])
            if not files:
                raise InputFileError(f"INPUT {text!r} matches no file")
            for path in files:
                add(path)
        else:
            raise MissingFileError(f"INPUT {text!r}: no such file or folder")
    return out


def _walk(folder: str, suffixes: set[str], unreadable: list[tuple[str, str]] | None = None) -> list[str]:
    found = []

    def refused(error: OSError) -> None:  # a sub-folder that cannot be listed: an error row, not a silent skip
        if unreadable is not None:
            unreadable.append((error.filename, error.strerror or type(error).__name__))

    for root, dirs, files in os.walk(folder, followlinks=False, onerror=refused):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        for name in sorted(files):
            if not name.startswith(".") and os.path.splitext(name)[1].lower() in suffixes:
                found.append(os.path.join(root, name))
    return found


def display_name(path: str | os.PathLike[str]) -> str:
    r"""A path as text that any table, JSON line and terminal takes.

    Bytes of a name that are not UTF-8 (kept by the OS as surrogate escapes) are written as ``\xNN``.

    Parameters
    ----------
    path : str or PathLike
        A path.

    Returns
    -------
    str
        Its text, undecodable bytes as ``\xNN``.
    """
    text = os.fspath(path)
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        return os.fsencode(text).decode("utf-8", "backslashreplace")


def _file_job(path: Path) -> dict:
    try:
        st = os.stat(path)
        size, mtime = int(st.st_size), int(st.st_mtime_ns)
    except OSError:
        size, mtime = -1, -1  # the worker stats again and reports why
    job = {"path": str(path), "size": size, "mtime_ns": mtime}
    name = display_name(path)
    if name != job["path"]:  # the worker opens "path"; tables and messages show "name"
        job["name"] = name
    return job


def _folder_job(path: str, reason: str) -> dict:
    return {"path": display_name(path), "size": -1, "mtime_ns": -1,
            "error": f"{display_name(path)}: folder cannot be read ({reason}); its files were not analysed"}


# -- settings ----------------------------------------------------------------------------------


def _check_harmonics(harmonics: object) -> int:
    return _validate.integer(harmonics, "harmonics", minimum=1, maximum=MAX_HARMONICS)


def _check_workers(workers: object) -> int:
    if workers is None:
        return default_workers()
    return _validate.integer(workers, "workers", minimum=1, maximum=1024)


MAX_TIMEOUT = 3600.0


def _check_timeout(timeout: object) -> float:
    timeout = _validate.positive_float(timeout, "timeout", "s")
    if timeout > MAX_TIMEOUT:
        raise InvalidParameterError(f"timeout={timeout:g} s is out of range; 0 < timeout <= {MAX_TIMEOUT:g} s")
    return timeout


def _check_seed(seed: object) -> int:
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise InvalidParameterError(f"seed={seed!r} must be an integer >= 0 (batch results must be repeatable)")
    return int(seed)


def _file_params(*, f0: float | str, refine: bool, harmonics: int, method: str, channel: str | int | None,
                 fs: float | None, unit: str | None, scale: float | None, time_column: str | int | None, seed: int,
                 offset: bool, detrend: bool, band: Sequence[float] | None, allow_clipped: bool,
                 output_unit: str | None = None, skip_rows: int | None = None, reference: str | int | None = None,
                 spec: Spec | None = None) -> Params:
    if isinstance(f0, str) and f0.strip().lower() == "auto":
        f0 = "auto"
        if refine:
            raise InvalidParameterError("refine needs a nominal f0 in Hz, not f0='auto'")
    else:
        f0 = _validate.positive_float(f0, "f0", "Hz")
    if band is not None:
        if f0 != "auto":
            raise InvalidParameterError("band is for f0='auto'; with refine the band is f0 +-10 %")
        band = [_validate.positive_float(b, "band", "Hz") for b in band]
    get_estimator(method)  # raises naming the known methods
    if fs is not None:
        fs = _validate.positive_float(fs, "fs", "Hz")
    if scale is not None:
        scale = _validate.positive_float(scale, "scale")
    for name, value in (("unit", unit), ("output_unit", output_unit)):
        if value is not None and value not in UNITS:
            raise InvalidParameterError(f"{name}={value!r} is not known; use one of {', '.join(UNITS)}")
    if skip_rows is not None:
        skip_rows = _validate.integer(skip_rows, "skip_rows", minimum=0)
    if channel is not None and not isinstance(channel, (str, int)):
        raise InvalidTypeError(f"channel={channel!r} must be a name or an index")
    if reference is not None:
        if isinstance(reference, bool) or not isinstance(reference, (str, int)):
            raise InvalidTypeError(f"reference={reference!r} must be a channel's name or index")
        if channel is not None and str(channel) == str(reference):
            raise InvalidParameterError(f"channel and reference both name {channel!r}: a channel is not analysed "
                                        "against itself")
    harmonics = _check_harmonics(harmonics)
    limits: dict[str, Any] | None = None
    if spec is not None:
        if not isinstance(spec, Spec):
            raise InvalidTypeError(f"spec={spec!r} is not a shaketable.verdict.Spec")
        spec.require(harmonics=harmonics, reference=reference is not None)
        # the limits only: a specification renamed gives the same rows
        limits = None if spec.empty else {k: v for k, v in spec.to_dict().items() if k not in ("name", "description")}
    params: Params = {"f0": f0, "refine": bool(refine), "harmonics": harmonics, "method": str(method),
                      "channel": channel, "fs": fs, "unit": unit, "scale": scale, "time_column": time_column,
                      "seed": _check_seed(seed), "offset": bool(offset), "detrend": bool(detrend), "band": band,
                      "allow_clipped": bool(allow_clipped)}
    # New settings enter the hash only when given, so the rows of earlier runs keep their keys.
    params.update({k: v for k, v in (("output_unit", output_unit), ("skip_rows", skip_rows), ("reference", reference),
                                     ("spec", limits)) if v is not None})
    params["config"] = _jobs.config_hash(params)
    return params


def _check_not_an_input(output: Path, inputs: Inputs) -> None:
    """Refuse an output that is one of the files named as inputs (it would be replaced by the table)."""
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    for item in inputs:
        if isinstance(item, (str, os.PathLike)) and os.path.isfile(item) and output.exists():
            try:
                same = os.path.samefile(item, output)
            except OSError:
                same = False
            if same:
                raise InvalidParameterError(f"output {output} is the input {os.fspath(item)}: writing the table would "
                                            "replace it; choose another output name")


# -- running -------------------------------------------------------------------------------------


def _run(kind: str, keyed_jobs: list[tuple[Key, Job]], params: Params, store: ResultStore, *, workers: int,
         scheduler: str | None, timeout: float, security: Any, progress: _Progress | None,
         checkpoint: float) -> tuple[int, int, tuple[Diagnostic, ...]]:
    """Run the jobs not yet in ``store``; returns (computed, reused, warnings)."""
    keys = [k for k, _ in keyed_jobs]
    todo = [(k, j) for k, j in keyed_jobs if not store.done(k)]
    reused = len(keyed_jobs) - len(todo)
    client = connect(scheduler, timeout=timeout, security=security) if scheduler is not None else None
    jobs = [j for _, j in todo]
    last_write = [time.monotonic()]
    warnings = []
    if progress is not None:
        progress.start(len(keyed_jobs), already=reused)
    with store.open_journal() as journal:

        def done(chunk: list[Job], results: list[list[Row]]) -> None:
            for rows in results:
                store.add(rows, journal)
            if progress is not None:
                progress.advance(len(chunk))
            if time.monotonic() - last_write[0] > checkpoint:
                store.write(keys)
                last_write[0] = time.monotonic()

        try:
            if not jobs:
                pass  # everything was done by an earlier run
            elif client is not None:
                n_workers = max(1, len(client.scheduler_info().get("workers", {})))
                _execute.run_dask(kind, jobs, params, done, client, _execute.chunk_size(len(jobs), n_workers))
            elif workers == 1:
                _execute.run_serial(kind, jobs, params, done, _execute.chunk_size(len(jobs), 1))
            else:
                size = _execute.chunk_size(len(jobs), workers)
                warnings += _execute.run_pool(kind, jobs, params, done, workers, size)
        finally:
            if client is not None:
                client.close()
    return len(jobs), reused, tuple(warnings)


def _check_scheduler(scheduler: str | None) -> None:
    if scheduler is not None:
        check_address(scheduler)


def _complete(kind: str, keyed: list[tuple[Key, Job]], params: Params, store: ResultStore, t0: float,
              **execution: Any) -> BatchResult:
    """Read what an earlier run left, run the rest, write the table of ``keyed`` in order."""
    store.load()
    computed, reused, warnings = _run(kind, keyed, params, store, **execution)
    table = store.finish([k for k, _ in keyed])
    return BatchResult(table, store.path, computed, reused, time.perf_counter() - t0,
                       tuple(store.warnings) + tuple(warnings))


def batch(inputs: Inputs, output: str | os.PathLike[str], *, f0: float | str = "auto", refine: bool = False,
          harmonics: int = 6, method: str = "sa", channel: str | int | None = None, fs: float | None = None,
          unit: str | None = None, scale: float | None = None, time_column: str | int | None = None, seed: int = 0,
          offset: bool = True, detrend: bool = False, band: Sequence[float] | None = None, allow_clipped: bool = False,
          workers: int | None = None, scheduler: str | None = None, timeout: float = 10.0, security: Any = None,
          progress: _Progress | None = None, output_unit: str | None = None, skip_rows: int | None = None,
          reference: str | int | None = None, spec: Spec | None = None,
          checkpoint: float = CHECKPOINT_SECONDS) -> BatchResult:
    """Estimate the harmonics of every channel of every recording named by ``inputs``.

    Parameters
    ----------
    inputs : path, glob pattern, or a list of them
        Files, folders (searched recursively for readable types) and glob patterns.
    output : path
        ``.parquet`` or ``.csv``; one row per channel: ``file, channel, f0, fs, n_samples, thd,
        thd_r, status, verdict, A1..AN, phi1..phiN, reference_gain, reference_phase`` and ``unit,
        offset, residual_rms, f0_source, warnings, size, mtime_ns, config``. ``status`` is ``ok`` or
        the one-line error; ``verdict`` is ``pass``, ``fail`` or empty (no ``spec``, an error row).
    f0, refine, harmonics, method, seed, offset, detrend, band
        As :func:`shaketable.estimate`; ``f0`` defaults to ``"auto"`` and ``seed`` to 0 so that
        a rerun or another backend gives the same bits.
    channel, fs, unit, output_unit, scale, time_column, skip_rows
        As :func:`shaketable.io.read_signal`; ``channel`` None analyses every channel; ``scale``
        applies to the WAV files among the inputs, ``skip_rows`` to the tables.
    allow_clipped : bool
        Analyse channels that look clipped (:func:`shaketable.records.check_record`); constant
        and clipped channels are error rows otherwise.
    reference : str or int, optional
        Each file's channel of this name (or index) is the reference of the others analysed
        (``reference_gain``, ``reference_phase`` [rad], as ``estimate(reference=...)``); it is
        not a row itself, and a file without it gives error rows saying so.
    spec : shaketable.verdict.Spec, optional
        Limits checked on every analysed row (``verdict``); refused before any work when it
        cannot be checked (a harmonic above ``harmonics``, a phase without ``reference``).
    workers : int, optional
        Local processes (default: the cores this process may use); 1 runs in this process.
    scheduler : str, optional
        ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` of a running Dask scheduler; its workers
        must see the files at the same paths. ``security`` is a ``distributed.Security``.
    timeout : float
        Seconds to wait for the scheduler before giving up (:class:`SchedulerError`).
    security : distributed.Security, optional
        TLS settings for a ``tls://`` scheduler.
    progress : object with ``start(total, already)`` and ``advance(n)``, optional
        Told how many jobs there are and as they finish.
    checkpoint : float
        Seconds between writes of the table while the run goes on [s].

    Returns
    -------
    BatchResult
        The table written and what this run did.

    Raises
    ------
    InvalidParameterError, InvalidTypeError
        A bad setting, refused before any work.
    MissingFileError, InputFileError
        An input that names nothing, or a folder without a readable recording.
    SchedulerError
        When the Dask scheduler cannot be reached.
    """
    t0 = time.perf_counter()
    params = _file_params(f0=f0, refine=refine, harmonics=harmonics, method=method, channel=channel, fs=fs,
                          unit=unit, scale=scale, time_column=time_column, seed=seed, offset=offset,
                          detrend=detrend, band=band, allow_clipped=allow_clipped, output_unit=output_unit,
                          skip_rows=skip_rows, reference=reference, spec=spec)
    workers, timeout = _check_workers(workers), _check_timeout(timeout)
    columns = (_jobs.FILE_COLUMNS + _jobs.FILE_VERDICT + _jobs.harmonic_columns(params["harmonics"])
               + _jobs.FILE_REFERENCE + _jobs.FILE_MEASURES + _jobs.uncertainty_columns(params["harmonics"])
               + _jobs.FILE_EXTRA)
    store = ResultStore(output, columns, _jobs.FILE_KEY, kind="batch")
    _check_not_an_input(store.path, inputs)
    _check_scheduler(scheduler)
    unreadable: list = []
    paths = discover(inputs, exclude=[store.path, store.journal], unreadable=unreadable)
    jobs = [_file_job(p) for p in paths] + [_folder_job(path, reason) for path, reason in unreadable]
    keyed = [((j.get("name", j["path"]), j["size"], j["mtime_ns"], params["config"]), j) for j in jobs]
    return _complete("file", keyed, params, store, t0, workers=workers, scheduler=scheduler, timeout=timeout,
                     security=security, progress=progress, checkpoint=checkpoint)


# -- the THD map -----------------------------------------------------------------------------------

MAX_GRID = 100_000


def grid(spec: GridSpec, name: str, unit: str) -> list[float]:
    """``"START:STOP:COUNT"`` (COUNT values, both ends included), ``"A,B,C"``, a number or a sequence.

    Parameters
    ----------
    spec : str, float or iterable of float
        The grid.
    name : str
        What it is a grid of (for messages).
    unit : str
        Its unit (for messages).

    Returns
    -------
    list of float
        The values, each > 0.

    Raises
    ------
    InvalidParameterError
        When ``spec`` is not a grid, is empty, or holds a value <= 0.
    """
    if isinstance(spec, str):
        text = spec.strip()
        try:
            if ":" in text:
                parts = text.split(":")
                if len(parts) != 3:
                    raise ValueError
                start, stop, count_text = float(parts[0]), float(parts[1]), parts[2]
                if not count_text.strip().isdigit():
                    raise ValueError
                count = int(count_text)
                if count < 1 or count > MAX_GRID:
                    raise InvalidParameterError(f"{name} {spec!r}: COUNT must be 1..{MAX_GRID}")
                values = np.linspace(start, stop, count).tolist() if count > 1 else [start]
            else:
                values = [float(v) for v in text.split(",")]
        except ValueError:
            raise InvalidParameterError(
                f"{name} {spec!r} is not a grid; give START:STOP:COUNT (e.g. 1:50:50), a list A,B,C or one value"
            ) from None
    elif isinstance(spec, (int, float, numbers.Real)):
        values = [spec]
    else:
        values = list(spec)
    values = [_validate.positive_float(v, name, unit) for v in values]
    if not values:
        raise InvalidParameterError(f"{name}: the grid is empty")
    return values


def _check_envelope(f0s: list[float], amps: list[float]) -> None:
    """Values no table could run are bad input; points merely outside this table's range are error rows."""
    nyquist = ControllerParameters().rate / 2
    limit = MAX_OVERDRIVE * PlantParameters().max_acceleration
    if max(f0s) >= nyquist:
        raise InvalidParameterError(f"f0={max(f0s):g} Hz is out of range; the simulated controller samples at "
                                    f"{2 * nyquist:g} Hz, so f0 must stay below {nyquist:g} Hz")
    if max(amps) > limit:
        raise InvalidParameterError(f"amplitude={max(amps):g} m/s^2 is out of range; at most {limit:g} m/s^2 "
                                    f"({MAX_OVERDRIVE:g} times the table's maximum acceleration)")


def thd_map(f0: GridSpec, amplitude: GridSpec, output: str | os.PathLike[str], *,
            nonlinearities: Nonlinearities | None = None, harmonics: int = 6, seed: int = 0, settle: float = 1.0,
            window: float = 1.0, periods: int = 3, workers: int | None = None, scheduler: str | None = None,
            timeout: float = 10.0, security: Any = None, progress: _Progress | None = None,
            checkpoint: float = CHECKPOINT_SECONDS) -> BatchResult:
    """The simulated table's THD and harmonics over a grid of command frequency x amplitude.

    Each point simulates ``settle`` seconds (the 0.5 s fade-in and the controller settling)
    and then at least ``periods`` periods and ``window`` seconds of whole periods, and
    estimates A1..AN by least squares over that window. Rows: ``f0, amplitude, thd, thd_r,
    status, A1..AN, phi1..phiN, saturated, flags, warnings, config``; a point the table cannot
    run (above its 50 Hz range, a diverging model) is an error row, a point that saturates it
    is a row with ``saturated`` True and the flags that say how.

    Parameters
    ----------
    f0 : str, float or sequence of float
        The command frequencies [Hz], as :func:`grid` reads them.
    amplitude : str, float or sequence of float
        The command amplitudes [m/s^2], as :func:`grid` reads them.
    output : path
        ``.parquet`` or ``.csv``.
    nonlinearities : shaketable.plant.Nonlinearities, optional
        The table's model; default Table 3's (``plant.calibration.table3_model()``).
    harmonics : int
        Harmonics estimated at each point.
    seed : int
        The simulator's seed (the same bits on a rerun or another backend).
    settle : float
        Seconds simulated before the window [s].
    window : float
        The least window estimated over [s] (whole periods).
    periods : int
        The fewest periods estimated over.
    workers, scheduler, timeout, security, progress, checkpoint
        As :func:`batch`.

    Returns
    -------
    BatchResult
        The table written and what this run did.

    Raises
    ------
    InvalidParameterError, InvalidTypeError
        A grid no table could run, too many points, or a bad setting.
    SchedulerError
        When the Dask scheduler cannot be reached.
    """
    t0 = time.perf_counter()
    f0s, amps = grid(f0, "f0", "Hz"), grid(amplitude, "amplitude", "m/s^2")
    _check_envelope(f0s, amps)
    if len(f0s) * len(amps) > MAX_GRID:
        raise InvalidParameterError(f"the grid has {len(f0s) * len(amps)} points; at most {MAX_GRID} are allowed")
    if nonlinearities is None:
        nonlinearities = table3_model()
    if not isinstance(nonlinearities, Nonlinearities):
        raise InvalidTypeError(f"nonlinearities={nonlinearities!r} is not a Nonlinearities")
    params: Params = {"nonlinearities": asdict(nonlinearities), "harmonics": _check_harmonics(harmonics),
                      "seed": _check_seed(seed), "settle": _validate.positive_float(settle, "settle", "s"),
                      "window": _validate.positive_float(window, "window", "s"),
                      "periods": _validate.integer(periods, "periods", minimum=1, maximum=10_000)}
    params["config"] = _jobs.config_hash(params)
    workers, timeout = _check_workers(workers), _check_timeout(timeout)
    store = ResultStore(output, _jobs.MAP_COLUMNS + _jobs.harmonic_columns(params["harmonics"]) + _jobs.MAP_EXTRA,
                        _jobs.MAP_KEY, kind="map")
    _check_scheduler(scheduler)
    # Frequency-major order: a row of the heat map is one frequency's amplitudes.
    keyed = [((f, a, params["config"]), {"f0": f, "amplitude": a}) for f in f0s for a in amps]
    return _complete("map", keyed, params, store, t0, workers=workers, scheduler=scheduler, timeout=timeout,
                     security=security, progress=progress, checkpoint=checkpoint)

