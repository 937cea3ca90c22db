"""The one type every reader returns."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..records import segment
from ..units import canonical


@dataclass(frozen=True, eq=False)
class Channel:
    """One uniformly sampled signal read from a file (fields after the sdypy SEP-005 convention).

    Attributes
    ----------
    values : numpy.ndarray
        The samples (float64, finite), read-only.
    fs : float
        Sampling frequency [Hz].
    name : str
        Column or channel name.
    t0 : float
        Time of the first sample [s] as written in the file (0 if the file has none).
        Phases are always referred to the first sample, whatever ``t0`` is.
    source : str
        Where the channel came from (file path).
    unit_str : str
        Unit as the file gives it ("" when it gives none).
    quantity : str
        What was measured, when the file says ("" otherwise).
    warnings : tuple of shaketable.diagnostics.Diagnostic
        What reading found that may make an answer wrong (a truncated file, a time step that
        disagrees with the declared sampling, a unit assumed or converted).
    """

    values: np.ndarray
    fs: float
    name: str = ""
    t0: float = 0.0
    source: str = ""
    unit_str: str = ""
    quantity: str = ""
    warnings: tuple = ()

    def __post_init__(self) -> None:
        v = np.array(self.values, dtype=np.float64)
        v.setflags(write=False)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "warnings", tuple(self.warnings))

    @property
    def unit(self) -> str:
        """The unit of ``values`` (canonical for acceleration units, as the file writes it otherwise)."""
        return canonical(self.unit_str)

    def segment(self, start: float | None = None, end: float | None = None) -> Channel:
        """The samples from ``start`` to ``end`` seconds after the first one, as a channel.

        ``t0`` is moved to the segment's first sample; see :func:`shaketable.records.segment`.

        Parameters
        ----------
        start, end : float, optional
            Seconds after the first sample; default the record's ends.

        Returns
        -------
        Channel
            The segment (``self`` when both are None).
        """
        if start is None and end is None:
            return self
        values = segment(self.values, self.fs, start=start, end=end)
        first = 0 if start is None else int(round(float(start) * self.fs))
        return replace(self, values=values, t0=self.t0 + first / self.fs)

    @property
    def data(self) -> np.ndarray:
        """The samples (SEP-005 name for ``values``)."""
        return self.values

    @property
    def n_samples(self) -> int:
        return self.values.size

    @property
    def duration(self) -> float:
        return self.values.size / self.fs
