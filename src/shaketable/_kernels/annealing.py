"""Simulated-annealing kernels (numba, cached on disk).

Imported only when annealing is first needed, so ``import shaketable`` and the
CLI's ``--help`` never load numba or compile anything. The schedule (Metropolis
test, step adaptation, initial temperature, cooling, stopping rule) and the
generator are ``primitives.py``'s, shared by every annealer in the project: the
weight annealer here, the frequency annealer in ``projection.py``, the online
annealers in ``trackers.py`` and ``optimize.anneal``. The module also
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
from .layout import AnnealOutcome, Stop
from .primitives import RUNNING, adapt_step, cool, initial_temperature, metropolis, rng_state, rng_uniform, stopping

_EPS = 2.220446049250313e-16


@njit(cache=True)
def _refresh_gradient(G, x, g):
    """G = G x, recomputed exactly (removes the drift of incremental updates)."""
    m = x.shape[0]
    for i in range(m):
        v = 0.0
        for j in range(m):
            v += G[i, j] * x[j]
        g[i] = v


def anneal(*, gram: np.ndarray, b: np.ndarray, c: float, x0: np.ndarray, seed: int, settings: np.ndarray,
           trace: np.ndarray) -> AnnealOutcome:
    """Simulated annealing on f(x) = c - 2 b'x + x'Gx (eq. 11 as a quadratic form): the kernel's Python face.

    ``settings`` is a :data:`layout.ANNEALING` record; ``trace`` (shape (K, 2)) receives (coordinate, step)
    of the first K accepted moves.
    """
    x, stages, moves, accepted, t0, first, stop, n_trace = _anneal(gram, b, c, x0, np.uint64(seed), settings, trace)
    # (x, stages, moves, accepted, initial_temperature, first_acceptance, stop, n_trace), by position once, here
    return AnnealOutcome(x, stages, moves, accepted, t0, first, _STOPS[stop], n_trace)


_STOPS = tuple(Stop)  # by value: Stop(k) is _STOPS[k], without the enum's lookup


@njit(cache=True)
def _anneal(G, b, c, x0, seed, settings, trace):
    """The kernel of :func:`anneal`: its settings read from the record, the run on scalars.

    Reading the fields in the function that holds the loops made the trackers' kernels slower.
    """
    s = settings[0]
    return _anneal_run(G, b, c, x0, seed, s["alpha"], s["sweeps"], s["initial_acceptance"], s["target"], s["gain"],
                       s["xtol"], s["max_moves"], trace)


@njit(cache=True)
def _anneal_run(G, b, c, x0, seed, alpha, sweeps, initial_acceptance, target, gain, xtol, max_moves, trace):
    """Returns ``(x, stages, moves, accepted, t0, first_acceptance, stop, n_trace)``."""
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

    # Initial temperature from trial moves around x0 (primitives.initial_temperature).
    uphill = 0.0
    n_uphill = 0
    for k in range(8 * m):
        i = k % m
        d = step[i] * (2.0 * rng_uniform(state) - 1.0)
        df = d * (2.0 * (g[i] - b[i]) + G[i, i] * d)
        if df > 0.0:
            uphill += df
            n_uphill += 1
    temperature = initial_temperature(uphill, n_uphill, initial_acceptance, 1.0)
    t0 = temperature

    accepted_here = np.zeros(m, dtype=np.int64)
    moves = 0
    accepted = 0
    n_trace = 0
    stages = 0
    first_acceptance = 0.0
    stop = RUNNING
    while stop == RUNNING:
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
        temperature = cool(temperature, alpha)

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
        stop = stopping(converged, moves, max_moves)
    return x, stages, moves, accepted, t0, first_acceptance, stop, n_trace
