"""``ls``: exact linear least squares, the reference optimum of eq. (11)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._base import Fit, Problem

# Above this condition number of the regressor the estimate is flagged: noise of
# 1e-3 of the signal becomes errors of order one.
CONDITION_LIMIT = 1e6


@dataclass(frozen=True)
class LeastSquares:
    """Minimise eq. (11) exactly with ``numpy.linalg.lstsq`` (SVD based)."""

    name: str = "ls"
    stochastic: bool = False

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        h = problem.design
        # Centre first when an offset is estimated: a large offset then costs no precision.
        mean = float(problem.signal.mean()) if problem.offset else 0.0
        solution, _, rank, singular = np.linalg.lstsq(h, problem.signal - mean, rcond=None)
        warnings = ()
        condition = singular[0] / singular[-1] if singular[-1] > 0 else np.inf
        if rank < h.shape[1] or condition > CONDITION_LIMIT:
            warnings = (
                f"the regressor is ill-conditioned (condition number {condition:.2g}, rank {rank} of {h.shape[1]}): "
                f"the record ({problem.cycles:.3g} periods) is too short to separate the harmonics reliably",
            )
        weights, offset, trend = problem.split(solution)
        return Fit(weights=weights, offset=offset + mean, trend=trend, warnings=warnings)
