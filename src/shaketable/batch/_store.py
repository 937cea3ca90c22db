"""The result table of a batch: a journal appended job by job, and an output replaced atomically.

Durability, in order of events:

1. every finished job appends one JSON line (its rows) to ``<output>.journal`` and
   ``fsync``s it; a line cut short by a crash does not parse and is ignored on reading;
2. every few seconds, and at the end, the whole table is written to a temporary file in
   the output's folder, ``fsync``ed and renamed over the output (``os.replace`` is atomic
   on POSIX), so the output is always either the previous good table or the new one;
3. after the final write the journal is removed.

A rerun reads the output (if it is one of ours) and the journal, and skips every job
whose key is already there. Keys are tuples of columns (for files: path, size,
modification time and the hash of the settings), so a changed file or a changed
setting is computed again.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError, InvalidParameterError

if TYPE_CHECKING:
    import pandas

FORMATS = (".parquet", ".csv")


def check_output(path: str | os.PathLike[str]) -> Path:
    """The output path, checked before any work: a known format in a folder that exists."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise InvalidParameterError(f"output {path}: format {path.suffix or '(none)'!r} is not one of .parquet, .csv")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidParameterError(f"output {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise InvalidParameterError(f"output {path}: folder {parent} is not writable")
    if path.is_dir():
        raise InvalidParameterError(f"output {path} is a directory")
    return path


def _text(value: str) -> str:
    r"""Text any table takes: a file name's bytes that are not UTF-8 (surrogate escapes) as ``\xNN``."""
    try:
        value.encode("utf-8")
        return value
    except UnicodeEncodeError:
        return value.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def _umask() -> int:
    """The umask of this process (read by setting it, and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _entry_rows(entry: object, columns: list[str]) -> list[dict[str, Any]] | None:
    """The rows of one journal entry, or None when it is not of our shape."""
    rows = entry.get("rows") if isinstance(entry, dict) else None
    if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
        return None
    if not all(c in r for r in rows for c in columns):
        return None
    return rows


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else value
    return value


class ResultStore:
    """Rows of finished jobs, keyed by ``key_columns``; see the module docstring."""

    def __init__(self, path: str | os.PathLike[str], columns: list[str], key_columns: list[str], *,
                 kind: str) -> None:
        self.path = check_output(path)
        self.columns = list(columns)
        self.key_columns = list(key_columns)
        self.kind = kind
        self.journal = self.path.with_name(self.path.name + ".journal")
        self.rows: dict[tuple, list[dict]] = {}
        self.warnings: list = []  # diagnostics.Diagnostic of what loading found

    # -- reading what an earlier run left -------------------------------------------------

    def key(self, row: dict) -> tuple:
        return tuple(row[c] for c in self.key_columns)

    def load(self) -> int:
        """Read the output and the journal; returns the number of jobs found done."""
        if self.path.exists():
            for row in self._read_output():
                self.rows.setdefault(self.key(row), []).append(row)
        if self.journal.exists():
            ignored = 0
            with open(self.journal, encoding="utf-8", errors="replace") as fh:
                for line in fh:
                    try:
                        rows = _entry_rows(json.loads(line), self.key_columns)
                    except ValueError:  # a line torn by a crash, or not JSON
                        rows = None
                    if rows is None:
                        ignored += int(bool(line.strip()))
                        continue
                    try:
                        normalised = [self._normalise(r) for r in rows]
                        self.rows[self.key(normalised[0])] = normalised
                    except (TypeError, ValueError):  # a key column of the wrong type
                        ignored += 1
            if ignored:
                self.warnings.append(Diagnostic(
                    WarningCode.JOURNAL_LINE_IGNORED,
                    f"{ignored} line(s) of the journal {self.journal} are not results of ours (torn by a crash, or "
                    "edited) and were ignored; the jobs they held, if any, were run again"))
        return len(self.rows)

    def _read_output(self) -> list[dict]:
        import pandas as pd

        try:
            if self.path.suffix.lower() == ".parquet":
                frame = pd.read_parquet(self.path)
            else:
                text = {"channel": str, "file": str, "status": str, "verdict": str}
                frame = pd.read_csv(self.path, keep_default_na=False, na_values=[""], dtype=text)
        except Exception as exc:  # pyarrow and pandas raise many types for a damaged file
            raise InputFileError(
                f"output {self.path} exists but cannot be read ({type(exc).__name__}); "
                "move it away or choose another name"
            ) from None
        missing = [c for c in self.key_columns + ["status"] if c not in frame.columns]
        if missing:
            raise InputFileError(
                f"output {self.path} exists and is not a shaketable {self.kind} table (no column {missing[0]!r}); "
                "move it away or choose another name"
            )
        return [self._normalise(r) for r in frame.to_dict("records")]

    def _normalise(self, row: dict) -> dict:
        out = {}
        for c in self.columns:
            v = row.get(c)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                v = None
            elif hasattr(v, "item"):
                v = v.item()
            if c in ("channel", "status", "file", "unit", "warnings", "f0_source", "config", "flags", "verdict") \
                    and v is None:
                v = ""
            if isinstance(v, str):
                v = _text(v)
            out[c] = v
        if "mtime_ns" in out and out["mtime_ns"] is not None:
            out["mtime_ns"] = int(out["mtime_ns"])
        if "size" in out and out["size"] is not None:
            out["size"] = int(out["size"])
        return out

    def done(self, key: tuple) -> bool:
        return key in self.rows

    # -- recording new results --------------------------------------------------------------

    def add(self, rows: list[dict[str, Any]], journal: TextIO) -> None:
        rows = [self._normalise(r) for r in rows]
        self.rows[self.key(rows[0])] = rows
        journal.write(json.dumps({"rows": [{k: _json_safe(v) for k, v in r.items()} for r in rows]}) + "\n")
        journal.flush()
        os.fsync(journal.fileno())

    def open_journal(self) -> TextIO:
        return open(self.journal, "a", encoding="utf-8")

    def frame(self, keys: list[tuple[Any, ...]]) -> pandas.DataFrame:
        """The table of ``keys`` in that order (each key's rows in their own order)."""
        import pandas as pd

        records = [r for k in keys if k in self.rows for r in self.rows[k]]
        frame = pd.DataFrame.from_records(records, columns=self.columns)
        for c in ("n_samples", "size", "mtime_ns"):
            if c in frame.columns:
                frame[c] = frame[c].astype("Int64")
        for c in ("reference_gain", "reference_phase"):  # NaN (None) in every row without a reference
            if c in frame.columns:
                frame[c] = frame[c].astype("float64")
        return frame

    def write(self, keys: list[tuple[Any, ...]]) -> pandas.DataFrame:
        """Replace the output atomically with the table of ``keys``."""
        frame = self.frame(keys)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        os.close(fd)
        try:
            if self.path.suffix.lower() == ".parquet":
                frame.to_parquet(tmp, index=False)
            else:
                frame.to_csv(tmp, index=False)
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o666 & ~_umask())  # as any file the user makes (mkstemp made it 0600)
            os.replace(tmp, self.path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        try:
            dir_fd = os.open(self.path.parent, os.O_RDONLY)
            os.fsync(dir_fd)
            os.close(dir_fd)
        except OSError:
            pass
        return frame

    def finish(self, keys: list[tuple[Any, ...]]) -> pandas.DataFrame:
        frame = self.write(keys)
        self.journal.unlink(missing_ok=True)
        return frame
