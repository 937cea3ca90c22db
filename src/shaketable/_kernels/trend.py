"""THD over time: the windows of a long record fitted one by one (numba, cached on disk, GIL released).

Each window fits ``c + sum_n a_n sin(n w t) + b_n cos(n w t)`` with ``t`` from the window's centre, and
f0 with them by Gauss-Newton (the column ``d/df0``), starting from the previous window's f0: a fundamental
that drifts is followed. Every iteration is one pass over the window that accumulates the normal
equations; the harmonics come from the fundamental's sine and cosine by the angle-addition recurrence
(each order adds about one rounding error). A final pass at the converged f0 gives the weights and the
residual's sum of squares.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# Gauss-Newton stops when the f0 step falls below this fraction of f0 (or after MAX_ITER passes).
_TOL = 1e-12
MAX_ITER = 8
# Columns: 2N harmonic parts, the offset, then d/df0 while f0 is fitted.


@njit(cache=True, nogil=True)
def _pass(x, start, length, fs, f0, harmonics, coef, with_f0, gram, rhs):
    """One pass over x[start:start + length]: the normal equations of the model's columns at ``f0`` (and, with
    ``with_f0``, of the d/df0 column at the coefficients ``coef``)."""
    m = 2 * harmonics
    p = m + 1 + (1 if with_f0 else 0)
    for i in range(p):
        rhs[i] = 0.0
        for j in range(p):
            gram[i, j] = 0.0
    row = np.empty(p)
    w = 2.0 * math.pi * f0
    mid = 0.5 * (length - 1)
    for k in range(length):
        t = (k - mid) / fs
        s1 = math.sin(w * t)
        c1 = math.cos(w * t)
        s, c = s1, c1
        deriv = 0.0
        for n in range(harmonics):
            if n > 0:
                s, c = s * c1 + c * s1, c * c1 - s * s1
            row[2 * n] = s
            row[2 * n + 1] = c
            if with_f0:
                deriv += (n + 1) * (coef[2 * n] * c - coef[2 * n + 1] * s)
        row[m] = 1.0
        if with_f0:
            row[m + 1] = 2.0 * math.pi * t * deriv
        v = x[start + k]
        for i in range(p):
            ri = row[i]
            rhs[i] += ri * v
            for j in range(i + 1):
                gram[i, j] += ri * row[j]
    for i in range(p):
        for j in range(i):
            gram[j, i] = gram[i, j]


@njit(cache=True, nogil=True)
def _solve(gram, rhs, p):
    """The normal equations, equilibrated: (solution, ok)."""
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
def fit_window(x, start, length, fs, f0, harmonics, follow, out_coef):
    """Fit one window; returns (f0, rss, sum of squares about the mean, iterations); ``out_coef`` gets the
    2N weights (phases at the window's centre) and the offset."""
    m = 2 * harmonics
    gram = np.empty((m + 2, m + 2))
    rhs = np.empty(m + 2)
    coef = np.zeros(m + 1)
    _pass(x, start, length, fs, f0, harmonics, coef, False, gram, rhs)
    coef[:] = _solve(gram[: m + 1, : m + 1], rhs[: m + 1], m + 1)
    iterations = 0
    if follow:
        for _ in range(MAX_ITER):
            iterations += 1
            _pass(x, start, length, fs, f0, harmonics, coef, True, gram, rhs)
            # Gauss-Newton on the residual: the linear terms re-solved, and the f0 step.
            sol = _solve(gram, rhs, m + 2)
            step = sol[m + 1]
            if not math.isfinite(step) or abs(step) > 0.25 * f0:
                break
            f0 += step
            coef[:] = sol[: m + 1]
            if abs(step) <= _TOL * f0:
                break
        _pass(x, start, length, fs, f0, harmonics, coef, False, gram, rhs)
        coef[:] = _solve(gram[: m + 1, : m + 1], rhs[: m + 1], m + 1)
    mean = 0.0
    for k in range(length):
        mean += x[start + k]
    mean /= length
    rss = 0.0
    tss = 0.0
    w = 2.0 * math.pi * f0
    mid = 0.5 * (length - 1)
    for k in range(length):
        t = (k - mid) / fs
        s1 = math.sin(w * t)
        c1 = math.cos(w * t)
        s, c = s1, c1
        model = coef[m]
        for n in range(harmonics):
            if n > 0:
                s, c = s * c1 + c * s1, c * c1 - s * s1
            model += coef[2 * n] * s + coef[2 * n + 1] * c
        v = x[start + k]
        rss += (v - model) ** 2
        tss += (v - mean) ** 2
    for i in range(m + 1):
        out_coef[i] = coef[i]
    return f0, rss, tss, iterations


@njit(cache=True, nogil=True, parallel=True)
def fit_windows(x, starts, length, fs, f0_start, harmonics, follow, groups, out_f0, out_coef, out_rss, out_tss):
    """Every window of ``starts`` (indices into x), in ``groups`` contiguous runs fitted in parallel, each run
    following f0 from window to window (its first from ``f0_start``)."""
    count = starts.size
    per = (count + groups - 1) // groups
    for g in prange(groups):
        f0 = f0_start
        first = g * per
        last = min(count, first + per)
        for i in range(first, last):
            f, rss, tss, _ = fit_window(x, starts[i], length, fs, f0, harmonics, follow, out_coef[i])
            out_f0[i] = f
            out_rss[i] = rss
            out_tss[i] = tss
            if follow and math.isfinite(f) and f > 0:
                f0 = f
