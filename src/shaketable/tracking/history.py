"""A tracker's history over a record, and its convergence time."""

from __future__ import annotations

from dataclasses import dataclass, replace
from os import PathLike
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validate
from ..checks import tracking_beyond_n_check
from ..diagnostics import Diagnostic, WarningCode, as_json, codes, merge
from ..errors import InvalidParameterError
from ..estimation import estimate
from ..harmonics import HarmonicEstimate, regressor, weights_to_amplitude_phase
from ..io import Channel
from ._registry import check_options, tracker

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

# A weight vector within 1 % total vector error: the IEEE C37.118.1 phasor limit,
# extended to every harmonic.
TVE_LIMIT = 0.01


def total_vector_error(weights: ArrayLike, reference: ArrayLike) -> NDArray[np.float64]:
    """TVE(k) = ||x_hat(k) - x_ref(k)|| / ||x_ref(k)|| over the whole weight vector of eq. (9).

    Parameters
    ----------
    weights : array_like
        One weight vector (2N,) or one per sample (n, 2N), ordered as eq. (9).
    reference : array_like
        One weight vector, or one per sample (same shape as ``weights``).

    Returns
    -------
    numpy.ndarray
        The TVE of each row of ``weights``.

    Raises
    ------
    InvalidParameterError
        The shapes do not match, or a reference vector is zero.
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


def convergence_time(t: ArrayLike, weights: ArrayLike, reference: ArrayLike, *, after: float = 0.0,
                     limit: float = TVE_LIMIT) -> float | None:
    """First time >= ``after`` from which the TVE stays within ``limit`` to the end; None if never.

    Parameters
    ----------
    t : array_like
        Sample times [s].
    weights : array_like
        The estimate after each sample, (n, 2N).
    reference : array_like
        The weight vector(s) to converge to: (2N,) or (n, 2N).
    after : float, optional
        Look from this time on [s] (default 0.0).
    limit : float, optional
        The TVE bound (default 0.01, the IEEE C37.118.1 phasor limit).

    Returns
    -------
    float or None
        The convergence time [s], or None if the TVE never stays within ``limit``.
    """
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
        The tracker's name (``sa``, ``rls``, ``nlms``, ``kalman``).
    f0 : float
        The fundamental tracked [Hz].
    fs : float
        Sampling frequency [Hz].
    final : HarmonicEstimate
        The tracker's estimate after the last sample.
    f0_source : str
        ``"given"``, ``"refined"`` or ``"found"`` (by the batch estimate, before tracking).
    warnings : tuple of shaketable.diagnostics.Diagnostic
        What the batch estimate's checks found (f0 off, harmonics above N, no fundamental),
        and TRACK_NOT_CONVERGED, with the likely reason, when the TVE never stays within 1 %.
    """

    t: NDArray[np.float64]
    weights: NDArray[np.float64]
    offsets: NDArray[np.float64]
    error: NDArray[np.float64]
    reference: NDArray[np.float64]
    method: str
    f0: float
    fs: float
    final: HarmonicEstimate
    f0_source: str = "given"
    warnings: tuple[Diagnostic, ...] = ()

    @property
    def amplitudes(self) -> NDArray[np.float64]:
        """(n_samples, N) amplitudes over time (eq. 12)."""
        return weights_to_amplitude_phase(self.weights)[0]

    @property
    def phases(self) -> NDArray[np.float64]:
        """(n_samples, N) phases over time [rad] (eq. 12 with atan2)."""
        return weights_to_amplitude_phase(self.weights)[1]

    @property
    def tve(self) -> NDArray[np.float64]:
        """Total vector error of each sample's estimate against the reference."""
        return total_vector_error(self.weights, self.reference)

    @property
    def convergence_time(self) -> float | None:
        """First time [s] from which the TVE stays within 1 % (None if it never does, or the reference is zero)."""
        if not np.any(self.reference):
            return None
        return convergence_time(self.t, self.weights, self.reference)

    def convergence_after(self, after: float) -> float | None:
        """Seconds from ``after`` (e.g. a step in the signal) until the TVE stays within 1 %; None if never.

        Parameters
        ----------
        after : float
            The time [s] to measure from.

        Returns
        -------
        float or None
            The re-convergence time [s], or None if the TVE never stays within 1 % (or the reference is zero).
        """
        if not np.any(self.reference):
            return None
        tc = convergence_time(self.t, self.weights, self.reference, after=after)
        return None if tc is None else tc - after

    @property
    def amplitude_error_at_convergence(self) -> float | None:
        """Worst single-harmonic amplitude error (signal units) at the convergence time."""
        tc = self.convergence_time
        if tc is None:
            return None
        k = int(np.searchsorted(self.t, tc))
        ref = self.reference if self.reference.ndim == 1 else self.reference[k]
        ref_amp = weights_to_amplitude_phase(ref)[0]
        return float(np.max(np.abs(self.amplitudes[k] - ref_amp)))

    def harmonic(self, order: int) -> NDArray[np.float64]:
        """Harmonic ``order`` extracted over time with the evolving weights (eq. 13).

        Parameters
        ----------
        order : int
            The harmonic, 1..N.

        Returns
        -------
        numpy.ndarray
            Its contribution to each sample.
        """
        n_harm = self.weights.shape[1] // 2
        order = _validate.integer(order, "order", minimum=1, maximum=n_harm)
        h = regressor(self.t, self.f0, order)[:, -2:]
        w = self.weights[:, 2 * order - 2 : 2 * order]
        return np.einsum("ij,ij->i", h, w)

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-ready values: method, f0, convergence, the final estimate and the warnings.

        Returns
        -------
        dict
            ``method``, ``f0``, ``f0_source``, ``unit``, ``convergence_time``, ``amplitude_error_at_convergence``,
            ``n_samples``, ``final`` (as :meth:`HarmonicEstimate.to_dict`) and ``warnings``.
        """
        tc = self.convergence_time
        amp_err = self.amplitude_error_at_convergence
        return {
            "method": self.method,
            "f0": self.f0,
            "f0_source": self.f0_source,
            "unit": self.final.unit,
            "convergence_time": tc,
            "amplitude_error_at_convergence": amp_err,
            "n_samples": int(self.t.size),
            "final": self.final.to_dict(),
            "warnings": as_json(self.warnings),
        }

    def __repr__(self) -> str:
        tc = self.convergence_time
        return (f"Track({self.method}): {self.t.size} samples at {self.fs:g} Hz, "
                f"f0 {self.f0:.9g} Hz ({self.f0_source}), "
                f"{'never converges' if tc is None else f'converged at {tc:.4g} s'} (TVE <= 1 %), "
                f"{len(self.warnings)} warning(s)")

    def to_dataframe(self) -> pd.DataFrame:
        """One row per sample: ``t``, ``A1..AN``, ``phi1..phiN``, ``offset``, ``error``.

        Returns
        -------
        pandas.DataFrame
            The history, with method, f0, unit and convergence time in its ``attrs``.
        """
        import pandas as pd

        n = self.weights.shape[1] // 2
        columns = {"t": self.t}
        columns.update({f"A{k + 1}": self.amplitudes[:, k] for k in range(n)})
        columns.update({f"phi{k + 1}": self.phases[:, k] for k in range(n)})
        columns.update({"offset": self.offsets, "error": self.error})
        frame = pd.DataFrame(columns)
        frame.attrs.update({"method": self.method, "f0": self.f0, "unit": self.final.unit,
                            "convergence_time": self.convergence_time})
        return frame

    def plot(self, *, path: str | PathLike[str] | None = None) -> Figure:
        """Amplitudes, phases and error against time; see :mod:`shaketable.plotting`.

        Parameters
        ----------
        path : str or path-like, optional
            Where to write the figure (not written when None).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from .. import plotting

        return plotting.track_figure([self], path=path)


def track(signal: ArrayLike | Channel, fs: float | None = None, *, f0: float | str, method: str = "sa",
          harmonics: int = 6, reference: ArrayLike | None = None, refine: bool = False,
          band: tuple[float, float] | None = None, seed: int | None = None, **options: Any) -> Track:
    """Run a tracker over a whole record and keep its history.

    Parameters
    ----------
    signal : array_like or Channel
        The record (a :class:`~shaketable.io.Channel` brings fs and unit).
    fs : float, optional
        Sampling frequency [Hz] (required for an array).
    f0 : float or "auto"
        The fundamental [Hz]; with ``refine`` a nominal value searched +-10 %, ``"auto"`` searched
        over the band: the batch estimate finds it before tracking.
    method : str, optional
        The tracker: ``sa`` (default), ``rls``, ``nlms`` or ``kalman``.
    harmonics : int, optional
        Harmonics tracked, 1..N (default 6).
    reference : array_like, optional
        What convergence is measured against: a weight vector (2N,), one per sample (n, 2N), or None
        for the batch least-squares estimate of the whole record (whose checks then say if f0 is off
        or harmonics are missing: see ``Track.warnings``).
    refine : bool, optional
        Take ``f0`` as nominal and find it within +-10 % first (default False).
    band : (float, float), optional
        With ``f0="auto"``: the band searched [Hz].
    seed : int, optional
        Seed of the frequency search (and, unless given in ``options``, of the ``sa`` tracker).
    **options
        The options tracker ``method`` declares (see :func:`~shaketable.tracking.tracker`); ``offset`` is the
        batch estimate's too.

    Returns
    -------
    Track
        The per-sample history, the final estimate, and the warnings.

    Raises
    ------
    InvalidParameterError
        No fs for an array, an empty record, a reference of the wrong shape, or a tracker option its class does
        not declare (refused before any work).
    """
    check_options(method, options)  # an unknown option is refused before the batch estimate runs
    record = signal if isinstance(signal, Channel) else None
    if record is not None:
        fs = record.fs if fs is None else fs
        signal = record.values
    if fs is None:
        raise InvalidParameterError("fs is required for an array of samples (give fs=, or pass a Channel)")
    a = _validate.signal_array(signal)
    if a.size < 1:
        raise InvalidParameterError("the signal is empty; tracking needs at least one sample")
    if method == "sa" and seed is not None:
        options.setdefault("seed", seed)
    found: str = "given"
    checked: tuple[Diagnostic, ...] = ()
    batch: HarmonicEstimate | None = None
    if reference is None or isinstance(f0, str) or refine:
        batch = estimate(a, fs, f0=f0, harmonics=harmonics, method="ls", offset=options.get("offset", True),
                         refine=refine, band=band, seed=seed)
        f0, found, checked = batch.f0, batch.f0_source, batch.warnings
        if WarningCode.HARMONICS_BEYOND_N not in codes(checked):
            ripple = tracking_beyond_n_check(a, batch)
            checked = checked + ((ripple,) if ripple is not None else ())
        if reference is None:
            reference = batch.weights
    tr = tracker(method, fs=fs, f0=f0, harmonics=harmonics, **options)
    reference = np.asarray(reference, dtype=np.float64)
    if reference.shape not in ((2 * tr.harmonics,), (a.size, 2 * tr.harmonics)):
        raise InvalidParameterError(
            f"reference has shape {reference.shape}; it must be ({2 * tr.harmonics},) or ({a.size}, {2 * tr.harmonics})"
        )
    history, error = tr.run(a)
    m = 2 * tr.harmonics
    offsets = history[:, m] if tr.offset else np.zeros(a.size)
    final = tr.estimate
    if batch is not None and batch.f0_source != "given":  # the tracker ran at the f0 the search found
        final = replace(final, f0_source=batch.f0_source, f0_nominal=batch.f0_nominal, f0_std=batch.f0_std)
    if record is not None:
        final = replace(final, unit=record.unit, file=record.source, channel=record.name)
    result = Track(
        t=np.arange(a.size) / tr.fs, weights=history[:, :m], offsets=offsets, error=error, reference=reference,
        method=tr.name, f0=tr.f0, fs=tr.fs, final=final, f0_source=found,
        warnings=merge(record.warnings if record else (), checked),
    )
    if result.convergence_time is None:
        reasons = {WarningCode.F0_OFF: "f0 is not the record's fundamental (use --refine)",
                   WarningCode.HARMONICS_BEYOND_N: "harmonics above N are left in the error (use more --harmonics)",
                   WarningCode.FUNDAMENTAL_MISSING: "there is no fundamental at f0"}
        why = [text for code, text in reasons.items() if code in codes(checked)]
        if not why:
            why = ["the record is short for the tracker's memory, or its harmonics change within it (a lower "
                   "forgetting factor follows faster)"]
        result = replace(result, warnings=result.warnings + (Diagnostic(
            WarningCode.TRACK_NOT_CONVERGED,
            f"the {tr.name} tracker never stays within 1 % total vector error of the reference: {'; '.join(why)}"),))
    return result
