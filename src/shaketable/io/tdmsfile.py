"""NI TDMS files (npTDMS).

Channels named ``group/channel``, fs from ``wf_increment``, unit from ``unit_string``; a file cut short is read with a
TRUNCATED warning that says how many samples its headers promised and how many it holds.

A TDMS file is a chain of segments, each a 28-byte lead-in (tag, table of contents, version,
the segment's length, its metadata's length), the metadata, then the raw data. Only the last
segment of a file can be cut: npTDMS then reads what is there and logs it. The samples it
would have held are counted by reading the metadata again from a view of the file that is
as long as the last lead-in says (the missing bytes read as zeros: metadata never reaches them).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from ._capture import library_messages, reader_warning
from ._channel import Channel
from ._files import check_exists
from ._messages import quote, reason
from ._table import TableEntry, from_channels, fs_from_increment, numeric_1d
from ._tdmslayout import segments_end

# npTDMS's log lines about a cut file (what the TRUNCATED warning says instead).
_CUT_MESSAGES = ("less data than expected", "is not a multiple of the chunk size", "Cropping data",
                 "metadata is incomplete")


class _Padded(io.RawIOBase):
    """The file's bytes, then zeros up to ``size``: the file as long as its last lead-in says."""

    def __init__(self, data: bytes, size: int):
        super().__init__()
        self.data, self.size, self.pos = data, size, 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def tell(self) -> int:
        return self.pos

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        start = {io.SEEK_SET: 0, io.SEEK_CUR: self.pos, io.SEEK_END: self.size}[whence]
        self.pos = start + offset
        return self.pos

    def readinto(self, buffer: Any) -> int:
        n = max(0, min(len(buffer), self.size - self.pos))
        real = self.data[self.pos : self.pos + n]
        buffer[: len(real)] = real
        buffer[len(real) : n] = bytes(n - len(real))
        self.pos += n
        return n


def _cut(raw: bytes) -> tuple[str, int | None]:
    """How the chain of segments in ``raw`` ends (:func:`segments_end`)."""
    return segments_end(io.BytesIO(raw), len(raw))


def _promised(raw: bytes, end: int) -> dict:
    """(group, channel) -> the number of samples the metadata promise for a file ``end`` bytes long.

    {} if npTDMS cannot tell.
    """
    from nptdms import TdmsFile

    try:
        with library_messages("nptdms"):
            meta = TdmsFile.read_metadata(_Padded(raw, end))
            return {(g.name, c.name): len(c) for g in meta.groups() for c in g.channels()}
    except Exception:  # npTDMS raises many types; without the count the warning says less, nothing more
        return {}


def tdms_channels(path: Path) -> dict[str, TableEntry]:
    """Channels of a TDMS file as 'group/channel' -> (data, fs from wf_increment, unit_string, warnings).

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    dict of str to TableEntry
        The channel table, name -> entry.

    Raises
    ------
    InputFileError
        When the file cannot be read as this format.
    """
    path = Path(path)
    check_exists(path)
    try:
        raw = path.read_bytes()  # one snapshot for the read and the count of what it promised
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    held, skipped, said = _read(raw, path)
    how, where = _cut(raw)
    promised = _promised(raw, where) if how == "data" and where is not None else {}
    if how:
        said = [m for m in said if not any(cut in m for cut in _CUT_MESSAGES)]  # said by the warning below
    library = reader_warning("npTDMS", said)
    file_note = _file_note(how, where, len(raw), promised, held, skipped)
    if not held and how:
        raise InputFileError(f"{path}: the file is cut short ({file_note}); no channel holds samples")
    channels = {}
    for (group, name), (array, fs, unit) in held.items():
        notes = []
        if promised.get((group, name), 0) > array.size:
            notes.append(f"channel {quote(f'{group}/{name}')} holds {array.size} of the {promised[(group, name)]} "
                         "samples its header promised")
        if file_note:
            notes.append(file_note)
        cut = (Diagnostic(WarningCode.TRUNCATED, "the TDMS file is cut short: " + "; ".join(notes)),) if notes else ()
        channels[f"{group}/{name}"] = TableEntry(array, fs, unit, cut + library)
    for (group, name), count in promised.items():  # channels the cut took every sample of: listed, not readable
        if (group, name) not in held and count > skipped.get((group, name), 0):
            # the file's note names every channel the cut emptied (the same words as the others' warnings)
            note = file_note or (f"channel {quote(f'{group}/{name}')} holds none of the {count} samples its header "
                                 "promised")
            channels[f"{group}/{name}"] = TableEntry(np.empty(0), None, "", (Diagnostic(
                WarningCode.TRUNCATED, "the TDMS file is cut short: " + note),) + library)
    return channels


def _read(raw: bytes, path: Path) -> tuple[dict, dict, list]:
    """(numeric channels as (group, channel) -> (samples, fs, unit), the sizes of the others, what npTDMS logged)."""
    from nptdms import TdmsFile

    held, skipped = {}, {}
    try:
        with library_messages("nptdms") as said:
            tdms = TdmsFile.read(io.BytesIO(raw))
            for group in tdms.groups():
                for ch in group.channels():
                    try:
                        data = ch[:]  # read with the file: the data are in memory
                    except Exception as exc:  # the same parser, decoding this channel's raw data
                        raise InputFileError(f"{path}: channel {quote(ch.path)} cannot be decoded "
                                             f"({type(exc).__name__}: {reason(exc)})") from None
                    array = numeric_1d(data)
                    if array is None:
                        skipped[(group.name, ch.name)] = int(np.size(data))
                        continue
                    name = f"{group.name}/{ch.name}"
                    fs = fs_from_increment(ch.properties.get("wf_increment"), path,
                                           f"channel {quote(name)} wf_increment")
                    unit = ch.properties.get("unit_string", "")
                    held[(group.name, ch.name)] = (array, fs, unit if isinstance(unit, str) else str(unit))
    except InputFileError:
        raise
    except Exception as exc:
        # npTDMS raises many types on a corrupt file (ValueError, KeyError, IndexError, struct.error,
        # EOFError, UnicodeDecodeError, its own errors ...) from deep in its parser: this narrow
        # broad catch covers the one parse.
        raise InputFileError(f"{path}: not a readable TDMS file ({type(exc).__name__}: {reason(exc)})") from None
    return held, skipped, said


def _file_note(how: str, where: int | None, size: int, promised: dict[Any, int], held: dict[Any, int],
               skipped: dict[Any, int]) -> str:
    """What a cut file lost beyond the shortfall of each channel read ('' when nothing)."""
    if how == "lead-in":
        assert where is not None  # segments_end names the byte of every cut
        return f"it ends {size - where} bytes into the lead-in of a segment at byte {where}, whose samples are missing"
    if how == "metadata":
        return f"it ends inside the metadata of the segment at byte {where}, whose samples are missing"
    if how == "unset":
        return (f"its last segment, at byte {where}, was never closed (its length is unset, as when the writer stops); "
                "its samples are those the file holds, how many it was to hold is unknown")
    lost = [f"{quote(f'{g}/{c}')} holds {skipped.get((g, c), 0)} of {n}" for (g, c), n in promised.items()
            if (g, c) not in held and n > skipped.get((g, c), 0)]
    if lost:
        return f"channel(s) {', '.join(lost)} samples and cannot be read"
    if how == "data" and not promised:
        return f"its last segment declares data up to byte {where}, the file has {size} bytes"
    return ""


def read_tdms(path: str | Path, *, column: str | int | None = None, fs: float | None = None) -> Channel:
    """A channel of a TDMS file (``group/channel``, its unique channel name, or index).

    fs from ``wf_increment``, unit from ``unit_string``.

    Parameters
    ----------
    path : str or Path
        The file.
    column : str or int, optional
        Channel name (or the unique last part of one) or 0-based index; default the first channel.
    fs : float, optional
        Sampling frequency [Hz]; overrides the file's (required when it gives none).

    Returns
    -------
    Channel
        The channel.

    Raises
    ------
    InputFileError
        When the file cannot be read as this format, or the channel is missing or unusable.
    """
    path = Path(path)
    return from_channels(tdms_channels(path), column, fs, path)
