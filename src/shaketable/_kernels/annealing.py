"""Simulated-annealing kernels (numba, cached on disk).

Imported only when annealing is first needed, so ``import shaketable`` and the
CLI's ``--help`` never load numba or compile anything. The Metropolis test and
the step adaptation are shared by every annealer in the project: the weight
annealer here and the frequency annealer in ``projection.py``. The module also
runs interpreted (``_jit.interpreted``), the same functions without numba: a
fresh process that anneals one small problem does not load numba at all
(``estimators/sa.py``), and gets the same bits.

The weight annealer's objective is eq. (11) written as a quadratic form,

    f(x) = c - 2 b'x + x'G x,   G = H'H,  b = H'a,  c = a'a,

so a move of coordinate i by d changes it by  df = d (2 (g_i - b_i) + G_ii d)
with g = G x kept up to date: O(1) to evaluate a neighbour, O(m) to accept one.
The annealing never solves, factors or inverts G; x changes only through
accepted moves.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit

_EPS = 2.220446049250313e-16
# The generator's uint64 constants, made once: numba takes a global as a compile-time constant, and
# the interpreted module does not build a numpy scalar (about 1 us) at every use.
_U5, _U7, _U9, _U11, _U17, _U45, _U64 = (np.uint64(k) for k in (5, 7, 9, 11, 17, 45, 64))
_TWO_TO_MINUS_53 = 1.0 / 9007199254740992.0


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
    """Grow a step when more than `target` of its moves were accepted, shrink it when fewer
    (after Corana et al. 1987), never beyond `step_max`."""
    step *= math.exp(gain * (rate - target))
    return step if step < step_max else step_max


@njit(cache=True)
def _refresh_gradient(G, x, g):
    """g = G x, recomputed exactly (removes the drift of incremental updates)."""
    m = x.shape[0]
    for i in range(m):
        v = 0.0
        for j in range(m):
            v += G[i, j] * x[j]
        g[i] = v


@njit(cache=True)
def anneal(G, b, c, x0, seed, alpha, sweeps, initial_acceptance, target, gain, xtol, max_moves, trace):
    """Simulated annealing on f(x) = c - 2 b'x + x'Gx (eq. 11 as a quadratic form).

    Returns ``(x, stages, moves, accepted, t0, first_acceptance, converged, n_trace)``.
    ``trace`` (shape (K, 2)) receives (coordinate, step) of the first K accepted moves.
    """
    m = b.shape[0]
    state = rng_state(seed)
    x = x0.copy()
    g = np.empty(m)
    _refresh_gradient(G, x, g)

    # Step sizes start at the scale of the weights, |x_i| ~ sqrt(c / G_ii), and may
    # grow to four times that while the chain is hot.
    energy = c
    for i in range(m):
        energy = max(energy, G[i, i] * x[i] * x[i])
    step = np.empty(m)
    step_max = np.empty(m)
    weight_scale = 0.0
    for i in range(m):
        gii = G[i, i] if G[i, i] > 0.0 else 1.0
        step[i] = math.sqrt(energy / gii) if energy > 0.0 else 1.0 / math.sqrt(gii)
        step_max[i] = 4.0 * step[i]
        weight_scale = max(weight_scale, step[i])

    # Initial temperature: the mean uphill change of trial moves from x0 is accepted
    # with probability `initial_acceptance` (paper: "high enough to allow acceptance
    # of any new state in the first step").
    uphill = 0.0
    n_uphill = 0
    for k in range(8 * m):
        i = k % m
        d = step[i] * (2.0 * rng_uniform(state) - 1.0)
        df = d * (2.0 * (g[i] - b[i]) + G[i, i] * d)
        if df > 0.0:
            uphill += df
            n_uphill += 1
    temperature = (uphill / n_uphill) / -math.log(initial_acceptance) if n_uphill > 0 else 1.0
    t0 = temperature

    accepted_here = np.zeros(m, dtype=np.int64)
    moves = 0
    accepted = 0
    n_trace = 0
    stages = 0
    first_acceptance = 0.0
    converged = False
    while moves < max_moves:
        stages += 1
        accepted_here[:] = 0
        # A fixed number of neighbour solutions per temperature: `sweeps` passes over
        # the coordinates, each proposing a uniform step in [-step_i, step_i].
        for _ in range(sweeps):
            for i in range(m):
                d = step[i] * (2.0 * rng_uniform(state) - 1.0)
                df = d * (2.0 * (g[i] - b[i]) + G[i, i] * d)
                moves += 1
                if metropolis(df, temperature, state):
                    x[i] += d
                    for j in range(m):
                        g[j] += d * G[j, i]
                    accepted_here[i] += 1
                    accepted += 1
                    if n_trace < trace.shape[0]:
                        trace[n_trace, 0] = i
                        trace[n_trace, 1] = d
                        n_trace += 1
        if stages == 1:
            first_acceptance = accepted_here.sum() / (sweeps * m)
        # Adaptive step per coordinate, towards an acceptance rate of `target`.
        x_max = 0.0
        for i in range(m):
            step[i] = adapt_step(step[i], accepted_here[i] / sweeps, target, gain, step_max[i])
            x_max = max(x_max, abs(x[i]))
        _refresh_gradient(G, x, g)
        temperature *= alpha  # geometric cooling, T <- alpha T

        # Converged when every step and every coordinate's distance to its own
        # minimum, |g_i - b_i| / G_ii, are below xtol of the weights' size (floored at
        # 1e-6 of the signal's weight scale), allowing for the rounding of g.
        scale = max(x_max, 1e-6 * weight_scale)
        converged = True
        for i in range(m):
            rounding = 4.0 * _EPS * (abs(b[i]) + abs(g[i]) + G[i, i] * x_max) * m
            if step[i] > xtol * scale or abs(g[i] - b[i]) > xtol * scale * G[i, i] + rounding:
                converged = False
                break
        if converged:
            break
    return x, stages, moves, accepted, t0, first_acceptance, converged, n_trace
