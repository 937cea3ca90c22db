"""A pre-check of MATLAB v5/v7 files, run before ``scipy.io.loadmat`` is let at their data.

scipy's Cython reader (``VarReader5.read_numeric`` and ``read_char``) looks the data type
of a data element up in a C array without checking it: a type it has no dtype for (0, 8,
10, 11, 14, 15, 19 and up) crashes the interpreter (a NULL or out-of-bounds pointer).
:func:`variables_to_read` walks the top-level variables the way scipy 1.10-1.17 reads them
and gives the names of those to load: the numeric and char variables (the only ones a
signal or ``fs`` can come from), after checking the types of their data elements (and that
a char matrix has dimensions: scipy's ``chars_to_strings`` crashes on one of none), and the
structs of one element whose fields are all numeric, char or such structs again (each
field checked the same way, in the order scipy reads them). Cells, struct arrays, objects,
sparse and opaque variables, and structs holding any of them, are left unread (``loadmat``
skips a variable not asked for after reading its header, which scipy checks itself): scipy
allocates what their headers declare (a cell or struct array of 2**31 elements) before
reading a byte of it.
"""

from __future__ import annotations

import struct
import zlib

from ..errors import InputFileError
from ._messages import quote

MI_INT8, MI_INT32, MI_UINT32, MI_MATRIX, MI_COMPRESSED, MI_UTF8 = 1, 5, 6, 14, 15, 16
MX_STRUCT, MX_CHAR, MX_OPAQUE = 2, 4, 17
NUMERIC_CLASSES = frozenset(range(6, 16))  # mxDOUBLE_CLASS .. mxUINT64_CLASS
# The data types scipy's reader has a dtype for (scipy.io.matlab._mio5_params.mdtypes_template).
KNOWN_TYPES = frozenset({1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 16, 17, 18})
BLOCK = 131072  # scipy's ZlibInputStream block: decompress the same pieces it does
MAX_DIMS_BYTES = 128  # VarHeader5.dims_ptr: 32 int32
# Structs nested deeper than this are not read: scipy reads them by recursion in C, where a file
# of nested structs could exhaust the stack (real recordings nest a few levels).
MAX_DEPTH = 16
# A blank char field (no data, only dimensions) makes scipy allocate its declared size in spaces.
MAX_BLANK_CHARS = 1 << 16


class _Stop(Exception):
    """scipy cannot go past this point either (it raises a Python exception there)."""


class _FileBytes:
    def __init__(self, data: bytes, start: int = 0):
        self.data, self.start = data, start

    def get(self, pos: int, n: int) -> bytes:
        return self.data[self.start + pos : self.start + pos + n]


class _Inflated:
    """The decompressed bytes of an miCOMPRESSED element, decompressed as far as they are asked for."""

    def __init__(self, compressed: bytes):
        self.compressed, self.fed, self.out = compressed, 0, bytearray()
        self.z = zlib.decompressobj()
        self.done = False

    def get(self, pos: int, n: int) -> bytes:
        while len(self.out) < pos + n and not self.done:
            block = self.compressed[self.fed : self.fed + BLOCK]
            self.fed += len(block)
            try:
                self.out += self.z.decompress(block) if block else self.z.flush()
            except zlib.error:
                self.done = True
            if not block:
                self.done = True
        return bytes(self.out[pos : pos + n])


class _Reader:
    """Reads elements as scipy's VarReader5 does (tags, small data elements, 8-byte padding)."""

    def __init__(self, source: _FileBytes | _Inflated, pos: int, big_endian: bool) -> None:
        self.source, self.pos = source, pos
        self.order = ">" if big_endian else "<"

    def take(self, n: int) -> bytes:
        data = self.source.get(self.pos, n)
        if len(data) < n:
            raise _Stop
        self.pos += n
        return data

    def full_tag(self) -> tuple[int, int]:
        return struct.unpack(self.order + "II", self.take(8))

    def element(self, payload: bool = False, max_count: int | None = None) -> tuple[int, int, bytes | None]:
        """(type, byte count, the bytes if ``payload``) of the next data element, skipping its data."""
        raw = self.take(8)
        mdtype, count = struct.unpack(self.order + "II", raw)
        if mdtype >> 16:  # small data element: type and size in the first 4 bytes, data in the last 4
            count, mdtype = mdtype >> 16, mdtype & 0xFFFF
            if count > 4:
                raise _Stop
            return mdtype, count, raw[4 : 4 + count]
        if max_count is not None and count > max_count:
            raise _Stop
        data = None
        if payload:
            data = self.take(count)
            self.pos += -count % 8
        else:
            self.pos += count + (-count % 8)
        return mdtype, count, data

    def int32s(self) -> list[int]:
        # scipy reads the dimensions into a 128-byte buffer, refusing a longer element.
        mdtype, count, data = self.element(payload=True, max_count=MAX_DIMS_BYTES)
        assert data is not None  # payload=True reads the bytes
        if mdtype not in (MI_INT32, MI_UINT32):
            raise _Stop
        values = list(struct.unpack(f"{self.order}{count // 4}i", data[: count // 4 * 4]))
        if mdtype == MI_UINT32 and any(v < 0 for v in values):
            raise _Stop
        return values

    def int8_string(self) -> bytes:
        mdtype, count, data = self.element(payload=True)
        assert data is not None  # payload=True reads the bytes
        if mdtype == MI_UTF8 and any(b > 127 for b in data):
            raise _Stop
        if mdtype not in (MI_INT8, MI_UTF8):
            raise _Stop
        return data

    def header(self) -> tuple[int, bool, bytes, list[int]]:
        """(class, is complex, name, dimensions) of a matrix, the reader left at its first data element."""
        self.take(8)  # the array-flags tag, which scipy does not look at
        flags, _ = struct.unpack(self.order + "II", self.take(8))
        mclass, is_complex = flags & 0xFF, bool(flags >> 11 & 1)
        dims = []
        if mclass != MX_OPAQUE:
            dims = self.int32s()
            if len(dims) > 32:
                raise _Stop
        return mclass, is_complex, self.int8_string(), dims


def variables_to_read(raw: bytes, path: object) -> tuple[list[str], list[str]]:
    """(numeric and char variables, structs) of a v5 MAT file whose data scipy can read safely.

    Raises InputFileError for a numeric or char variable whose data element has a type no
    MAT-file numeric type (the file is corrupt, and scipy would crash on it). A struct with
    such a field is left out instead (it is not read, like any struct that fails the walk).
    """
    big_endian = raw[126:128] != b"IM"
    names: list[str] = []
    structs: list[str] = []
    seen: set[str] = set()
    pos = 128
    while pos < len(raw):
        try:
            mdtype, count = _Reader(_FileBytes(raw), pos, big_endian).full_tag()
            if count == 0:
                break
            if mdtype == MI_COMPRESSED:
                reader = _Reader(_Inflated(raw[pos + 8 : pos + 8 + count]), 0, big_endian)
                mdtype, _ = reader.full_tag()
            else:
                reader = _Reader(_FileBytes(raw), pos + 8, big_endian)
            if mdtype != MI_MATRIX:
                break
            mclass, is_complex, name, dims = reader.header()
        except _Stop:
            break  # scipy raises on this variable's header: nothing after it is read
        key = name.decode("latin1") or "__function_workspace__"
        if mclass == MX_OPAQUE:  # older scipy versions name every opaque variable 'None'
            seen.add("None")
        if key not in seen:  # loadmat(variable_names=...) reads the first variable of a name only
            seen.add(key)
            if mclass == MX_CHAR and not dims:
                pass  # a char matrix of no dimensions: scipy's chars_to_strings reads shape[-1] and crashes
            elif mclass in NUMERIC_CLASSES or mclass == MX_CHAR:
                if _data_types_known(reader, mclass, is_complex, key, path):
                    names.append(key)
            elif mclass == MX_STRUCT and _struct_readable(reader, dims, 1):
                structs.append(key)
        pos += 8 + count
    return names, structs


def _struct_readable(reader: _Reader, dims: list[int], depth: int) -> bool:
    """Whether scipy reads the struct whose header ``reader`` has just read safely.

    Safely: without allocating what only its header declares or looking up an unknown data type:
    one element (or none), and every field numeric with known data types, char, or such a struct.
    Walked as scipy's ``read_struct`` reads: the field-name length (one int32), the names, then each
    field's matrix in turn.
    """
    if depth > MAX_DEPTH or any(d < 0 for d in dims) or _product(dims) > 1:
        return False
    try:
        mdtype, count, data = reader.element(payload=True, max_count=4)
        if mdtype not in (MI_INT32, MI_UINT32) or count != 4:
            return False
        assert data is not None  # payload=True reads the bytes
        (length,) = struct.unpack(reader.order + "i", data)
        if length <= 0:  # scipy divides the names' size by it
            return False
        n_fields = len(reader.int8_string()) // length
        return all(_field_readable(reader, depth) for _ in range(_product(dims) * n_fields))
    except _Stop:
        return False


def _field_readable(reader: _Reader, depth: int) -> bool:
    """One field of a struct (scipy's ``read_mi_matrix``): a full miMATRIX tag, empty or a matrix."""
    mdtype, count = reader.full_tag()
    if mdtype != MI_MATRIX:
        return False  # scipy raises 'Expecting matrix here'
    if count == 0:
        return True  # an empty matrix: nothing more is read
    mclass, is_complex, _, dims = reader.header()
    if mclass in NUMERIC_CLASSES:
        return all(reader.element()[0] in KNOWN_TYPES for _ in range(2 if is_complex else 1))
    if mclass == MX_CHAR:
        if not dims:
            return False  # as at the top level: no dimensions crash chars_to_strings
        mdtype, count, _ = reader.element()
        if count == 0:
            return all(d >= 0 for d in dims) and _product(dims) <= MAX_BLANK_CHARS
        return mdtype in KNOWN_TYPES
    if mclass == MX_STRUCT:
        return _struct_readable(reader, dims, depth + 1)
    return False


def _product(dims: list[int]) -> int:
    out = 1
    for d in dims:
        out *= d
    return out


def _data_types_known(reader: _Reader, mclass: int, is_complex: bool, name: str, path: object) -> bool:
    """Check the data element(s) of a numeric (real, and imaginary part) or char matrix."""
    for _ in range(2 if is_complex and mclass != MX_CHAR else 1):
        try:
            mdtype, count, _ = reader.element()
        except _Stop:
            return True  # scipy finds the data missing and raises
        if mclass == MX_CHAR and count == 0:
            return False  # a blank char matrix (its declared size could be anything): not a signal
        if mdtype not in KNOWN_TYPES:
            what = f"variable {quote(name)}" if name != "__function_workspace__" else "an unnamed variable"
            raise InputFileError(f"{path}: {what} has a data element of type {mdtype}, "
                                 "which is no MAT-file data type (corrupt file)")
    return True
