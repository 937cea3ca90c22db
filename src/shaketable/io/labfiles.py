"""Readers for lab formats: Universal File Format dataset 58 (pyuff) and LabVIEW ``.lvm``.

lvm-read is used without its pickle cache (it neither writes nor loads one next to the
data). Where it fails on a valid file (channels of different lengths with their own
Delta_X, an empty first column), the file is read by the small parser here, which
follows the LVM layout: a file header and a channel header, each closed by
``***End_of_Header***``, then tab-separated columns under the ``X_Value`` row.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputFileError
from ._channel import Channel
from ._messages import quote, reason
from .containers import _numeric_1d, fs_from_increment, from_channels


def uff_channels(path: Path) -> dict:
    """Time-series channels (dataset 58) as name -> (data, fs, unit)."""
    import pyuff

    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises several types on malformed files (a narrow catch: one parse call)
        raise InputFileError(f"{path}: not a readable UFF file ({type(exc).__name__}: {reason(exc)})") from None
    if isinstance(sets, dict):
        sets = [sets]
    channels = {}
    for i, s in enumerate(sets):
        if s.get("type") != 58:
            continue
        data = _numeric_1d(s.get("data"))
        if data is None:
            continue
        name = str(s.get("id1") or f"dataset {i}").strip() or f"dataset {i}"
        fs = fs_from_increment(s.get("abscissa_inc"), path, f"dataset {quote(name)} abscissa_inc")
        channels[name] = (data, fs, str(s.get("ordinate_axis_units_lab", "") or "").strip())
    return channels


def read_uff(path, *, column=None, fs=None) -> Channel:
    """A dataset-58 channel of a UFF file; fs from ``abscissa_inc``, unit from the ordinate label."""
    path = Path(path)
    return from_channels(uff_channels(path), column, fs, path)


def _parse_lvm(path: Path) -> dict:
    """name -> (data, fs, unit) of a LabVIEW measurement file (first segment)."""
    try:
        lines = path.read_text(encoding="utf-8-sig", errors="strict").splitlines()
    except (UnicodeDecodeError, OSError) as exc:
        raise InputFileError(f"{path}: not a readable LVM file ({exc})") from None
    if not lines or not lines[0].startswith("LabVIEW Measurement"):
        raise InputFileError(f"{path}: not a LabVIEW measurement file (no 'LabVIEW Measurement' header)")
    decimal = "."
    for line in lines:
        if line.startswith("Decimal_Separator"):
            fields = line.split("\t")
            decimal = (fields[1].strip() if len(fields) > 1 else "") or "."
            break
    ends = [i for i, ln in enumerate(lines) if ln.startswith("***End_of_Header***")]
    if len(ends) < 2:
        raise InputFileError(f"{path}: truncated LVM file (no channel header)")
    header = {ln.split("\t")[0]: ln.split("\t")[1:] for ln in lines[ends[0] + 1 : ends[1]] if ln.strip()}
    names_row = next((i for i in range(ends[1] + 1, len(lines)) if lines[i].startswith("X_Value")), None)
    if names_row is None:
        raise InputFileError(f"{path}: no 'X_Value' row under the channel header")
    names = lines[names_row].split("\t")
    deltas = header.get("Delta_X", [])
    rows = [ln.split("\t") for ln in lines[names_row + 1 :] if ln.strip()]
    channels = {}
    for col in range(1, len(names)):
        name = names[col].strip()
        if not name or name == "Comment":
            continue
        values = []
        for row in rows:
            cell = row[col].strip() if col < len(row) else ""
            if not cell:
                break
            try:
                values.append(float(cell.replace(decimal, ".") if decimal != "." else cell))
            except ValueError:
                raise InputFileError(f"{path}: channel {quote(name)} is not numeric ({cell!r})") from None
        delta = deltas[col - 1].strip() if col - 1 < len(deltas) else ""
        try:
            increment = float(delta.replace(decimal, ".")) if delta else None
        except ValueError:
            increment = None  # an unreadable Delta_X: the caller gives fs
        fs = fs_from_increment(increment, path, f"channel {quote(name)} Delta_X")
        if len(values) >= 2:
            channels[name] = (np.array(values), fs, "")
    return channels


def lvm_channels(path: Path) -> dict:
    """Channels of an ``.lvm`` file as name -> (data, fs, unit): lvm-read first (no pickle cache), the
    parser above where it fails."""
    try:
        import lvm_read

        data = lvm_read.read(str(path), read_from_pickle=False, dump_file=False)
        segment = data[0]
        names = [n for n in segment["Channel names"] if n and n not in ("X_Value", "Comment")]
        block = np.asarray(segment["data"], dtype=np.float64)
        deltas = [float(d) for d in segment.get("Delta_X", [])]
        counts = [int(c) for c in segment.get("Samples", [])]
        if block.ndim != 2 or len(set(counts)) > 1 or not names or np.isnan(block).any():
            raise ValueError("layout lvm-read does not handle")
        offset = block.shape[1] - len(names)
        # lvm-read gives an empty Delta_X field as NaN: no sampling given, as in the parser below
        table = {name: (block[:, offset + i], deltas[i] if i < len(deltas) and not np.isnan(deltas[i]) else None, "")
                 for i, name in enumerate(names)}
    except InputFileError:
        raise
    except Exception:  # lvm-read fails on some valid files: read them anyway
        return _parse_lvm(path)
    return {name: (data, fs_from_increment(delta, path, f"channel {quote(name)} Delta_X"), unit)
            for name, (data, delta, unit) in table.items()}


def read_lvm(path, *, column=None, fs=None) -> Channel:
    """A channel of a LabVIEW ``.lvm`` file; fs from its Delta_X."""
    path = Path(path)
    return from_channels(lvm_channels(path), column, fs, path)
