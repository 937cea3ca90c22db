"""Simulated annealing for black-box objectives (calibration), with the project's annealing schedule.

The same schedule and generator as the compiled annealers (``_kernels/primitives.py``, run
interpreted here: an objective evaluation costs far more than a move): an initial temperature
at which the mean uphill trial move is accepted with probability ``initial_acceptance``,
Metropolis acceptance, geometric cooling T <- alpha T after a fixed number of neighbour
solutions per temperature, per-coordinate steps adapted towards an acceptance rate, and the
stopping rule (here the budget of evaluations), drawing from the kernels' xoshiro256**
generator. Coordinates are scaled to their bounds; moves are reflected at the bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from . import _validate
from ._kernels import _jit
from .errors import InvalidParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

_PRIMITIVES = "shaketable._kernels.primitives"
# Steps in units of each coordinate's range stay within these.
_STEP_MIN, _STEP_MAX = 1e-4, 0.5


@dataclass(frozen=True)
class AnnealResult:
    """The outcome of :func:`anneal`.

    Attributes
    ----------
    x : numpy.ndarray
        The best point found.
    fun : float
        The objective there.
    evaluations : int
        Evaluations of the objective.
    accepted : int
        Accepted moves.
    history : numpy.ndarray
        The best objective after each evaluation.
    """

    x: np.ndarray
    fun: float
    evaluations: int
    accepted: int
    history: np.ndarray  # best objective after each evaluation


def anneal(fun: Callable[[NDArray[np.float64]], float], x0: ArrayLike, bounds: Sequence[tuple[float, float]], *,
           seed: int | np.random.Generator | None = None, evaluations: int = 300, alpha: float = 0.85,
           moves_per_temperature: int | None = None, initial_acceptance: float = 0.8, target_acceptance: float = 0.3,
           step_gain: float = 1.0, initial_step: float = 0.25,
           progress: Callable[[int, int, float], None] | None = None) -> AnnealResult:
    """Minimise ``fun(x)`` within ``bounds`` [(lo, hi), ...] by simulated annealing.

    Parameters
    ----------
    fun : callable
        The objective, ``fun(x) -> float``; a non-finite value counts as +inf.
    x0 : array_like
        The starting point (clipped to the bounds).
    bounds : sequence of (float, float)
        (low, high) for each coordinate, high > low.
    seed : None, int or numpy.random.Generator
        The same seed gives the same result, to the bit.
    evaluations : int
        Budget of evaluations of ``fun`` (at least 2).
    alpha : float
        Cooling factor, T <- alpha T after each temperature stage.
    moves_per_temperature : int, optional
        Neighbour solutions per temperature; default two per coordinate.
    initial_acceptance : float
        Probability with which the mean uphill trial move around ``x0`` is accepted at T0.
    target_acceptance : float
        Acceptance rate the per-coordinate steps steer towards.
    step_gain : float
        Gain of the step adaptation.
    initial_step : float
        The first step size as a fraction of each coordinate's range (small values refine around ``x0``).
    progress : callable, optional
        ``progress(done, total, best)``, called after every evaluation.

    Returns
    -------
    AnnealResult
        The best point, its objective, the counts and the history of the best objective.

    Raises
    ------
    InvalidParameterError
        For bounds that are not (low, high) pairs, an ``x0`` of another size, or a bad budget or step.
    """
    lo, hi = (np.asarray(v, dtype=np.float64) for v in zip(*bounds))
    if lo.shape != hi.shape or np.any(~(hi > lo)):
        raise InvalidParameterError(f"bounds {bounds!r} must be (low, high) pairs with high > low")
    x = np.clip(np.asarray(x0, dtype=np.float64), lo, hi)
    if x.shape != lo.shape:
        raise InvalidParameterError(f"x0 has {x.size} values for {lo.size} bounds")
    evaluations = _validate.integer(evaluations, "evaluations", minimum=2)
    schedule = _jit.interpreted(_PRIMITIVES)
    with np.errstate(over="ignore"):  # the generator's uint64 arithmetic wraps, as compiled
        state = schedule.rng_state(np.uint64(_validate.seed_value(seed)))
    m = x.size
    per_t = 2 * m if moves_per_temperature is None else _validate.integer(
        moves_per_temperature, "moves_per_temperature", minimum=1)
    span = hi - lo
    initial_step = _validate.positive_float(initial_step, "initial_step")
    step = [min(initial_step, _STEP_MAX)] * m  # in units of each coordinate's range
    done = 0
    history: list[float] = []

    def evaluate(v: NDArray[np.float64]) -> float:
        nonlocal done
        value = float(fun(v))
        done += 1
        best_so_far = min(value, history[-1]) if history else value
        history.append(best_so_far)
        if progress is not None:
            progress(done, evaluations, best_so_far)
        return value if math.isfinite(value) else math.inf

    def uniform() -> float:
        with np.errstate(over="ignore"):
            return float(schedule.rng_uniform(state))

    def neighbour(v: NDArray[np.float64], j: int) -> NDArray[np.float64]:
        out = v.copy()
        u = (v[j] - lo[j]) / span[j] + step[j] * (2.0 * uniform() - 1.0)
        u = abs(u) if u < 0 else (2.0 - u if u > 1 else u)  # reflect at the bounds
        out[j] = lo[j] + span[j] * min(max(u, 0.0), 1.0)
        return out

    f = evaluate(x)
    best_x, best_f = x.copy(), f
    # Initial temperature from trial moves around x0.
    uphill, n_uphill = 0.0, 0
    for j in range(min(m, evaluations - done - 1)):
        trial = neighbour(x, j)
        g = evaluate(trial)
        if g < best_f:
            best_x, best_f = trial, g
        if math.isfinite(g) and g > f:
            uphill += g - f
            n_uphill += 1
    temperature = schedule.initial_temperature(uphill, n_uphill, initial_acceptance, max(abs(f), 1e-12))
    accepted = 0
    stop = schedule.RUNNING
    while stop == schedule.RUNNING:
        taken = [0] * m
        tried = [0] * m
        for t in range(per_t):
            if done >= evaluations:
                break
            j = t % m
            candidate = neighbour(x, j)
            g = evaluate(candidate)
            tried[j] += 1
            with np.errstate(over="ignore"):
                move = schedule.metropolis(g - f, temperature, state)
            if move:
                x, f = candidate, g
                taken[j] += 1
                accepted += 1
                if f < best_f:
                    best_x, best_f = x.copy(), f
        for j in range(m):
            rate = taken[j] / tried[j] if tried[j] else target_acceptance
            step[j] = max(schedule.adapt_step(step[j], rate, target_acceptance, step_gain, _STEP_MAX), _STEP_MIN)
        temperature = schedule.cool(temperature, alpha)
        stop = schedule.stopping(False, done, evaluations)
    return AnnealResult(x=best_x, fun=best_f, evaluations=done, accepted=accepted, history=np.array(history))
