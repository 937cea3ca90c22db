"""The calibrated table as a file: a plant file's nonlinearities, written and read, and the shipped one.

The fit itself (:func:`shaketable.calibration.calibrate`) measures the simulated response with the
package's analysis, so it lives above the plant; the plant only knows the file it leaves
(``simulate --plant FILE``) and the shipped calibration to Table 3 (``table3.json``).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

from ..errors import InputFileError
from .nonlinearities import Nonlinearities

__all__ = ["save", "load", "table3_model", "TABLE3_FILE"]

# The shipped calibration to the paper's Table 3 (docs/plant.md, "Calibration").
TABLE3_FILE = Path(__file__).with_name("table3.json")


def save(nonlinearities: Nonlinearities, path: str | os.PathLike[str], *,
         extra: dict[str, Any] | None = None) -> Path:
    """Write a plant file (JSON) that ``simulate --plant FILE`` reads.

    Parameters
    ----------
    nonlinearities : Nonlinearities
        What the file holds.
    path : str or path-like
        The file (its folder is made if missing).
    extra : dict, optional
        More top-level entries (e.g. the calibration's figures).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = Path(path)
    data: dict[str, Any] = {"nonlinearities": asdict(nonlinearities)}
    if extra:
        data.update(extra)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def load(path: str | os.PathLike[str]) -> Nonlinearities:
    """Read a plant file written by :func:`save` (or shipped: ``table3.json``).

    Parameters
    ----------
    path : str or path-like
        The plant file.

    Returns
    -------
    Nonlinearities
        The nonlinearities it holds.

    Raises
    ------
    InputFileError
        When the file is missing, is not a plant file, or names parameters this model does not have.
    """
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"{path}: no such plant file")
    try:
        data = json.loads(path.read_text())
        values = data["nonlinearities"]
        known = {f.name for f in fields(Nonlinearities)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise InputFileError(
                f"{path}: not a plant file of this shaketable: unknown parameter(s) {', '.join(unknown)} (the model "
                "changed: friction_smoothing, dead_zone and asymmetry became presliding, "
                "overlap_extend/overlap_retract "
                "and flow_asymmetry); run 'shaketable calibrate' again"
            )
        return Nonlinearities(**values)
    except InputFileError:
        raise
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputFileError(f"{path}: not a plant file ({exc})") from None


def table3_model() -> Nonlinearities:
    """The shipped calibration to Table 3 (``plant/table3.json``).

    Returns
    -------
    Nonlinearities
        The nonlinearities fitted to the paper's Table 3.
    """
    return load(TABLE3_FILE)
