"""The text side of reading a table (no pandas here).

Decoding the bytes, finding where the table starts below a preamble, the separator, and the name and unit in a header
cell.

Rules, in the order the reader applies them:

Encoding
    A byte-order mark first (UTF-8, UTF-16 LE, UTF-16 BE); without one, strict UTF-8; if that
    fails, Windows-1252, the encoding European-locale Windows DAQ software and controllers
    write (it holds Latin-1's letters and signs: ä, ß, é, ñ, °, ², µ). A NUL byte, or one of
    the five bytes Windows-1252 leaves undefined, means the file is not text in any of these.
Preamble
    The table starts at its first line of numbers (every cell a number, and the next line too:
    a lone number in the metadata is not data); a line above it that starts with a number and
    has the same shape is a bad data row, not a header. The line above the data is the header
    when it has as many cells as the data rows, else it is metadata and the table has no
    header; a line of units between header and data (``s,m/s^2``, ``[s];[g]``) is taken as
    such. Everything above is preamble (``Date: ...``, ``Sample rate: 1000 Hz``,
    ``Operator;Smith``, titles). No line of numbers in the first ``SCAN_LINES`` lines: the
    table starts at the first line, as the caller's ``skip_rows`` makes it start too.
Header cells
    ``Accel (g)``, ``acc [m/s^2]``, ``t/s``: the name and the unit after it in brackets,
    parentheses, or after a slash (ISO 80000 ``quantity/unit``, when the part after the
    slash is a unit and the part before is not).
"""

from __future__ import annotations

import codecs
import re
from collections.abc import Iterable, Sequence

from ..errors import InputFileError

# Lines looked through for the first line of numbers (DAQ preambles run to some tens of lines).
SCAN_LINES = 1000
WHITESPACE = r"\s+"

# ---------------------------------------------------------------- decoding

def decode(raw: bytes, source: str) -> tuple[str, str]:
    """The text of a file and the encoding it was read in (see the module docstring)."""
    if raw.startswith(codecs.BOM_UTF8):
        encoding = "utf-8-sig"
    elif raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        encoding = "utf-16"  # the codec reads the mark for the byte order and drops it
    else:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            # Latin-1 text is Windows-1252 text but for 0x80-0x9F, C1 control codes no text holds;
            # the codec refuses the five bytes Windows-1252 leaves undefined (0x81 0x8D 0x8F 0x90 0x9D).
            encoding = "cp1252"
        else:
            return _check_nul(text, "utf-8", source), "utf-8"
    try:
        text = raw.decode(encoding)
    except UnicodeDecodeError as exc:
        at = exc.start
        if encoding == "cp1252":
            raise InputFileError(f"{source}: not a text file: byte 0x{raw[at]:02X} at byte {at} is neither UTF-8 "
                                 "nor a Windows-1252 character") from None
        what = "UTF-8" if encoding == "utf-8-sig" else "UTF-16"
        raise InputFileError(f"{source}: not a text file: it starts with a {what} byte-order mark, but byte {at} "
                             f"is not {what} ({exc.reason})") from None
    return _check_nul(text, encoding, source), encoding


def _check_nul(text: str, encoding: str, source: str) -> str:
    # Text never holds NUL; binary files and UTF-16 without a byte-order mark do.
    i = text.find("\x00")
    if i < 0:
        return text
    before = text[:i]
    at = {"cp1252": i, "utf-8": len(before.encode()), "utf-8-sig": 3 + len(before.encode()),
          "utf-16": 2 + len(before.encode("utf-16-le"))}[encoding]
    raise InputFileError(f"{source}: not a text file: a NUL byte at byte {at} (binary data, or UTF-16 without "
                         "a byte-order mark)")


def fallback_byte(cell: str) -> str:
    """The first byte of a Windows-1252-decoded cell that is not ASCII, as ``0xFF``."""
    char = next(c for c in cell if not c.isascii())
    return f"0x{char.encode('cp1252')[0]:02X}"


# ---------------------------------------------------------------- units

_PREFIX = "[pnuµμmckMG]"  # SI prefixes a DAQ unit carries
_ATOM = (rf"(?:{_PREFIX}?(?:Nm|sec|Pa|bar|psi|Hz|rad|deg|°C|°F|ohm|Ohm|lbf|lbs|lb|in|ft|min|rpm|gn|gal|dB|FS"
         r"|[mgsVANWJKCLlhΩ°])|%|‰)")
_EXP = r"(?:\^?[-+]?\d+|²|³|⁻¹|⁻²)?"
# Atoms apart by one sign or by white space, never both ways: no backtracking on long cells.
_UNIT = re.compile(rf"(?:1/)?{_ATOM}{_EXP}(?:(?:\s*[/*·.]\s*|\s+){_ATOM}{_EXP})*")
MAX_UNIT = 40  # characters: a longer cell is a name or a sentence, not a unit
_NO_UNIT = ("", "-", "--")


def looks_like_unit(text: str) -> bool:
    """Whether ``text`` is written like a unit (``s``, ``ms``, ``m/s^2``, ``m/s²``, ``g``, ``mV/g``, ``°C``)."""
    text = text.strip()
    return len(text) <= MAX_UNIT and bool(_UNIT.fullmatch(text))


def unit_cell(cell: str) -> str | None:
    """The unit a cell of a units row gives (``"[s]"`` -> ``"s"``, ``"-"`` -> ``""``); None if it is no unit."""
    text = cell.strip()
    if len(text) >= 2 and (text[0], text[-1]) in (("[", "]"), ("(", ")")):
        return text[1:-1].strip()
    if text in _NO_UNIT:
        return ""
    return text if looks_like_unit(text) else None


def is_units_row(cells: Sequence[str]) -> bool:
    """Every cell a unit or empty, and at least one a unit."""
    units = [unit_cell(c) for c in cells]
    return all(u is not None for u in units) and any(units)


_BRACKETED = re.compile(r"(?P<name>.*?\S)\s*(?:\[(?P<b>[^\[\]]*)\]|\((?P<p>[^()]*)\))", re.S)
_SLASHED = r"(?P<name>[^/]*?\S)\s*/\s*(?P<unit>\S.*)"  # compiled where first used, as _RATE


def split_cell(cell: str) -> tuple[str, str]:
    """A header cell as (name, unit).

    ``"Accel (g)"`` -> ``("Accel", "g")``, ``"t/s"`` -> ``("t", "s")``, ``"accel"`` -> ``("accel", "")``.
    """
    text = cell.strip()
    m = _BRACKETED.fullmatch(text)
    if m:
        return m["name"], (m["b"] if m["b"] is not None else m["p"]).strip()
    m = re.fullmatch(_SLASHED, text, re.S)
    # "m/s^2" alone is a unit, not the quantity "m" in s^2; "x/y" is a name.
    if m and looks_like_unit(m["unit"]) and not looks_like_unit(m["name"]):
        return m["name"], m["unit"].strip()
    return text, ""


# Seconds per unit of a time column, as (multiply, divide): dividing by an exact integer turns
# times written in ms into seconds with one rounding, where multiplying by 1e-3 (not exact in
# binary) would add a second one.
TIME_UNIT_NAMES = "s, ms, us (µs), ns, min, h"
TIME_UNITS = {"": (1, 1), "s": (1, 1), "sec": (1, 1), "secs": (1, 1), "second": (1, 1), "seconds": (1, 1),
              "ms": (1, 1000), "msec": (1, 1000), "us": (1, 10**6), "µs": (1, 10**6), "μs": (1, 10**6),
              "usec": (1, 10**6), "ns": (1, 10**9), "min": (60, 1), "h": (3600, 1)}


def seconds_per(unit: str) -> tuple[int, int] | None:
    """(multiply, divide) taking a time in ``unit`` to seconds; None for a unit that is not one of time."""
    return TIME_UNITS.get(unit.strip().lower())


# ---------------------------------------------------------------- where the table starts

# Each digit belongs to one part of the pattern: a long run of digits is read once, not tried
# in every split (a 200 kB cell must not hang the search).
_NUM = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
# A number as a cell may hold it, quoted or not, with a decimal point; a decimal comma splits
# into two such tokens. NaN and Inf are numbers here (the reader refuses them, naming the line).
_TOKEN = re.compile(rf'"?(?:{_NUM}|[+-]?(?:nan|inf(?:inity)?))"?', re.I)
_ANY_SEPARATORS = re.compile(r"[;,\s]+")


def _tokens(line: str) -> list[str]:
    return [t for t in _ANY_SEPARATORS.split(line.strip()) if t]


def numeric_line(line: str) -> bool:
    """Every cell a number, whatever the separator."""
    tokens = _tokens(line)
    return bool(tokens) and all(_TOKEN.fullmatch(t) for t in tokens)


def _starts_with_number(line: str) -> bool:
    tokens = _tokens(line)
    return bool(tokens) and bool(_TOKEN.fullmatch(tokens[0]))


def _shape(line: str) -> tuple[str, int]:
    """The separator a line most likely uses and how many times (cell count for white space)."""
    for sep in (";", "\t", ","):
        if sep in line:
            return sep, line.count(sep)
    return WHITESPACE, len(line.split())


def cells(line: str, sep: str) -> list[str]:
    """A line's cells under ``sep``, quotes honoured as pandas does.

    In white-space tables a bracketed unit standing alone, ``Time (s)``, stays with its name.
    """
    if sep == WHITESPACE:
        out: list[str] = []
        for token in line.split():
            if out and len(token) >= 2 and token[0] + token[-1] in ("[]", "()"):
                out[-1] = f"{out[-1]} {token}"
            else:
                out.append(token)
        return out
    import csv

    try:
        return next(csv.reader([line], delimiter=sep, skipinitialspace=True), [])
    except csv.Error:  # a field beyond the csv module's limit: the count is what matters here
        return line.split(sep)


def _width(line: str, sep: str) -> int:
    """Cells, not counting empty ones at the end (a trailing separator)."""
    row = cells(line, sep)
    while row and not row[-1].strip():
        row.pop()
    return len(row)


def separator(header: str | None, data: str) -> str:
    """The separator of a table from its header line (None without one) and first data line.

    Candidates are the separators the data line holds, then white space; the first under which
    every data cell is a number and the header has as many cells as the data wins (';' and tab
    first: a number never holds them, where a comma may be a decimal comma). Failing that, the
    most frequent of ';', tab and ',' in the first line, as this reader has always chosen.
    """
    candidates = [s for s in (";", "\t", ",") if s in data] + [WHITESPACE]
    valid = []
    for sep in candidates:
        row = [c.strip().strip('"') for c in cells(data, sep)]
        decimal = r"\d+(?:[.,]\d*)?|[.,]\d+" if sep != "," else r"\d+(?:\.\d*)?|\.\d+"
        pattern = rf"[+-]?(?:{decimal})(?:[eE][+-]?\d+)?|[+-]?(?:nan|inf(?:inity)?)"
        if row and all(not c or re.fullmatch(pattern, c, re.I) for c in row):
            valid.append(sep)
    if header is not None:
        matching = [s for s in valid if _width(header, s) == _width(data, s)]
        if matching:
            return matching[0]
    if valid:
        return valid[0]
    first = header if header is not None else data
    counts = {d: first.count(d) for d in (";", "\t", ",")}
    return max(counts, key=counts.__getitem__) if max(counts.values()) else WHITESPACE


def _first_numbers(lines: list[str]) -> int | None:
    """The first line of numbers followed by another (or ending the file), within ``SCAN_LINES``."""
    for i in range(min(len(lines), SCAN_LINES)):
        if numeric_line(lines[i]) and (i + 1 == len(lines) or numeric_line(lines[i + 1])):
            return i
    return None


def find_table(lines: list[str]) -> tuple[int, bool | None]:
    """Where the table starts among the content lines (no blank or comment lines), found as the module docstring says.

    (index of its first line, whether that line is a header; None when no line of numbers was found and the caller
    decides from the line's cells).
    """
    data = _first_numbers(lines)
    if data is None:
        return 0, None
    # Rows above that start with a number and have the data's shape are data gone bad ("0,x"):
    # taking one as the header would read the wrong columns without a word.
    shape = _shape(lines[data])
    while data > 0 and _starts_with_number(lines[data - 1]) and _shape(lines[data - 1]) == shape:
        data -= 1
    if data == 0:
        return 0, False
    above = lines[data - 1]
    sep = separator(above, lines[data])
    width = _width(lines[data], sep)
    if (data >= 2 and is_units_row(cells(above, sep)) and _could_be_header(lines[data - 2], sep, width)
            and _width(above, sep) == width):
        return data - 2, True
    if _could_be_header(above, sep, width):
        return data - 1, True
    return data, False  # the line above is metadata: a table without header


# "Date: 2024-03-01", "fs=2000": a key, then ':' and a space or '=', then a value.
_KEY_VALUE = re.compile(r"[^\W\d][^:=]*(?::\s|=)\s*\S.*", re.S)


def _could_be_header(line: str, sep: str, width: int) -> bool:
    """As many cells as the data rows, not a number first, not a ``key: value`` line."""
    first = next(iter(cells(line, sep)), "").strip()
    return _width(line, sep) == width and not _starts_with_number(line) and not _KEY_VALUE.fullmatch(first)


def header_line_for_pandas(line: str) -> str:
    """A white-space table's header with each cell quoted, so that ``Time (s)`` stays one cell."""
    if '"' in line:
        return line
    return " ".join(f'"{c}"' for c in cells(line, WHITESPACE))


# ---------------------------------------------------------------- sampling rate in the preamble

# Compiled when a preamble line is first matched against it (re keeps it): most files have no preamble, and
# compiling it at import, or on every call, cost a fresh CLI run about 5 M instructions (docs/benchmarks.md).
_RATE = (
    r"""[\s#%;/*]*                                           # comment marks
        (?:sampl(?:e|ing)[\s_-]*(?:rate|frequency|freq)|scan[\s_-]*rate|samples[\s_-]*per[\s_-]*second|fs|sr)
        (?:\s*[\[(]\s*(?P<key_unit>(?-i:[kM])?Hz|S/s)\s*[\])])?   # Sample rate [Hz]
        (?:\s*[:=;,\t]\s*|\s+)                               # key and value apart
        (?P<value>\d+(?:[.,]\d+)?(?:[eE][+-]?\d+)?)
        (?:\s*(?P<unit>(?-i:[kM])?Hz|(?-i:[kM])?S/s|Sa/s|sps|samples?/s|1/s))?
        [\s;,]*"""
)


MAX_RATE_LINE = 200  # characters: a line stating a rate is short; longer ones are not searched


def preamble_rate(lines: Iterable[str]) -> tuple[float, str] | None:
    """The first sampling rate a preamble line states, in Hz, with the line; None if none does.

    Such as ``Sample rate: 1000 Hz``, ``fs=2000``, ``Sampling Frequency;500``, ``Scan rate: 2 kHz``.
    """
    for line in lines:
        if len(line) > MAX_RATE_LINE:
            continue
        m = re.fullmatch(_RATE, line, re.I | re.X)
        if not m:
            continue
        rate = float(m["value"].replace(",", "."))
        unit = m["unit"] or m["key_unit"] or ""
        rate *= {"k": 1e3, "M": 1e6}.get(unit[:1], 1.0)
        if rate > 0 and rate != float("inf"):
            return rate, line.strip()
    return None
