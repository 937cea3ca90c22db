"""Variable projection over the fundamental frequency (numba, cached on disk).

For a candidate fundamental, the harmonic weights (and offset, trend) enter the
model linearly, so the best residual of eq. (11) at that frequency is

    r(f0) = a'a - b' G^-1 b,   G = H(f0)'H(f0),  b = H(f0)'a,

with the weights solved exactly. G comes from closed-form sums (Dirichlet
kernels), b from one pass over the samples, so one evaluation costs O(n N).
``anneal_frequency`` minimises r(f0) over an interval with the project's
annealing schedule (``primitives``: Metropolis test, initial temperature,
geometric cooling, adaptive step, stopping rule).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..harmonics import COLUMN_PHASORS, COS, SIN, column, product_to_sum
from .layout import FREQUENCY_SEARCH, FrequencyOutcome, Stop, record
from .primitives import RUNNING, adapt_step, cool, initial_temperature, metropolis, rng_state, rng_uniform, stopping

# Re-anchor the sample phasor exp(j theta k) with an exact sin/cos this often, so
# the recurrence's rounding never accumulates over long records.
_ANCHOR = 64


@njit(cache=True)
def _dirichlet(phi, n):
    """S = sum_{k=0}^{n-1} exp(j phi k) as (re, im), from the closed form."""
    half = 0.5 * phi
    s = math.sin(half)
    if abs(s) < 1e-300:
        return float(n), 0.0
    d = math.sin(n * half) / s
    centre = half * (n - 1)
    return d * math.cos(centre), d * math.sin(centre)


# The partial sums one block of samples contributes: b's real and imaginary parts, the trend's (4 N), then
# a'a, sum a, sum u, sum u^2, sum u a.
@njit(cache=True, nogil=True)
def _block_sums(a, theta, nh, trend, start, stop, out):
    """Add the sums of samples start..stop-1 into ``out`` (layout above).

    The phasor exp(j theta k) is re-anchored with an exact sin/cos at every multiple of _ANCHOR, so a block's
    sums do not depend on where it starts.
    """
    n = a.shape[0]
    step_re = math.cos(theta)
    step_im = math.sin(theta)
    zr = math.cos(theta * start)
    zi = math.sin(theta * start)
    scale = 2.0 / (n - 1) if n > 1 else 0.0
    o = 4 * nh
    for k in range(start, stop):
        if k % _ANCHOR == 0:
            zr = math.cos(theta * k)
            zi = math.sin(theta * k)
        ak = a[k]
        u = k * scale - 1.0
        pr = zr
        pi = zi
        for p in range(nh):
            out[p] += ak * pr
            out[nh + p] += ak * pi
            if trend:
                out[2 * nh + p] += u * pr
                out[3 * nh + p] += u * pi
            pr, pi = pr * zr - pi * zi, pr * zi + pi * zr
        out[o] += ak * ak
        out[o + 1] += ak
        out[o + 2] += u
        out[o + 3] += u * u
        out[o + 4] += u * ak
        zr, zi = zr * step_re - zi * step_im, zr * step_im + zi * step_re


# The Gram entry of two phasor columns, the one formula blocksums' Gram uses too (harmonics.product_to_sum), and
# the columns' layout and phasors from harmonics.py (numba freezes them as constants).
_product_to_sum = njit(cache=True, inline="always")(product_to_sum)
_column = njit(cache=True, inline="always")(column)
_SIN = SIN
_COS = COS
_PHASORS = COLUMN_PHASORS


@njit(cache=True, inline="always")
def _sum_at(sre, sim, j):
    """sum_k exp(j phi j k) for a signed multiple j of phi, from the tables of j >= 0 (conjugate below 0)."""
    return complex(sre[j], sim[j]) if j >= 0 else complex(sre[-j], -sim[-j])


@njit(cache=True)
def _assemble(sums, n, theta, nh, offset, trend):
    """G, b and c from the partial sums and the closed-form Gram sums (Dirichlet kernels).

    Each harmonic column is Re(w e^{j p phi}) with w from harmonics.COLUMN_PHASORS, so G's entries are
    harmonics.product_to_sum of the Dirichlet sums at p + q and p - q, and b's are Re(w D_p).
    """
    m = 2 * nh + offset + trend
    bre = sums[:nh]
    bim = sums[nh: 2 * nh]
    tre = sums[2 * nh: 3 * nh]
    tim = sums[3 * nh: 4 * nh]
    o4 = 4 * nh
    c, s_a, s_u, s_uu, s_ua = sums[o4], sums[o4 + 1], sums[o4 + 2], sums[o4 + 3], sums[o4 + 4]

    sre = np.empty(2 * nh + 1)
    sim = np.empty(2 * nh + 1)
    for j in range(2 * nh + 1):
        sre[j], sim[j] = _dirichlet(j * theta, n)

    G = np.empty((m, m))
    b = np.empty(m)
    for p in range(1, nh + 1):
        for i in (_SIN, _COS):
            row = _column(p, i)
            wp = _PHASORS[i]
            b[row] = (wp * complex(bre[p - 1], bim[p - 1])).real  # sum a Re(w e^{j p phi}) = Re(w sum a e^{j p phi})
            for q in range(p, nh + 1):
                for k in (_SIN, _COS):
                    col = _column(q, k)
                    if col < row:
                        continue
                    wq = _PHASORS[k]
                    G[row, col] = _product_to_sum(wp, wq, _sum_at(sre, sim, p + q), _sum_at(sre, sim, p - q))
                    G[col, row] = G[row, col]
            if offset:
                o = 2 * nh
                G[row, o] = G[o, row] = (wp * complex(sre[p], sim[p])).real
            if trend:
                r = 2 * nh + offset
                G[row, r] = G[r, row] = (wp * complex(tre[p - 1], tim[p - 1])).real
    if offset:
        o = 2 * nh
        G[o, o] = n
        b[o] = s_a
    if trend:
        r = 2 * nh + offset
        G[r, r] = s_uu
        b[r] = s_ua
        if offset:
            G[2 * nh, r] = G[r, 2 * nh] = s_u
    return G, b, c


@njit(cache=True)
def normal_equations(a, theta, harmonics, offset, trend):
    """G, b and c = a'a of the linear model at a fundamental of theta rad/sample.

    Columns: [sin theta k, cos theta k, ..., sin N theta k, cos N theta k], then a
    column of ones if ``offset``, then the centred ramp u_k in [-1, 1] if ``trend``.
    """
    sums = np.zeros(4 * harmonics + 5)
    _block_sums(a, theta, harmonics, trend, 0, a.shape[0], sums)
    return _assemble(sums, a.shape[0], theta, harmonics, offset, trend)


@njit(cache=True)
def _cholesky_solve(G, b):
    """Solve G x = b for symmetric positive definite G; returns (x, ok)."""
    m = b.shape[0]
    L = np.zeros((m, m))
    for j in range(m):
        s = G[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 1e-300:
            return b * 0.0, False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, m):
            s = G[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    y = np.empty(m)
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.empty(m)
    for i in range(m - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, m):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x, True


@njit(cache=True)
def projected_residual(a, fs, f0, harmonics, offset, trend):
    """r(f0) = min over the linear terms of sum_k e(k)^2 (eq. 11); +inf if G is singular."""
    G, b, c = normal_equations(a, 2.0 * math.pi * f0 / fs, harmonics, offset, trend)
    x, ok = _cholesky_solve(G, b)
    if not ok:
        return math.inf
    r = c
    for i in range(b.shape[0]):
        r -= b[i] * x[i]
    return r


def frequency_search(*, harmonics: int, offset: bool, trend: bool, lo: float, hi: float, alpha: float, moves: int,
                     initial_acceptance: float, target: float, gain: float, ftol: float,
                     max_evals: int) -> np.ndarray:
    """The :data:`layout.FREQUENCY_SEARCH` record of :func:`anneal_frequency`'s settings."""
    return record(FREQUENCY_SEARCH, harmonics=harmonics, offset=int(bool(offset)), trend=int(bool(trend)), lo=lo,
                  hi=hi, alpha=alpha, moves=moves, initial_acceptance=initial_acceptance, target=target, gain=gain,
                  ftol=ftol, max_evals=max_evals)


def anneal_frequency(*, a: np.ndarray, fs: float, start: float, seed: int, settings: np.ndarray) -> FrequencyOutcome:
    """Anneal f0 in [lo, hi] on the projected residual r(f0): the kernel's Python face.

    ``settings`` is a :func:`frequency_search` record. Stops once the step is below ``ftol`` [Hz]
    (``Stop.CONVERGED``) or after ``max_evals`` evaluations of r (``Stop.BUDGET_EXHAUSTED``).
    """
    best_f, best_r, evals, stages, stop = _anneal_frequency(a, float(fs), float(start), np.uint64(seed), settings)
    return FrequencyOutcome(f0=float(best_f), residual=float(best_r), evaluations=int(evals), stages=int(stages),
                            stop=Stop(int(stop)))


@njit(cache=True)
def _anneal_frequency(a, fs, f_start, seed, settings):
    """The kernel of :func:`anneal_frequency`; returns (best_f0, best_r, evaluations, stages, stop)."""
    s = settings[0]
    harmonics = int(s["harmonics"])
    offset = int(s["offset"])
    trend = int(s["trend"])
    lo = float(s["lo"])
    hi = float(s["hi"])
    alpha = float(s["alpha"])
    moves = int(s["moves"])
    target = float(s["target"])
    gain = float(s["gain"])
    ftol = float(s["ftol"])
    max_evals = int(s["max_evals"])
    state = rng_state(seed)
    width = hi - lo
    f = min(max(f_start, lo), hi)
    r = projected_residual(a, fs, f, harmonics, offset, trend)
    best_f = f
    best_r = r
    evals = 1
    step = 0.25 * width
    step_max = 0.5 * width

    # Initial temperature from trial moves over the interval (primitives.initial_temperature).
    uphill = 0.0
    n_uphill = 0
    for _ in range(moves):
        cand = lo + width * rng_uniform(state)
        rc = projected_residual(a, fs, cand, harmonics, offset, trend)
        evals += 1
        if rc < best_r:
            best_f = cand
            best_r = rc
        if rc > r and rc < math.inf:
            uphill += rc - r
            n_uphill += 1
    temperature = initial_temperature(uphill, n_uphill, float(s["initial_acceptance"]), 0.0)

    stages = 0
    stop = stopping(False, evals, max_evals)
    while stop == RUNNING:
        stages += 1
        accepted = 0
        for _ in range(moves):
            cand = f + step * (2.0 * rng_uniform(state) - 1.0)
            if cand < lo:  # reflect at the interval's ends
                cand = min(2.0 * lo - cand, hi)
            elif cand > hi:
                cand = max(2.0 * hi - cand, lo)
            rc = projected_residual(a, fs, cand, harmonics, offset, trend)
            evals += 1
            if metropolis(rc - r, temperature, state):
                f = cand
                r = rc
                accepted += 1
                if r < best_r:
                    best_f = f
                    best_r = r
        step = adapt_step(step, accepted / moves, target, gain, step_max)
        temperature = cool(temperature, alpha)
        stop = stopping(step < ftol, evals, max_evals)
    return best_f, best_r, evals, stages, stop
