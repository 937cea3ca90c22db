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
    forgetting : float
        Forgetting factor in (0, 1]; 1 is growing-window least squares.
    prior : float
        Initial covariance P(0) = prior * I (dimensionless; large means a weak prior).
    """

    name = "rls"

    def __init__(self, *, fs, f0, harmonics=6, offset=True, forgetting=0.999, prior=1e14):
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
        return self.forgetting

    def _run(self, block, history, errors):
        from .._kernels import trackers

        trackers.rls(samples=block, k0=self._k, settings=self._settings, x=self._x, S=self._S, stats=self._stats,
                     history=history, errors=errors)
