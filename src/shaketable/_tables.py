"""Result tables.

Result tables: harmonic columns shared by the point-by-point analyses (sweep points, dwells), the harmonic
table of one estimate (``estimate --table``, the report), numbers to significant digits, and table files.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import InvalidParameterError
from .units import label

if TYPE_CHECKING:
    import os

    import pandas as pd

    from .harmonics import HarmonicEstimate

SUFFIXES = (".csv", ".parquet")
DIGITS = 5  # significant digits of the numbers a report shows (files keep every digit)


def significant(value: float | None, digits: int = DIGITS) -> str:
    """``value`` to ``digits`` significant digits.

    Positional from 1e-5 up to ``10**digits`` (``4.0002``,
    ``0.000040123``, ``22.219``), scientific outside (``4.0123e-06``); ``"n/a"`` for NaN or None, ``"inf"``
    and ``"-inf"``. Trailing zeros are kept: they are significant digits too (``4.0000``).
    """
    if value is None:
        return "n/a"
    v = float(value)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == 0.0:
        return "0"
    mantissa, exponent = f"{abs(v):.{digits - 1}e}".split("e")  # rounded once, here: 9.99996 -> 1.0000e+01
    e = int(exponent)
    if not -5 <= e < digits:
        return f"{v:.{digits - 1}e}"
    figures = mantissa.replace(".", "")
    if e < 0:
        text = "0." + "0" * (-e - 1) + figures
    else:
        text = figures[: e + 1] + ("." + figures[e + 1:] if e + 1 < digits else "")
    return ("-" if v < 0 else "") + text


def harmonic_table(est: HarmonicEstimate) -> pd.DataFrame:
    """One row per harmonic of an estimate, the headers bearing their units.

    One row per harmonic of a :class:`~shaketable.harmonics.HarmonicEstimate`, the headers bearing their units:
    ``order, frequency [Hz], amplitude [UNIT], amplitude_u [UNIT], percent_of_a1 [%], dbc [dB], phase [deg],
    phase_u [deg], relative_phase [deg]`` (``_u``: standard uncertainties, k = 1; NaN when not computed).

    ``percent_of_a1`` is 100 A_n / A_1 and ``dbc`` 20 log10(A_n / A_1) (NaN when the fundamental is missing);
    ``relative_phase`` is phi_n - n phi_1 (:attr:`~shaketable.harmonics.HarmonicEstimate.relative_phases`).
    A pandas DataFrame; ``attrs`` holds f0 [Hz], the unit, THD_F, THD_R and the distortion (fractions).
    """
    import pandas as pd

    a = est.amplitudes
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.full(a.shape, math.nan) if est.fundamental_missing else a / a[0]
    nan = np.full(a.shape, math.nan)
    frame = pd.DataFrame({
        "order": est.orders,
        "frequency [Hz]": est.frequencies,
        "amplitude" + label(est.unit): a,
        "amplitude_u" + label(est.unit): nan if est.amplitude_u is None else est.amplitude_u,
        "percent_of_a1 [%]": 100.0 * ratio,
        "dbc [dB]": est.amplitudes_dbc,
        "phase [deg]": np.degrees(est.phases),
        "phase_u [deg]": nan if est.phase_u is None else np.degrees(est.phase_u),
        "relative_phase [deg]": np.degrees(est.relative_phases),
    })
    frame.attrs.update({"f0": est.f0, "unit": est.unit, "thd": est.thd, "thd_r": est.thd_r,
                        "distortion": est.distortion})
    return frame


def harmonic_columns(amplitudes: Iterable[float], phases: Iterable[float]) -> dict[str, float]:
    """``{"A1": .., "AN": .., "phi1": .., "phiN": ..}`` of one row."""
    row = {f"A{n + 1}": float(a) for n, a in enumerate(amplitudes)}
    row.update({f"phi{n + 1}": float(p) for n, p in enumerate(phases)})
    return row


def check_table_path(path: str | os.PathLike[str]) -> Path:
    """The path of a table to write, refused unless it ends in .csv or .parquet."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise InvalidParameterError(f"output {path}: give a .csv or .parquet file name")
    return path


def write_table(frame: pd.DataFrame, path: str | os.PathLike[str]) -> None:
    """A pandas DataFrame as CSV or Parquet, by the file's suffix."""
    path = check_table_path(path)
    if path.suffix.lower() == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_csv(path, index=False)
