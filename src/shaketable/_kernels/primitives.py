"""Primitives the compiled kernels share (numba): the regressor row of eq. (9), a dot product,
Potter's square-root RLS update. Public within the package, so no kernel imports another's privates."""

from __future__ import annotations

import math

from numba import njit

_TWO_PI = 2.0 * math.pi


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
