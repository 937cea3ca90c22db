"""``nlms``: normalised least mean squares."""

from __future__ import annotations

import numpy as np

from .. import _validate
from ..errors import InvalidParameterError
from ._base import Tracker


class NLMSTracker(Tracker):
    """x <- x + mu e h / (eps + h'h); stable for 0 < mu < 2.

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
    mu : float
        Step size in (0, 2).
    eps : float
        Regularisation of the normalisation, > 0.
    """

    name = "nlms"

    def __init__(self, *, fs: float, f0: float, harmonics: int = 6, offset: bool = True, mu: float = 0.5,
                 eps: float = 1e-6) -> None:
        super().__init__(fs=fs, f0=f0, harmonics=harmonics, offset=offset)
        mu = _validate.positive_float(mu, "mu")
        if not 0.0 < mu < 2.0:
            raise InvalidParameterError(f"mu={mu} is outside the stable range of NLMS; it must be in (0, 2)")
        self.mu = mu
        self.eps = _validate.positive_float(eps, "eps")
        self._settings = self._kernel_settings(mu=self.mu, eps=self.eps)

    def _run(self, block: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
        from .._kernels import trackers

        trackers.nlms(samples=block, k0=self._k, settings=self._settings, x=self._x, stats=self._stats,
                      history=history, errors=errors)
