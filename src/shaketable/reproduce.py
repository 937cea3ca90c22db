"""Reproductions of the paper's tables and figures, and of its experiment and the cancellation in simulation."""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import paper
from .cancellation import CancellationResult, cancel
from .distortion import thd_f, thd_r
from .estimation import estimate
from .harmonics import HarmonicEstimate, _json_float, amplitude_phase_to_weights, wrap_phase
from .plant import Nonlinearities, Sine, simulate
from .plant.calibration import table3_model
from .signals import paper_signal
from .tracking import track

__all__ = ["table2", "table3", "Table2", "Table3"]


@dataclass(frozen=True)
class Table2:
    """Table 2: given harmonics of section 5, the paper's estimates and ours.

    Attributes
    ----------
    estimate : HarmonicEstimate
        Our estimate of the section-5 signal.
    given_amplitudes, given_phases : tuple of float
        The harmonics the signal is made of [m/s^2, rad].
    paper_amplitudes, paper_phases : tuple of float
        The paper's estimates of them (Table 2).
    """

    estimate: HarmonicEstimate
    given_amplitudes: tuple[float, ...] = paper.TABLE2_AMPLITUDES
    given_phases: tuple[float, ...] = paper.TABLE2_PHASES
    paper_amplitudes: tuple[float, ...] = paper.TABLE2_PAPER_AMPLITUDES
    paper_phases: tuple[float, ...] = paper.TABLE2_PAPER_PHASES

    @property
    def amplitude_errors(self) -> NDArray[np.float64]:
        """Our amplitude errors against the given amplitudes."""
        return np.abs(self.estimate.amplitudes - np.asarray(self.given_amplitudes))

    @property
    def phase_errors(self) -> NDArray[np.float64]:
        """Phase errors modulo 2 pi [rad]."""
        return np.abs(wrap_phase(self.estimate.phases - np.asarray(self.given_phases)))

    @property
    def paper_amplitude_errors(self) -> NDArray[np.float64]:
        """The paper's amplitude errors against the given amplitudes."""
        return np.abs(np.asarray(self.paper_amplitudes) - np.asarray(self.given_amplitudes))

    @property
    def paper_phase_errors(self) -> NDArray[np.float64]:
        """The paper's phase errors modulo 2 pi [rad]."""
        return np.abs(wrap_phase(np.asarray(self.paper_phases) - np.asarray(self.given_phases)))

    def to_dict(self) -> dict[str, Any]:
        """The table as JSON-ready values.

        Returns
        -------
        dict
            ``rows`` (order, given, ours and the paper's amplitude and phase), the largest errors, and the method,
            seed, fs and sample count of our estimate.
        """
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


def table2(*, method: str = "sa", seed: int | None = 0, fs: float = paper.TABLE2_FS,
           duration: float = paper.TABLE2_DURATION) -> Table2:
    """Estimate the section-5 signal (1 kHz, 1 s by default) and compare with Table 2.

    Parameters
    ----------
    method : str, optional
        The estimator (default ``sa``).
    seed : int, optional
        Its seed (default 0).
    fs : float, optional
        Sampling frequency [Hz] (default 1000, the paper's).
    duration : float, optional
        Record length [s] (default 1, the paper's).

    Returns
    -------
    Table2
        Our estimate beside the given harmonics and the paper's estimates.
    """
    _, a = paper_signal(fs=fs, duration=duration)
    est = estimate(a, fs, f0=paper.TABLE2_F0, harmonics=len(paper.TABLE2_AMPLITUDES), method=method, seed=seed)
    return Table2(estimate=est)


@dataclass(frozen=True)
class Table3:
    """Table 3: THD of the measured response from the paper's A1..A6.

    Attributes
    ----------
    amplitudes : tuple of float
        The paper's A1..A6 [m/s^2].
    f0 : float
        The excitation's frequency [Hz].
    paper_thd : float
        The THD the paper prints (truncated).
    """

    amplitudes: tuple[float, ...] = paper.TABLE3_AMPLITUDES
    f0: float = paper.TABLE3_F0
    paper_thd: float = paper.TABLE3_THD

    @property
    def thd(self) -> float:
        """THD_F (eq. 14) of the amplitudes."""
        return thd_f(self.amplitudes)

    @property
    def thd_r(self) -> float:
        """THD_R of the amplitudes."""
        return thd_r(self.amplitudes)

    def to_dict(self) -> dict[str, Any]:
        """The table as JSON-ready values.

        Returns
        -------
        dict
            ``f0``, ``harmonics`` (order, frequency, amplitude), ``thd``, ``thd_r`` and ``paper_thd``.
        """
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
    """THD (eq. 14) of the paper's Table 3 amplitudes.

    Returns
    -------
    Table3
        The amplitudes, their THD and the paper's.
    """
    return Table3()


# Figures 11-13 are drawn on the simulated experiment's response (4 sin(2 pi 5 t) m/s^2 on the
# calibrated table), as the paper drew them on its measured one: this much of it after the settling.
FIGURE_RESPONSE = (1.0, 2.0)  # (settling, length) [s]


def experiment_response(*, seed: int | None = 0, nonlinearities: Nonlinearities | None = None,
                        settle: float = FIGURE_RESPONSE[0],
                        length: float = FIGURE_RESPONSE[1]) -> tuple[NDArray[np.float64], float]:
    """The acceleration of the simulated section-6 experiment after ``settle`` s, ``length`` s of it.

    Parameters
    ----------
    seed : int, optional
        Seed of the measurement noise (default 0).
    nonlinearities : Nonlinearities, optional
        The plant's (default: the simulator's, calibrated to Table 3).
    settle : float, optional
        Seconds left out at the start (default 1.0).
    length : float, optional
        Seconds kept (default 2.0).

    Returns
    -------
    acceleration : numpy.ndarray
        The response [m/s^2].
    fs : float
        Its sampling frequency [Hz].
    """
    r = simulate(Sine(paper.TABLE3_EXCITATION_AMPLITUDE, paper.TABLE3_F0), settle + length,
                 nonlinearities=nonlinearities, seed=seed)
    return r.acceleration[int(round(settle * r.fs)):], r.fs


def figures(out_dir: str | PathLike[str], *, seed: int | None = 0,
            nonlinearities: Nonlinearities | None = None) -> dict[str, Any]:
    """Figures 6-8 (SA on the section-5 signal) and 11-13 (SA against RLS on the simulated table's response).

    Writes ``fig6.png`` ... ``fig13.png`` to ``out_dir``.

    Parameters
    ----------
    out_dir : str or path-like
        The folder the figures are written to.
    seed : int, optional
        Seed of the SA tracker and of the simulation's noise (default 0).
    nonlinearities : Nonlinearities, optional
        The simulated table's (default: the simulator's, calibrated to Table 3).

    Returns
    -------
    dict
        ``files`` (figure name -> path), ``convergence_time`` (TVE within 1 %) of the tracks drawn, and ``seed``.
    """
    from .plotting import single_panel_figure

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


def experiment(out_dir: str | PathLike[str], *, seed: int | None = 0, nonlinearities: Nonlinearities | None = None,
               duration: float = 3.0, settle: float = 1.0) -> dict[str, Any]:
    """The experiment of section 6 in simulation: 4 sin(2 pi 5 t) m/s^2 on the calibrated model.

    Writes Figure 9 (response in time) and Figure 10 (in frequency) to ``out_dir`` and
    returns the harmonics A1..A6 (estimated by SA over the record after ``settle`` s)
    beside the paper's Table 3.

    Parameters
    ----------
    out_dir : str or path-like
        The folder the figures are written to.
    seed : int, optional
        Seed of the noise and of the SA estimate (default 0).
    nonlinearities : Nonlinearities, optional
        The plant's (default: the shipped Table 3 calibration).
    duration : float, optional
        Simulated time [s] (default 3.0).
    settle : float, optional
        Seconds left out before the estimate (default 1.0).

    Returns
    -------
    dict
        ``amplitudes``, ``phases`` and ``thd`` simulated, ``paper_amplitudes`` and ``paper_thd``, ``saturated``,
        ``files`` and ``seed``.
    """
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


def cancellation(out_dir: str | PathLike[str], *, seed: int | None = 0, duration: float = 10.0,
                 nonlinearities: Nonlinearities | None = None) -> dict[str, Any]:
    """Harmonic cancellation at 2, 5, 10, 20 and 40 Hz on the calibrated plant; figures of the 5 Hz run.

    Parameters
    ----------
    out_dir : str or path-like
        The folder the 5 Hz run's figure is written to.
    seed : int, optional
        Seed of the measurement noise (default 0).
    duration : float, optional
        Simulated time of each run [s] (default 10.0).
    nonlinearities : Nonlinearities, optional
        The plant's (default: the canceller's, the Table 3 calibration).

    Returns
    -------
    dict
        ``runs`` (each run's summary), ``files`` (the figure) and ``seed``.
    """
    runs: list[dict[str, Any]] = []
    figure: CancellationResult | None = None
    for f0, amplitude in CANCELLATION_TESTS:
        result = cancel(Sine(amplitude, f0), duration, seed=seed, nonlinearities=nonlinearities)
        runs.append(result.to_dict())
        if f0 == 5.0:
            figure = result
    out = Path(out_dir)
    path = out / "cancellation_5Hz.png"
    assert figure is not None  # CANCELLATION_TESTS holds a 5 Hz run
    figure.plot(path=path)
    return {"runs": runs, "files": {"figure": str(path)}, "seed": seed}
