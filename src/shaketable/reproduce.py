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


# Figures 11-13 are drawn on the simulated experiment's response (4 sin(2 pi 5 t) m/s^2 on the
# calibrated table), as the paper drew them on its measured one: this much of it after the settling.
FIGURE_RESPONSE = (1.0, 2.0)  # (settling, length) [s]


def experiment_response(*, seed=0, nonlinearities=None, settle=FIGURE_RESPONSE[0], length=FIGURE_RESPONSE[1]):
    """The acceleration of the simulated section-6 experiment after ``settle`` s, ``length`` s of it."""
    from .plant import Sine, simulate

    r = simulate(Sine(paper.TABLE3_EXCITATION_AMPLITUDE, paper.TABLE3_F0), settle + length,
                 nonlinearities=nonlinearities, seed=seed)
    return r.acceleration[int(round(settle * r.fs)):], r.fs


def figures(out_dir, *, seed=0, nonlinearities=None) -> dict:
    """Figures 6-8 (SA on the section-5 signal) and 11-13 (SA against RLS on the simulated table's response).

    Writes ``fig6.png`` ... ``fig13.png`` to ``out_dir``; returns the paths and the
    convergence times (TVE within 1 %) of the tracks drawn.
    """
    from pathlib import Path

    from .harmonics import amplitude_phase_to_weights
    from .plotting import single_panel_figure
    from .tracking import track

    out = Path(out_dir)
    fs, f0 = paper.TABLE2_FS, paper.TABLE2_F0
    _, a = paper_signal(duration=1.0)
    truth = amplitude_phase_to_weights(paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES)
    sim = track(a, fs, f0=f0, method="sa", offset=False, reference=truth, seed=seed)
    paths = {
        "fig6": single_panel_figure([sim], "amplitudes", out / "fig6.png", given=paper.TABLE2_AMPLITUDES,
                                    title="Figure 6: estimated amplitudes (SA, section-5 signal)"),
        "fig7": single_panel_figure([sim], "phases", out / "fig7.png", given=paper.TABLE2_PHASES,
                                    title="Figure 7: estimated phases (SA, section-5 signal)"),
        "fig8": single_panel_figure([sim], "abs_error", out / "fig8.png",
                                    title="Figure 8: estimation error |e(k)| (SA, section-5 signal, log scale)"),
    }
    response, rate = experiment_response(seed=seed, nonlinearities=nonlinearities)
    sa = track(response, rate, f0=paper.TABLE3_F0, method="sa", seed=seed)
    rls = track(response, rate, f0=paper.TABLE3_F0, method="rls")
    what = "simulated response"
    paths["fig11"] = single_panel_figure([sa, rls], "amplitudes", out / "fig11.png",
                                         title=f"Figure 11: amplitudes, SA (solid) against RLS (dashed), {what}")
    paths["fig12"] = single_panel_figure([sa, rls], "phases", out / "fig12.png",
                                         title=f"Figure 12: phases, SA (solid) against RLS (dashed), {what}")
    paths["fig13"] = single_panel_figure([sa], "harmonics", out / "fig13.png",
                                         title=f"Figure 13: each harmonic extracted over time (SA), {what}")
    return {
        "files": {name: str(p) for name, p in paths.items()},
        "convergence_time": {"sa_simulation": sim.convergence_time, "sa_response": sa.convergence_time,
                             "rls_response": rls.convergence_time},
        "seed": seed,
    }


def experiment(out_dir, *, seed=0, nonlinearities=None, duration=3.0, settle=1.0) -> dict:
    """The experiment of section 6 in simulation: 4 sin(2 pi 5 t) m/s^2 on the calibrated model.

    Writes Figure 9 (response in time) and Figure 10 (in frequency) to ``out_dir`` and
    returns the harmonics A1..A6 (estimated by SA over the record after ``settle`` s)
    beside the paper's Table 3.
    """
    from pathlib import Path

    from .plant import Sine, simulate
    from .plant.calibration import table3_model
    from .plotting import single_axes_spectrum, single_axes_time

    nonlinearities = table3_model() if nonlinearities is None else nonlinearities
    result = simulate(Sine(paper.TABLE3_EXCITATION_AMPLITUDE, paper.TABLE3_F0), duration,
                      nonlinearities=nonlinearities, seed=seed)
    start = int(settle * result.fs)
    est = estimate(result.acceleration[start:], result.fs, f0=paper.TABLE3_F0, harmonics=6, seed=seed)
    out = Path(out_dir)
    fig9, fig10 = out / "fig9.png", out / "fig10.png"
    single_axes_time(result, fig9, title="Figure 9: command and acceleration response in time (simulated)")
    single_axes_spectrum(result, fig10, title="Figure 10: acceleration response in frequency (simulated)")
    from .harmonics import _json_float

    return {
        "amplitudes": est.amplitudes.tolist(),
        "phases": est.phases.tolist(),
        "thd": _json_float(est.thd),
        "paper_amplitudes": list(paper.TABLE3_AMPLITUDES),
        "paper_thd": paper.TABLE3_THD,
        "saturated": result.saturated,
        "files": {"fig9": str(fig9), "fig10": str(fig10)},
        "seed": seed,
    }


# Fixed-sine cancellation tests: 4 m/s^2 wherever the stroke allows it; at 2 Hz the
# stroke (+-12.5 mm) limits the table to about 1.9 m/s^2, so 1 m/s^2 is tested there.
CANCELLATION_TESTS = ((2.0, 1.0), (5.0, 4.0), (10.0, 4.0), (20.0, 4.0), (40.0, 4.0))


def cancellation(out_dir, *, seed=0, duration=10.0, nonlinearities=None) -> dict:
    """Harmonic cancellation at 2, 5, 10, 20 and 40 Hz on the calibrated plant; figures of the 5 Hz run."""
    from pathlib import Path

    from .cancellation import cancel
    from .plant import Sine

    runs, figure = [], None
    for f0, amplitude in CANCELLATION_TESTS:
        result = cancel(Sine(amplitude, f0), duration, seed=seed, nonlinearities=nonlinearities)
        runs.append(result.to_dict())
        if f0 == 5.0:
            figure = result
    out = Path(out_dir)
    path = out / "cancellation_5Hz.png"
    figure.plot(path=path)
    return {"runs": runs, "files": {"figure": str(path)}, "seed": seed}
