"""``rls``: recursive least squares with a forgetting factor (Potter square-root form)."""

from __future__ import annotations

import math

import numpy as np

from .. import _validate
from ..errors import InvalidParameterError
from ._base import Tracker, forgetting_factor


class RLSTracker(Tracker):
    """Minimises sum_i forgetting^(k-i) e_i^2 + forgetting^k x'x / prior exactly at every sample.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    f0 : float
        The fundamental [Hz] (known).
    harmonics : int
        Harmonics tracked, N (all below Nyquist).
    offset : bool
        Whether an offset is tracked too (the last weight).
    forgetting : float
        Forgetting factor in (0, 1]; 1 is growing-window least squares.
    prior : float
        Initial covariance P(0) = prior * I (dimensionless; large means a weak prior).
    """

    name = "rls"

    def __init__(self, *, fs: float, f0: float, harmonics: int = 6, offset: bool = True, forgetting: float = 0.999,
                 prior: float = 1e14) -> None:
        super().__init__(fs=fs, f0=f0, harmonics=harmonics, offset=offset)
        self.forgetting = forgetting_factor(forgetting)
        self.prior = _validate.positive_float(prior, "prior")
        if self.prior > 1e20:
            raise InvalidParameterError(f"prior={prior:g} is out of range; it must be in (0, 1e20]")
        self._S = np.eye(self.unknowns) * math.sqrt(self.prior)  # P = S S'
        self._settings = self._kernel_settings(forgetting=self.forgetting)

    @property
    def covariance(self) -> np.ndarray:
        """P = S S' (symmetric positive semi-definite by construction)."""
        return self._S @ self._S.T

    @property
    def statistics_memory(self) -> float:
        """Factor of the running RMS values: the forgetting factor."""
        return self.forgetting

    def _run(self, block: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
        from .._kernels import trackers

        trackers.rls(samples=block, k0=self._k, settings=self._settings, x=self._x, S=self._S, stats=self._stats,
                     history=history, errors=errors)
