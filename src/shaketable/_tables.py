"""Result tables shared by the point-by-point analyses (sweep points, dwells): harmonic columns and files."""

from __future__ import annotations

from pathlib import Path

from .errors import InvalidParameterError

SUFFIXES = (".csv", ".parquet")


def harmonic_columns(amplitudes, phases) -> dict:
    """``{"A1": .., "AN": .., "phi1": .., "phiN": ..}`` of one row."""
    row = {f"A{n + 1}": float(a) for n, a in enumerate(amplitudes)}
    row.update({f"phi{n + 1}": float(p) for n, p in enumerate(phases)})
    return row


def check_table_path(path) -> Path:
    """The path of a table to write, refused unless it ends in .csv or .parquet."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise InvalidParameterError(f"output {path}: give a .csv or .parquet file name")
    return path


def write_table(frame, path) -> None:
    """A pandas DataFrame as CSV or Parquet, by the file's suffix."""
    path = check_table_path(path)
    if path.suffix.lower() == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_csv(path, index=False)
