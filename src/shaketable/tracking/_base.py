"""The streaming protocol every tracker follows, and the shared loop around its kernel."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import _validate
from .._kernels.layout import TRACKER, record
from ..errors import InvalidParameterError, InvalidSignalError
from ..harmonics import HarmonicEstimate

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

# Trackers keep (2N+1)^2 state and cost as much per sample.
MAX_TRACKED_HARMONICS = 200
_NO_HISTORY = np.empty((0, 1))
_NO_ERRORS = np.empty(0)
# The TRACKER record's method fields, 0 where a method does not use them.
_NOT_USED = {"forgetting": 0.0, "mu": 0.0, "eps": 0.0, "q": 0.0, "r": 0.0, "moves": 0, "innovation_moves": 0,
             "theta": 0.0, "target": 0.0, "gain": 0.0, "rate_memory": 0.0}


def forgetting_factor(value: float, name: str = "forgetting") -> float:
    """A forgetting factor in (0, 1].

    Parameters
    ----------
    value : float
        The factor.
    name : str
        The option's name, for the error.

    Returns
    -------
    float
        ``value``, checked.

    Raises
    ------
    InvalidParameterError
        When it is not in (0, 1].
    """
    value = _validate.positive_float(value, name)
    if value > 1.0:
        raise InvalidParameterError(f"{name}={value} is out of range; a forgetting factor must be in (0, 1]")
    return value


class Tracker:
    """Base of the trackers: one update per sample, memory independent of the samples seen.

    Subclasses set ``name``, hold their state in numpy arrays and implement
    ``_run(block, history, errors)``, which calls their compiled kernel.
    ``update(samples)`` takes one sample or a block; the result is the same as
    feeding the samples one by one.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    f0 : float
        The fundamental [Hz] (known).
    harmonics : int
        Harmonics tracked, N (all below Nyquist).
    offset : bool
        Whether an offset is tracked too (the last weight).
    """

    name = ""
    stochastic = False

    def __init__(self, *, fs: float, f0: float, harmonics: int = 6, offset: bool = True) -> None:
        self.fs = _validate.positive_float(fs, "fs", "Hz")
        self.f0 = _validate.positive_float(f0, "f0", "Hz")
        # The per-sample cost and state grow as (2N)^2: 200 harmonics is 1.3 MB and ~40 us.
        self.harmonics = _validate.integer(harmonics, "harmonics", minimum=1, maximum=MAX_TRACKED_HARMONICS)
        if not isinstance(offset, (bool, np.bool_)):
            raise InvalidParameterError(f"offset={offset!r} must be True or False")
        self.offset = bool(offset)
        if self.harmonics * self.f0 >= self.fs / 2.0:
            raise InvalidParameterError(
                f"f0={self.f0:g} Hz puts harmonic {self.harmonics} at {self.harmonics * self.f0:g} Hz, at or "
                f"above Nyquist ({self.fs / 2:g} Hz)"
            )
        self.unknowns = 2 * self.harmonics + int(self.offset)
        self._x = np.zeros(self.unknowns)
        self._k = 0
        self._stats = np.zeros(4)  # exponentially weighted: count, e^2, a, a^2

    # --- the protocol -------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Samples seen so far."""
        return self._k

    @property
    def weights(self) -> np.ndarray:
        """Current weight vector of eq. (9) (a copy; the offset is not part of it)."""
        return self._x[: 2 * self.harmonics].copy()

    @property
    def ratio(self) -> float:
        """f0 / fs, the fundamental in cycles per sample."""
        return self.f0 / self.fs

    @property
    def statistics_memory(self) -> float:
        """Factor of the running RMS values of the estimate (the forgetting factor, or 0.999)."""
        return 0.999

    def update(self, samples: ArrayLike) -> HarmonicEstimate:
        """Feed one sample or a block of samples; returns the current estimate.

        A block with a NaN or Inf is rejected whole and the state is left untouched.

        Parameters
        ----------
        samples : float or array_like
            One sample or a 1-D block.

        Returns
        -------
        HarmonicEstimate
            The estimate after the block.

        Raises
        ------
        InvalidSignalError
            For a sample that is not finite, or a block on which the tracker diverges (state restored).
        """
        block = self._block(samples)
        if block.size:
            self._guarded_run(block, _NO_HISTORY, _NO_ERRORS)
        return self.estimate

    def run(self, samples: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Feed a block and return its history.

        Parameters
        ----------
        samples : float or array_like
            One sample or a 1-D block.

        Returns
        -------
        tuple of numpy.ndarray
            The weights incl. offset after each sample (n, m) and the a-priori errors (n,).

        Raises
        ------
        InvalidSignalError
            For a sample that is not finite, or a block on which the tracker diverges (state restored).
        """
        block = self._block(samples)
        history = np.empty((block.size, self.unknowns))
        errors = np.empty(block.size)
        if block.size:
            self._guarded_run(block, history, errors)
        return history, errors

    def _guarded_run(self, block: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:
        """Run the kernel; if the estimate stops being finite, restore the state and say so."""
        saved = {k: v.copy() for k, v in vars(self).items() if isinstance(v, np.ndarray)}
        self._run(block, history, errors)
        if not (np.isfinite(self._x).all() and np.isfinite(self._stats).all()):
            for k, v in saved.items():
                getattr(self, k)[...] = v
            raise InvalidSignalError(
                f"the {self.name} tracker diverged on this block (its estimate is no longer finite; state restored): "
                "the options make it unstable for this signal (forgetting too small, prior or process noise too large)"
            )
        self._k += block.size

    @property
    def estimate(self) -> HarmonicEstimate:
        """The current estimate; residual and total RMS are running (exponentially weighted)."""
        count, e2, s1, s2 = self._stats
        offset = float(self._x[-1]) if self.offset else 0.0
        residual = math.sqrt(e2 / count) if count > 0 else math.nan
        total = math.sqrt(max(s2 / count - 2 * offset * s1 / count + offset**2, 0.0)) if count > 0 else math.nan
        return HarmonicEstimate(
            weights=self._x[: 2 * self.harmonics], f0=self.f0, fs=self.fs, n_samples=self._k, offset=offset,
            residual_rms=residual, total_rms=total, method=self.name, seed=getattr(self, "seed", None),
        )

    # --- helpers ---------------------------------------------------------------------
    @staticmethod
    def _block(samples: ArrayLike) -> np.ndarray:
        if samples is None or isinstance(samples, (bool, np.bool_, str)):
            raise InvalidSignalError(f"samples={samples!r} cannot be tracked; give a number or a 1-D block of numbers")
        raw = np.atleast_1d(np.asarray(samples))
        if raw.dtype.kind not in "fiu":
            raise InvalidSignalError(f"samples of dtype {raw.dtype} cannot be tracked; they must be real numbers")
        block = raw
        if block.ndim != 1:
            raise InvalidSignalError(f"samples have shape {block.shape}; give one sample or a 1-D block")
        block = np.ascontiguousarray(block, dtype=np.float64)
        bad = ~np.isfinite(block) | (np.abs(block) > _validate.MAX_ABS_SAMPLE)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InvalidSignalError(
                f"block rejected: sample {k} of the block is {block[k]}; all samples must be finite and within "
                f"+-{_validate.MAX_ABS_SAMPLE:g} (the tracker's state is unchanged)"
            )
        return block

    def _kernel_settings(self, **method: float) -> np.ndarray:
        """The kernel's :data:`~shaketable._kernels.layout.TRACKER` record, built once per tracker.

        The regressor's and the running statistics' settings, and the method's own by name
        (the fields other methods use are 0).
        """
        return record(TRACKER, **{**_NOT_USED, **method, "ratio": self.ratio, "harmonics": self.harmonics,
                                  "offset": int(self.offset), "beta": self.statistics_memory})

    def _run(self, block: np.ndarray, history: np.ndarray, errors: np.ndarray) -> None:  # pragma: no cover - abstract
        raise NotImplementedError
