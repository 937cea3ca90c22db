"""Reproductions of the paper's tables."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import paper
from .distortion import thd_f, thd_r
from .estimation import estimate
from .harmonics import HarmonicEstimate, wrap_phase
from .signals import paper_signal

__all__ = ["table2", "table3", "Table2", "Table3"]


@dataclass(frozen=True)
class Table2:
    """Table 2: given harmonics of section 5, the paper's estimates and ours."""

    estimate: HarmonicEstimate
    given_amplitudes: tuple[float, ...] = paper.TABLE2_AMPLITUDES
    given_phases: tuple[float, ...] = paper.TABLE2_PHASES
    paper_amplitudes: tuple[float, ...] = paper.TABLE2_PAPER_AMPLITUDES
    paper_phases: tuple[float, ...] = paper.TABLE2_PAPER_PHASES

    @property
    def amplitude_errors(self) -> np.ndarray:
        return np.abs(self.estimate.amplitudes - np.asarray(self.given_amplitudes))

    @property
    def phase_errors(self) -> np.ndarray:
        """Phase errors modulo 2 pi [rad]."""
        return np.abs(wrap_phase(self.estimate.phases - np.asarray(self.given_phases)))

    @property
    def paper_amplitude_errors(self) -> np.ndarray:
        return np.abs(np.asarray(self.paper_amplitudes) - np.asarray(self.given_amplitudes))

    @property
    def paper_phase_errors(self) -> np.ndarray:
        return np.abs(wrap_phase(np.asarray(self.paper_phases) - np.asarray(self.given_phases)))

    def to_dict(self) -> dict:
        e = self.estimate
        rows = [
            {
                "order": int(n),
                "given_amplitude": ga,
                "given_phase": gp,
                "amplitude": float(a),
                "phase": float(p),
                "paper_amplitude": pa,
                "paper_phase": pp,
            }
            for n, ga, gp, a, p, pa, pp in zip(
                e.orders, self.given_amplitudes, self.given_phases, e.amplitudes, e.phases,
                self.paper_amplitudes, self.paper_phases,
            )
        ]
        return {
            "rows": rows,
            "max_amplitude_error": float(self.amplitude_errors.max()),
            "max_phase_error": float(self.phase_errors.max()),
            "paper_max_amplitude_error": float(self.paper_amplitude_errors.max()),
            "paper_max_phase_error": float(self.paper_phase_errors.max()),
            "method": e.method,
            "seed": e.seed,
            "fs": e.fs,
            "n_samples": e.n_samples,
        }


def table2(*, method="sa", seed=0, fs=paper.TABLE2_FS, duration=paper.TABLE2_DURATION) -> Table2:
    """Estimate the section-5 signal (1 kHz, 1 s by default) and compare with Table 2."""
    _, a = paper_signal(fs=fs, duration=duration)
    est = estimate(a, fs, f0=paper.TABLE2_F0, harmonics=len(paper.TABLE2_AMPLITUDES), method=method, seed=seed)
    return Table2(estimate=est)


@dataclass(frozen=True)
class Table3:
    """Table 3: THD of the measured response from the paper's A1..A6."""

    amplitudes: tuple[float, ...] = paper.TABLE3_AMPLITUDES
    f0: float = paper.TABLE3_F0
    paper_thd: float = paper.TABLE3_THD

    @property
    def thd(self) -> float:
        return thd_f(self.amplitudes)

    @property
    def thd_r(self) -> float:
        return thd_r(self.amplitudes)

    def to_dict(self) -> dict:
        return {
            "f0": self.f0,
            "harmonics": [
                {"order": n, "frequency": n * self.f0, "amplitude": a}
                for n, a in enumerate(self.amplitudes, start=1)
            ],
            "thd": self.thd,
            "thd_r": self.thd_r,
            "paper_thd": self.paper_thd,
        }


def table3() -> Table3:
    """THD (eq. 14) of the paper's Table 3 amplitudes."""
    return Table3()
