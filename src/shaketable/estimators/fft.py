"""``fft``: harmonic amplitudes and phases from the spectrum.

For a record of whole periods the harmonics sit exactly on FFT bins and the bins
give the least-squares answer. For any other record a Hann window is applied
and the windowed spectrum is evaluated at the exact harmonic frequencies (the
limit of interpolating between bins); leakage from the other harmonics then
limits the accuracy, and the result says so in its warnings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..diagnostics import Diagnostic, WarningCode
from ..harmonics import phasors_to_weights, trend_column
from ._base import Fit, Problem

# A record counts as whole periods when n f0 / fs is within this of an integer.
COHERENCE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class FourierBins:
    """Spectral estimator: FFT bins for coherent records, Hann window otherwise.

    Attributes
    ----------
    name : str
        ``"fft"``.
    stochastic : bool
        False.
    """

    name: str = "fft"
    stochastic: bool = False

    def fit(self, problem: Problem, seed: int | None = None) -> Fit:
        """Estimate the weights (and offset, trend) of ``problem``.

        Parameters
        ----------
        problem : Problem
            The validated record and model.
        seed : int or None, optional
            Unused (a deterministic estimator).

        Returns
        -------
        Fit
            The solution and notes on it.
        """
        signal, trend = problem.signal, 0.0
        notes: tuple[Diagnostic, ...] = ()
        if problem.detrend:
            # A straight-line fit removed before the transform; it ignores the harmonics,
            # so it is only approximate for a record of partial periods.
            u = trend_column(problem.n_samples, problem.fs)
            trend = float(u @ signal / (u @ u))
            signal = signal - trend * u
            notes = (Diagnostic(WarningCode.FFT_TREND, "fft removes the trend by a straight-line fit before the "
                                "transform, which takes part of the harmonics with it (strongly on short records); "
                                "use method 'ls' or 'sa' for a joint fit"),)
        cycles = problem.cycles
        whole = round(cycles)
        if whole >= 1 and abs(cycles - whole) <= COHERENCE_TOLERANCE * max(1.0, cycles):
            fit = self._coherent(problem, signal, whole)
        else:
            fit = self._windowed(problem, signal)
        return Fit(weights=fit.weights, offset=fit.offset, trend=trend, warnings=notes + fit.warnings)

    @staticmethod
    def _coherent(problem: Problem, signal: np.ndarray, cycles: int) -> Fit:
        n = problem.n_samples
        spectrum = np.fft.rfft(signal)
        bins = spectrum[cycles * np.arange(1, problem.harmonics + 1)]
        # x1 sin + x2 cos = Re(z e^{j w k}) puts (n/2) z in the bin (z = x2 - j x1: harmonics.weights_to_phasors).
        weights = 2.0 * phasors_to_weights(bins) / n
        offset = float(spectrum[0].real / n) if problem.offset else 0.0
        return Fit(weights=weights, offset=offset)

    @staticmethod
    def _windowed(problem: Problem, signal: np.ndarray) -> Fit:
        window = np.hanning(problem.n_samples)
        gain = window.sum()
        offset = 0.0
        if problem.offset:
            offset = float(window @ signal / gain)  # windowed mean: little leakage from the harmonics
            signal = signal - offset
        # Windowed spectrum at n f0: sum w a sin / (gain/2) -> x_n1, sum w a cos / (gain/2) -> x_n2.
        m = 2 * problem.harmonics
        weighted = window * signal
        projection = np.zeros(m)
        for start, stop, h in problem.chunks():
            projection += h[:, :m].T @ weighted[start:stop]
        weights = 2.0 * projection / gain
        warning = Diagnostic(
            WarningCode.LEAKAGE,
            f"the record holds {problem.cycles:.6g} periods of f0, not a whole number: FFT leakage "
            "limits accuracy (Hann window, spectrum evaluated at the harmonic frequencies); "
            "use method 'ls' or 'sa' for the exact least-squares answer"
        )
        return Fit(weights=weights, offset=offset, warnings=(warning,))
