"""Shared pieces of the CLI: the usage error, printing, and early checks of output paths."""

from __future__ import annotations

import json
import math
import os

EXIT_USAGE = 2


class _UsageError(Exception):
    pass


def _percent(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:.2f} %"


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _plant_file(path):
    if path is None:
        return None
    from ..plant.calibration import load

    return load(path)


def _check_plot_path(path) -> None:
    """Fail before any work if a figure could not be written to ``path``."""
    from pathlib import Path

    from ..errors import InvalidParameterError

    if path is None:
        return
    path = Path(path)
    formats = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp", "pgf", "raw", "rgba", "svgz")
    if path.suffix.lstrip(".").lower() not in formats:
        raise InvalidParameterError(f"plot file {path}: format {path.suffix or '(none)'!r} is not one of {', '.join(formats)}")
    if path.is_dir():
        raise InvalidParameterError(f"plot file {path} is a directory")
    _check_output_parent(path)


def _check_output_parent(path) -> None:
    """Fail before any work if no file can be created at ``path``."""
    from pathlib import Path

    from ..errors import InvalidParameterError

    for parent in Path(path).parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidParameterError(f"output {path}: {parent} is a file, not a directory")
            if not os.access(parent, os.W_OK):
                raise InvalidParameterError(f"output {path}: {parent} is not writable")
            return
