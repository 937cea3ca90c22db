"""A tracker's history over a record, and its convergence time."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import _validate
from ..errors import InvalidParameterError
from ..harmonics import HarmonicEstimate, regressor, weights_to_amplitude_phase

# A weight vector within 1 % total vector error: the IEEE C37.118.1 phasor limit,
# extended to every harmonic.
TVE_LIMIT = 0.01


def total_vector_error(weights, reference) -> np.ndarray:
    """TVE(k) = ||x_hat(k) - x_ref(k)|| / ||x_ref(k)|| over the whole weight vector of eq. (9).

    ``reference`` is one weight vector or one per sample (same shape as ``weights``).
    """
    w = np.atleast_2d(np.asarray(weights, dtype=np.float64))
    ref = np.asarray(reference, dtype=np.float64)
    if ref.ndim == 1:
        ref = np.broadcast_to(ref, w.shape)
    if ref.shape != w.shape:
        raise InvalidParameterError(f"reference has shape {ref.shape}; it must be ({w.shape[1]},) or {w.shape}")
    norm = np.linalg.norm(ref, axis=1)
    if np.any(norm == 0):
        raise InvalidParameterError("the reference weight vector is zero; the TVE is undefined")
    return np.linalg.norm(w - ref, axis=1) / norm


def convergence_time(t, weights, reference, *, after=0.0, limit=TVE_LIMIT):
    """First time >= ``after`` from which the TVE stays within ``limit`` to the end; None if never."""
    t = np.asarray(t, dtype=np.float64)
    tve = total_vector_error(weights, reference)
    start = int(np.searchsorted(t, after, side="left"))
    outside = np.flatnonzero(~(tve[start:] <= limit))  # NaN (a diverged estimate) is outside too
    if outside.size == 0:
        return float(t[start]) if start < t.size else None
    last = start + int(outside[-1]) + 1
    return float(t[last]) if last < t.size else None


@dataclass(frozen=True, eq=False)
class Track:
    """A tracker's per-sample history over one record.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s] from the first sample.
    weights : numpy.ndarray
        Shape (n_samples, 2N): the estimate after each sample, ordered as eq. (9).
    offsets : numpy.ndarray
        The offset estimate after each sample (zeros without an offset term).
    error : numpy.ndarray
        e(k) = a(k) - a_hat(k) with a_hat(k) = h(k)'x(k-1), the prediction before sample k.
    reference : numpy.ndarray
        The weight vector(s) convergence is measured against (true weights, or batch LS).
    method : str
    per_sample_us : float
        Wall time per sample of the update [us], measured on this run.
    final : HarmonicEstimate
    """

    t: np.ndarray
    weights: np.ndarray
    offsets: np.ndarray
    error: np.ndarray
    reference: np.ndarray
    method: str
    f0: float
    fs: float
    per_sample_us: float
    final: HarmonicEstimate
    options: dict = field(default_factory=dict)

    @property
    def amplitudes(self) -> np.ndarray:
        """(n_samples, N) amplitudes over time (eq. 12)."""
        return weights_to_amplitude_phase(self.weights)[0]

    @property
    def phases(self) -> np.ndarray:
        """(n_samples, N) phases over time [rad] (eq. 12 with atan2)."""
        return weights_to_amplitude_phase(self.weights)[1]

    @property
    def tve(self) -> np.ndarray:
        return total_vector_error(self.weights, self.reference)

    @property
    def convergence_time(self):
        """First time [s] from which the TVE stays within 1 % (None if it never does, or the reference is zero)."""
        if not np.any(self.reference):
            return None
        return convergence_time(self.t, self.weights, self.reference)

    def convergence_after(self, after: float):
        """Seconds from ``after`` (e.g. a step in the signal) until the TVE stays within 1 %; None if never."""
        if not np.any(self.reference):
            return None
        tc = convergence_time(self.t, self.weights, self.reference, after=after)
        return None if tc is None else tc - after

    @property
    def amplitude_error_at_convergence(self):
        """Worst single-harmonic amplitude error (signal units) at the convergence time."""
        tc = self.convergence_time
        if tc is None:
            return None
        k = int(np.searchsorted(self.t, tc))
        ref = self.reference if self.reference.ndim == 1 else self.reference[k]
        ref_amp = weights_to_amplitude_phase(ref)[0]
        return float(np.max(np.abs(self.amplitudes[k] - ref_amp)))

    def harmonic(self, order: int) -> np.ndarray:
        """Harmonic ``order`` extracted over time with the evolving weights (eq. 13)."""
        n_harm = self.weights.shape[1] // 2
        order = _validate.integer(order, "order", minimum=1, maximum=n_harm)
        h = regressor(self.t, self.f0, order)[:, -2:]
        w = self.weights[:, 2 * order - 2 : 2 * order]
        return np.einsum("ij,ij->i", h, w)

    def to_dict(self) -> dict:
        tc = self.convergence_time
        amp_err = self.amplitude_error_at_convergence
        return {
            "method": self.method,
            "convergence_time": tc,
            "amplitude_error_at_convergence": amp_err,
            "per_sample_us": self.per_sample_us,
            "n_samples": int(self.t.size),
            "final": self.final.to_dict(),
        }

    def plot(self, *, path=None):
        """Amplitudes, phases and error against time; see :mod:`shaketable.plotting`."""
        from .. import plotting

        return plotting.track_figure([self], path=path)


def track(signal, fs, *, f0, method="sa", harmonics=6, reference=None, **options) -> Track:
    """Run a tracker over a whole record and keep its history.

    ``reference`` (for the convergence time) is a weight vector (2N,), one per sample
    (n, 2N), or None for the batch least-squares estimate of the whole record.
    """
    from ..estimation import estimate
    from . import tracker as make_tracker

    a = _validate.signal_array(signal)
    tr = make_tracker(method, fs=fs, f0=f0, harmonics=harmonics, **options)
    if a.size < 1:
        raise InvalidParameterError("the signal is empty; tracking needs at least one sample")
    if reference is None:
        reference = estimate(a, fs, f0=f0, harmonics=harmonics, method="ls", offset=tr.offset).weights
    reference = np.asarray(reference, dtype=np.float64)
    if reference.shape not in ((2 * tr.harmonics,), (a.size, 2 * tr.harmonics)):
        raise InvalidParameterError(
            f"reference has shape {reference.shape}; it must be ({2 * tr.harmonics},) or ({a.size}, {2 * tr.harmonics})"
        )
    warm = make_tracker(method, fs=fs, f0=f0, harmonics=harmonics, **options)
    warm.run(a[: min(a.size, 16)])  # compile (or load) the kernel before timing
    t0 = time.perf_counter()
    history, error = tr.run(a)
    elapsed = time.perf_counter() - t0
    m = 2 * tr.harmonics
    offsets = history[:, m] if tr.offset else np.zeros(a.size)
    return Track(
        t=np.arange(a.size) / tr.fs, weights=history[:, :m], offsets=offsets, error=error, reference=reference,
        method=tr.name, f0=tr.f0, fs=tr.fs, per_sample_us=elapsed / a.size * 1e6, final=tr.estimate,
        options=dict(options),
    )
