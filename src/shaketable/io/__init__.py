"""Readers: every format gives a :class:`Channel` (samples, fs, name).

A facade over the submodules: :mod:`.reading` chooses the reader by the file's extension
(``read_signal``, ``list_channels``), one module per format reads it. The readers of the
formats other than tables are imported when first used (``from shaketable.io import read_mat``
too): see :mod:`.reading` for why.
"""

from __future__ import annotations

from typing import Any

from ._channel import Channel
from ._files import check_exists
from .csvfile import read_csv
from .reading import FORMATS, RAW_UNITS, READERS, UNITS, Listing, apply_units, list_channels, read_signal, reader

__all__ = ["Channel", "read_signal", "read_csv", "read_npy", "read_npz", "read_mat", "read_hdf5", "read_tdms",
           "read_wav", "read_uff", "read_lvm", "READERS", "list_channels", "apply_units", "check_exists", "Listing",
           "UNITS", "RAW_UNITS"]

_LAZY = {r for _, r, _ in FORMATS.values()}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = reader(name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
