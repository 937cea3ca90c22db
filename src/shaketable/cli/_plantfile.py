"""A command's ``--plant FILE``: the plant file read, or None for the default model."""

from __future__ import annotations

from os import PathLike

from ..plant import Nonlinearities
from ..plant.calibration import load


def _plant_file(path: str | PathLike[str] | None) -> Nonlinearities | None:
    """The nonlinearities of the plant file at ``path`` (from ``shaketable calibrate``), or None when not given."""
    if path is None:
        return None
    return load(path)
