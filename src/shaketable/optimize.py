"""Simulated annealing for black-box objectives (calibration), with the project's annealing rules.

The same rules as the compiled annealers: an initial temperature at which the mean
uphill trial move is accepted with probability ``initial_acceptance``, Metropolis
acceptance, geometric cooling T <- alpha T after a fixed number of neighbour
solutions per temperature, and per-coordinate steps adapted towards an acceptance
rate. Coordinates are scaled to their bounds; moves are reflected at the bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _validate
from .errors import InvalidParameterError


@dataclass(frozen=True)
class AnnealResult:
    x: np.ndarray
    fun: float
    evaluations: int
    accepted: int
    history: np.ndarray  # best objective after each evaluation


def anneal(fun, x0, bounds, *, seed=None, evaluations=300, alpha=0.85, moves_per_temperature=None,
           initial_acceptance=0.8, target_acceptance=0.3, step_gain=1.0, initial_step=0.25,
           progress=None) -> AnnealResult:
    """Minimise ``fun(x)`` within ``bounds`` [(lo, hi), ...] by simulated annealing.

    ``initial_step`` is the first step size as a fraction of each coordinate's range
    (small values refine around ``x0``). ``progress(done, total, best)`` is called after
    every evaluation.
    """
    lo, hi = (np.asarray(v, dtype=np.float64) for v in zip(*bounds))
    if lo.shape != hi.shape or np.any(~(hi > lo)):
        raise InvalidParameterError(f"bounds {bounds!r} must be (low, high) pairs with high > low")
    x = np.clip(np.asarray(x0, dtype=np.float64), lo, hi)
    if x.shape != lo.shape:
        raise InvalidParameterError(f"x0 has {x.size} values for {lo.size} bounds")
    evaluations = _validate.integer(evaluations, "evaluations", minimum=2)
    rng = np.random.default_rng(_validate.seed_value(seed))
    m = x.size
    per_t = 2 * m if moves_per_temperature is None else _validate.integer(moves_per_temperature, "moves_per_temperature", minimum=1)
    span = hi - lo
    initial_step = _validate.positive_float(initial_step, "initial_step")
    step = np.full(m, min(initial_step, 0.5))  # in units of each coordinate's range
    done = 0
    history = []

    def evaluate(v):
        nonlocal done
        value = float(fun(v))
        done += 1
        best_so_far = min(value, history[-1]) if history else value
        history.append(best_so_far)
        if progress is not None:
            progress(done, evaluations, best_so_far)
        return value if math.isfinite(value) else math.inf

    def neighbour(v, j):
        out = v.copy()
        u = (v[j] - lo[j]) / span[j] + step[j] * (2.0 * rng.random() - 1.0)
        u = abs(u) if u < 0 else (2.0 - u if u > 1 else u)  # reflect at the bounds
        out[j] = lo[j] + span[j] * min(max(u, 0.0), 1.0)
        return out

    f = evaluate(x)
    best_x, best_f = x.copy(), f
    # Initial temperature from trial moves around x0.
    uphill = []
    for j in range(min(m, evaluations - done - 1)):
        trial = neighbour(x, j)
        g = evaluate(trial)
        if g < best_f:
            best_x, best_f = trial, g
        if math.isfinite(g) and g > f:
            uphill.append(g - f)
    temperature = (np.mean(uphill) / -math.log(initial_acceptance)) if uphill else max(abs(f), 1e-12)
    accepted = 0
    while done < evaluations:
        taken = np.zeros(m)
        tried = np.zeros(m)
        for t in range(per_t):
            if done >= evaluations:
                break
            j = t % m
            candidate = neighbour(x, j)
            g = evaluate(candidate)
            tried[j] += 1
            df = g - f
            if df <= 0 or (temperature > 0 and rng.random() < math.exp(-df / temperature)):
                x, f = candidate, g
                taken[j] += 1
                accepted += 1
                if f < best_f:
                    best_x, best_f = x.copy(), f
        rate = np.divide(taken, tried, out=np.full(m, target_acceptance), where=tried > 0)
        step = np.clip(step * np.exp(step_gain * (rate - target_acceptance)), 1e-4, 0.5)
        temperature *= alpha
    return AnnealResult(x=best_x, fun=best_f, evaluations=done, accepted=accepted, history=np.array(history))
