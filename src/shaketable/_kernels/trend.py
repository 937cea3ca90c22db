"""THD over time: the windows of a long record fitted one by one (numba, cached on disk, GIL released).

Each window fits ``c + sum_n a_n sin(n w t) + b_n cos(n w t)`` with ``t`` from the window's centre, and
f0 with them by Gauss-Newton (the column ``d/df0``), starting from the previous window's f0: a fundamental
that drifts is followed. Every iteration is one pass over the window that accumulates the normal
equations; the harmonics come from the fundamental's sine and cosine by the angle-addition recurrence
(each order adds about one rounding error). Gauss-Newton starts from the neighbouring window's f0 and
coefficients and stops when the f0 step is below 1e-10 of f0 (typically two passes); the residual's sum of
squares comes from the normal equations (x'x - sol' H'x: its rounding, ~1e-16 of x'x, is far below any
recorded noise).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# Gauss-Newton stops when the f0 step falls below this fraction of f0 (or after MAX_ITER passes). The first
# pass's d/df0 column is built from the neighbour's coefficients, so convergence is fast but not quadratic:
# a step of 1e-7 f0 can leave 1e-9 f0; 1e-10 leaves f0 and the weights where estimate(refine=True) puts
# them (typically two passes a window).
_TOL = 1e-10
MAX_ITER = 8


# Re-anchor the fundamental's phasor with an exact sin/cos this often: the rotation's rounding never builds up.
_ANCHOR = 64


@njit(cache=True, nogil=True)
def _pass(x, start, length, fs, f0, harmonics, coef, with_f0, mean):
    """One pass over x[start:start + length] (centred on ``mean``).

    The normal equations (gram, rhs) of the model's columns at ``f0`` (and, with ``with_f0``, of the
    d/df0 column at the coefficients ``coef``), and x'x. Each sample's row is built (the fundamental's
    sine and cosine from a rotation by w / fs per sample, anchored every _ANCHOR samples) and summed at once;
    no design matrix is kept. The sums are by hand: BLAS
    called from the kernel's threads contends on its own lock (measured: two runs 1.2-1.4x one with BLAS, 1.8x
    without), and at 14 columns it is no faster.
    """
    m = 2 * harmonics
    p = m + 1 + (1 if with_f0 else 0)
    gram = np.zeros((p, p))
    rhs = np.zeros(p)
    row = np.empty(p)
    row[m] = 1.0
    xx = 0.0
    w = 2.0 * math.pi * f0
    mid = 0.5 * (length - 1)
    cd, sd = math.cos(w / fs), math.sin(w / fs)
    s1 = c1 = 0.0
    for k in range(length):
        t = (k - mid) / fs
        if k % _ANCHOR == 0:
            s1, c1 = math.sin(w * t), math.cos(w * t)
        else:
            s1, c1 = s1 * cd + c1 * sd, c1 * cd - s1 * sd
        s, c = s1, c1
        deriv = 0.0
        for n in range(harmonics):
            if n > 0:
                s, c = s * c1 + c * s1, c * c1 - s * s1
            row[2 * n] = s
            row[2 * n + 1] = c
            if with_f0:
                deriv += (n + 1) * (coef[2 * n] * c - coef[2 * n + 1] * s)
        if with_f0:
            row[m + 1] = 2.0 * math.pi * t * deriv
        v = x[start + k] - mean  # centred: the offset column takes the mean, and x'x - sol'H'x keeps its digits
        xx += v * v
        for i in range(p):
            ri = row[i]
            rhs[i] += ri * v
            for j in range(i + 1):
                gram[i, j] += ri * row[j]
    for i in range(p):
        for j in range(i):
            gram[j, i] = gram[i, j]
    return gram, rhs, xx


@njit(cache=True, nogil=True)
def _solve(gram, rhs, p):
    """The solution of the normal equations, solved equilibrated (scaled to a unit diagonal)."""
    d = np.empty(p)
    for i in range(p):
        d[i] = math.sqrt(gram[i, i]) if gram[i, i] > 0 else 1.0
    a = np.empty((p, p))
    b = np.empty(p)
    for i in range(p):
        b[i] = rhs[i] / d[i]
        for j in range(p):
            a[i, j] = gram[i, j] / (d[i] * d[j])
    sol = np.linalg.solve(a, b)
    for i in range(p):
        sol[i] /= d[i]
    return sol


@njit(cache=True, nogil=True)
def fit_window(x, start, length, fs, f0, harmonics, follow, out_coef, have_start):
    """Fit one window; returns (f0, rss, iterations).

    ``out_coef`` gets the 2N weights (phases at the window's centre) and the offset; with
    ``have_start`` it holds the neighbour's, the Gauss-Newton start.
    """
    m = 2 * harmonics
    mean = 0.0
    for k in range(length):
        mean += x[start + k]
    mean /= length
    coef = np.zeros(m + 1)
    if follow and have_start:
        coef[:] = out_coef[: m + 1]
        coef[m] -= mean  # the neighbour's offset, about this window's mean
    else:
        gram, rhs, xx = _pass(x, start, length, fs, f0, harmonics, coef, False, mean)
        coef[:] = _solve(gram, rhs, m + 1)
        if not follow:
            rss = xx
            for i in range(m + 1):
                rss -= coef[i] * rhs[i]
                out_coef[i] = coef[i]
            out_coef[m] += mean
            return f0, max(rss, 0.0), 0
    iterations = 0
    rss = math.nan
    for _ in range(MAX_ITER):
        iterations += 1
        gram, rhs, xx = _pass(x, start, length, fs, f0, harmonics, coef, True, mean)
        # Gauss-Newton: the linear terms and the f0 step together, from x ~ H(f0) c + J df.
        sol = _solve(gram, rhs, m + 2)
        step = sol[m + 1]
        if not math.isfinite(step) or abs(step) > 0.25 * f0:
            return math.nan, math.nan, iterations
        rss = xx
        for i in range(m + 2):
            rss -= sol[i] * rhs[i]
        coef[:] = sol[: m + 1]
        f0 += step
        if abs(step) <= _TOL * f0:
            break
    for i in range(m + 1):
        out_coef[i] = coef[i]
    out_coef[m] += mean
    return f0, max(rss, 0.0), iterations


@njit(cache=True, nogil=True, parallel=True)
def fit_windows(x, starts, length, fs, seeds, harmonics, follow, out_f0, out_coef, out_rss):
    """Fit every window of ``starts`` (indices into x), in ``seeds.size`` contiguous runs in parallel.

    Each run follows f0 (and starts Gauss-Newton from the coefficients) from window to window; run g's
    first window from ``seeds[g]``.
    """
    count = starts.size
    groups = seeds.size
    per = (count + groups - 1) // groups
    for g in prange(groups):
        f0 = seeds[g]
        first = g * per
        last = min(count, first + per)
        have = False
        for i in range(first, last):
            if have:
                out_coef[i, :] = out_coef[i - 1, :]
            f, rss, _ = fit_window(x, starts[i], length, fs, f0, harmonics, follow, out_coef[i], have)
            out_f0[i] = f
            out_rss[i] = rss
            have = follow and math.isfinite(f) and f > 0
            if have:
                f0 = f
