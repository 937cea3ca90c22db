"""Primitives the kernels share: the regressor row, Potter's update, the generator, the annealing schedule.

The regressor row of eq. (9), a dot product, Potter's square-root RLS update, the one random
generator (xoshiro256**), and the one annealing schedule (Metropolis test, step adaptation,
initial temperature, geometric cooling, stopping rule). Public within the package, so no
kernel imports another's privates. Decorated with ``_jit.njit``: compiled (and cached on disk)
when imported as usual, plain Python functions in the interpreted twin (``_jit.interpreted``),
so the annealing kernel's twin and ``optimize.anneal`` use this very source without numba.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit

_TWO_PI = 2.0 * math.pi
# The generator's uint64 constants, made once: numba takes a global as a compile-time constant, and
# the interpreted module does not build a numpy scalar (about 1 us) at every use.
_U5, _U7, _U9, _U11, _U17, _U45, _U64 = (np.uint64(k) for k in (5, 7, 9, 11, 17, 45, 64))
_TWO_TO_MINUS_53 = 1.0 / 9007199254740992.0

# What the stopping rule returns (``layout.Stop`` names them for Python).
RUNNING, CONVERGED, BUDGET_EXHAUSTED = 0, 1, 2


@njit(cache=True, inline="always")
def harmonic_row(k, ratio, nh, offset, h):
    """h(k) = [sin w k, cos w k, ..., sin N w k, cos N w k, (1)] with w k = 2 pi k f0 / fs."""
    cycles = k * ratio
    cycles -= math.floor(cycles)
    theta = _TWO_PI * cycles
    s1 = math.sin(theta)
    c1 = math.cos(theta)
    s = s1
    c = c1
    for n in range(nh):
        h[2 * n] = s
        h[2 * n + 1] = c
        s, c = s * c1 + c * s1, c * c1 - s * s1
    if offset:
        h[2 * nh] = 1.0


@njit(cache=True, inline="always")
def dot(a, b):
    v = 0.0
    for i in range(a.shape[0]):
        v += a[i] * b[i]
    return v


@njit(cache=True, inline="always")
def potter(S, h, lam, phi, sphi):
    """Potter's square-root update S <- (S - beta_p (S phi) phi') / sqrt(lam) for P = S S'.

    Leaves phi = S_old' h and sphi = S_old phi in the work arrays; returns
    (alpha, beta_p) with alpha = lam + phi'phi, beta_p = 1 / (alpha (1 + sqrt(lam / alpha))).
    """
    m = h.shape[0]
    for j in range(m):
        v = 0.0
        for q in range(m):
            v += S[q, j] * h[q]
        phi[j] = v
    alpha = lam + dot(phi, phi)
    for q in range(m):
        v = 0.0
        for j in range(m):
            v += S[q, j] * phi[j]
        sphi[q] = v
    beta_p = 1.0 / (alpha * (1.0 + math.sqrt(lam / alpha)))
    root_lam = math.sqrt(lam)
    for q in range(m):
        bq = beta_p * sphi[q]
        for j in range(m):
            S[q, j] = (S[q, j] - bq * phi[j]) / root_lam
    return alpha, beta_p


# --------------------------------------------------------------- the random generator

@njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << k) | (x >> (_U64 - k))


@njit(cache=True)
def rng_state(seed):
    """xoshiro256** state from a 64-bit seed via splitmix64 (Vigna's recommended seeding)."""
    state = np.empty(4, dtype=np.uint64)
    z = np.uint64(seed)
    for i in range(4):
        z = z + np.uint64(0x9E3779B97F4A7C15)
        y = z
        y = (y ^ (y >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        y = (y ^ (y >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        state[i] = y ^ (y >> np.uint64(31))
    return state


@njit(cache=True, inline="always")
def rng_uniform(state):
    """Next uniform double in [0, 1) from a xoshiro256** state (advanced in place)."""
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    result = _rotl(s1 * _U5, _U7) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _U45)
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
    return float(result >> _U11) * _TWO_TO_MINUS_53


# --------------------------------------------------------------- the annealing schedule

@njit(cache=True, inline="always")
def metropolis(df, temperature, state):
    """Metropolis criterion: accept a downhill move, an uphill one with probability exp(-df / T)."""
    if df <= 0.0:
        return True
    if temperature > 0.0 and df < 700.0 * temperature:
        return rng_uniform(state) < math.exp(-df / temperature)
    return False


@njit(cache=True, inline="always")
def adapt_step(step, rate, target, gain, step_max):
    """Grow a step when more than `target` of its moves were accepted, shrink it when fewer.

    After Corana et al. (1987); never beyond `step_max`.
    """
    step *= math.exp(gain * (rate - target))
    return step if step < step_max else step_max


@njit(cache=True, inline="always")
def initial_temperature(uphill, n_uphill, initial_acceptance, fallback):
    """The initial temperature: the mean uphill trial change is accepted with probability ``initial_acceptance``.

    T0 = (uphill / n_uphill) / -ln(initial_acceptance) (paper: "high enough to allow acceptance
    of any new state in the first step"); ``fallback`` when no trial move went uphill.
    """
    return (uphill / n_uphill) / -math.log(initial_acceptance) if n_uphill > 0 else fallback


@njit(cache=True, inline="always")
def cool(temperature, alpha):
    """Geometric cooling, T <- alpha T, after each temperature stage."""
    return temperature * alpha


@njit(cache=True, inline="always")
def stopping(converged, used, budget):
    """The stopping rule, after each stage.

    CONVERGED once the search's own tolerance is met, BUDGET_EXHAUSTED once ``used``
    evaluations reach ``budget``, else RUNNING.
    """
    if converged:
        return CONVERGED
    if used >= budget:
        return BUDGET_EXHAUSTED
    return RUNNING
