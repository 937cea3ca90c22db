"""The harmonic model of the paper, eq. (5)-(13): the one home of its conventions.

A record ``a(k)``, ``k = 0 .. n-1``, sampled at ``fs`` is modelled as

    a(k) = offset + sum_n  x_n1 sin(n w t_k) + x_n2 cos(n w t_k),   t_k = k / fs,  w = 2 pi f0

(eq. 8 with the time origin at the first sample), where ``x_n1 = A_n cos(phi_n)``
and ``x_n2 = A_n sin(phi_n)`` so that each harmonic is ``A_n sin(n w t + phi_n)``
(eq. 5). Every estimator, tracker, report and canceller builds its regressor and
reads amplitudes and phases here, so the sine/cosine order and the phase
convention cannot drift. See ``docs/conventions.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from . import _validate
from .diagnostics import Diagnostic, as_json
from .distortion import decibels, enob, sfdr_db, sinad_db, snr_db, thd_f, thd_r
from .errors import InvalidParameterError

if TYPE_CHECKING:
    import os
    from collections.abc import Sequence

    import pandas as pd
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from .uncertainty import Uncertainty

__all__ = [
    "SIN",
    "COS",
    "COLUMN_PHASORS",
    "column",
    "design",
    "phasors_to_weights",
    "weights_to_phasors",
    "product_to_sum",
    "f0_derivative",
    "linearised_step",
    "sample_times",
    "regressor",
    "weights_to_amplitude_phase",
    "amplitude_phase_to_weights",
    "wrap_phase",
    "synthesize",
    "trend_column",
    "HarmonicEstimate",
]


# -- the column layout of h(k), eq. (9) ------------------------------------------------------------------------------
# Harmonic n (1-based) owns columns 2 (n - 1) + SIN and 2 (n - 1) + COS of h(k) and of the weight vector. Every
# other implementation of the regressor (the compiled kernels' rows, the closed-form Gram sums, the block moments'
# design terms, the FFT's bins) takes its order from these names, or is checked against :func:`regressor` in
# tests/test_harmonics.py.
SIN = 0
COS = 1
# Column 2 (n - 1) + i of h(k) as the real part of a phasor times e^{j n theta}: sin(n theta) = Re(-j e^{j n theta}),
# cos(n theta) = Re(e^{j n theta}) (indexed by SIN and COS).
COLUMN_PHASORS: tuple[complex, complex] = (-1j, 1.0 + 0j)


def column(n: int, part: int) -> int:
    """The column of h(k) (and entry of the weight vector) that holds harmonic ``n``'s sine or cosine.

    Parameters
    ----------
    n : int
        Harmonic order, 1-based.
    part : int
        :data:`SIN` or :data:`COS`.

    Returns
    -------
    int
        ``2 (n - 1) + part``.

    Examples
    --------
    >>> column(1, SIN), column(1, COS), column(3, COS)
    (0, 1, 5)
    """
    return 2 * (n - 1) + part


def weights_to_phasors(weights: ArrayLike) -> np.ndarray:
    """The complex phasors ``z_n`` with ``x_n1 sin(n theta) + x_n2 cos(n theta) = Re(z_n e^{j n theta})``.

    ``z_n = sum_i x_ni COLUMN_PHASORS[i]`` (``x_n2 - j x_n1``).

    Parameters
    ----------
    weights : array_like
        Weight vectors ``[x11, x12, ..., xN1, xN2]`` along the last axis.

    Returns
    -------
    numpy.ndarray
        Complex, the last axis of length ``N``.

    Examples
    --------
    >>> weights_to_phasors([3.0, 4.0])
    array([4.-3.j])
    """
    w = np.asarray(weights, dtype=np.float64)
    return w[..., SIN::2] * COLUMN_PHASORS[SIN] + w[..., COS::2] * COLUMN_PHASORS[COS]


def phasors_to_weights(phasors: ArrayLike) -> np.ndarray:
    """The weight vector from phasors ``z_n`` (the inverse of :func:`weights_to_phasors`).

    ``x_ni = Re(conj(COLUMN_PHASORS[i]) z_n)``. An FFT bin ``sum_k a(k) e^{-j n theta k}`` of a record of ``n``
    samples over whole periods is ``(n / 2) z_n``: ``2 / n`` times its weights are the least-squares ones.

    Parameters
    ----------
    phasors : array_like
        Complex ``z_n`` along the last axis.

    Returns
    -------
    numpy.ndarray
        Weights ``[x11, x12, ..., xN1, xN2]``, the last axis twice as long.

    Examples
    --------
    >>> phasors_to_weights([4.0 - 3.0j])
    array([3., 4.])
    """
    z = np.asarray(phasors, dtype=np.complex128)
    w = np.empty(z.shape[:-1] + (2 * z.shape[-1],), dtype=np.float64)
    for part in (SIN, COS):
        w[..., part::2] = (np.conj(COLUMN_PHASORS[part]) * z).real
    return w


def product_to_sum(w1: complex, w2: complex, s_sum: complex, s_diff: complex) -> float:
    """The sum over k of ``Re(w1 e^{j phi1 k}) Re(w2 e^{j phi2 k})`` from the sums of the exponentials.

    ``Re(u) Re(v) = Re(u v + u conj(v)) / 2``: the Gram entry of two columns written as phasors (e.g.
    :data:`COLUMN_PHASORS`), the one formula of both Gram implementations (the compiled Dirichlet-kernel sums
    of ``shaketable._kernels.projection`` and the block moments of :mod:`shaketable.blocksums`).

    Parameters
    ----------
    w1, w2 : complex
        The columns' phasors (with any weight they carry).
    s_sum, s_diff : complex
        ``sum_k e^{j (phi1 + phi2) k}`` and ``sum_k e^{j (phi1 - phi2) k}`` (weighted alike).

    Returns
    -------
    float
        The inner product of the two columns.

    Examples
    --------
    >>> float(product_to_sum(1.0, 1.0, 0.0, 10.0))  # cos against cos over whole periods: n / 2
    5.0
    """
    return 0.5 * (w1 * w2 * s_sum + w1 * np.conj(w2) * s_diff).real


def f0_derivative(h: np.ndarray, weights: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The model's derivative in f0 at ``weights``: the column of the joint fit of f0 with the weights.

    d/df0 of ``sum_n x_n1 sin(2 pi n f0 t) + x_n2 cos(2 pi n f0 t)`` is
    ``2 pi t sum_n n (x_n1 cos(2 pi n f0 t) - x_n2 sin(2 pi n f0 t))``, read from the regressor's columns.

    Parameters
    ----------
    h : numpy.ndarray
        The regressor at ``t`` (:func:`regressor`; further columns after its ``2N`` are ignored).
    weights : numpy.ndarray
        The weights ``[x11, x12, ..., xN1, xN2]``.
    t : numpy.ndarray
        The sample times [s].

    Returns
    -------
    numpy.ndarray
        One value per sample [signal units / Hz].
    """
    m = weights.size
    orders = np.arange(1, m // 2 + 1)
    return (2.0 * math.pi * t) * ((h[:, COS:m:2] * weights[SIN:m:2] - h[:, SIN:m:2] * weights[COS:m:2]) @ orders)


def linearised_step(normal: np.ndarray, rhs: np.ndarray, rss: float, n: int) -> tuple[float, float]:
    """``(step, std)`` of the last unknown (f0) of the linearised joint fit ``normal [dx; df] = rhs``.

    Parameters
    ----------
    normal : numpy.ndarray
        ``J'J``, the f0 column last.
    rhs : numpy.ndarray
        ``J'r``.
    rss : float
        The residual's sum of squares (giving sigma^2).
    n : int
        Samples.

    Returns
    -------
    step, std : float
        The step in the last unknown and its standard deviation (0 and inf when ``normal`` is singular).
    """
    p = normal.shape[0]
    scale = np.sqrt(np.diag(normal))
    if not np.all(scale > 0):
        return 0.0, math.inf
    scaled = normal / np.outer(scale, scale)  # equilibrated: a small, well-scaled solve
    both = np.zeros((p, 2))
    both[:, 0], both[-1, 1] = rhs / scale, 1.0  # the step, and the f0 row of the inverse
    try:
        solved = np.linalg.solve(scaled, both)
    except np.linalg.LinAlgError:
        return 0.0, math.inf
    solution = solved[:, 0] / scale
    var = float(solved[-1, 1]) / scale[-1] ** 2
    sigma2 = max(rss - float(solution @ rhs), 0.0) / max(n - p, 1)
    return float(solution[-1]), math.sqrt(max(sigma2 * var, 0.0))


def sample_times(n_samples: int, fs: float) -> np.ndarray:
    """Times ``t_k = k / fs`` [s] of ``n_samples`` samples, origin at the first one.

    Parameters
    ----------
    n_samples : int
        Number of samples (>= 0).
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    numpy.ndarray
        The times [s].

    Raises
    ------
    InvalidParameterError
        If ``n_samples`` is negative or ``fs`` not a positive finite frequency.
    """
    n_samples = _validate.integer(n_samples, "n_samples", minimum=0)
    fs = _validate.positive_float(fs, "fs", "Hz")
    return np.arange(n_samples) / fs


def regressor(t: ArrayLike, f0: float, harmonics: int, *, offset: bool = False) -> np.ndarray:
    """The regressor of eq. (9), one row ``h(k)`` per time in ``t``.

    Parameters
    ----------
    t : array_like
        Times [s], origin at the first sample of the record.
    f0 : float
        Fundamental frequency [Hz].
    harmonics : int
        Number of harmonics ``N`` (>= 1).
    offset : bool, optional
        Append a column of ones for the offset (DC) term. It is the last column
        and never part of the weight vector.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(t), 2N)`` (``2N + 1`` with the offset column), columns
        ``[sin wt, cos wt, sin 2wt, cos 2wt, ..., sin Nwt, cos Nwt]``
        (Fortran-ordered).
    """
    f0 = _validate.positive_float(f0, "f0", "Hz")
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    return phase_regressor((2.0 * math.pi * f0) * t, harmonics, offset=offset)


def phase_regressor(theta: ArrayLike, harmonics: int, *, offset: bool = False) -> np.ndarray:
    """:func:`regressor` for any phase of the fundamental, ``theta(k)`` [rad] (a swept sine's, say).

    Parameters
    ----------
    theta : array_like
        The fundamental's phase at each sample [rad].
    harmonics : int
        Number of harmonics ``N`` (>= 1).
    offset : bool, optional
        Append a column of ones (the last).

    Returns
    -------
    numpy.ndarray
        Columns ``[sin theta, cos theta, ..., sin N theta, cos N theta]`` (and ones with ``offset``),
        Fortran-ordered.
    """
    harmonics = _validate.integer(harmonics, "harmonics", minimum=1)
    theta = np.asarray(theta, dtype=np.float64).reshape(-1)
    # Harmonic n+1 from harmonic n by the angle-addition formulas: one sin/cos per
    # sample, each further order adds about one rounding error (|err| <= N eps).
    s1, c1 = np.sin(theta), np.cos(theta)
    rows = np.empty((2 * harmonics + int(bool(offset)), theta.size))  # one row per column of h
    rows[column(1, SIN)], rows[column(1, COS)] = s1, c1
    for n in range(1, harmonics):
        s_prev, c_prev = rows[column(n, SIN)], rows[column(n, COS)]
        s_next, c_next = rows[column(n + 1, SIN)], rows[column(n + 1, COS)]
        np.multiply(s_prev, c1, out=s_next)
        s_next += c_prev * s1  # sin((n+1) wt) = sin(n wt) cos(wt) + cos(n wt) sin(wt)
        np.multiply(c_prev, c1, out=c_next)
        c_next -= s_prev * s1  # cos((n+1) wt) = cos(n wt) cos(wt) - sin(n wt) sin(wt)
    if offset:
        rows[-1] = 1.0
    h = rows.T  # built row-wise for speed; a Fortran-ordered view
    return h


def trend_column(n_samples: int, fs: float) -> np.ndarray:
    """The trend regressor ``t_k - t_mid`` [s], centred on the record's midpoint ``(n - 1) / (2 fs)``.

    With a trend estimated, ``offset`` is the level at the midpoint and ``trend`` the
    slope in signal units per second.

    Parameters
    ----------
    n_samples : int
        Number of samples.
    fs : float
        Sampling frequency [Hz].

    Returns
    -------
    numpy.ndarray
        ``t_k - t_mid`` [s].
    """
    return (np.arange(n_samples) - (n_samples - 1) / 2.0) / fs


@overload
def wrap_phase(phase: float) -> float: ...
@overload
def wrap_phase(phase: np.ndarray) -> np.ndarray: ...  # (a 0-d array gives a float)
@overload
def wrap_phase(phase: ArrayLike) -> np.ndarray | float: ...
def wrap_phase(phase: ArrayLike) -> np.ndarray | float:
    """Wrap phases [rad] to the interval (-pi, pi].

    Parameters
    ----------
    phase : array_like
        Phases [rad].

    Returns
    -------
    numpy.ndarray or float
        The wrapped phases (a float for a scalar).

    Examples
    --------
    >>> wrap_phase(3 * np.pi) == np.pi, wrap_phase(-np.pi) == np.pi
    (True, True)
    """
    wrapped = np.pi - np.mod(np.pi - np.asarray(phase, dtype=np.float64), 2.0 * np.pi)
    return wrapped if np.ndim(wrapped) else float(wrapped)


def design(n_samples: int, fs: float, f0: float, harmonics: int, *, offset: bool, detrend: bool) -> np.ndarray:
    """The regressor of every linear term, in the estimators' column order.

    Eq. (9)'s sine/cosine columns at ``t_k = k / fs``, then a column of ones (``offset``), then
    :func:`trend_column` (``detrend``).

    Parameters
    ----------
    n_samples : int
        Number of samples.
    fs : float
        Sampling frequency [Hz].
    f0 : float
        Fundamental [Hz].
    harmonics : int
        Harmonics in the model, N.
    offset : bool
        Whether the offset column is there.
    detrend : bool
        Whether the trend column is there.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_samples, 2N + offset + detrend)``.
    """
    h = regressor(np.arange(n_samples) / fs, f0, harmonics, offset=offset)
    if detrend:
        h = np.column_stack([h, trend_column(n_samples, fs)])
    return h


def weights_to_amplitude_phase(weights: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes and phases from the weight vector, eq. (12).

    The paper prints ``phi_n = tan(x_n2 / x_n1)``; the quadrant-safe reading used
    here is ``phi_n = atan2(x_n2, x_n1)``, wrapped to (-pi, pi].

    Parameters
    ----------
    weights : array_like
        Weight vectors ``[x11, x12, ..., xN1, xN2]`` along the last axis.

    Returns
    -------
    amplitudes, phases : numpy.ndarray
        ``A_n`` (signal units) and ``phi_n`` [rad], the last axis of length ``N``.

    Raises
    ------
    InvalidParameterError
        If the last axis is not of even length >= 2.

    Examples
    --------
    >>> a, p = weights_to_amplitude_phase([0.0, 2.0])  # 2 cos(w t) = 2 sin(w t + pi / 2)
    >>> float(a[0]), float(p[0]) == np.pi / 2
    (2.0, True)
    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim < 1 or w.shape[-1] % 2 or w.shape[-1] == 0:
        raise InvalidParameterError(f"weights have shape {w.shape}; the last axis must have even length 2N >= 2")
    x1 = w[..., SIN::2]
    x2 = w[..., COS::2]
    amplitudes = np.hypot(x1, x2)  # eq. (12): A_n = sqrt(x_n1^2 + x_n2^2)
    phases = np.arctan2(x2, x1)  # eq. (12), corrected: atan2, not tan
    phases = np.where(phases == -np.pi, np.pi, phases)  # (-pi, pi]: atan2 gives -pi for x2 = -0.0
    return amplitudes, phases


def amplitude_phase_to_weights(amplitudes: ArrayLike, phases: ArrayLike) -> np.ndarray:
    """The weight vector ``[x11, x12, x21, x22, ...]`` from amplitudes and phases (eq. 12 inverted).

    Parameters
    ----------
    amplitudes : array_like
        Peak amplitudes ``A_n`` along the last axis.
    phases : array_like
        Phases ``phi_n`` [rad], sine convention, of the same shape.

    Returns
    -------
    numpy.ndarray
        ``x_n1 = A_n cos(phi_n)``, ``x_n2 = A_n sin(phi_n)``, the last axis twice as long.

    Raises
    ------
    InvalidParameterError
        If the shapes differ or are empty.
    """
    a = np.asarray(amplitudes, dtype=np.float64)
    p = np.asarray(phases, dtype=np.float64)
    if a.shape != p.shape or a.ndim < 1 or a.shape[-1] == 0:
        raise InvalidParameterError(
            f"amplitudes {a.shape} and phases {p.shape} must have the same non-empty shape"
        )
    w = np.empty(a.shape[:-1] + (2 * a.shape[-1],), dtype=np.float64)
    w[..., SIN::2] = a * np.cos(p)  # x_n1 = A_n cos(phi_n)
    w[..., COS::2] = a * np.sin(p)  # x_n2 = A_n sin(phi_n)
    return w


def _orders_mask(order: int | Sequence[int] | np.ndarray, harmonics: int) -> np.ndarray:
    """Boolean mask over harmonic orders 1..N selected by ``order``."""
    orders = np.atleast_1d(np.asarray(order))
    if orders.dtype == bool or not np.issubdtype(orders.dtype, np.integer):
        raise InvalidParameterError(f"order={order!r} must be an integer or a sequence of integers in 1..{harmonics}")
    bad = orders[(orders < 1) | (orders > harmonics)]
    if bad.size:
        raise InvalidParameterError(f"order={int(bad[0])} is out of range; orders run from 1 to {harmonics}")
    mask = np.zeros(harmonics, dtype=bool)
    mask[orders - 1] = True
    return mask


def synthesize(t: ArrayLike, weights: ArrayLike, f0: float, *, offset: float = 0.0, trend: float = 0.0,
               t_mid: float = 0.0, order: int | Sequence[int] | None = None) -> np.ndarray:
    """Evaluate the model at times ``t`` [s]: eq. (10), or eq. (13) for single orders.

    With ``order=None`` the whole signal including ``offset + trend (t - t_mid)`` is
    returned; with an integer (or a sequence of integers) only those harmonics.

    Parameters
    ----------
    t : array_like
        Times [s], origin at the first sample of the record.
    weights : array_like
        The weight vector ``[x11, x12, ..., xN1, xN2]``.
    f0 : float
        Fundamental frequency [Hz].
    offset : float, optional
        The offset (DC) term (whole signal only).
    trend : float, optional
        Slope of a linear trend [signal units / s] (whole signal only).
    t_mid : float, optional
        The time the trend is taken about [s].
    order : int or sequence of int, optional
        Harmonic orders 1..N to return alone (None: the whole signal).

    Returns
    -------
    numpy.ndarray
        The model at ``t``.

    Raises
    ------
    InvalidParameterError
        If ``weights`` is not a vector of even length or ``order`` is out of 1..N.

    Examples
    --------
    >>> synthesize([0.0, 0.05], [1.0, 0.0], 5.0, offset=0.5).round(12)  # 0.5 + sin(2 pi 5 t)
    array([0.5, 1.5])
    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1 or w.size % 2 or w.size == 0:
        raise InvalidParameterError(f"weights have shape {w.shape}; they must be a vector of even length 2N >= 2")
    harmonics = w.size // 2
    h = regressor(t, f0, harmonics)
    if order is None:
        out = h @ w + float(offset)
        if trend:
            out += float(trend) * (np.asarray(t, dtype=np.float64).reshape(-1) - t_mid)
        return out
    mask = np.repeat(_orders_mask(order, harmonics), 2)
    return h[:, mask] @ w[mask]  # eq. (13): a_n(k) = x_n1 sin(n w k) + x_n2 cos(n w k)


# The fundamental counts as missing more than 40 dB below a harmonic, or within this many of its standard errors
# of zero (see HarmonicEstimate.fundamental_missing).
FUNDAMENTAL_FLOOR = 0.01
NOISE_STANDARD_ERRORS = 3.0


def _json_float(value: float) -> float | None:
    """A float for JSON: NaN and infinities become ``None``."""
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True, eq=False)
class HarmonicEstimate:
    """Amplitudes and phases of the harmonics of one record.

    Attributes
    ----------
    weights : numpy.ndarray
        The paper's weight vector ``[x11, x12, ..., xN1, xN2]`` (eq. 9), read-only.
    f0, fs : float
        Fundamental and sampling frequency [Hz].
    n_samples : int
        Length of the record the estimate was made from.
    offset : float
        The offset (DC) term, in signal units; not part of ``weights``. With a trend,
        the level at the record's midpoint.
    trend : float
        Slope of the linear trend [signal units / s] when one was estimated (``detrend``), else 0.
    residual_rms : float
        RMS of ``a(k) - a_hat(k)`` over the record (eq. 11, as an RMS).
    total_rms : float
        RMS of the record after removing ``offset`` (and ``trend``).
    method : str
        Name of the estimator that produced it.
    seed : int or None
        The seed a stochastic estimator used (``None`` for deterministic ones).
    warnings : tuple of Diagnostic
        Anything that limits the accuracy of the estimate.
    f0_source : str
        ``"given"`` (f0 taken as exact), ``"refined"`` (from a nominal value) or ``"found"``.
    f0_nominal : float or None
        The f0 the user gave (the nominal value when refined); ``None`` when found.
    f0_std : float or None
        Standard deviation of f0 [Hz] when it was estimated; ``None`` when given.
    unit : str
        Unit of the amplitudes, offset and residual (the channel's; ``""`` when not known).
    file, channel : str
        The file and channel the record came from (``""`` for an array).
    reference : dict or None
        ``{"channel", "gain", "phase", "gain_u", "phase_u"}``: the fundamental against a reference channel's.
    uncertainty : Uncertainty or None
        Standard uncertainties (GUM, k = 1) of every amplitude, phase, THD and f0
        (:mod:`shaketable.uncertainty`); ``None`` when not computed (:func:`least_squares`).
    spur : (float, float) or None
        Frequency [Hz] and peak amplitude of the largest line of the residual (for SFDR).
    robust : dict or None
        What the M-estimator did with ``robust=`` (its name, scale, samples down-weighted).
    streamed : dict or None
        How a record read a chunk at a time was read (passes, chunks, the f0 of each pass); ``None``: held in
        memory.
    """

    weights: np.ndarray
    f0: float
    fs: float
    n_samples: int
    offset: float = 0.0
    residual_rms: float = math.nan
    total_rms: float = math.nan
    method: str = ""
    seed: int | None = None
    warnings: tuple[Diagnostic, ...] = field(default=())
    trend: float = 0.0
    f0_source: str = "given"
    f0_nominal: float | None = None
    f0_std: float | None = None
    unit: str = ""
    file: str = ""
    channel: str = ""
    reference: dict | None = None  # {"channel", "gain", "phase"}: the fundamental against a reference channel's
    uncertainty: Uncertainty | None = None  # shaketable.uncertainty.Uncertainty (None: not computed)
    spur: tuple[float, float] | None = None  # (frequency, peak amplitude) of the residual's largest line
    robust: dict | None = None  # what an M-estimator did (None: plain least squares)
    streamed: dict | None = None  # how a record read a chunk at a time was read (None: held in memory)

    def __post_init__(self) -> None:
        if self.f0_source not in ("given", "refined", "found"):
            raise InvalidParameterError(f"f0_source={self.f0_source!r} must be 'given', 'refined' or 'found'")
        w = np.array(self.weights, dtype=np.float64)
        if w.ndim != 1 or w.size % 2 or w.size == 0:
            raise InvalidParameterError(f"weights have shape {w.shape}; they must be a vector of even length 2N >= 2")
        w.setflags(write=False)
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "warnings", tuple(self.warnings))

    @property
    def harmonics(self) -> int:
        """Number of harmonics ``N``."""
        return self.weights.size // 2

    @property
    def orders(self) -> np.ndarray:
        """Harmonic orders ``1 .. N``."""
        return np.arange(1, self.harmonics + 1)

    @property
    def frequencies(self) -> np.ndarray:
        """Harmonic frequencies ``n f0`` [Hz]."""
        return self.orders * self.f0

    @cached_property
    def amplitudes(self) -> np.ndarray:
        """Peak amplitudes ``A_n`` (eq. 12), signal units."""
        return weights_to_amplitude_phase(self.weights)[0]

    @cached_property
    def phases(self) -> np.ndarray:
        """Phases ``phi_n`` [rad] (eq. 12 with atan2), sine convention, wrapped to (-pi, pi]."""
        return weights_to_amplitude_phase(self.weights)[1]

    @cached_property
    def fundamental_missing(self) -> str:
        """Why there is no fundamental to refer the harmonics to (``""`` when there is one).

        A1 below three standard errors of an amplitude (``residual_rms sqrt(2 / n)``) is
        noise; A1 more than 40 dB below a harmonic means f0 is not the record's fundamental
        (10 Hz + 15 Hz analysed at 5 Hz). THD_F and the distortion are then undefined (NaN).
        """
        a = self.amplitudes
        strongest = int(np.argmax(a))
        if a.size > 1 and a[0] < FUNDAMENTAL_FLOOR * a[strongest]:
            return (f"A1 = {a[0]:.3g} is more than {-20 * math.log10(FUNDAMENTAL_FLOOR):g} dB below harmonic "
                    f"{strongest + 1} ({a[strongest]:.3g}, at {(strongest + 1) * self.f0:g} Hz): {self.f0:g} Hz is "
                    "not the record's fundamental")
        u = self.residual_rms * math.sqrt(2.0 / self.n_samples) if math.isfinite(self.residual_rms) else 0.0
        if a[0] < NOISE_STANDARD_ERRORS * u or a[0] == 0.0:
            return (f"A1 = {a[0]:.3g} is within the noise (standard error {u:.3g}): there is no fundamental at "
                    f"{self.f0:g} Hz")
        return ""

    @property
    def thd(self) -> float:
        """THD relative to the fundamental, eq. (14), as a fraction (NaN when the fundamental is missing)."""
        return math.nan if self.fundamental_missing else thd_f(self.amplitudes)

    @property
    def thd_r(self) -> float:
        """THD relative to the RMS of all harmonics, as a fraction."""
        return thd_r(self.amplitudes)

    @property
    def distortion(self) -> float:
        """Sine-test distortion incl. noise, ``sqrt(a_rms^2 - a1_rms^2) / a1_rms``.

        ``a_rms^2 - a1_rms^2`` is taken as the power of the harmonics 2..N plus the
        residual, ``sum_{n>=2} A_n^2 / 2 + residual_rms^2``: on whole periods that is the
        textbook value exactly (Parseval), and a partial last period does not bias it.
        """
        a = self.amplitudes
        if self.fundamental_missing:
            return math.nan
        # In ratios to A_1, so that nothing is squared out of range.
        ratios = a[1:] / a[0]
        noise = self.residual_rms / (a[0] / math.sqrt(2.0))
        return float(math.sqrt(float(ratios @ ratios) + noise * noise))

    @property
    def noise_power(self) -> float:
        """Mean square of what the model does not explain, ``RSS / (n - p)``.

        ``residual_rms^2`` when the model's size is not known; NaN when n <= p. With ``robust=``, the
        M-estimate's scale squared.
        """
        if not math.isfinite(self.residual_rms):
            return math.nan
        rss = self.residual_rms**2 * self.n_samples
        dof = self.uncertainty.dof if self.uncertainty is not None else self.n_samples
        return rss / dof if dof > 0 else math.nan  # no sample to spare: the noise is not measured

    @property
    def thd_dbc(self) -> float:
        """THD_F in dB relative to the fundamental, ``20 log10(THD_F)``."""
        return decibels(self.thd)

    @property
    def amplitudes_dbc(self) -> np.ndarray:
        """Each harmonic in dB relative to the fundamental, ``20 log10(A_n / A_1)``.

        0 for the fundamental; NaN when the fundamental is missing.
        """
        if self.fundamental_missing:
            return np.full(self.harmonics, math.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            return 20.0 * np.log10(self.amplitudes / self.amplitudes[0])

    @property
    def sinad_db(self) -> float:
        """SINAD [dB], IEEE 1241: the fundamental against harmonics 2..N and noise (docs/conventions.md)."""
        return math.nan if self.fundamental_missing else sinad_db(self.amplitudes, self.noise_power)

    @property
    def snr_db(self) -> float:
        """SNR [dB] with harmonics 1..N excluded from the noise, IEEE 1241 / MATLAB ``snr``."""
        return math.nan if self.fundamental_missing else snr_db(self.amplitudes, self.noise_power)

    @property
    def sfdr_db(self) -> float:
        """SFDR [dB]: the fundamental over the largest harmonic or residual line."""
        if self.fundamental_missing:
            return math.nan
        return sfdr_db(self.amplitudes, None if self.spur is None else self.spur[1])

    @property
    def enob(self) -> float:
        """Effective number of bits, ``(SINAD - 1.76) / 6.02``."""
        return enob(self.sinad_db)

    def _u(self, name: str) -> Any:
        return None if self.uncertainty is None else getattr(self.uncertainty, name)

    @property
    def amplitude_u(self) -> np.ndarray | None:
        """Standard uncertainty of each A_n (signal units), or None."""
        return self._u("amplitude")

    @property
    def phase_u(self) -> np.ndarray | None:
        """Standard uncertainty of each phi_n [rad], or None."""
        return self._u("phase")

    @property
    def thd_u(self) -> float | None:
        """Standard uncertainty of THD_F (fraction), or None."""
        return self._u("thd")

    @property
    def f0_u(self) -> float | None:
        """Standard uncertainty of f0 [Hz] (0 when f0 was given: taken as exact), or None."""
        return self._u("f0")

    @property
    def duration(self) -> float:
        """Length of the record [s], ``n_samples / fs``."""
        return self.n_samples / self.fs

    def reconstruct(self, t: ArrayLike | None = None, order: int | Sequence[int] | None = None) -> np.ndarray:
        """The estimated signal at times ``t`` [s from the first sample].

        Parameters
        ----------
        t : array_like, optional
            Times [s]; None means the record's own sample times.
        order : int or sequence of int, optional
            None gives the whole signal with its offset and trend (eq. 10); an integer or a sequence of
            integers only those harmonics (eq. 13).

        Returns
        -------
        numpy.ndarray
            The estimated signal at ``t``.
        """
        if t is None:
            t = np.arange(self.n_samples) / self.fs
        t_mid = (self.n_samples - 1) / (2.0 * self.fs)
        return synthesize(t, self.weights, self.f0, offset=self.offset, trend=self.trend, t_mid=t_mid, order=order)

    @property
    def relative_phases(self) -> np.ndarray:
        """``phi_n - n phi_1`` wrapped to (-pi, pi]: each harmonic's phase against the fundamental.

        The waveform's shape whatever the record's start.
        """
        return np.asarray(wrap_phase(self.phases - self.orders * self.phases[0]), dtype=np.float64)

    def to_dict(self) -> dict:
        """A JSON-ready dictionary (fractions, not percent; NaN/inf as ``None``).

        Returns
        -------
        dict
            Every field and derived measure, and one dictionary per harmonic under ``"harmonics"``.
        """
        return {
            "file": self.file,
            "channel": self.channel,
            "unit": self.unit,
            "method": self.method,
            "f0": self.f0,
            "f0_source": self.f0_source,
            "f0_nominal": self.f0_nominal,
            "f0_std": None if self.f0_std is None else _json_float(self.f0_std),
            "fs": self.fs,
            "n_samples": self.n_samples,
            "offset": self.offset,
            "trend": self.trend,
            "f0_u": None if self.f0_u is None else _json_float(self.f0_u),
            "harmonics": self._harmonic_dicts(),
            "reference": None if self.reference is None else {
                k: (_json_float(v) if isinstance(v, float) else v) for k, v in self.reference.items()},
            "thd": _json_float(self.thd),
            "thd_u": None if self.thd_u is None else _json_float(self.thd_u),
            "thd_dbc": _json_float(self.thd_dbc),
            "thd_r": _json_float(self.thd_r),
            "distortion": _json_float(self.distortion),
            "sinad_db": _json_float(self.sinad_db),
            "snr_db": _json_float(self.snr_db),
            "sfdr_db": _json_float(self.sfdr_db),
            "enob": _json_float(self.enob),
            "spur": None if self.spur is None else {"frequency": self.spur[0], "amplitude": self.spur[1]},
            "residual_rms": _json_float(self.residual_rms),
            "uncertainty": None if self.uncertainty is None else self.uncertainty.to_dict(),
            "robust": self.robust,
            "streamed": self.streamed,
            "seed": self.seed,
            "warnings": as_json(self.warnings),
        }

    def _harmonic_dicts(self) -> list[dict]:
        rows = []
        u = self.uncertainty
        for i, (n, f, a, p, r, db) in enumerate(zip(self.orders, self.frequencies, self.amplitudes, self.phases,
                                                    self.relative_phases, self.amplitudes_dbc)):
            row = {"order": int(n), "frequency": float(f), "amplitude": float(a), "phase": float(p),
                   "relative_phase": float(r), "dbc": _json_float(db)}
            if u is not None:
                row.update(amplitude_u=_json_float(u.amplitude[i]), phase_u=_json_float(u.phase[i]),
                           relative_phase_u=_json_float(u.relative_phase[i]))
            rows.append(row)
        return rows

    def to_dataframe(self) -> pd.DataFrame:
        """One row per harmonic: ``order, frequency, amplitude, phase``.

        Returns
        -------
        pandas.DataFrame
            ``attrs`` holds f0, the unit, THD_F, THD_R, the distortion and the warnings.
        """
        import pandas as pd

        frame = pd.DataFrame({"order": self.orders, "frequency": self.frequencies, "amplitude": self.amplitudes,
                              "phase": self.phases})
        frame.attrs.update({"f0": self.f0, "unit": self.unit, "thd": self.thd, "thd_r": self.thd_r,
                            "distortion": self.distortion, "warnings": [w.to_dict() for w in self.warnings]})
        return frame

    def _rows(self) -> list[tuple[str, str, str, str]]:
        return [(str(n), f"{f:.6g}", f"{a:.6g}", f"{p:+.6f}")
                for n, f, a, p in zip(self.orders, self.frequencies, self.amplitudes, self.phases)]

    def _summary(self) -> str:
        thd = "undefined (no fundamental)" if self.fundamental_missing else f"{100 * self.thd:.4g} %"
        return f"f0 {self.f0:.9g} Hz ({self.f0_source}), THD_F {thd}, {len(self.warnings)} warning(s)"

    def __repr__(self) -> str:
        unit = f" [{self.unit}]" if self.unit else ""
        head = f"{'order':>5}  {'frequency [Hz]':>14}  {'amplitude' + unit:>16}  {'phase [rad]':>11}"
        lines = [f"HarmonicEstimate({self.method}): {self._summary()}", head]
        lines += [f"{n:>5}  {f:>14}  {a:>16}  {p:>11}" for n, f, a, p in self._rows()]
        lines += [f"warning [{w.code.value}]: {w.message}" for w in self.warnings]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        import html

        unit = f" [{html.escape(self.unit)}]" if self.unit else ""
        rows = "".join(f"<tr><td>{n}</td><td>{f}</td><td>{a}</td><td>{p}</td></tr>" for n, f, a, p in self._rows())
        notes = "".join(f"<li><code>{w.code.value}</code> {html.escape(w.message)}</li>" for w in self.warnings)
        return (f"<p>HarmonicEstimate ({html.escape(self.method)}): {html.escape(self._summary())}</p>"
                f"<table><tr><th>order</th><th>frequency [Hz]</th><th>amplitude{unit}</th><th>phase [rad]</th></tr>"
                f"{rows}</table>" + (f"<ul>{notes}</ul>" if notes else ""))

    def plot(self, signal: ArrayLike | None = None, *, ax: Axes | None = None,
             path: str | os.PathLike[str] | None = None) -> Any:
        """Plot the estimate (and the record, if given). See :mod:`shaketable.plotting`.

        Parameters
        ----------
        signal : array_like, optional
            The record the estimate was made from.
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (new ones when None).
        path : str or path-like, optional
            Write the full figure there instead (record, reconstruction, harmonics, spectrum).

        Returns
        -------
        object
            The axes drawn into, or what :func:`shaketable.plotting.save_estimate_figure` returns with ``path``.
        """
        from . import plotting

        if path is not None:
            return plotting.save_estimate_figure(self, signal, path)
        return plotting.plot_estimate(self, signal, ax=ax)
