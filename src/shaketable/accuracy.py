"""Accuracy against the Cramer-Rao bound: the bound itself, and a Monte Carlo study of every estimator.

The record is ``y_k = sum_n (x_n1 sin(n w t_k) + x_n2 cos(n w t_k)) + c + e_k`` with white
Gaussian ``e_k`` of variance ``sigma^2``. For that model the Fisher information of the
parameters ``theta`` is ``J^T J / sigma^2`` with ``J = d y / d theta``: the regressor columns
(and the offset column) when f0 is known, plus ``d y / d f0`` when it is not. The bound on the
amplitudes ``A_n = hypot(x_n1, x_n2)`` and phases ``phi_n = atan2(x_n2, x_n1)`` is
``G C G^T`` with ``C`` the weights' block of the inverse and ``G`` the Jacobian of that map.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate, paper
from .errors import InvalidParameterError
from .estimation import estimate
from .harmonics import amplitude_phase_to_weights, regressor, sample_times
from .tracking import tracker

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["crb", "crb_study", "CrbStudy", "STUDY_METHODS"]


def crb(amplitudes: ArrayLike, phases: ArrayLike, *, f0: float, fs: float, n_samples: int, noise_std: float,
        offset: bool = True, f0_known: bool = True) -> tuple[Any, ...]:
    """Cramer-Rao bound standard deviations ``(amplitude_std, phase_std[, f0_std])``.

    ``phases`` in the sine convention with the origin at the first sample; ``noise_std`` the
    standard deviation of the white Gaussian noise. With ``f0_known=False`` the bound
    includes f0 as a parameter and its own standard deviation is returned third.

    Parameters
    ----------
    amplitudes, phases : array_like
        Peak amplitudes (each > 0) and phases [rad] of harmonics 1..N.
    f0 : float
        Fundamental frequency [Hz].
    fs : float
        Sampling frequency [Hz].
    n_samples : int
        Samples of the record (at least 2 N + 2).
    noise_std : float
        Standard deviation of the noise.
    offset : bool, optional
        Whether the model has an offset column.
    f0_known : bool, optional
        Whether f0 is known (else it is a parameter of the bound).

    Returns
    -------
    tuple
        ``(amplitude_std, phase_std)`` (arrays over the harmonics; phases in rad), and ``f0_std`` [Hz] third
        when ``f0_known=False``.

    Raises
    ------
    InvalidParameterError
        If amplitudes and phases are not two 1-D sequences of one length, an amplitude is not > 0, or a
        number is out of range.
    """
    amplitudes = np.asarray(amplitudes, dtype=float)
    phases = np.asarray(phases, dtype=float)
    if amplitudes.shape != phases.shape or amplitudes.ndim != 1 or amplitudes.size == 0:
        raise InvalidParameterError("amplitudes and phases must be two 1-D sequences of the same length")
    if np.any(amplitudes <= 0):
        raise InvalidParameterError("the bound on a phase needs every amplitude > 0")
    noise_std = _validate.positive_float(noise_std, "noise_std")
    n_samples = _validate.integer(n_samples, "n_samples", minimum=2 * amplitudes.size + 2)
    f0 = _validate.positive_float(f0, "f0", "Hz")
    fs = _validate.positive_float(fs, "fs", "Hz")
    m = amplitudes.size
    t = sample_times(n_samples, fs)
    jac = regressor(t, f0, m, offset=offset)
    w = amplitude_phase_to_weights(amplitudes, phases)
    if not f0_known:
        # d/d f0 of x_n1 sin(2 pi n f0 t) + x_n2 cos(2 pi n f0 t)
        n = np.arange(1, m + 1)
        arg = 2 * np.pi * np.outer(t, n) * f0
        dy = (2 * np.pi * t[:, None] * n) * (w[0::2] * np.cos(arg) - w[1::2] * np.sin(arg))
        jac = np.column_stack([jac, dy.sum(axis=1)])
    cov = noise_std**2 * np.linalg.inv(jac.T @ jac)
    cw = cov[: 2 * m, : 2 * m]
    g = np.zeros((2 * m, 2 * m))
    x1, x2 = w[0::2], w[1::2]
    for k in range(m):
        a2 = x1[k] ** 2 + x2[k] ** 2
        g[k, 2 * k], g[k, 2 * k + 1] = x1[k] / math.sqrt(a2), x2[k] / math.sqrt(a2)  # dA / dx
        g[m + k, 2 * k], g[m + k, 2 * k + 1] = -x2[k] / a2, x1[k] / a2  # dphi / dx
    std = np.sqrt(np.diag(g @ cw @ g.T))
    if f0_known:
        return std[:m], std[m:]
    return std[:m], std[m:], math.sqrt(cov[-1, -1])


# What is compared: batch estimators with f0 known and found, and trackers at the end of the record.
STUDY_METHODS = {
    "known": ("sa", "ls", "fft", "rls tracker", "sa tracker"),
    "unknown": ("sa", "ls"),
}
TARGET = 1.1  # error std / CRB std, for sa and ls


@dataclass(frozen=True)
class CrbStudy:
    """Ratios of error standard deviation to the bound: ``ratios[case][snr][method] = (amp[], phase[])``.

    Attributes
    ----------
    ratios : dict
        ``ratios[case][snr][method] = (amplitude ratios, phase ratios)`` over the harmonics; ``case`` is
        ``"known"`` or ``"unknown"`` f0, ``snr`` in dB.
    trials : int
        Trials per case, SNR and method.
    seed : int
        The study's seed.
    snrs : tuple of float
        The SNRs [dB].
    f0 : dict
        The f0 [Hz] of each case.
    crb : dict
        ``crb[case][str(snr)] = {"amplitude_std": [...], "phase_std": [...]}``, the bounds.
    """

    ratios: dict[str, dict[float, dict[str, tuple[np.ndarray, np.ndarray]]]]
    trials: int
    seed: int
    snrs: tuple[float, ...]
    f0: dict[str, float]
    crb: dict[str, dict[str, dict[str, list[float]]]]

    def worst(self, case: str, snr: float, method: str) -> tuple[float, float]:
        """The largest amplitude and phase ratio of one method.

        Parameters
        ----------
        case : str
            ``"known"`` or ``"unknown"`` f0.
        snr : float
            The SNR [dB].
        method : str
            The method's name.

        Returns
        -------
        amplitude, phase : float
            The worst ratios over the harmonics.
        """
        amp, ph = self.ratios[case][snr][method]
        return float(np.max(amp)), float(np.max(ph))

    def holds(self) -> bool:
        """Whether sa and ls keep every ratio within TARGET.

        Returns
        -------
        bool
            True when they do.
        """
        return all(max(self.worst(case, snr, m)) <= TARGET for case in self.ratios for snr in self.snrs
                   for m in ("sa", "ls") if m in self.ratios[case][snr])

    def to_dict(self) -> dict[str, Any]:
        """The study as a JSON-ready dictionary.

        Returns
        -------
        dict
            Trials, seed, SNRs, f0, target, whether it holds, the ratios and the bounds.
        """
        return {
            "trials": self.trials, "seed": self.seed, "snr_db": list(self.snrs), "f0": self.f0, "target": TARGET,
            "holds": self.holds(),
            "cases": {case: {str(snr): {m: {"amplitude_ratio": list(map(float, a)), "phase_ratio": list(map(float, p)),
                                            "worst_amplitude_ratio": float(np.max(a)),
                                            "worst_phase_ratio": float(np.max(p))}
                                        for m, (a, p) in by_method.items()}
                              for snr, by_method in by_snr.items()}
                      for case, by_snr in self.ratios.items()},
            "crb": self.crb,
        }


def _run(method: str, a: np.ndarray, fs: float, f0: float, seed: int, case: str) -> tuple[np.ndarray, np.ndarray]:
    if method.endswith("tracker"):
        name = method.split()[0]
        options = {"forgetting": 1.0} | ({"seed": seed} if name == "sa" else {})
        est = tracker(name, fs=fs, f0=f0, harmonics=len(paper.TABLE2_AMPLITUDES), **options).update(a)
    else:
        est = estimate(a, fs, f0=f0, harmonics=len(paper.TABLE2_AMPLITUDES), method=method, seed=seed,
                       refine=case == "unknown")
    return est.amplitudes, est.phases


def crb_study(*, trials: int = 1000, snrs: Iterable[float] = (10.0, 20.0, 40.0), seed: int = 0,
              unknown_f0: float = 5.07, methods: dict[str, tuple[str, ...]] | None = None,
              progress: Callable[[int, int], object] | None = None) -> CrbStudy:
    """Monte Carlo on the paper's section-5 signal: each estimator's error scatter over its bound.

    Known f0: the paper's 5 Hz, 1 s at 1 kHz (whole periods). Unknown f0: the same harmonics at
    ``unknown_f0`` Hz (not whole periods), estimated with ``refine`` from the nominal 5 Hz. Each
    trial draws its own noise from ``seed``; trackers (forgetting 1) are read at the last sample.

    Parameters
    ----------
    trials : int, optional
        Trials per case, SNR and method (10 to 1,000,000).
    snrs : iterable of float, optional
        SNRs [dB].
    seed : int, optional
        Seed of the noise (>= 0).
    unknown_f0 : float, optional
        The f0 [Hz] of the unknown-f0 case.
    methods : dict, optional
        Methods of each case (default: :data:`STUDY_METHODS`).
    progress : callable, optional
        ``progress(done, total)`` in estimates.

    Returns
    -------
    CrbStudy
        The ratios and the bounds.

    Raises
    ------
    InvalidParameterError
        If ``trials`` or ``seed`` is out of range or an SNR is not finite.
    """
    trials = _validate.integer(trials, "trials", minimum=10, maximum=1_000_000)
    snrs = tuple(float(s) for s in snrs)
    for s in snrs:
        if not math.isfinite(s):
            raise InvalidParameterError(f"snr={s} dB must be finite")
    seed = _validate.integer(seed, "seed", minimum=0)
    methods = STUDY_METHODS if methods is None else methods
    amps, phases = np.array(paper.TABLE2_AMPLITUDES), np.array(paper.TABLE2_PHASES)
    fs, n = paper.TABLE2_FS, int(round(paper.TABLE2_FS * paper.TABLE2_DURATION))
    power = float(np.sum(amps**2) / 2)
    f0s = {"known": paper.TABLE2_F0, "unknown": unknown_f0}
    t = sample_times(n, fs)
    ratios: dict[str, dict[float, dict[str, tuple[np.ndarray, np.ndarray]]]] = {}
    bounds: dict[str, dict[str, dict[str, list[float]]]] = {}
    steps = sum(len(methods[c]) for c in methods) * len(snrs) * trials
    done = 0
    for case, names in methods.items():
        f0 = f0s[case]
        clean = sum(a * np.sin(2 * np.pi * (k + 1) * f0 * t + p) for k, (a, p) in enumerate(zip(amps, phases)))
        ratios[case], bounds[case] = {}, {}
        for snr in snrs:
            sigma = math.sqrt(power / 10 ** (snr / 10))
            bound = crb(amps, phases, f0=f0, fs=fs, n_samples=n, noise_std=sigma, f0_known=case == "known")
            bounds[case][str(snr)] = {"amplitude_std": bound[0].tolist(), "phase_std": bound[1].tolist()}
            errors: dict[str, tuple[list[np.ndarray], list[np.ndarray]]] = {m: ([], []) for m in names}
            for trial in range(trials):
                rng = np.random.default_rng([seed, int(round(snr * 1000)), trial, case == "known"])
                a = clean + rng.normal(0.0, sigma, n)
                for m in names:
                    est_a, est_p = _run(m, a, fs, f0 if case == "known" else paper.TABLE2_F0, trial, case)
                    errors[m][0].append(est_a - amps)
                    errors[m][1].append(np.angle(np.exp(1j * (est_p - phases))))
                done += len(names)
                if progress is not None:
                    progress(done, steps)
            ratios[case][snr] = {m: (np.std(e[0], axis=0) / bound[0], np.std(e[1], axis=0) / bound[1])
                                 for m, e in errors.items()}
    return CrbStudy(ratios=ratios, trials=trials, seed=seed, snrs=snrs, f0=f0s, crb=bounds)
