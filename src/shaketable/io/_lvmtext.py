"""The text layer of a LabVIEW ``.lvm`` file: file and segment headers, packets, data rows.

:func:`parse` turns the text into :class:`Segment` values (each with its header tags, channel
labels and data rows); :mod:`.lvm` turns segments into channels. The layout rules are in
:mod:`.lvm`'s docstring.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, overload

import numpy as np

from ..errors import InputFileError
from ._files import check_exists
from ._messages import describe

MAGIC, END = "LabVIEW Measurement", "***End_of_Header***"
SPECIAL_START, SPECIAL_END = "***Start_Special***", "***End_Special***"
# The spec's segment-header tags: one of them may start a segment right after data rows.
SEGMENT_TAGS = {"Channels", "Samples", "Date", "Time", "Y_Unit_Label", "Y_Dimension", "X_Unit_Label", "X_Dimension",
                "X0", "Delta_X", "Notes", "Test_Name", "Test_Numbers", "Test_Series", "UUT_Name", "UUT_M/N",
                "UUT_S/N", "X_Value"}
_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:inf|infinity|nan)"
_NUMBER = re.compile(_NUM, re.IGNORECASE)
_COLUMN = re.compile(rf"(?:{_NUM})(?:\n(?:{_NUM}))*", re.IGNORECASE)
_COMMA_NUMBER = re.compile(r"[+-]?\d*,\d+(?:[eE][+-]?\d+)?")


@dataclass
class Settings:
    """What a file header says about the segments after it."""

    sep: str = "\t"
    decimal: str | None = None
    multi_headings: bool = False
    x_columns: str = "One"
    absolute: bool = False


@dataclass
class Segment:
    number: int
    header: dict  # tag -> its row's cells (cell c belongs to data column c)
    labels: list
    settings: Settings
    rows: list = field(default_factory=list)  # (line number, cells)
    packets: int = 1
    cut: bool = False  # its last row is the file's last line, without a newline


def split(line: str, sep: str) -> list[str]:
    return [cell.strip() for cell in line.split(sep)]


def read_text(path: Path) -> str:
    check_exists(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:  # LabVIEW on Windows writes the system code page
        return raw.decode("cp1252", errors="replace")


def file_header(lines: list, start: int, path: Path) -> tuple[Settings, int]:
    """The settings of the file header opened at ``lines[start]``, and the index after its end."""
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith(END)), None)
    if end is None:
        raise InputFileError(f"{path}: truncated LVM file (no channel header): the file header has no {END} line")
    body, sep = lines[start + 1 : end], "\t"
    for line in body:  # spec: the character that follows the Separator tag is the separator
        if line.startswith("Separator") and len(line) > 9 and not (line[9].isalnum() or line[9] in "_\n"):
            sep = line[9]
            break
    fields = {cells[0]: (cells[1] if len(cells) > 1 else "") for cells in (split(ln, sep) for ln in body)}
    decimal = fields.get("Decimal_Separator") or None
    if decimal is not None and (len(decimal) != 1 or decimal == sep or decimal.isalnum()):
        raise InputFileError(f"{path}: Decimal_Separator {describe(decimal)} is not a decimal mark (with separator "
                             f"{describe(sep)})")
    return Settings(sep, decimal, fields.get("Multi_Headings", "").lower() == "yes",
                     fields.get("X_Columns") or "One", fields.get("Time_Pref", "").lower() == "absolute"), end + 1


def skip_special(lines: list, i: int, sep: str, path: Path) -> int:
    """The index after the special block opened at ``lines[i]`` (spec: readers skip special blocks)."""
    end = next((k for k in range(i + 1, len(lines)) if split(lines[k], sep)[0] == SPECIAL_END), None)
    if end is None:
        raise InputFileError(f"{path}: line {i + 1}: a {SPECIAL_START} block never ends")
    return end + 1


def segment_header(lines: list, i: int, st: Settings, path: Path) -> tuple[dict, list, int, bool]:
    """A segment header from ``lines[i]``.

    Its tags, the channel-name row, the index after that row, and whether the header ended as the spec says.
    """
    header: dict[str, Any] = {}
    while i < len(lines):
        cells = split(lines[i], st.sep)
        if cells[0] == "X_Value":  # a channel-name row closes a header without END (as lvm-read reads it)
            return header, cells, i + 1, False
        if cells[0] == END:  # spec: the channel-name row follows the segment header's end
            i += 1
            while i < len(lines) and not any(split(lines[i], st.sep)):
                i += 1
            if i == len(lines):
                break
            labels = split(lines[i], st.sep)
            if all(not cell or _NUMBER.fullmatch(cell.replace(",", ".")) for cell in labels):
                raise InputFileError(f"{path}: line {i + 1}: no channel-name row after the segment header")
            return header, labels, i + 1, True
        if cells[0] == SPECIAL_START:
            i = skip_special(lines, i, st.sep, path)
            continue
        if lines[i].startswith(MAGIC):
            raise InputFileError(f"{path}: line {i + 1}: a file header inside a segment header")
        if any(cells):
            header[cells[0]] = cells
        i += 1
    raise InputFileError(f"{path}: truncated LVM file (a segment header without its channel-name row)")


def parse(text: str, path: Path) -> tuple[list, bool]:
    """The segments of the file, and whether its layout is plain enough for lvm-read."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    unterminated = lines[-1] != ""
    if not unterminated:
        lines.pop()
    segments: list[Segment] = []
    st, plain, in_data, i, headers = Settings(), True, False, 0, 0
    while i < len(lines):
        if lines[i].startswith(MAGIC):  # spec: 'LabVIEW Measurement' opens a file header
            st, i = file_header(lines, i, path)
            headers, in_data = headers + 1, False
            continue
        cells = split(lines[i], st.sep)
        if not any(cells):  # a blank line ends a packet
            in_data, i = False, i + 1
        elif cells[0] == SPECIAL_START:
            i, plain = skip_special(lines, i, st.sep, path), False
        elif not cells[0] or _NUMBER.fullmatch(cells[0].replace(",", ".")):
            if not segments:
                raise InputFileError(f"{path}: line {i + 1}: data before any channel-name row")
            if not in_data:  # a packet without its own header: more of the last header's channels
                segments[-1].packets += 1
            segments[-1].rows.append((i + 1, cells))
            in_data, i = True, i + 1
        elif in_data and cells[0] not in SEGMENT_TAGS:
            raise InputFileError(f"{path}: line {i + 1}: {describe(cells[0])} is neither a number nor a segment "
                                 "header tag")
        else:
            header, labels, i, ended = segment_header(lines, i, st, path)
            segments.append(Segment(len(segments) + 1, header, labels, st))
            in_data, plain = True, plain and ended
    if unterminated and segments and segments[-1].rows and segments[-1].rows[-1][0] == len(lines):
        segments[-1].cut = True
    return segments, plain and headers == 1


@overload
def number(cell: str, decimal: str, where: str, path: Path, default: float) -> float: ...
@overload
def number(cell: str, decimal: str, where: str, path: Path, default: None = None) -> float | None: ...
def number(cell: str, decimal: str, where: str, path: Path, default: float | None = None) -> float | None:
    if not cell:
        return default
    text = cell.replace(",", ".") if decimal == "," and "." not in cell else cell
    if not _NUMBER.fullmatch(text):
        raise InputFileError(f"{path}: {where} {describe(cell)} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise InputFileError(f"{path}: {where} {describe(cell)} is not a finite number")
    return value


def numbers(cells: list[str], decimal: str, where: Callable[[int], str], path: Path) -> np.ndarray:
    """The cells as float64, one regular-expression check for the whole column."""
    if not cells:
        return np.empty(0)
    joined = "\n".join(cells)
    if decimal == ",":
        joined = joined.replace(".", ";").replace(",", ".")  # a '.' with a decimal comma is no number
    if not _COLUMN.fullmatch(joined):
        k = next(k for k, cell in enumerate(joined.split("\n")) if not _NUMBER.fullmatch(cell))
        raise InputFileError(f"{path}: {where(k)} holds {describe(cells[k])}, not a number")
    return np.array(joined.split("\n"), dtype=np.float64)


def count(cell: str, where: str, path: Path) -> int | None:
    if not cell:
        return None
    if not (cell.isascii() and cell.isdigit()) or len(cell) > 15:
        raise InputFileError(f"{path}: {where} {describe(cell)} is not a count of samples")
    return int(cell)


def decimal_mark(seg: Segment, chans: list) -> str:
    """The decimal mark.

    The file header's, else ',' if the segment's numbers are written so (spec: the default is the writing system's
    mark), else '.'.
    """
    if seg.settings.decimal:
        return seg.settings.decimal
    rows = [seg.header.get("Delta_X", []), seg.header.get("X0", [])] + [row for _, row in seg.rows[:5]]
    written = (row[c] for row in rows for c in chans if c < len(row))
    return "," if seg.settings.sep != "," and any(_COMMA_NUMBER.fullmatch(cell) for cell in written) else "."
