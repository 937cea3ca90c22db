"""A record's sums against the harmonics' exponentials, by blocks.

The normal equations of eq. (9)-(11) and of the joint fit of f0, from one pass over the samples, for records of
any length.

The record is cut into blocks of ``B`` samples starting at ``s_m = m B``. With ``phi = theta k`` and
``k = s_m + i``,

    sum_k kappa^q a_k e^{j p theta k} = sum_m e^{j p theta s_m} sum_{i<B} (s_m - c + i)^q a_{s_m+i} e^{j p theta i},

(``kappa = k - c``, ``c = (n - 1) / 2``), so every sum the fits need comes from the block *moments*

    C[m, q, p] = sum_{i<B} i^q a_{s_m+i} e^{j p theta0 i},     q = 0..order, p = 0..N,

one matrix product of the record, viewed as an (n / B) x B matrix, with a B x 2 (order+1)(N+1) table of
``i^q cos(p theta0 i)``, ``i^q sin(p theta0 i)`` (BLAS, on every core: about the time of reading the record).
The outer factors ``e^{j p theta s_m}`` are exact sines and cosines per block. At a fundamental ``theta``
near the moments' ``theta0`` the inner sums follow by Taylor's series in ``delta = theta - theta0``,

    sum_i i^q a e^{j p theta i} = sum_r C[m, q + r, p] (j p delta)^r / r!,

whose first term left out is below ``(N delta B)^(order+1-q) / (order+1-q)!`` of the sum: the Gauss-Newton
fit of f0 runs on the moments of one pass and takes another pass only when it moves theta so far that this
bound exceeds :data:`TAYLOR_LIMIT` (then at the new theta0). The moments of a block depend on nothing but its
samples, so the moments of a record read in chunks (on block boundaries), or on a cluster, are the same
numbers as in memory, and their sums the same to the last bit when added in the same order.

The Gram sums are data-free: ``K_q[j] = sum_k kappa^q e^{j j theta k}``, by the same block factorisation. A
real regressor column is a sum of terms ``Re(w kappa^q e^{j p phi})``; the inner product of two such terms is
``Re(w1 w2 K[q1+q2, p1+p2] + w1 conj(w2) K[q1+q2, p1-p2]) / 2`` and that of a term with the record
``Re(w D[q, p])``, ``D[q, p] = sum_k kappa^q a_k e^{j p theta k}``.

Rounding: the moments and outer factors are exact to a few ulps; the normal equations equal the dense
regressor's ``H'H``, ``H'a`` to about 1e-13 relative (tests), the same order as the dense sums' own rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .harmonics import COLUMN_PHASORS, COS, SIN, linearised_step, product_to_sum, weights_to_phasors

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

# A regressor column as terms Re(w kappa^q e^{j p phi}): (w, q, p) each.
Term = tuple[complex, int, int]

__all__ = ["Moments", "Collector", "block_length", "chunk_moments", "table_for", "concatenate", "NormalSums",
           "sums_at", "TAYLOR_LIMIT", "MAX_BLOCKS"]

BLOCK = 1024
MAX_BLOCKS = 1 << 17  # the block doubles beyond this many blocks: the moments of any record stay <= 15 MB (order 0,
# 6 harmonics); order-3 moments (f0 fitted) take at most half as many blocks: <= 30 MB
_SLICE = 8192  # blocks summed at a time after the pass
TAYLOR_LIMIT = 1e-3  # N |delta| B: the series' first term left out is below 1e-3^(order+1-q) / (order+1-q)!


def block_length(n: int, max_blocks: int = MAX_BLOCKS) -> int:
    """The block ``B`` for a record of ``n`` samples: 1024, doubled until there are at most ``max_blocks``.

    Parameters
    ----------
    n : int
        Samples of the record.
    max_blocks : int, optional
        The most blocks the moments may have.

    Returns
    -------
    int
        ``B``.
    """
    b = BLOCK
    while -(-n // b) > max_blocks:
        b *= 2
    return b


@dataclass(frozen=True, eq=False)
class Moments:
    """Block moments ``C[m, q, p]`` of samples ``start .. start + length`` of a record of ``n`` samples.

    Attributes
    ----------
    C : numpy.ndarray
        Complex, (blocks, order + 1, N + 1).
    theta0 : float
        The fundamental they are taken at [rad/sample].
    block : int
        ``B``.
    start : int
        The first sample (a multiple of ``block``).
    length : int
        Samples covered.
    n : int
        Samples of the whole record.
    energy : float
        ``sum a^2`` over the samples covered.
    lo, hi : float
        Smallest and largest sample.
    at_lo, at_hi : int
        Samples exactly at lo and at hi (the clipping check).
    """

    C: np.ndarray
    theta0: float
    block: int
    start: int
    length: int
    n: int
    energy: float
    lo: float = math.inf
    hi: float = -math.inf
    at_lo: int = 0
    at_hi: int = 0

    @property
    def order(self) -> int:
        """The highest power ``q`` of the moments."""
        return self.C.shape[1] - 1

    @property
    def harmonics(self) -> int:
        """The number of harmonics ``N``."""
        return self.C.shape[2] - 1


def table_for(theta0: float, harmonics: int, order: int, block: int) -> np.ndarray:
    """The B x 2 (order + 1) (N + 1) table :func:`chunk_moments` multiplies by (build once, pass to each chunk).

    Parameters
    ----------
    theta0 : float
        The fundamental [rad/sample].
    harmonics : int
        ``N``.
    order : int
        The highest power ``q``.
    block : int
        ``B``.

    Returns
    -------
    numpy.ndarray
        Columns ``i^q cos(p theta0 i)``, ``i^q sin(p theta0 i)`` for q = 0..order, p = 0..N.
    """
    i = np.arange(block, dtype=np.float64)
    phase = np.outer(i, np.arange(harmonics + 1)) * theta0
    cos, sin = np.cos(phase), np.sin(phase)
    parts = []
    for q in range(order + 1):
        w = (i**q)[:, None]
        parts += [w * cos, w * sin]
    return np.hstack(parts)  # B x 2 (order + 1) (N + 1)


def chunk_moments(x: ArrayLike, start: int, n: int, theta0: float, harmonics: int, order: int, block: int,
                  table: np.ndarray | None = None, *, extremes: bool = True) -> Moments:
    """The moments of samples ``x`` (float64) that start at sample ``start`` of a record of ``n`` samples.

    ``table`` (from a previous chunk at the same settings) saves building it again. ``extremes`` takes the
    smallest and largest sample too (two more reductions; NaN when not taken). A sample that is not finite makes
    ``energy`` NaN or infinite: the caller refuses the chunk (``finite``).

    Parameters
    ----------
    x : array_like
        The chunk's samples.
    start : int
        Its first sample's index in the record (a multiple of ``block``).
    n : int
        Samples of the whole record.
    theta0 : float
        The fundamental [rad/sample].
    harmonics : int
        ``N``.
    order : int
        The highest power ``q``.
    block : int
        ``B``.
    table : numpy.ndarray, optional
        :func:`table_for` at the same settings.
    extremes : bool, optional
        Take the smallest and largest sample.

    Returns
    -------
    Moments
        The chunk's moments.
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    if start % block:
        raise ValueError(f"a chunk starts on a block boundary (start={start}, block={block})")
    whole = x.size // block
    Z = table_for(theta0, harmonics, order, block) if table is None else table
    parts = [x[: whole * block].reshape(whole, block) @ Z] if whole else []
    if x.size > whole * block:  # the last, partial block, padded with zeros (which add nothing)
        tail = np.zeros(block)
        tail[: x.size - whole * block] = x[whole * block:]
        parts.append(tail[None, :] @ Z)
    R = np.vstack(parts) if parts else np.zeros((0, Z.shape[1]))
    R = R.reshape(R.shape[0], order + 1, 2, harmonics + 1)
    C = R[:, :, 0, :] + 1j * R[:, :, 1, :]
    lo, hi, at_lo, at_hi = math.nan, math.nan, 0, 0
    if extremes and x.size:
        lo, hi = float(x.min()), float(x.max())
        at_lo, at_hi = int(np.count_nonzero(x == lo)), int(np.count_nonzero(x == hi))
    with np.errstate(over="ignore", invalid="ignore"):
        energy = float(x @ x)
    return Moments(C=C, theta0=float(theta0), block=block, start=int(start), length=int(x.size), n=int(n),
                   energy=energy, lo=lo, hi=hi, at_lo=at_lo, at_hi=at_hi)


class Collector:
    """Consecutive chunks' moments gathered into one array allocated once (no copy of them all at the end).

    Parameters
    ----------
    rows : int
        Blocks to hold.
    block : int
        ``B``.
    order : int
        The highest power ``q``.
    harmonics : int
        ``N``.
    n : int
        Samples of the whole record.
    theta0 : float
        The fundamental of the moments [rad/sample].
    start : int, optional
        The first sample.
    """

    def __init__(self, rows: int, block: int, order: int, harmonics: int, *, n: int, theta0: float,
                 start: int = 0) -> None:
        self.C = np.empty((rows, order + 1, harmonics + 1), dtype=complex)
        self.block, self.n, self.theta0, self.start = block, n, float(theta0), start
        self.filled = self.length = 0
        self.energy = 0.0
        self.lo, self.hi, self.at_lo, self.at_hi = math.inf, -math.inf, 0, 0

    def add(self, m: Moments) -> None:
        """Append the moments of the chunk that follows.

        Parameters
        ----------
        m : Moments
            The next chunk's, at the same settings.
        """
        if m.start != self.start + self.length or m.theta0 != self.theta0 or m.block != self.block:
            raise ValueError("moments of chunks that do not follow each other at the same settings")
        rows = m.C.shape[0]
        self.C[self.filled: self.filled + rows] = m.C
        self.filled += rows
        self.length += m.length
        self.energy += m.energy
        self.lo, self.at_lo = _extreme(min, self.lo, self.at_lo, m.lo, m.at_lo)
        self.hi, self.at_hi = _extreme(max, self.hi, self.at_hi, m.hi, m.at_hi)

    def moments(self) -> Moments:
        """The moments gathered so far, as one.

        Returns
        -------
        Moments
            Over the chunks added.
        """
        return Moments(C=self.C[: self.filled], theta0=self.theta0, block=self.block, start=self.start,
                       length=self.length, n=self.n, energy=self.energy, lo=self.lo, hi=self.hi, at_lo=self.at_lo,
                       at_hi=self.at_hi)


def _extreme(pick: Callable[[float, float], float], mine: float, count: int, theirs: float,
             their_count: int) -> tuple[float, int]:
    """The extreme so far and the samples at it, with a chunk's (NaN: a chunk whose extremes were not taken)."""
    if math.isnan(mine) or math.isnan(theirs):
        return math.nan, 0
    best = pick(mine, theirs)
    return best, (count if mine == best else 0) + (their_count if theirs == best else 0)


def concatenate(parts: Iterable[Moments]) -> Moments:
    """The moments of consecutive chunks as one (in the order given; each starts where the last ended).

    Parameters
    ----------
    parts : iterable of Moments
        The chunks' moments, in order.

    Returns
    -------
    Moments
        Over all of them.
    """
    parts = list(parts)
    first = parts[0]
    into = Collector(sum(p.C.shape[0] for p in parts), first.block, first.order, first.harmonics, n=first.n,
                     theta0=first.theta0, start=first.start)
    for part in parts:
        into.add(part)
    return into.moments()


def taylor_reach(moments: Moments, theta: float) -> float:
    """``N |theta - theta0| B``: how far ``theta`` is from the moments' own, in the Taylor bound's terms.

    Parameters
    ----------
    moments : Moments
        The moments.
    theta : float
        The fundamental [rad/sample].

    Returns
    -------
    float
        The reach (compare with :data:`TAYLOR_LIMIT`).
    """
    return moments.harmonics * abs(theta - moments.theta0) * moments.block


@dataclass(frozen=True, eq=False)
class NormalSums:
    """The sums the normal equations are built from, at ``theta``, over ``n`` samples.

    Attributes
    ----------
    D : numpy.ndarray
        ``D[q, p] = sum_k kappa^q a_k e^{j p theta k}`` (data, q = 0, 1).
    K : numpy.ndarray
        ``K[q, j] = sum_k kappa^q e^{j j theta k}`` (data-free, q = 0..2, j = 0..2N).
    theta : float
        The fundamental [rad/sample].
    n : int
        Samples of the record.
    energy : float
        ``sum a^2``.
    lo, hi : float
        Smallest and largest sample.
    c : float
        The centre ``(n - 1) / 2`` that kappa is taken about.
    """

    D: np.ndarray
    K: np.ndarray
    theta: float
    n: int
    energy: float
    lo: float
    hi: float
    c: float = field(default=0.0)

    @property
    def harmonics(self) -> int:
        """The number of harmonics ``N``."""
        return self.D.shape[1] - 1


def _outer(theta: float, starts: np.ndarray, orders: int) -> np.ndarray:
    """``e^{j p theta s_m}`` for p = 0 .. orders - 1 (blocks x orders).

    The exact sine and cosine of each block's ``theta s_m``, its powers by products (an error of p ulps, never
    growing along the record).
    """
    phase = starts * theta
    first = np.cos(phase) + 1j * np.sin(phase)
    out = np.empty((starts.size, orders), dtype=complex)
    out[:, 0] = 1.0
    for p in range(1, orders):
        out[:, p] = out[:, p - 1] * first
    return out


def sums_at(moments: Moments, theta: float, *, derivative: bool) -> NormalSums:
    """The sums at ``theta`` from moments taken at ``theta0`` (Taylor's series when they differ).

    Parameters
    ----------
    moments : Moments
        The record's moments.
    theta : float
        The fundamental [rad/sample].
    derivative : bool
        Add the kappa-weighted data sums D[1] (the joint fit of f0, and the trend column: moments of order >= 1).

    Returns
    -------
    NormalSums
        The sums at ``theta``.
    """
    if derivative and moments.order < 1:
        raise ValueError("kappa-weighted sums need moments of order 1 or more")
    N, order, B = moments.harmonics, moments.order, moments.block
    blocks = moments.C.shape[0]
    n, c = moments.n, (moments.n - 1) / 2.0
    starts = moments.start + B * np.arange(blocks, dtype=np.float64)
    shift = starts - c  # s_m - c
    p = np.arange(N + 1, dtype=np.float64)
    step = 1j * p * (theta - moments.theta0)  # j p delta
    need = 2 if derivative else 1
    D = np.zeros((need, N + 1), dtype=complex)
    for a in range(0, blocks, _SLICE):  # in slices of blocks: the temporaries stay small
        part = slice(a, min(a + _SLICE, blocks))
        # T[r][m, p] = sum_i i^r a e^{j p theta i} (r < need), by Taylor's series over the moments
        T = []
        for r in range(need):
            acc = np.zeros((part.stop - part.start, N + 1), dtype=complex)
            term = np.ones(N + 1, dtype=complex)
            for s in range(order + 1 - r):
                acc += moments.C[part, r + s, :] * term
                term = term * step / (s + 1)
            T.append(acc)
        P = _outer(theta, starts[part], N + 1)
        D[0] += np.einsum("mp,mp->p", P, T[0])
        if derivative:
            D[1] += np.einsum("mp,mp->p", P, shift[part, None] * T[0] + T[1])
    K = _gram_sums(theta, moments.start, moments.length, n, B, 2 * N, 3)
    return NormalSums(D=D, K=K, theta=float(theta), n=n, energy=moments.energy, lo=moments.lo, hi=moments.hi, c=c)


def _gram_sums(theta: float, start: int, length: int, n: int, B: int, jmax: int, qs: int) -> np.ndarray:
    """``K[q, j] = sum_k kappa^q e^{j j theta k}`` over samples start .. start + length, q < qs, j = 0 .. jmax."""
    c = (n - 1) / 2.0
    j = np.arange(jmax + 1, dtype=np.float64)
    K = np.zeros((qs, jmax + 1), dtype=complex)
    whole = length // B
    spans = []
    for a in range(0, whole, _SLICE):  # in slices of blocks: the temporaries stay small
        spans.append((start + B * np.arange(a, min(a + _SLICE, whole), dtype=np.float64), B))
    if length > whole * B:
        spans.append((np.array([start + whole * B], dtype=np.float64), length - whole * B))
    inner_sums: dict[int, np.ndarray] = {}
    for starts, size in spans:
        if size not in inner_sums:  # S[r, j] = sum_i i^r e^{j j theta i}, once per block length
            i = np.arange(size, dtype=np.float64)
            inner = np.exp(1j * np.outer(i, j) * theta)  # size x (jmax + 1)
            inner_sums[size] = np.stack([(i**r) @ inner for r in range(qs)])
        S = inner_sums[size]
        P = _outer(theta, starts, jmax + 1)
        shift = starts - c
        for q in range(qs):
            for r in range(q + 1):  # (shift + i)^q = sum_r binom(q, r) shift^(q - r) i^r
                K[q] += math.comb(q, r) * ((shift ** (q - r)) @ P) * S[r]
    return K


# -- regressor columns as terms Re(w kappa^q e^{j p phi}) ------------------------------------------------------------


def design_terms(harmonics: int, offset: bool, detrend: bool, fs: float) -> list[list[Term]]:
    """The columns of :attr:`shaketable.estimators.Problem.design` as terms ``Re(w kappa^q e^{j p phi})``.

    Sin, cos of each harmonic (harmonics.COLUMN_PHASORS), then the offset's ones, then the trend
    ``t - t_mid = kappa / fs``.

    Parameters
    ----------
    harmonics : int
        ``N``.
    offset : bool
        Whether the design has the offset column.
    detrend : bool
        Whether it has the trend column.
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    list of list of (complex, int, int)
        One list of terms ``(w, q, p)`` per column.
    """
    cols: list[list[Term]] = []
    for p in range(1, harmonics + 1):
        for part in (SIN, COS):  # the layout of h(k): sin(p phi) = Re(-j e^{j p phi}), cos(p phi) = Re(e^{j p phi})
            cols.append([(COLUMN_PHASORS[part], 0, p)])
    if offset:
        cols.append([(1.0 + 0j, 0, 0)])
    if detrend:
        cols.append([(1.0 / fs + 0j, 1, 0)])
    return cols


def f0_terms(weights: np.ndarray, fs: float, c: float) -> list[Term]:
    """d/df0 of the harmonic model ``sum_p x_sp sin(p phi) + x_cp cos(p phi)``, ``phi = 2 pi f0 k / fs``.

    ``sum_p Re(2 pi p (x_sp + j x_cp) / fs * (kappa + c) e^{j p phi})``.

    Parameters
    ----------
    weights : numpy.ndarray
        The harmonic weights.
    fs : float
        Sampling frequency [Hz].
    c : float
        The centre kappa is taken about.

    Returns
    -------
    list of (complex, int, int)
        The column's terms.
    """
    terms: list[Term] = []
    phasors = weights_to_phasors(weights)  # each harmonic Re(z_p e^{j p phi}); d/dphi: Re(j p z_p e^{j p phi})
    for p in range(1, weights.size // 2 + 1):
        w = 2.0 * math.pi * p * (1j * phasors[p - 1]) / fs
        terms += [(w * c, 0, p), (w, 1, p)]
    return terms


def _k(K: np.ndarray, q: int, j: int) -> complex:
    return K[q, j] if j >= 0 else np.conj(K[q, -j])


def gram(sums: NormalSums, cols: list[list[Term]]) -> np.ndarray:
    """The Gram matrix of ``cols`` (lists of terms) over the record.

    Each entry is :func:`shaketable.harmonics.product_to_sum` of the Gram sums, the formula the compiled
    Dirichlet-kernel Gram (``shaketable._kernels.projection``) uses too.

    Parameters
    ----------
    sums : NormalSums
        The record's sums.
    cols : list of list of (complex, int, int)
        The columns as terms.

    Returns
    -------
    numpy.ndarray
        ``H'H``.
    """
    m = len(cols)
    G = np.empty((m, m))
    for a in range(m):
        for b in range(a, m):
            v: float = 0.0
            for w1, q1, p1 in cols[a]:
                for w2, q2, p2 in cols[b]:
                    q = q1 + q2
                    v += product_to_sum(w1, w2, _k(sums.K, q, p1 + p2), _k(sums.K, q, p1 - p2))
            G[a, b] = G[b, a] = v
    return G


def data(sums: NormalSums, cols: list[list[Term]]) -> np.ndarray:
    """``H'a`` of ``cols``.

    Parameters
    ----------
    sums : NormalSums
        The record's sums.
    cols : list of list of (complex, int, int)
        The columns as terms.

    Returns
    -------
    numpy.ndarray
        One inner product with the record per column.
    """
    return np.array([sum((w * sums.D[q, p]).real for w, q, p in col) for col in cols])


def normal_equations(sums: NormalSums, harmonics: int, offset: bool, detrend: bool,
                     fs: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(G, b, c) over the design's columns (as :attr:`Problem.normal_equations` gives them).

    Parameters
    ----------
    sums : NormalSums
        The record's sums.
    harmonics : int
        ``N``.
    offset : bool
        Whether the design has the offset column.
    detrend : bool
        Whether it has the trend column.
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    G, b : numpy.ndarray
        ``H'H`` and ``H'a``.
    c : float
        ``a'a``.
    """
    cols = design_terms(harmonics, offset, detrend, fs)
    return gram(sums, cols), data(sums, cols), sums.energy


def augmented_gram(sums: NormalSums, weights: ArrayLike, harmonics: int, offset: bool, detrend: bool,
                   fs: float) -> np.ndarray:
    """The Gram matrix of the design's columns and d/df0 at ``weights`` (the uncertainty's J'J).

    Parameters
    ----------
    sums : NormalSums
        The record's sums (with ``derivative``).
    weights : array_like
        The harmonic weights the derivative is taken at.
    harmonics : int
        ``N``.
    offset : bool
        Whether the design has the offset column.
    detrend : bool
        Whether it has the trend column.
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    numpy.ndarray
        ``J'J``, the f0 column last.
    """
    cols = design_terms(harmonics, offset, detrend, fs) + [f0_terms(np.asarray(weights), fs, sums.c)]
    return gram(sums, cols)


def gauss_newton(moments: Moments, f0: float, fs: float, *, harmonics: int, offset: bool, detrend: bool,
                 max_iter: int = 30) -> tuple[float, int, float]:
    """Polish f0 jointly with the linear terms on the moments.

    As :func:`shaketable.frequency.gauss_newton_f0` does on the whole regressor.

    Parameters
    ----------
    moments : Moments
        The record's moments (order >= 1).
    f0 : float
        The start [Hz].
    fs : float
        Sampling frequency [Hz].
    harmonics : int
        ``N``.
    offset : bool
        Whether the design has the offset column.
    detrend : bool
        Whether it has the trend column.
    max_iter : int, optional
        The most iterations.

    Returns
    -------
    f0 : float
        The fitted fundamental [Hz].
    iterations : int
        Iterations taken.
    reach : float
        The final :func:`taylor_reach`.
    """
    cols = design_terms(harmonics, offset, detrend, fs)
    m = 2 * harmonics
    sums = sums_at(moments, 2 * math.pi * f0 / fs, derivative=True)
    G, b = gram(sums, cols), data(sums, cols)
    x = np.linalg.solve(G, b)
    it = 0
    for it in range(1, max_iter + 1):
        full = cols + [f0_terms(x[:m], fs, sums.c)]
        normal, rhs = gram(sums, full), data(sums, full)
        scale = np.sqrt(np.diag(normal))
        sol = np.linalg.solve(normal / np.outer(scale, scale), rhs / scale) / scale
        x, step = sol[:-1], float(sol[-1])
        f0 += step
        sums = sums_at(moments, 2 * math.pi * f0 / fs, derivative=True)
        if abs(step) <= 1e-14 * f0 or not math.isfinite(f0):
            break
    return float(f0), it, taylor_reach(moments, 2 * math.pi * f0 / fs)


def f0_step(sums: NormalSums, solution: np.ndarray, harmonics: int, offset: bool, detrend: bool,
            fs: float) -> tuple[float, float]:
    """The Gauss-Newton step in f0 from a fit, and its standard deviation, over the whole record.

    :func:`shaketable.checks.f0_offset`'s, exactly.

    Parameters
    ----------
    sums : NormalSums
        The record's sums (with ``derivative``).
    solution : numpy.ndarray
        The fit over the design's columns.
    harmonics : int
        ``N``.
    offset : bool
        Whether the design has the offset column.
    detrend : bool
        Whether it has the trend column.
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    step, std : float
        [Hz].
    """
    cols = design_terms(harmonics, offset, detrend, fs)
    full = cols + [f0_terms(np.asarray(solution)[: 2 * harmonics], fs, sums.c)]
    normal, rhs = gram(sums, full), data(sums, full)
    x = np.asarray(solution, dtype=np.float64)
    rhs = rhs - normal[:, : len(cols)] @ x  # J'r = J'a - J'H x
    rss = max(sums.energy - 2.0 * float(data(sums, cols) @ x) + float(x @ normal[: len(cols), : len(cols)] @ x), 0.0)
    return linearised_step(normal, rhs, rss, sums.n)


def drift(sums: NormalSums, solution: np.ndarray, harmonics: int, offset: bool, fs: float) -> tuple[float, float]:
    """The residual's linear slope over the whole record from a fit, and its standard deviation.

    :func:`shaketable.checks.drift`'s, over every sample: ``sum u r / sum u^2`` with ``u = kappa / fs``,
    ``sum u r = sum u a - sum u h' x``.

    Parameters
    ----------
    sums : NormalSums
        The record's sums (with ``derivative``).
    solution : numpy.ndarray
        The fit over the design's columns (no trend column).
    harmonics : int
        ``N``.
    offset : bool
        Whether the design has the offset column.
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    slope, std : float
        [signal units / s].
    """
    cols = design_terms(harmonics, offset, False, fs)
    ramp: list[Term] = [(1.0 / fs + 0j, 1, 0)]
    x = np.asarray(solution, dtype=np.float64)
    both = gram(sums, cols + [ramp])
    uu = float(both[-1, -1])
    if sums.n < 4 or uu <= 0:
        return 0.0, math.inf
    slope = (float(data(sums, [ramp])[0]) - float(both[-1, :-1] @ x)) / uu
    rss = max(sums.energy - 2.0 * float(data(sums, cols) @ x) + float(x @ both[:-1, :-1] @ x), 0.0)
    left = max(rss - slope * slope * uu, 0.0)  # the residual less its ramp (its mean is ~0: the offset is fitted)
    return slope, math.sqrt(left / (sums.n - 2) / uu)
