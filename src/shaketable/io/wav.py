"""WAV reader (scipy.io.wavfile): integer samples map to [-1, 1) of digital full scale."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import _validate
from ..errors import InputFileError
from ._channel import Channel


def read_wav(path, *, column=None, fs=None, scale=None) -> Channel:
    """One channel of a WAV file; ``scale`` is full scale in physical units (required).

    A WAV file holds no physical unit: ``scale=8`` with accelerations means digital full
    scale is 8 m/s^2. Float WAV files are taken as already in [-1, 1].
    """
    from scipy.io import wavfile

    path = Path(path)
    if scale is None:
        raise InputFileError(f"{path}: a WAV file carries no physical unit; give its full scale (scale, --scale)")
    scale = _validate.positive_float(scale, "scale")
    try:
        rate, data = wavfile.read(path)
    except (ValueError, OSError, EOFError) as exc:
        raise InputFileError(f"{path}: not a readable WAV file ({exc})") from None
    if data.ndim == 1:
        data = data[:, None]
    index = 0 if column is None else column
    if isinstance(index, str) and index.startswith(f"{path.stem}[") and index.endswith("]"):
        index = index[len(path.stem) + 1 : -1]  # the name `shaketable channels` lists
    try:
        index = int(index)
    except (TypeError, ValueError):
        raise InputFileError(f"{path}: channel {column!r} must be an index 0..{data.shape[1] - 1}") from None
    if not 0 <= index < data.shape[1]:
        raise InputFileError(f"{path}: channel index {index} is out of range; the file has channels 0..{data.shape[1] - 1}")
    x = data[:, index]
    if x.dtype.kind == "u":  # 8-bit WAV is unsigned, centred on 128
        bits = 8 * x.dtype.itemsize
        values = (x.astype(np.float64) - 2 ** (bits - 1)) / 2 ** (bits - 1)
    elif x.dtype.kind == "i":
        values = x.astype(np.float64) / 2 ** (8 * x.dtype.itemsize - 1)
    else:
        values = x.astype(np.float64)
    if fs is not None and not np.isclose(_validate.positive_float(fs, "fs", "Hz"), rate):
        raise InputFileError(f"{path}: fs {fs:g} Hz disagrees with the file's {rate} Hz")
    return Channel(values=values * scale, fs=float(rate), name=f"{path.stem}[{index}]", source=str(path))
