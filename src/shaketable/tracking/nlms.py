"""``nlms``: normalised least mean squares."""

from __future__ import annotations

from .. import _validate
from ..errors import InvalidParameterError
from ._base import Tracker


class NLMSTracker(Tracker):
    """x <- x + mu e h / (eps + h'h); stable for 0 < mu < 2.

    Parameters
    ----------
    mu : float
        Step size in (0, 2).
    eps : float
        Regularisation of the normalisation, > 0.
    """

    name = "nlms"

    def __init__(self, *, fs, f0, harmonics=6, offset=True, mu=0.5, eps=1e-6):
        super().__init__(fs=fs, f0=f0, harmonics=harmonics, offset=offset)
        mu = _validate.positive_float(mu, "mu")
        if not 0.0 < mu < 2.0:
            raise InvalidParameterError(f"mu={mu} is outside the stable range of NLMS; it must be in (0, 2)")
        self.mu = mu
        self.eps = _validate.positive_float(eps, "eps")
        self._settings = self._kernel_settings(mu=self.mu, eps=self.eps)

    def _run(self, block, history, errors):
        from .._kernels import trackers

        trackers.nlms(samples=block, k0=self._k, settings=self._settings, x=self._x, stats=self._stats,
                      history=history, errors=errors)
