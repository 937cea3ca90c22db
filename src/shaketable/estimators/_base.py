"""The protocol every estimator follows, the problem it is given, and the registry."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from .._blas import all_cores
from ..diagnostics import Diagnostic
from ..errors import InvalidParameterError, InvalidTypeError
from ..harmonics import design, f0_derivative, regressor

if TYPE_CHECKING:
    from ..blocksums import NormalSums

__all__ = ["Problem", "Fit", "Estimator", "register", "get_estimator", "available_methods"]

# Records whose regressor has more elements than this are handled in chunks of about
# CHUNK_ELEMENTS regressor elements (20 MB), so memory does not grow with the record.
LARGE_REGRESSOR = 20_000_000
CHUNK_ELEMENTS = 2_500_000
# From this many samples the normal equations come from block moments (a matrix product on every core; below,
# the compiled recurrence is quicker).
PARALLEL_SAMPLES = 1_000_000


@dataclass(frozen=True, eq=False)
class Problem:
    """One validated estimation problem: a record, its sampling and the model size.

    Built by :func:`shaketable.estimate`, which has already checked every field.

    Attributes
    ----------
    signal : numpy.ndarray
        The record's samples (float64).
    fs : float
        Sampling frequency [Hz].
    f0 : float
        Fundamental frequency [Hz].
    harmonics : int
        Number of harmonics ``N``.
    offset : bool
        Whether the offset (DC) term is estimated.
    detrend : bool
        Whether a linear trend is estimated with the harmonics.
    """

    signal: np.ndarray
    fs: float
    f0: float
    harmonics: int
    offset: bool = True
    detrend: bool = False

    @property
    def n_samples(self) -> int:
        """Number of samples of the record."""
        return self.signal.size

    @property
    def unknowns(self) -> int:
        """Number of unknowns: 2N weights, plus one each for the offset and the trend."""
        return 2 * self.harmonics + int(self.offset) + int(self.detrend)

    @property
    def cycles(self) -> float:
        """Number of fundamental periods in the record, ``n f0 / fs``."""
        return self.n_samples * self.f0 / self.fs

    @cached_property
    def t(self) -> np.ndarray:
        """Sample times [s] from the first sample."""
        return np.arange(self.n_samples) / self.fs

    @cached_property
    def design(self) -> np.ndarray:
        """Regressor of eq. (9), then the offset column (``offset``), then the trend column (``detrend``)."""
        return design(self.n_samples, self.fs, self.f0, self.harmonics, offset=self.offset, detrend=self.detrend)

    @cached_property
    def gram(self) -> np.ndarray:
        """``design' design``, built once (the sa fit and the checks on its residual both use it)."""
        h = self.design
        return h.T @ h

    @cached_property
    def signal_mean(self) -> float:
        """The record's mean (the estimators centre on it); a long record's from its block moments' sums."""
        if self.n_samples >= PARALLEL_SAMPLES:
            return float(self.sums.D[0, 0].real) / self.n_samples
        return float(self.signal.mean())

    @cached_property
    def signal_range(self) -> tuple[float, float]:
        """The record's smallest and largest sample."""
        return float(self.signal.min()), float(self.signal.max())

    def gram_with_f0(self, weights: np.ndarray) -> np.ndarray:
        """J'J of the design's columns and d a_hat / d f0 at ``weights`` (the uncertainty of a fitted f0).

        Parameters
        ----------
        weights : numpy.ndarray
            The harmonic weights the derivative is taken at.

        Returns
        -------
        numpy.ndarray
            ``(unknowns + 1) x (unknowns + 1)``, the f0 column last.
        """
        column = f0_derivative(self.design, weights, self.t)
        cross = self.design.T @ column
        return np.block([[self.gram, cross[:, None]], [cross[None, :], np.array([[column @ column]])]])

    @property
    def large(self) -> bool:
        """Whether the regressor is too large to build whole (then it is used in chunks)."""
        return self.n_samples * self.unknowns > LARGE_REGRESSOR

    def chunks(self, size: int | None = None) -> Iterator[tuple[int, int, np.ndarray]]:
        """The design's rows over the record, about CHUNK_ELEMENTS at a time.

        Parameters
        ----------
        size : int, optional
            Rows per chunk (default: CHUNK_ELEMENTS regressor elements, at least 1000 rows).

        Yields
        ------
        start, stop : int
            The chunk's samples.
        rows : numpy.ndarray
            The design's rows at those samples.
        """
        size = size or max(1000, CHUNK_ELEMENTS // self.unknowns)
        for start in range(0, self.n_samples, size):
            stop = min(start + size, self.n_samples)
            t = np.arange(start, stop) / self.fs
            h = regressor(t, self.f0, self.harmonics, offset=self.offset)
            if self.detrend:
                h = np.column_stack([h, t - (self.n_samples - 1) / (2.0 * self.fs)])
            yield start, stop, h

    @cached_property
    def normal_equations(self) -> tuple[np.ndarray, np.ndarray, float]:
        """G = H'H, b = H'a and c = a'a of the record over ``design``'s columns, in one O(n N) pass.

        Short records: the compiled kernel of the frequency search (closed-form Gram sums, one recurrence pass
        for b). From PARALLEL_SAMPLES samples: the block moments of :mod:`shaketable.blocksums` (one matrix
        product with the record, on every core), the sums a record read in chunks gets too.
        """
        if self.n_samples >= PARALLEL_SAMPLES:
            from .. import blocksums  # the long-record path: imported where a record takes it (docs/architecture.md)

            return blocksums.normal_equations(self.sums, self.harmonics, self.offset, self.detrend, self.fs)
        from .._kernels import projection

        theta = 2.0 * np.pi * self.f0 / self.fs
        G, b, c = projection.normal_equations(self.signal, theta, self.harmonics, int(self.offset),
                                              int(self.detrend))
        if self.detrend:
            scale = (self.n_samples - 1) / (2.0 * self.fs)  # u = (t - t_mid) / scale
            G[-1, :] *= scale
            G[:, -1] *= scale
            b[-1] *= scale
        return G, b, float(c)

    @cached_property
    def sums(self) -> NormalSums:
        """The record's :class:`~shaketable.blocksums.NormalSums` at f0, from block moments of order 1.

        One matrix product with the record, on every core: its normal equations and the check's f0 step.
        """
        from .. import blocksums  # the long-record path (see normal_equations)

        theta = 2.0 * np.pi * self.f0 / self.fs
        with all_cores():
            moments = blocksums.chunk_moments(self.signal, 0, self.n_samples, theta, self.harmonics, 1,
                                              blocksums.block_length(self.n_samples), extremes=False)
        return blocksums.sums_at(moments, theta, derivative=True)

    def f0_step(self, solution: np.ndarray) -> tuple[float, float] | None:
        """``(step, std)`` of f0 from ``solution`` over the design's columns, from :attr:`sums`.

        Parameters
        ----------
        solution : numpy.ndarray
            A solution over the design's columns.

        Returns
        -------
        (float, float) or None
            The Gauss-Newton step in f0 and its standard deviation [Hz] for a long record; None for a short
            one, whose check takes it from the residual.
        """
        if self.n_samples < PARALLEL_SAMPLES:
            return None
        from .. import blocksums  # the long-record path (see normal_equations)

        return blocksums.f0_step(self.sums, solution, self.harmonics, self.offset, self.detrend, self.fs)

    def drift(self, solution: np.ndarray) -> tuple[float, float] | None:
        """``(slope, std)`` of the residual from ``solution`` over the design's columns, from :attr:`sums`.

        Parameters
        ----------
        solution : numpy.ndarray
            A solution over the design's columns.

        Returns
        -------
        (float, float) or None
            The slope and its standard deviation [signal units / s] for a long record without a trend column;
            None otherwise (the check samples the residual).
        """
        if self.n_samples < PARALLEL_SAMPLES or self.detrend or self.sums.D.shape[0] < 2:
            return None
        from .. import blocksums  # the long-record path (see normal_equations)

        return blocksums.drift(self.sums, solution, self.harmonics, self.offset, self.fs)

    def centred(self, mean: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(G, b, c) of the record minus ``mean`` (exact algebra on ``normal_equations``).

        Parameters
        ----------
        mean : float
            The value taken off every sample.

        Returns
        -------
        G, b : numpy.ndarray
            ``H'H`` and ``H'(a - mean)``.
        c : float
            ``(a - mean)'(a - mean)``.
        """
        G, b, c = self.normal_equations
        if not self.offset or mean == 0.0:
            return G, b, c
        m = 2 * self.harmonics
        column_sums = G[:, m]  # sum over samples of each regressor column (the offset column is ones)
        return G, b - mean * column_sums, c - 2.0 * mean * b[m] + self.n_samples * mean * mean

    def split(self, solution: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Split a solution over ``design``'s columns into (weights, offset, trend).

        Parameters
        ----------
        solution : numpy.ndarray
            A solution over the design's columns.

        Returns
        -------
        weights : numpy.ndarray
            The ``2N`` harmonic weights.
        offset, trend : float
            The offset and the trend (0 when not estimated).
        """
        m = 2 * self.harmonics
        offset = float(solution[m]) if self.offset else 0.0
        trend = float(solution[m + int(self.offset)]) if self.detrend else 0.0
        return solution[:m], offset, trend


@dataclass(frozen=True, eq=False)
class Fit:
    """What an estimator returns: the solution vector and notes on it.

    Attributes
    ----------
    weights : numpy.ndarray
        The harmonic weights ``[x11, x12, ..., xN1, xN2]``.
    offset : float
        The offset (DC) term.
    warnings : tuple of Diagnostic
        Anything that limits the fit's accuracy.
    trend : float
        The trend's slope [signal units / s].
    """

    weights: np.ndarray
    offset: float = 0.0
    warnings: tuple[Diagnostic, ...] = field(default=())
    trend: float = 0.0


@runtime_checkable
class Estimator(Protocol):
    """An estimator turns a :class:`Problem` into a :class:`Fit`.

    ``stochastic`` estimators receive an integer seed; deterministic ones get ``None``.
    """

    @property
    def name(self) -> str:
        """The name the registry knows it by."""
        ...

    @property
    def stochastic(self) -> bool:
        """Whether it draws random numbers (and so takes a seed)."""
        ...

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        """Estimate the weights (and offset, trend) of ``problem``.

        Parameters
        ----------
        problem : Problem
            The validated record and model.
        seed : int or None, optional
            The seed of a stochastic estimator (None for a deterministic one).

        Returns
        -------
        Fit
            The solution and notes on it.
        """
        ...


_REGISTRY: dict[str, Estimator] = {}


def register(estimator: Estimator) -> Estimator:
    """Add an estimator instance to the registry under ``estimator.name``.

    Parameters
    ----------
    estimator : Estimator
        An instance following the protocol (``name``, ``stochastic``, ``fit``).

    Returns
    -------
    Estimator
        ``estimator`` itself.

    Raises
    ------
    InvalidTypeError
        If ``estimator`` does not follow the protocol.
    """
    if not isinstance(estimator, Estimator):
        raise InvalidTypeError(f"{estimator!r} does not follow the Estimator protocol (name, stochastic, fit)")
    _REGISTRY[estimator.name] = estimator
    return estimator


def available_methods() -> tuple[str, ...]:
    """Names of the registered estimators.

    Returns
    -------
    tuple of str
        Sorted.
    """
    return tuple(sorted(_REGISTRY))


def get_estimator(method: str | Estimator) -> Estimator:
    """Look up an estimator by name, or pass an :class:`Estimator` instance through.

    Parameters
    ----------
    method : str or Estimator
        A registered name (``"ls"``, ``"sa"``, ``"fft"``, ...) or an instance.

    Returns
    -------
    Estimator
        The registered estimator.

    Raises
    ------
    InvalidParameterError
        If no estimator is registered under the name.
    InvalidTypeError
        If ``method`` is neither a name nor an estimator.
    """
    if isinstance(method, str):
        try:
            return _REGISTRY[method]
        except KeyError:
            raise InvalidParameterError(
                f"method={method!r} is not known; choose one of {', '.join(available_methods())}"
            ) from None
    if isinstance(method, Estimator):
        return method
    raise InvalidTypeError(f"method={method!r} must be a method name or an Estimator instance")
