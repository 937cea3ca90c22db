"""WAV reader (scipy.io.wavfile): integer samples map to [-1, 1) of digital full scale.

A data chunk shorter than its header says (a recording cut short) is read as far as it
holds whole frames, with a TRUNCATED warning giving the samples promised and held; what
scipy warns about (``WavFileWarning``) is one READER_WARNING, never printed.
"""

from __future__ import annotations

import io
import struct
from pathlib import Path

import numpy as np

from .. import _validate
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from ._capture import library_messages, reader_warning
from ._channel import Channel
from ._files import check_exists
from ._messages import reason

# What scipy.io.wavfile raises on a malformed file besides ValueError: struct.error on a
# truncated chunk, ZeroDivisionError for 0 channels or a 0-byte sample container, TypeError
# for a float container that is not 4 or 8 bytes, UnboundLocalError (a NameError) when the
# file ends before any data chunk.
_WAV_ERRORS = (ValueError, EOFError, struct.error, ZeroDivisionError, TypeError, UnboundLocalError)


_FORMS = {b"RIFF": "<", b"RIFX": ">", b"RF64": "<"}
UNSET = 0xFFFFFFFF  # a data size a recorder leaves when it is stopped before closing the file


def _data_chunk(raw: bytes) -> tuple[int, int, int] | None:
    """(offset of the samples, size the data chunk declares, bytes per frame) of the first data chunk.

    The first after a fmt chunk, walking the chunks as scipy does; None if the file is not laid
    out so (scipy then says what is wrong).
    """
    order = _FORMS.get(raw[:4])
    if order is None or raw[8:12] != b"WAVE":
        return None
    rf64_size, frame, pos = None, None, 12
    while pos + 8 <= len(raw):
        chunk, size = raw[pos : pos + 4], struct.unpack(order + "I", raw[pos + 4 : pos + 8])[0]
        body = pos + 8
        if chunk == b"ds64" and len(raw) >= body + 16:
            rf64_size = struct.unpack("<Q", raw[body + 8 : body + 16])[0]
        elif chunk == b"fmt " and len(raw) >= body + 14:
            frame = struct.unpack(order + "H", raw[body + 12 : body + 14])[0]
        elif chunk == b"data":
            if not frame:
                return None
            declared = rf64_size if raw[:4] == b"RF64" and rf64_size is not None else size
            return body, declared, frame
        pos = body + size + (size & 1)
    return None


def _cut_short(raw: bytes) -> tuple[bytes, tuple[Diagnostic, ...]]:
    """The file up to its last whole frame and a TRUNCATED warning, if its data chunk is cut short."""
    found = _data_chunk(raw)
    if found is None:
        return raw, ()
    start, declared, frame = found
    held = max(len(raw) - start, 0)
    if held >= declared:
        return raw, ()
    frames = held // frame
    if declared == UNSET and raw[:4] != b"RF64":
        message = (f"the WAV file's data chunk has no size (0x{UNSET:X}, as a recorder that was stopped leaves it): "
                   f"{frames} samples per channel are read, how many it was to hold is unknown")
    else:
        message = (f"the WAV file is cut short: its data chunk promised {declared // frame} samples per channel "
                   f"({declared} bytes) and the file holds {frames} ({held} bytes)")
    # Cut to whole frames: scipy cannot shape a partial frame into channels.
    return raw[: start + frames * frame], (Diagnostic(WarningCode.TRUNCATED, message),)


def load(path: Path) -> tuple[float, np.ndarray, tuple[Diagnostic, ...]]:
    """A WAV file's sample rate, samples (a 2-D array, one column per channel) and warnings, checked.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    tuple of (float, numpy.ndarray, tuple of Diagnostic)
        Sample rate [Hz], samples (one column per channel), warnings.

    Raises
    ------
    InputFileError
        When the file is not a readable WAV file.
    """
    from scipy.io import wavfile

    check_exists(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    raw, cut = _cut_short(raw)
    try:
        # From memory: a data chunk declaring more bytes than the file holds gives the bytes
        # there are, instead of a buffer of the declared size (up to 2**64 in RF64 files).
        with library_messages() as said:
            rate, data = wavfile.read(io.BytesIO(raw))
    except UnboundLocalError:  # scipy's name for a file that ends without a fmt and a data chunk
        raise InputFileError(f"{path}: not a readable WAV file (it ends before a fmt and a data chunk)") from None
    except struct.error:
        raise InputFileError(f"{path}: not a readable WAV file (it ends inside a chunk header)") from None
    except ZeroDivisionError:
        raise InputFileError(f"{path}: not a readable WAV file (its fmt chunk gives 0 channels, or fewer bytes per "
                             "frame than channels)") from None
    except _WAV_ERRORS as exc:
        raise InputFileError(f"{path}: not a readable WAV file ({reason(exc)})") from None
    if not rate > 0:
        raise InputFileError(f"{path}: not a readable WAV file (sample rate {rate} Hz)")
    if data.dtype.kind not in "iuf":
        raise InputFileError(f"{path}: WAV samples of type {data.dtype} are not numbers")
    if data.ndim == 1:
        data = data[:, None]
    if data.shape[0] == 0 or data.shape[1] == 0:
        raise InputFileError(f"{path}: the WAV file holds no samples" + (f" ({cut[0].message})" if cut else ""))
    if cut:  # scipy's 'Reached EOF prematurely' is what the TRUNCATED warning says
        said = [m for m in said if "EOF prematurely" not in m]
    return float(rate), data, cut + reader_warning("scipy.io.wavfile", said)


def read_wav(path: str | Path, *, column: str | int | None = None, fs: float | None = None,
             scale: float | None = None) -> Channel:
    """One channel of a WAV file; ``scale`` is full scale in physical units (required).

    A WAV file holds no physical unit: ``scale=8`` with accelerations means digital full
    scale is 8 m/s^2. Float WAV files are taken as already in [-1, 1].

    Parameters
    ----------
    path : str or Path
        The file.
    column : str or int, optional
        0-based index (or the name ``stem[i]`` that ``list_channels`` gives); default the first channel.
    fs : float, optional
        Sampling frequency [Hz]; overrides the file's.
    scale : float
        Digital full scale in physical units (required: None is refused).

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
    if scale is None:
        raise InputFileError(f"{path}: a WAV file carries no physical unit; give its full scale (scale, --scale)")
    scale = _validate.positive_float(scale, "scale")
    rate, data, warnings = load(path)
    index = 0 if column is None else column
    if isinstance(index, str) and index.startswith(f"{path.stem}[") and index.endswith("]"):
        index = index[len(path.stem) + 1 : -1]  # the name `shaketable channels` lists
    try:
        index = int(index)
    except (TypeError, ValueError):
        raise InputFileError(f"{path}: channel {column!r} must be an index 0..{data.shape[1] - 1}") from None
    if not 0 <= index < data.shape[1]:
        raise InputFileError(f"{path}: channel index {index} is out of range; the file has channels "
                             f"0..{data.shape[1] - 1}")
    x = data[:, index]
    if x.dtype.kind == "u":  # 8-bit WAV is unsigned, centred on 128
        bits = 8 * x.dtype.itemsize
        values = (x.astype(np.float64) - 2 ** (bits - 1)) / 2 ** (bits - 1)
    elif x.dtype.kind == "i":
        values = x.astype(np.float64) / 2 ** (8 * x.dtype.itemsize - 1)
    else:
        values = x.astype(np.float64)
    if fs is not None and not np.isclose(_validate.positive_float(fs, "fs", "Hz"), rate):
        raise InputFileError(f"{path}: fs {fs:g} Hz disagrees with the file's {rate:g} Hz")
    with np.errstate(over="ignore"):
        values = values * scale
    if not np.isfinite(values).all():
        k = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputFileError(f"{path}: channel {index} holds {x[k]} at sample {k} (times the full scale "
                             f"{scale:g}); all samples must be finite")
    return Channel(values=values, fs=rate, name=f"{path.stem}[{index}]", source=str(path), warnings=warnings)
