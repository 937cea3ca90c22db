"""The TDMS segment chain read from its lead-ins alone (no npTDMS): where a file cut short ends.

Each segment starts with a 28-byte lead-in: tag ``TDSm``, table of contents, version, the
segment's length and its metadata's length. Shared by the TDMS reader and the streamed
reader, which must not load npTDMS to check a file.
"""

from __future__ import annotations

import struct
from typing import BinaryIO

LEAD_IN = 28
UNSET = 0xFFFFFFFFFFFFFFFF  # the segment length LabVIEW leaves when it stops writing
BIG_ENDIAN = 1 << 6  # kTocBigEndian

def segments_end(f: BinaryIO, size: int) -> tuple[str, int | None]:
    """How the chain of segments of a file of ``size`` bytes ends, read from its lead-ins alone (``f`` seekable).

    ("", None) complete; ("lead-in", offset), ("metadata", offset) or ("unset", offset) for a last segment cut in its
    lead-in, cut in its metadata, or never closed; ("data", declared end) for one whose data are cut short.
    """
    pos = 0
    while pos < size:
        f.seek(pos)
        lead = f.read(LEAD_IN)
        if len(lead) < LEAD_IN:
            return "lead-in", pos
        tag, toc = lead[:4], struct.unpack("<i", lead[4:8])[0]
        if tag != b"TDSm":
            return "", None  # npTDMS refuses the file itself
        order = ">" if toc & BIG_ENDIAN else "<"
        length, meta = struct.unpack(order + "QQ", lead[12:LEAD_IN])
        if pos + LEAD_IN + meta > size:
            return "metadata", pos
        if length == UNSET:
            return "unset", pos
        end = pos + LEAD_IN + length
        if end > size:
            return "data", end
        pos = end
    return "", None
