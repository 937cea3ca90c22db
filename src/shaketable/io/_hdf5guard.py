"""Checks of an HDF5 file's bytes for corruptions the HDF5 library (2.0.0, bundled with h5py 3.16) does not survive.

It loops for ever, or fills gigabytes, before it reports an error.

* :func:`superblock_problem`, before the file is opened: an end-of-file address beyond the file
  (the library zero-fills what it reads past the end, up to that address, before it checks the
  address against the file's size), or a driver information block reaching past the file (read
  at open, before that check, into a buffer of the size it declares: up to 4 GB).
* :func:`heap_problem`, before an attribute of variable length (a string as h5py stores it) is
  read: a global heap collection whose decoding loops for ever (a free-space object of size 0
  leaves the step from object to object at 0), or a reference to a heap object declaring more
  elements than the object holds (the library allocates and zeroes what the reference declares,
  up to 4 GB, before it compares the two).
"""

from __future__ import annotations

import mmap
from pathlib import Path

# What the guard reads: the file mapped in memory, or its bytes.
Buffer = bytes | mmap.mmap

SIGNATURE = b"\x89HDF\r\n\x1a\n"
_SIZES = (2, 4, 8, 16)


def _u(data: Buffer, pos: int, n: int) -> int:
    """A little-endian unsigned field (bytes past the end read as 0, as HDF5's driver fills them)."""
    return int.from_bytes(bytes(data[pos : pos + n]).ljust(n, b"\0"), "little") if pos < len(data) else 0


def _align8(n: int) -> int:
    return (n + 7) // 8 * 8


class _Superblock:
    """The fields of the superblock used here, or ``ok = False`` when HDF5 refuses it itself."""

    def __init__(self, data: Buffer) -> None:
        self.ok = False
        at = 0
        while at + 16 <= len(data) and data[at : at + 8] != SIGNATURE:
            at = 512 if at == 0 else at * 2
        if at + 16 > len(data):
            return
        version = data[at + 8]
        if version in (0, 1):
            self.offsets, self.lengths = data[at + 13], data[at + 14]
            fields = at + (24 if version == 0 else 28)
        elif version in (2, 3, 4):
            self.offsets, self.lengths = data[at + 9], data[at + 10]
            fields = at + 12
        else:
            return
        if self.offsets not in _SIZES or self.lengths not in _SIZES:
            return
        o = self.offsets
        self.undefined = (1 << 8 * o) - 1
        self.base = _u(data, fields, o)
        if version in (0, 1):
            self.eoa, self.driver = _u(data, fields + 2 * o, o), _u(data, fields + 3 * o, o)
        else:
            self.eoa, self.driver = _u(data, fields + 2 * o, o), self.undefined
        self.ok = True


def _open(path: Path) -> mmap.mmap | None:
    with open(path, "rb") as f:
        try:
            return mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:  # an empty file
            return None


def superblock_problem(path: Path) -> str | None:
    """What in the superblock would make HDF5 fill memory at open (None if nothing)."""
    data = _open(path)
    if data is None:
        return None
    with data:
        sb = _Superblock(data)
        if not sb.ok:
            return None
        size = len(data)
        # Compared as HDF5 does (H5F__super_read: the stored end of file against the file's size).
        if sb.eoa != sb.undefined and sb.eoa > size:
            return f"its end-of-file address {sb.eoa} is beyond the file's {size} bytes (truncated or corrupt)"
        if sb.driver != sb.undefined:
            at = sb.base + sb.driver
            declared = _u(data, at + 4, 4)
            if at + 16 + declared > size:
                return f"its driver information block at byte {at} declares {declared} bytes beyond the file's end"
    return None


def _collection(data: Buffer, at: int, lengths: int) -> dict[int, int] | None:
    """{object index: size} of the global heap collection at ``at``, or None if HDF5 would loop on it."""
    size = _u(data, at + 8, lengths)
    object_header = _align8(8 + lengths)
    objects = {}
    p = _align8(8 + lengths)
    while p < size:
        if p + object_header > size:
            break  # the rest is free space
        index = _u(data, at + p, 2)
        length = _u(data, at + p + 8, lengths)
        need = object_header + _align8(length) if index > 0 else length
        if need == 0 or need >= 1 << 63:
            return None  # no progress (or a step wrapping the pointer): HDF5 loops for ever
        if index > 0:
            objects[index] = length
        p += need
    return objects


def heap_problem(path: Path) -> str | None:
    """What in the global heaps would hang HDF5 or make it fill memory reading variable-length data."""
    data = _open(path)
    if data is None:
        return None
    with data:
        sb = _Superblock(data)
        if not sb.ok:
            return None
        at = data.find(b"GCOL")
        while at >= 0:
            if data[at + 4 : at + 5] == b"\x01":  # HDF5 refuses a collection of another version itself
                objects = _collection(data, at, sb.lengths)
                if objects is None:
                    return f"its global heap at byte {at} holds an object of size 0"
                problem = _references_problem(data, at, objects, sb)
                if problem:
                    return problem
            at = data.find(b"GCOL", at + 1)
    return None


def _references_problem(data: Buffer, at: int, objects: dict[int, int], sb: _Superblock) -> str | None:
    """A variable-length element that refers to the collection at ``at`` and overstates its object.

    It declares more elements than the object holds bytes. Such an element is 4 bytes of length,
    the collection's address and a 4-byte object index; the address is searched for in the whole file.
    """
    if at < sb.base:
        return None
    address = (at - sb.base).to_bytes(sb.offsets, "little")
    hit = data.find(address)
    while hit >= 0:
        if hit >= 4:
            index = _u(data, hit + sb.offsets, 4)
            declared = _u(data, hit - 4, 4)
            if index in objects and declared > objects[index]:
                return (f"a variable-length value at byte {hit - 4} declares {declared} elements of its global heap "
                        f"object of {objects[index]} bytes")
        hit = data.find(address, hit + 1)
    return None
