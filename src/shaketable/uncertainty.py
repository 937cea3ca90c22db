"""Standard uncertainties of an estimate (GUM, first order), and what the residual's spectrum says.

The fit is linear least squares in the weights (and, when f0 was estimated, Gauss-Newton
in f0 with them), so its covariance is the textbook one:

    C = sigma^2 (J'J)^-1,   sigma^2 = RSS / (n - p)

with ``J`` the regressor of eq. (9) with its offset and trend columns, and, when f0 was
estimated from the record, the column ``d a_hat / d f0`` (the phases then carry the
uncertainty of the frequency they are measured at). ``p`` counts J's columns.

**Correlated residuals.** ``sigma^2 (J'J)^-1`` assumes white noise. A sine or cosine column
at ``n f0`` sees only the noise near ``n f0``: its variance is ``2 S(n f0) / n`` where ``S`` is
the residual's power spectral density (white noise: ``S = sigma^2``). The residual's Hann-
windowed periodogram, averaged over the bins within ``f0 / 2`` of ``n f0`` that are clear of
every fitted line, estimates ``S(n f0)``; where it exceeds ``sigma^2`` by more than chance
would (``1 + 3.5 sqrt(1.8 / K)`` over ``K`` correlated bins), the rows and columns of C that belong to harmonic
``n`` are scaled by ``sqrt(S / sigma^2)``. The offset takes the factor of the bins near DC,
the f0 column the average over harmonics weighted by ``(n A_n)^2``. Uncertainties are only
ever widened, never narrowed. With fewer than 4 clear bins (a record of few periods) no
widening is possible and ``widening`` says so with NaN.

Propagation to ``A_n = hypot(x_n1, x_n2)``, ``phi_n = atan2(x_n2, x_n1)``, ``phi_n - n phi_1``
and THD_F uses their gradients (first order, GUM section 5.1). It is exact enough while every
amplitude is well above its u; an amplitude within a few u of zero is biased upwards (Rice)
and its interval is not symmetric: see docs/conventions.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .frequency import _interpolated_peak
from .harmonics import weights_to_amplitude_phase

__all__ = ["Uncertainty", "ResidualSpectrum", "residual_spectrum", "fit_uncertainty", "propagate"]

# Bins of the Hann window's main lobe (+-2) and one more on each side are not clear of a line.
_LINE_GUARD = 3
_MIN_CLEAR_BINS = 4
# Widen only when S / sigma^2 exceeds 1 + 3.5 sqrt(1.8 / K): adjacent bins of a Hann-windowed periodogram are
# correlated, so the mean of K of them varies as about K / 1.8 independent ones would (measured on white noise:
# 0.20 at K = 44); 3.5 of those standard deviations, for the chi-square's long right tail.
_SIGNIFICANCE = 3.5
_BINS_PER_DOF = 1.8


@dataclass(frozen=True, eq=False)
class ResidualSpectrum:
    """What the residual's Hann-windowed spectrum shows.

    Attributes
    ----------
    local_psd : numpy.ndarray
        ``local_psd[n-1]``: the residual's power density near ``n f0`` relative to its mean
        (white noise: 1), NaN when fewer than 4 bins there are clear of fitted lines.
    clear_bins : numpy.ndarray
        The bins near each ``n f0`` clear of fitted lines, that ``local_psd`` is taken over.
    dc_psd : float
        The same as ``local_psd`` near 0 Hz.
    spur_frequency, spur_amplitude : float or None
        Frequency [Hz] and amplitude [signal units, peak] of the largest line of the residual clear
        of the fitted harmonics and DC (None for a record too short to have one).
    """

    local_psd: np.ndarray
    clear_bins: np.ndarray
    dc_psd: float
    spur_frequency: float | None
    spur_amplitude: float | None


def residual_spectrum(residual: np.ndarray, fs: float, f0: float, harmonics: int) -> ResidualSpectrum:
    """The :class:`ResidualSpectrum` of a fit's residual.

    Parameters
    ----------
    residual : numpy.ndarray
        The fit's residual.
    fs : float
        Sampling frequency [Hz].
    f0 : float
        The fundamental [Hz].
    harmonics : int
        ``N``.

    Returns
    -------
    ResidualSpectrum
        Its power density near each harmonic and at DC, and its largest line.
    """
    n = residual.size
    window = np.hanning(n + 2)[1:-1]  # no zero end points: every sample counts
    spectrum = np.fft.rfft(residual * window)
    power = np.abs(spectrum) ** 2 / float(window @ window)  # E = sigma^2 for white noise
    mean_power = float(power[1:].mean()) if power.size > 1 else 0.0
    bin_hz = fs / n
    k = np.arange(power.size)
    line_bins = np.arange(0, harmonics + 1) * f0 / bin_hz  # DC and every fitted harmonic
    nearest = np.abs(k[:, None] - line_bins[None, :]).min(axis=1)
    clear = nearest > _LINE_GUARD
    local = np.full(harmonics, np.nan)
    counts = np.zeros(harmonics, dtype=int)
    half = 0.5 * f0 / bin_hz
    for order in range(1, harmonics + 1):
        near = clear & (np.abs(k - order * f0 / bin_hz) <= half)
        counts[order - 1] = int(near.sum())
        if counts[order - 1] >= _MIN_CLEAR_BINS and mean_power > 0:
            local[order - 1] = float(power[near].mean()) / mean_power
    dc = clear & (k <= half)
    dc_psd = float(power[dc].mean()) / mean_power if dc.sum() >= _MIN_CLEAR_BINS and mean_power > 0 else math.nan
    spur_f = spur_a = None
    if clear.any():
        i = int(np.argmax(np.where(clear, power, -1.0)))
        spur_f, spur_a = _line(residual * window, window.sum(), power, i, bin_hz)
    return ResidualSpectrum(local_psd=local, clear_bins=counts, dc_psd=dc_psd, spur_frequency=spur_f,
                            spur_amplitude=spur_a)


def _line(windowed: np.ndarray, gain: float, power: np.ndarray, i: int, bin_hz: float) -> tuple[float, float]:
    """Frequency and peak amplitude of the line at bin ``i``.

    Its peak interpolated by the spectral f0 search's
    parabola through the log powers of three bins, then the windowed DTFT there, which for a tone is free of the
    up-to-1.4 dB scalloping of the bin itself.
    """
    k = _interpolated_peak(power, i)
    omega = 2.0 * math.pi * k / windowed.size
    value = windowed @ np.exp(-1j * omega * np.arange(windowed.size))
    return float(k * bin_hz), float(2.0 * abs(value) / gain)


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """Standard uncertainties (k = 1) of one estimate.

    Attributes
    ----------
    amplitude : numpy.ndarray
        u(A_n), one per harmonic.
    phase : numpy.ndarray
        u(phi_n) [rad], one per harmonic.
    relative_phase : numpy.ndarray
        u(phi_n - n phi_1) [rad], one per harmonic.
    thd : float
        u(THD_F) (fraction).
    f0 : float
        u(f0) [Hz] (0 when f0 was given: taken as exact).
    offset : float
        u of the offset.
    widening : numpy.ndarray
        The factor each harmonic's u was multiplied by for correlated residuals
        (1: white; NaN: too few clear bins to tell).
    dof : int
        n - p.
    method : str
        How it was made.
    phase_at_f0 : numpy.ndarray or None
        u(phi_n) were f0 exact (the conditional covariance given f0).
    """

    amplitude: np.ndarray
    phase: np.ndarray
    relative_phase: np.ndarray
    thd: float
    f0: float
    offset: float
    widening: np.ndarray
    dof: int
    method: str
    # u(phi_n) were f0 exact (the conditional covariance given f0): what a phase difference between two channels
    # analysed at the same f0 is uncertain by, f0's error shifting both alike. Equal to ``phase`` for a given f0.
    phase_at_f0: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """The uncertainties as a JSON-ready dictionary (non-finite values as ``None``).

        Returns
        -------
        dict
            One list per quantity.
        """

        def clean(values: np.ndarray) -> list[float | None]:
            return [float(v) if math.isfinite(v) else None for v in values]

        return {"method": self.method, "coverage": "standard uncertainty, k = 1", "dof": self.dof,
                "widening": clean(self.widening)}


def _widening(spectrum: ResidualSpectrum | None, harmonics: int) -> tuple[np.ndarray, float]:
    """Per-harmonic factors on u (>= 1; NaN where unknown) and the offset's."""
    if spectrum is None:
        return np.full(harmonics, np.nan), math.nan

    def factor(ratio: float, bins: int) -> float:
        if not math.isfinite(ratio):
            return math.nan
        return math.sqrt(ratio) if ratio > 1.0 + _SIGNIFICANCE * math.sqrt(_BINS_PER_DOF / max(bins, 1)) else 1.0

    per = np.array([factor(r, b) for r, b in zip(spectrum.local_psd, spectrum.clear_bins)])
    dc_bins = _MIN_CLEAR_BINS if math.isfinite(spectrum.dc_psd) else 0
    return per, factor(spectrum.dc_psd, dc_bins)


def fit_uncertainty(jacobian_gram: np.ndarray, sigma2: float, weights: np.ndarray, *, harmonics: int,
                    offset: bool, f0_column: bool, spectrum: ResidualSpectrum | None, dof: int,
                    scale: float = 1.0, how: str = "least squares") -> Uncertainty:
    """Propagate ``C = sigma2 scale (J'J)^-1`` (widened by the residual's spectrum) to A_n, phi_n, THD and f0.

    ``jacobian_gram`` is ``J'J`` over the columns [weights (2N), offset?, trend?, f0?]; ``scale``
    multiplies the covariance (an M-estimator's correction; 1 for least squares).

    Parameters
    ----------
    jacobian_gram : numpy.ndarray
        ``J'J`` over the columns [weights (2N), offset?, trend?, f0?].
    sigma2 : float
        The noise's variance (RSS / (n - p) for least squares).
    weights : numpy.ndarray
        The fitted weights (2N).
    harmonics : int
        N.
    offset : bool
        Whether the columns hold an offset.
    f0_column : bool
        Whether the last column is f0's (f0 estimated jointly).
    spectrum : ResidualSpectrum or None
        The residual's spectrum, that widens u for correlated residuals (None: not widened).
    dof : int
        n - p.
    scale : float, optional
        Multiplies the covariance.
    how : str, optional
        What the covariance is of, for ``method``.

    Returns
    -------
    Uncertainty
        The standard uncertainties.
    """
    m = 2 * harmonics
    p = jacobian_gram.shape[0]
    d = np.sqrt(np.diag(jacobian_gram))
    d[d == 0] = 1.0
    equilibrated = jacobian_gram / np.outer(d, d)
    cov = np.linalg.pinv(equilibrated, hermitian=True) / np.outer(d, d) * (sigma2 * scale)
    per, dc = _widening(spectrum, harmonics)
    factors = np.ones(p)
    factors[:m] = np.repeat(np.where(np.isfinite(per), per, 1.0), 2)
    if offset:
        factors[m] = dc if math.isfinite(dc) else 1.0
    a, _ = _amplitude_phase(weights)
    if f0_column:
        w = (np.arange(1, harmonics + 1) * a) ** 2
        known = np.isfinite(per)
        if w[known].sum() > 0:
            factors[-1] = float(np.sqrt(np.sum(w[known] * per[known] ** 2) / w[known].sum()))
    cov = cov * np.outer(factors, factors)
    amplitude_u, phase_u, relative_u, thd_u = propagate(cov, weights, harmonics)
    phase_at_f0 = phase_u
    if f0_column and cov[-1, -1] > 0:  # given f0: the conditional covariance C_xx - C_xf C_fx / C_ff
        conditional = cov[:-1, :-1] - np.outer(cov[:-1, -1], cov[-1, :-1]) / cov[-1, -1]
        phase_at_f0 = propagate(conditional, weights, harmonics)[1]
    method = (f"GUM first order: {how}, C = sigma^2 (J'J)^-1, sigma^2 = RSS/(n - p), "
              + ("f0 estimated jointly (its column in J); " if f0_column else "f0 taken as exact; ")
              + _widening_note(spectrum, per))
    return Uncertainty(
        amplitude=amplitude_u, phase=phase_u, relative_phase=relative_u, thd=thd_u,
        f0=float(math.sqrt(max(cov[-1, -1], 0.0))) if f0_column else 0.0,
        offset=float(math.sqrt(max(cov[m, m], 0.0))) if offset else 0.0,
        widening=per, dof=int(dof), method=method, phase_at_f0=phase_at_f0,
    )


def propagate(cov: np.ndarray, weights: np.ndarray,
              harmonics: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Standard uncertainties of A_n, phi_n, phi_n - n phi_1 and THD_F from a covariance.

    (u(A_n), u(phi_n), u(phi_n - n phi_1), u(THD_F)) from the covariance ``cov`` of a solution whose first 2N
    entries are the weights (GUM first order). Each gradient touches one harmonic's two weights, so only the
    2 x 2 blocks of ``cov`` are needed: A_n's gradient is (x_n1, x_n2) / A_n, phi_n's (-x_n2, x_n1) / A_n^2.

    Parameters
    ----------
    cov : numpy.ndarray
        Covariance of the solution.
    weights : numpy.ndarray
        The weights (2N).
    harmonics : int
        N.

    Returns
    -------
    amplitude_u, phase_u, relative_phase_u : numpy.ndarray
        u(A_n), u(phi_n), u(phi_n - n phi_1) (NaN for a phase of a harmonic of amplitude 0).
    thd_u : float
        u(THD_F) (NaN for one harmonic or no fundamental).
    """
    m = 2 * harmonics
    blocks = cov[:m, :m].reshape(harmonics, 2, harmonics, 2)
    w = np.asarray(weights, dtype=np.float64).reshape(harmonics, 2)
    a = np.hypot(w[:, 0], w[:, 1])
    safe = np.where(a > 0, a, 1.0)
    ga = w / safe[:, None]  # (N, 2)
    gp = np.column_stack([-w[:, 1], w[:, 0]]) / (safe * safe)[:, None]
    idx = np.arange(harmonics)
    diag = blocks[idx, :, idx, :]  # (N, 2, 2)

    def quad(g: np.ndarray, h: np.ndarray, block: np.ndarray) -> np.ndarray:
        return np.einsum("ni,nij,nj->n", g, block, h)

    var_a = quad(ga, ga, diag)
    var_p = quad(gp, gp, diag)
    orders = np.arange(1, harmonics + 1)
    cross = blocks[idx, :, 0, :]  # cov of harmonic n's weights with the fundamental's, (N, 2, 2)
    var_r = var_p + orders**2 * var_p[0] - 2.0 * orders * quad(gp, np.broadcast_to(gp[0], gp.shape), cross)
    var_r[0] = 0.0  # phi_1 - phi_1 is 0 exactly
    thd_u = math.nan
    if harmonics > 1 and a[0] > 0:
        s2 = float(np.sqrt(np.sum(a[1:] ** 2)))
        thd = s2 / a[0]
        g = np.zeros((harmonics, 2))  # THD's gradient over the weights
        if s2 > 0:
            g[1:] = a[1:, None] * ga[1:] / (a[0] * s2)
        g[0] = -thd / a[0] * ga[0]
        flat = g.reshape(-1)
        thd_u = float(math.sqrt(max(flat @ cov[:m, :m] @ flat, 0.0)))
        if s2 == 0:  # THD 0 exactly: first order says nothing; the harmonics' own u does
            thd_u = float(np.sqrt(np.sum(np.maximum(var_a[1:], 0.0))) / a[0])
    u_p, u_r = np.sqrt(np.maximum(var_p, 0.0)), np.sqrt(np.maximum(var_r, 0.0))
    u_p[a == 0] = math.nan  # a harmonic of amplitude 0 has no phase to be uncertain about
    u_r[(a == 0) | (a[0] == 0)] = math.nan
    u_r[0] = 0.0
    return np.sqrt(np.maximum(var_a, 0.0)), u_p, u_r, thd_u


def _widening_note(spectrum: ResidualSpectrum | None, per: np.ndarray) -> str:
    if spectrum is None:
        return "not widened for correlated residuals (a record this long is held as sums only)"
    if not np.isfinite(per).any():
        return ("not widened for correlated residuals: fewer than 4 residual bins clear of the lines near each "
                "harmonic (a record of more periods allows it)")
    return "widened per harmonic by the residual's spectral density near n f0"


def _amplitude_phase(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return weights_to_amplitude_phase(weights)
