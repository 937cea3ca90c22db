"""A check of an HDF5 file's global heap collections, before h5py reads variable-length data.

HDF5 (2.0.0, bundled with h5py 3.16) decodes a collection by stepping from object to object
by each object's size; a free-space object of size 0 leaves the step at 0 and the library
loops for ever. Strings stored by h5py (``attrs["unit"] = "m/s^2"``) live in such a
collection, so :func:`collections_ok` is asked before an attribute of variable length is
read. It finds the collections by their ``GCOL`` signature and decodes each as HDF5 does.
"""

from __future__ import annotations

import mmap
from pathlib import Path

SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _align8(n: int) -> int:
    return (n + 7) // 8 * 8


def _size_of_lengths(data) -> int | None:
    """The superblock's "size of lengths" (bytes of a length field), found where HDF5 looks for it."""
    offset = 0
    while offset + 16 <= len(data):
        if data[offset : offset + 8] == SIGNATURE:
            version = data[offset + 8]
            return data[offset + 14] if version in (0, 1) else data[offset + 10]
        offset = 512 if offset == 0 else offset * 2
    return None


def _collection_ok(data, at: int, lengths: int) -> bool:
    """Whether HDF5 gets through the collection at ``at`` (bytes past the file's end read as 0)."""
    if data[at + 4 : at + 5] != b"\x01":
        return True  # HDF5 refuses a collection of another version, with an error
    size = int.from_bytes(data[at + 8 : at + 8 + lengths], "little")
    header = _align8(8 + lengths)
    object_header = _align8(8 + lengths)

    def u(pos, n):
        return int.from_bytes(data[at + pos : at + pos + n].ljust(n, b"\0"), "little") if at + pos < len(data) else 0

    p = header
    while p < size:
        if p + object_header > size:
            break  # the rest is free space
        index = u(p, 2)
        length = u(p + 8, lengths)
        need = object_header + _align8(length) if index > 0 else length
        if need == 0 or need >= 1 << 63:
            return False  # no progress, or a step that wraps the pointer
        if p >= len(data) - at:
            return False  # past the end of the file all is 0: a free-space object of size 0 follows
        p += need
    return True


def collections_ok(path: Path) -> tuple[bool, int | None]:
    """(True, None) if every global heap collection can be decoded, else (False, its offset)."""
    with open(path, "rb") as f:
        try:
            data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:  # an empty file
            return True, None
        with data:
            lengths = _size_of_lengths(data)
            if lengths not in (2, 4, 8, 16):
                return True, None  # HDF5 refuses the superblock itself
            at = data.find(b"GCOL")
            while at >= 0:
                if not _collection_ok(data, at, lengths):
                    return False, at
                at = data.find(b"GCOL", at + 1)
    return True, None
