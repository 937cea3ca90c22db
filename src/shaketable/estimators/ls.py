"""``ls``: exact linear least squares, the reference optimum of eq. (11)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..diagnostics import Diagnostic, WarningCode
from ._base import Fit, Problem

# Above this condition number of the regressor the estimate is flagged: noise of
# 1e-3 of the signal becomes errors of order one.
CONDITION_LIMIT = 1e6


@dataclass(frozen=True)
class LeastSquares:
    """Minimise eq. (11) exactly with ``numpy.linalg.lstsq`` (SVD based).

    Attributes
    ----------
    name : str
        ``"ls"``.
    stochastic : bool
        False.
    """

    name: str = "ls"
    stochastic: bool = False

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        """Estimate the weights (and offset, trend) of ``problem``.

        Parameters
        ----------
        problem : Problem
            The validated record and model.
        seed : int or None, optional
            Unused (a deterministic estimator).

        Returns
        -------
        Fit
            The solution and notes on it.
        """
        # Centre first when an offset is estimated: a large offset then costs no precision.
        mean = problem.signal_mean if problem.offset else 0.0
        if problem.large:
            return self._normal_equations(problem, mean)
        h = problem.design
        solution, _, rank, singular = np.linalg.lstsq(h, problem.signal - mean, rcond=None)
        warnings: tuple[Diagnostic, ...] = ()
        condition = singular[0] / singular[-1] if singular[-1] > 0 else np.inf
        if rank < h.shape[1] or condition > CONDITION_LIMIT:
            warnings = (Diagnostic(
                WarningCode.ILL_CONDITIONED,
                f"the regressor is ill-conditioned (condition number {condition:.2g}, rank {rank} of {h.shape[1]}): "
                f"the record ({problem.cycles:.3g} periods) is too short to separate the harmonics reliably"),
            )
        weights, offset, trend = problem.split(solution)
        return Fit(weights=weights, offset=offset + mean, trend=trend, warnings=warnings)

    @staticmethod
    def _normal_equations(problem: Problem, mean: float) -> Fit:
        """A record too long for the whole regressor: the normal equations, built in chunks.

        Squaring the condition number costs nothing here: a record this long holds many
        periods and its regressor is nearly orthogonal (condition number near sqrt(2)).
        """
        gram, b, _ = problem.centred(mean)
        eigen = np.linalg.eigvalsh(gram)
        condition = math.sqrt(eigen[-1] / eigen[0]) if eigen[0] > 0 else math.inf
        warnings: tuple[Diagnostic, ...] = ()
        if condition > CONDITION_LIMIT:
            warnings = (Diagnostic(WarningCode.ILL_CONDITIONED,
                                   f"the regressor is ill-conditioned (condition number {condition:.2g})"),)
        solution = np.linalg.solve(gram, b)
        weights, offset, trend = problem.split(solution)
        return Fit(weights=weights, offset=offset + mean, trend=trend, warnings=warnings)
