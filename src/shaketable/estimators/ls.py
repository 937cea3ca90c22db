"""``ls``: exact linear least squares, the reference optimum of eq. (11)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._base import Fit, Problem


@dataclass(frozen=True)
class LeastSquares:
    """Minimise eq. (11) exactly with ``numpy.linalg.lstsq`` (SVD based)."""

    name: str = "ls"
    stochastic: bool = False

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        h = problem.design
        solution, _, rank, _ = np.linalg.lstsq(h, problem.signal, rcond=None)
        warnings = ()
        if rank < h.shape[1]:
            warnings = (
                f"the regressor has rank {rank} < {h.shape[1]} unknowns: the record "
                f"({problem.cycles:.3g} periods) is too short to separate the harmonics",
            )
        weights, offset, trend = problem.split(solution)
        return Fit(weights=weights, offset=offset, trend=trend, warnings=warnings)
