"""``kalman``: a Kalman filter whose state is the weight vector, as a random walk."""

from __future__ import annotations

import numpy as np

from .. import _validate
from ..errors import InvalidParameterError
from ._base import Tracker


class KalmanTracker(Tracker):
    """x(k) = x(k-1) + w(k), a(k) = h(k)'x(k) + v(k); follows slowly drifting amplitudes.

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
    q : float
        Variance of each weight's random-walk step per sample, relative to ``r``.
    r : float
        Measurement-noise variance (signal units^2); only q / r and prior / r matter for
        the weights.
    prior : float
        Initial covariance P(0) = prior * I, in the units of ``r``.
    """

    name = "kalman"

    def __init__(self, *, fs: float, f0: float, harmonics: int = 6, offset: bool = True, q: float = 1e-6,
                 r: float = 1.0, prior: float = 1e6) -> None:
        super().__init__(fs=fs, f0=f0, harmonics=harmonics, offset=offset)
        self.r = _validate.positive_float(r, "r")
        self.q = _validate.positive_float(q, "q") if q != 0 else 0.0
        self.prior = _validate.positive_float(prior, "prior")
        if self.prior > 1e20:
            raise InvalidParameterError(f"prior={prior:g} is out of range; it must be in (0, 1e20]")
        self._P = np.eye(self.unknowns) * (self.prior * self.r)
        self._settings = self._kernel_settings(q=self.q * self.r, r=self.r)

    @property
    def covariance(self) -> np.ndarray:
        """P, the weights' error covariance (a copy)."""
        return self._P.copy()

    def _run(self, block: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
        from .._kernels import trackers

        trackers.kalman(samples=block, k0=self._k, settings=self._settings, x=self._x, P=self._P, stats=self._stats,
                        history=history, errors=errors)
