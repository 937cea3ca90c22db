"""Per-sample tracker kernels (numba, cached on disk).

Every kernel runs one block of samples through one tracker's update, in place on
the tracker's state arrays, and optionally writes the per-sample history. The
regressor row h(k) of eq. (9) is computed from the sample index k (phase
2 pi frac(k f0 / fs), then angle addition for the harmonics), so nothing drifts
however long a tracker runs. Each kernel records the a-priori error
e(k) = a(k) - h(k)'x(k-1), the prediction error before sample k is used.

Each kernel has one Python face here (``rls``, ``nlms``, ``kalman``, ``sa_whitened``,
``sa_coordinate``), called with keywords: the tracker's settings in one
:data:`layout.TRACKER` record (built once per tracker by ``Tracker._kernel_settings``), its state
arrays by name.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .primitives import adapt_step, dot, harmonic_row, metropolis, potter, rng_uniform


def rls(*, samples: np.ndarray, k0: int, settings: np.ndarray, x: np.ndarray, S: np.ndarray, stats: np.ndarray,
        history: np.ndarray, errors: np.ndarray) -> None:
    """Run :func:`rls_run` on a block, in place on the state (x, S, stats) and the history."""
    rls_run(samples, k0, settings, x, S, stats, history, errors)


def nlms(*, samples: np.ndarray, k0: int, settings: np.ndarray, x: np.ndarray, stats: np.ndarray,
         history: np.ndarray, errors: np.ndarray) -> None:
    """Run :func:`nlms_run` on a block, in place on the state (x, stats) and the history."""
    nlms_run(samples, k0, settings, x, stats, history, errors)


def kalman(*, samples: np.ndarray, k0: int, settings: np.ndarray, x: np.ndarray, P: np.ndarray, stats: np.ndarray,
           history: np.ndarray, errors: np.ndarray) -> None:
    """Run :func:`kalman_run` on a block, in place on the state (x, P, stats) and the history."""
    kalman_run(samples, k0, settings, x, P, stats, history, errors)


def sa_whitened(*, samples: np.ndarray, k0: int, settings: np.ndarray, x: np.ndarray, S: np.ndarray,
                r: np.ndarray, state: np.ndarray, steps: np.ndarray, rates: np.ndarray, rng: np.ndarray,
                stats: np.ndarray, counters: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
    """Run :func:`sa_whitened_run` on a block, in place on the state and the history."""
    sa_whitened_run(samples, k0, settings, x, S, r, state, steps, rates, rng, stats, history, errors, counters)


def sa_coordinate(*, samples: np.ndarray, k0: int, settings: np.ndarray, x: np.ndarray, G: np.ndarray,
                  b: np.ndarray, state: np.ndarray, steps: np.ndarray, rates: np.ndarray, rng: np.ndarray,
                  stats: np.ndarray, counters: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
    """Run :func:`sa_coordinate_run` on a block, in place on the state and the history."""
    sa_coordinate_run(samples, k0, settings, x, G, b, state, steps, rates, rng, stats, history, errors, counters)


@njit(cache=True, inline="always")
def _record(i, x, e, stats, beta, a, hist_w, hist_e):
    """Running statistics (exponentially weighted by beta) and the history row of sample i."""
    stats[0] = beta * stats[0] + 1.0
    stats[1] = beta * stats[1] + e * e
    stats[2] = beta * stats[2] + a
    stats[3] = beta * stats[3] + a * a
    if hist_w.shape[0] > 0:
        for j in range(hist_w.shape[1]):
            hist_w[i, j] = x[j]
        hist_e[i] = e


# Each kernel reads its record in a thin entry and runs on scalars: reading the fields in the function that holds
# the loops made it slower (measured: the Kalman kernel 0.40 against 0.36 us per sample, sa's about 8 %).
@njit(cache=True)
def rls_run(samples, k0, settings, x, S, stats, hist_w, hist_e):
    """:func:`_rls_run` with its settings read from the record."""
    p = settings[0]
    _rls_run(samples, k0, p.ratio, p.harmonics, p.offset, p.beta, p.forgetting, x, S, stats, hist_w, hist_e)


@njit(cache=True)
def _rls_run(samples, k0, ratio, nh, offset, beta, lam, x, S, stats, hist_w, hist_e):
    """Recursive least squares with forgetting ``lam`` in Potter's square-root form.

    The covariance is kept as P = S S', symmetric and positive semi-definite by
    construction: with phi = S'h, alpha = lam + phi'phi, the gain is S phi / alpha and
    S <- (S - beta_p (S phi) phi') / sqrt(lam), beta_p = 1 / (alpha (1 + sqrt(lam / alpha))).
    """
    m = x.shape[0]
    h = np.empty(m)
    phi = np.empty(m)
    sphi = np.empty(m)
    for i in range(samples.shape[0]):
        harmonic_row(k0 + i, ratio, nh, offset, h)
        a = samples[i]
        e = a - dot(h, x)
        alpha, _ = potter(S, h, lam, phi, sphi)
        for r in range(m):  # gain S_old phi / alpha
            x[r] += sphi[r] * (e / alpha)
        _record(i, x, e, stats, beta, a, hist_w, hist_e)


@njit(cache=True)
def nlms_run(samples, k0, settings, x, stats, hist_w, hist_e):
    """:func:`_nlms_run` with its settings read from the record."""
    p = settings[0]
    _nlms_run(samples, k0, p.ratio, p.harmonics, p.offset, p.beta, p.mu, p.eps, x, stats, hist_w, hist_e)


@njit(cache=True)
def _nlms_run(samples, k0, ratio, nh, offset, beta, mu, eps, x, stats, hist_w, hist_e):
    """Normalised LMS: x <- x + mu e h / (eps + h'h)."""
    m = x.shape[0]
    h = np.empty(m)
    for i in range(samples.shape[0]):
        harmonic_row(k0 + i, ratio, nh, offset, h)
        a = samples[i]
        e = a - dot(h, x)
        g = mu * e / (eps + dot(h, h))
        for j in range(m):
            x[j] += g * h[j]
        _record(i, x, e, stats, beta, a, hist_w, hist_e)


@njit(cache=True)
def kalman_run(samples, k0, settings, x, P, stats, hist_w, hist_e):
    """:func:`_kalman_run` with its settings read from the record."""
    p = settings[0]
    _kalman_run(samples, k0, p.ratio, p.harmonics, p.offset, p.beta, p.q, p.r, x, P, stats, hist_w, hist_e)


@njit(cache=True)
def _kalman_run(samples, k0, ratio, nh, offset, beta, q, r, x, P, stats, hist_w, hist_e):
    """Kalman filter on a random-walk weight state: x(k) = x(k-1) + w, a(k) = h'x + v.

    Var(w) = q I, Var(v) = r. The covariance is re-symmetrised after every update.
    """
    m = x.shape[0]
    h = np.empty(m)
    ph = np.empty(m)
    for i in range(samples.shape[0]):
        harmonic_row(k0 + i, ratio, nh, offset, h)
        for j in range(m):  # time update: P <- P + q I
            P[j, j] += q
        a = samples[i]
        e = a - dot(h, x)
        for j in range(m):
            v = 0.0
            for c in range(m):
                v += P[j, c] * h[c]
            ph[j] = v
        s = dot(h, ph) + r
        for j in range(m):
            x[j] += ph[j] * (e / s)
        for j in range(m):  # P <- P - (P h)(P h)' / s, kept symmetric
            for c in range(j, m):
                v = P[j, c] - ph[j] * ph[c] / s
                P[j, c] = v
                P[c, j] = v
        _record(i, x, e, stats, beta, a, hist_w, hist_e)


# What the two online annealers (sa_whitened_run, sa_coordinate_run) share: the temperature from the noise
# variance, and each step's adaptation on its remembered acceptance rate.
@njit(cache=True, inline="always")
def _noise_variance(energy, excess, n_eff, m):
    """J_min / (n_eff - m), with J_min = J(x) - (its excess over the optimum); 0 until n_eff exceeds m + 1."""
    dof = n_eff - m
    return max(energy - excess, 0.0) / dof if dof > 1.0 else 0.0


@njit(cache=True, inline="always")
def _adapt(j, rate, rates, steps, target, gain):
    """Remember step j's acceptance rate (averaged by the caller) and adapt the step towards ``target``.

    The step stays within [1e-12, 2] of the length scale.
    """
    rates[j] = rate
    steps[j] = max(adapt_step(steps[j], rate, target, gain, 2.0), 1e-12)


@njit(cache=True)
def sa_whitened_run(samples, k0, settings, x, S, r, state, steps, rates, rng, stats, hist_w, hist_e, counters):
    """:func:`_sa_whitened_run` with its settings read from the record."""
    p = settings[0]
    _sa_whitened_run(samples, k0, p.ratio, p.harmonics, p.offset, p.beta, p.forgetting, p.moves, p.innovation_moves,
                     p.theta, p.target, p.gain, p.rate_memory, x, S, r, state, steps, rates, rng, stats, hist_w,
                     hist_e, counters)


@njit(cache=True)
def _sa_whitened_run(samples, k0, ratio, nh, offset, beta, lam, moves, innovation_moves, theta, target, gain,
                     rate_memory, x, S, r, state, steps, rates, rng, stats, hist_w, hist_e, counters):
    """The paper's SA online, in whitened coordinates z with x = x* + S (z - z*), S S' = G^-1.

    The objective J_k(x) = sum_i lam^(k-i) e_i(x)^2 + lam^k x'x / prior is kept up to
    date without forming G (which is too ill-conditioned in the first fraction of a
    period): S by the Potter update, the whitened gradient r = S'(G x - b) = z - z*
    and the energy J_k(x) by the exact recursions

        r <- sqrt(lam) (r - beta_p phi (phi'r)) - e phi / sqrt(alpha),
        J <- lam J + e^2,

    with phi = S'h, alpha = lam + phi'phi, e = a - h'x. In z the energy is isotropic,
    J = J_min + |r|^2, so a move z_j += d changes it by d (2 r_j + d), exactly.
    After each sample: ``innovation_moves`` random steps along phi (the direction the
    sample moved the optimum), then ``moves`` coordinate steps in z, each accepted by
    Metropolis at T = theta J_min / (n_eff - m), a fraction of the noise variance.
    ``state`` holds (J, n_eff, recent mean squared prediction error); ``counters``
    accumulates (moves, accepted).
    """
    m = x.shape[0]
    gain_per_move = gain / max(moves // m, 1)  # a coordinate's step adapts after each of its moves
    h = np.empty(m)
    phi = np.empty(m)
    sphi = np.empty(m)
    root_lam = math.sqrt(lam)
    for i in range(samples.shape[0]):
        harmonic_row(k0 + i, ratio, nh, offset, h)
        a = samples[i]
        e = a - dot(h, x)
        alpha, beta_p = potter(S, h, lam, phi, sphi)
        phir = dot(phi, r)
        for j in range(m):
            r[j] = root_lam * (r[j] - beta_p * phi[j] * phir) - e * phi[j] / math.sqrt(alpha)
        state[0] = lam * state[0] + e * e  # J_k at the current x
        state[1] = lam * state[1] + 1.0  # n_eff
        excess = dot(r, r)
        noise = _noise_variance(state[0], excess, state[1], m)
        # J carries the rounding of its own large early values; the recent mean squared
        # prediction error bounds the noise variance too, and falls to zero on a
        # noiseless signal, so the smaller of the two sets the temperature.
        state[2] = 0.9 * state[2] + 0.1 * e * e  # recent mean squared prediction error
        noise = min(noise, state[2])
        temperature = theta * noise
        length = math.sqrt(excess / m + temperature)
        accepted = 0
        # Innovation moves along v = phi / |phi|; x moves along S_new v = S_old phi / (|phi| sqrt(alpha)).
        norm = math.sqrt(dot(phi, phi))
        tried_v = 0.0
        taken_v = 0.0
        if norm > 0.0:
            rv = dot(r, phi) / norm  # the component of r along v
            for t in range(innovation_moves):
                step = steps[m] * length * (2.0 * rng_uniform(rng) - 1.0)
                df = step * (2.0 * rv + step)
                tried_v += 1.0
                if metropolis(df, temperature, rng):
                    scale = step / (norm * math.sqrt(alpha))
                    for q in range(m):
                        x[q] += scale * sphi[q]
                        r[q] += step * phi[q] / norm
                    rv += step
                    state[0] += df
                    taken_v += 1.0
        if tried_v > 0.0:
            _adapt(m, rate_memory * rates[m] + (1.0 - rate_memory) * (taken_v / tried_v), rates, steps, target, gain)
        for t in range(moves):
            j = t % m
            step = steps[j] * length * (2.0 * rng_uniform(rng) - 1.0)
            df = step * (2.0 * r[j] + step)
            if metropolis(df, temperature, rng):
                for q in range(m):
                    x[q] += step * S[q, j]
                r[j] += step
                state[0] += df
                accepted += 1
                rate = rate_memory * rates[j] + (1.0 - rate_memory)
            else:
                rate = rate_memory * rates[j]
            _adapt(j, rate, rates, steps, target, gain_per_move)  # once, after the branch: one exp in the loop
        counters[0] += moves + int(tried_v)
        counters[1] += accepted + int(taken_v)
        _record(i, x, e, stats, beta, a, hist_w, hist_e)


@njit(cache=True)
def sa_coordinate_run(samples, k0, settings, x, G, b, state, steps, rates, rng, stats, hist_w, hist_e, counters):
    """:func:`_sa_coordinate_run` with its settings read from the record."""
    p = settings[0]
    _sa_coordinate_run(samples, k0, p.ratio, p.harmonics, p.offset, p.beta, p.forgetting, p.moves, p.theta, p.target,
                       p.gain, p.rate_memory, x, G, b, state, steps, rates, rng, stats, hist_w, hist_e, counters)


@njit(cache=True)
def _sa_coordinate_run(samples, k0, ratio, nh, offset, beta, lam, moves, theta, target, gain, rate_memory, x, G, b,
                       state, steps, rates, rng, stats, hist_w, hist_e, counters):
    """The paper's SA online with moves in the weight coordinates, as the batch annealer.

    J_k = c - 2 b'x + x'G x with G <- lam G + h h', b <- lam b + a h (G starts at the
    prior's I / prior); a move x_j += d changes it by d (2 d_j + G_jj d) with d = G x - b.
    Metropolis at T = theta J_min / (n_eff - m) with J_min estimated as
    J(x) - sum_j d_j^2 / G_jj. ``state`` holds (c, n_eff).
    """
    m = x.shape[0]
    gain_per_move = gain / max(moves // m, 1)  # a coordinate's step adapts after each of its moves
    h = np.empty(m)
    d = np.empty(m)
    for i in range(samples.shape[0]):
        harmonic_row(k0 + i, ratio, nh, offset, h)
        a = samples[i]
        e = a - dot(h, x)
        state[0] = lam * state[0] + a * a
        state[1] = lam * state[1] + 1.0
        for p in range(m):
            b[p] = lam * b[p] + a * h[p]
            for c in range(p, m):
                v = lam * G[p, c] + h[p] * h[c]
                G[p, c] = v
                G[c, p] = v
        for p in range(m):
            v = -b[p]
            for c in range(m):
                v += G[p, c] * x[c]
            d[p] = v
        energy = state[0] - dot(b, x) + dot(x, d)
        excess = 0.0
        for j in range(m):
            excess += d[j] * d[j] / G[j, j]
        noise = _noise_variance(energy, excess, state[1], m)
        temperature = theta * noise
        length = math.sqrt(excess / m + temperature)
        accepted = 0
        for t in range(moves):
            j = t % m
            step = steps[j] * length / math.sqrt(G[j, j]) * (2.0 * rng_uniform(rng) - 1.0)
            df = step * (2.0 * d[j] + G[j, j] * step)
            if metropolis(df, temperature, rng):
                x[j] += step
                for q in range(m):
                    d[q] += step * G[q, j]
                accepted += 1
                rate = rate_memory * rates[j] + (1.0 - rate_memory)
            else:
                rate = rate_memory * rates[j]
            _adapt(j, rate, rates, steps, target, gain_per_move)  # once, after the branch: one exp in the loop
        counters[0] += moves
        counters[1] += accepted
        _record(i, x, e, stats, beta, a, hist_w, hist_e)
