"""Robust estimation for records with sensor glitches: M-estimators by iteratively reweighted least squares.

A spike of 20 x the fundamental in 1 % of the samples moves a least-squares fit by several percent:
every sample counts with the square of its residual. An M-estimator counts it with a bounded
influence ``psi(u)`` of its scaled residual ``u = r / s``:

* **Huber** (c = 1.345): ``psi(u) = u`` for ``|u| <= c``, ``c sign(u)`` beyond: 95 % efficient on
  Gaussian noise, but a spike still pulls with ``c s``.
* **Hampel** three-part (a, b, c = 2, 4, 8), as the authors' own follow-up (ADALINE-LMM, Appl. Sci. 2018,
  8(8), 1332) uses against impulse noise: linear to a, flat to b, falling to zero at c, so a sample beyond
  ``c s`` has no influence at all.

The scale ``s`` is the residuals' median absolute value / 0.6745 (a standard deviation on Gaussian
noise; about zero, the fit being the centre), re-taken at each iteration. Hampel's psi redescends, so it starts
from Huber's solution (itself started from the plain fit). The iteration stops when no weight moves the
solution by more than 1e-10 of its size, or after 100 iterations (then the result says so).

Its covariance is Huber's (1981, eq. 7.6.5): ``K^2 [sum psi^2 / (n - p)] / [mean psi']^2 s^2 (H'H)^-1``,
``K = 1 + (p / n) var(psi') / mean(psi')^2``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InvalidParameterError
from .harmonics import f0_derivative

if TYPE_CHECKING:
    from .estimators import Problem

__all__ = ["ESTIMATORS", "RobustFit", "irls", "robust_sigma"]

HUBER_C = 1.345
HAMPEL = (2.0, 4.0, 8.0)
MAX_ITERATIONS = 100
TOLERANCE = 1e-10
ESTIMATORS = ("huber", "hampel")
_MAD_TO_SIGMA = 1.0 / 0.6744897501960817


@dataclass(frozen=True, eq=False)
class RobustFit:
    """The solution over the design's columns, the final weights and scale, and what the iteration did.

    Attributes
    ----------
    solution : numpy.ndarray
        The M-estimate over the design's columns.
    weights : numpy.ndarray
        Each sample's final weight ``psi(u) / u`` (1 for a sample kept whole, 0 for one rejected).
    scale : float
        The final scale ``s`` (median |r| / 0.6745).
    iterations : int
        Iterations run (Huber's and Hampel's together).
    converged : bool
        Whether the iteration converged within its budget.
    covariance_scale : float
        Huber's covariance factor: it multiplies ``s^2 (H'H)^-1``.
    estimator : str
        ``"huber"`` or ``"hampel"``.
    """

    solution: np.ndarray
    weights: np.ndarray
    scale: float
    iterations: int
    converged: bool
    covariance_scale: float  # multiplies s^2 (H'H)^-1
    estimator: str

    def summary(self, start: str) -> dict[str, Any]:
        """What the M-estimator did, for the estimate's ``robust``.

        Parameters
        ----------
        start : str
            The estimator whose fit it started from.

        Returns
        -------
        dict
            Its name, the start, the scale and the samples down-weighted and rejected.
        """
        return {"estimator": self.estimator, "start": start, "scale": self.scale,
                "downweighted": int(np.count_nonzero(self.weights < 1.0)),
                "rejected": int(np.count_nonzero(self.weights == 0.0)),
                "iterations": self.iterations, "converged": self.converged,
                "tuning": {"c": HUBER_C} if self.estimator == "huber" else dict(zip("abc", HAMPEL))}


def check_estimator(name: object) -> str:
    """The name of an M-estimator shaketable has, refused otherwise.

    Parameters
    ----------
    name : object
        What ``robust=`` was given.

    Returns
    -------
    str
        ``name``, one of :data:`ESTIMATORS`.

    Raises
    ------
    InvalidParameterError
        If ``name`` is not one of them.
    """
    if name not in ESTIMATORS:
        raise InvalidParameterError(f"robust={name!r} is not an M-estimator shaketable has; choose one of "
                                    f"{', '.join(ESTIMATORS)} (or None for least squares)")
    return name


def _psi(u: np.ndarray, estimator: str) -> np.ndarray:
    if estimator == "huber":
        return np.clip(u, -HUBER_C, HUBER_C)
    a, b, c = HAMPEL
    x = np.abs(u)
    out = np.where(x <= a, x, np.where(x <= b, a, np.where(x <= c, a * (c - x) / (c - b), 0.0)))
    return np.sign(u) * out


def _psi_prime(u: np.ndarray, estimator: str) -> np.ndarray:
    x = np.abs(u)
    if estimator == "huber":
        return (x <= HUBER_C).astype(float)
    a, b, c = HAMPEL
    return np.where(x <= a, 1.0, np.where(x <= b, 0.0, np.where(x <= c, -a / (c - b), 0.0)))


def _weights(u: np.ndarray, estimator: str) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        w = _psi(u, estimator) / u
    return np.where(u == 0.0, 1.0, w)


def robust_sigma(residual: np.ndarray) -> float:
    """The residuals' standard deviation as outliers leave it.

    Median |r| / 0.6745, about zero, not about the
    residuals' median, since the fit is the centre (a record with an offset the model has no term for is then
    not "all outliers").

    Parameters
    ----------
    residual : numpy.ndarray
        The residuals.

    Returns
    -------
    float
        Their robust standard deviation.
    """
    return _median(np.abs(residual)) * _MAD_TO_SIGMA


def _median(x: np.ndarray) -> float:
    """``float(np.median(x))`` without numpy.ma's import.

    ``float(np.median(x))``, by numpy's own steps (the same partition, the mean of the same
    middle slice, NaN when the partition's last element is NaN) but for the masked-array test of its NaN
    check, whose first call imports numpy.ma: ~18 ms of a fresh process's small estimate (issue 16).
    """
    x = np.ravel(x)
    n = x.size
    if n == 0:
        return float(np.median(x))  # numpy's warning, and NaN
    k = n // 2
    part = np.partition(x, [k - 1, k, -1] if n % 2 == 0 else [k, -1])
    if np.isnan(part[-1]):
        return float(part[-1])
    return float(np.mean(part[k - 1: k + 1] if n % 2 == 0 else part[k: k + 1]))


def _scale(residual: np.ndarray, floor: float) -> float:
    return max(robust_sigma(residual), floor)


def _run(problem_at: Callable[[float], Problem], a: np.ndarray, f0: float, solution: np.ndarray, estimator: str,
         floor: float, *, fit_f0: bool) -> tuple[np.ndarray, float, np.ndarray, float, int, bool]:
    """IRLS from ``solution``.

    Each iteration the weights of the current residual, then weighted least squares
    (with ``fit_f0``, a weighted Gauss-Newton step in the linear terms and f0 together).
    """
    weights = np.ones(a.size)
    scale = floor
    prob = problem_at(f0)
    for iteration in range(1, MAX_ITERATIONS + 1):
        design = prob.design
        residual = a - design @ solution
        scale = _scale(residual, floor)
        weights = _weights(residual / scale, estimator)
        root = np.sqrt(weights)
        if fit_f0:
            design = np.column_stack([design, f0_derivative(design, solution[: 2 * prob.harmonics], prob.t)])
            target = residual + prob.design @ solution  # the Gauss-Newton step's right-hand side
        else:
            target = a
        full = design * root[:, None]
        norms = np.sqrt(np.einsum("ij,ij->j", full, full))
        norms[norms == 0] = 1.0
        new = np.linalg.lstsq(full / norms, target * root, rcond=None)[0] / norms
        step_f = 0.0
        if fit_f0:
            new, step_f = new[:-1], float(new[-1])
            f0 += step_f
            prob = problem_at(f0)
        moved = float(np.max(np.abs(new - solution)))
        solution = new
        if moved <= TOLERANCE * max(float(np.max(np.abs(solution))), floor) and abs(step_f) <= 1e-13 * f0:
            return solution, f0, weights, scale, iteration, True
    return solution, f0, weights, scale, MAX_ITERATIONS, False


def irls(problem_at: Callable[[float], Problem], a: np.ndarray, f0: float, start: np.ndarray, estimator: str, *,
            fit_f0: bool = True) -> tuple[RobustFit, float]:
    """The M-estimate from ``start`` (Hampel after Huber).

    Of the linear terms at ``f0``, or with ``fit_f0`` of them
    and f0 together; ``problem_at(f)`` gives the problem (its design) at frequency f. Returns the fit at the final
    f0, and that f0.

    Parameters
    ----------
    problem_at : callable
        ``problem_at(f)``: the problem at frequency ``f`` [Hz].
    a : numpy.ndarray
        The record.
    f0 : float
        The frequency [Hz] the iteration starts at (and stays at without ``fit_f0``).
    start : numpy.ndarray
        The starting solution over the design's columns.
    estimator : str
        ``"huber"`` or ``"hampel"``.
    fit_f0 : bool, optional
        Fit f0 with the linear terms.

    Returns
    -------
    fit : RobustFit
        The fit at the final f0.
    f0 : float
        That f0 [Hz].

    Raises
    ------
    InvalidParameterError
        If ``estimator`` is not an M-estimator, or the record has fewer than twice as many samples as unknowns.
    """
    estimator = check_estimator(estimator)
    n, p = a.size, problem_at(f0).unknowns + int(fit_f0)
    if n < 2 * p:
        raise InvalidParameterError(f"robust= needs at least twice as many samples as unknowns ({2 * p}); the record "
                                    f"has {n}: its median residual would not measure the noise")
    # a noiseless record's scale: its residuals are rounding
    floor = max(float(np.sqrt(np.mean(a * a))), 1e-300) * 1e-13
    solution, f0, weights, scale, iterations, converged = _run(problem_at, a, f0, np.asarray(start, float), "huber",
                                                               floor, fit_f0=fit_f0)
    if estimator == "hampel":
        solution, f0, weights, scale, more, converged = _run(problem_at, a, f0, solution, "hampel", floor,
                                                             fit_f0=fit_f0)
        iterations += more
    fit = _finish(problem_at(f0).design, a, solution, weights, scale, iterations, converged, estimator)
    return fit, f0


def _finish(design: np.ndarray, a: np.ndarray, solution: np.ndarray, weights: np.ndarray, scale: float,
            iterations: int, converged: bool, estimator: str) -> RobustFit:
    """The fit with Huber's covariance factor."""
    u = (a - design @ solution) / scale
    n, p = design.shape
    psi, dpsi = _psi(u, estimator), _psi_prime(u, estimator)
    mean_d = float(dpsi.mean())
    if not mean_d > 0:  # every sample beyond the redescending part: nothing to scale by
        covariance_scale = math.inf
    else:
        k = 1.0 + (p / n) * float(dpsi.var()) / mean_d**2
        covariance_scale = k * k * float(psi @ psi) / max(n - p, 1) / mean_d**2
    return RobustFit(solution=solution, weights=weights, scale=scale, iterations=iterations, converged=converged,
                     covariance_scale=covariance_scale, estimator=estimator)
