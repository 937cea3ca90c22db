"""The ``reproduce`` command: the paper's tables and figures, its experiment and the cancellation in simulation.

And the accuracy against the Cramer-Rao bound (``reproduce crb``).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from .. import paper, reproduce
from ..accuracy import TARGET, CrbStudy, crb_study
from ..progress import JobProgress
from ._common import _percent, _print_json, _UsageError
from ._plantfile import _plant_file


def _table2_text(result: reproduce.Table2) -> str:
    """Table 2 as ``reproduce table2`` prints it: given, the paper's and our amplitudes and phases."""
    e = result.estimate
    head = (
        f"Table 2: section-5 signal, {e.n_samples} samples at {e.fs:g} Hz, "
        f"method {e.method}" + (f" (seed {e.seed})" if e.seed is not None else "")
    )
    lines = [
        head,
        "",
        f"{'order':>5}  {'given A':>8}  {'given phi':>9}  {'paper A':>9}  {'paper phi':>9}  "
        f"{'ours A':>14}  {'ours phi':>14}  {'|dA|':>8}  {'|dphi|':>8}",
    ]
    rows = zip(e.orders, result.given_amplitudes, result.given_phases, result.paper_amplitudes,
               result.paper_phases, e.amplitudes, e.phases, result.amplitude_errors, result.phase_errors)
    for n, ga, gp, pa, pp, a, p, da, dp in rows:
        lines.append(
            f"{n:>5}  {ga:>8g}  {gp:>9g}  {pa:>9.6f}  {pp:>9.6f}  {a:>14.10f}  {p:>14.10f}  {da:>8.1e}  {dp:>8.1e}"
        )
    lines += [
        "",
        f"max amplitude error  ours {result.amplitude_errors.max():.2e}   "
        f"paper {result.paper_amplitude_errors.max():.2e}",
        f"max phase error      ours {result.phase_errors.max():.2e}   paper {result.paper_phase_errors.max():.2e} rad",
    ]
    return "\n".join(lines)


def _table3_text(result: reproduce.Table3) -> str:
    """Table 3 as ``reproduce table3`` prints it: the paper's amplitudes and their THD."""
    lines = [
        f"Table 3: THD of the response to {paper.TABLE3_EXCITATION_AMPLITUDE:g} sin(2 pi {result.f0:g} t) m/s^2 "
        "(paper's A1..A6)",
        "",
        f"{'order':>5}  {'frequency [Hz]':>14}  {'amplitude [m/s^2]':>17}",
    ]
    for n, a in enumerate(result.amplitudes, start=1):
        lines.append(f"{n:>5}  {n * result.f0:>14.1f}  {a:>17.4f}")
    lines += [
        "",
        f"THD_F (eq. 14)  {100 * result.thd:.3f} %   (paper prints {_percent(result.paper_thd)}: it truncates)",
        f"THD_R           {_percent(result.thd_r)}",
    ]
    return "\n".join(lines)


def _experiment_text(result: dict[str, Any]) -> str:
    """The simulated section-6 experiment beside the paper's Table 3."""
    lines = [
        "Experiment of section 6 in simulation: 4 sin(2 pi 5 t) m/s^2, calibrated table model",
        "",
        f"{'order':>5}  {'paper A [m/s^2]':>15}  {'simulated A':>11}  {'phase [rad]':>11}",
    ]
    for n, (pa, a, p) in enumerate(zip(result["paper_amplitudes"], result["amplitudes"], result["phases"]), start=1):
        lines.append(f"{n:>5}  {pa:>15.4f}  {a:>11.4f}  {p:>11.4f}")
    lines += [
        "",
        f"THD (eq. 14)  paper {100 * result['paper_thd']:.2f} %   simulated {100 * result['thd']:.2f} %",
        f"figures       {result['files']['fig9']}, {result['files']['fig10']}",
    ]
    return "\n".join(lines)


def _cancellation_table(result: dict[str, Any]) -> str:
    """One line per cancellation test: THD before and after, settling, the fundamental's errors."""
    lines = [f"{'f0 [Hz]':>7}  {'A [m/s^2]':>9}  {'THD before':>10}  {'THD after':>9}  {'driven only':>11}  "
             f"{'settling [s]':>12}  {'dA1':>8}  {'dphi1 [deg]':>11}"]
    for row in result["runs"]:
        st = row["settling_time"]
        lines.append(
            f"{row['f0']:>7g}  {row['amplitude']:>9g}  {100 * row['thd_before']:>9.2f}%  "
            f"{100 * row['thd_after']:>8.2f}%  {100 * row['thd_after_driven']:>10.2f}%  "
            f"{'-' if st is None else f'{st:.1f}':>12}  {100 * row['fundamental_amplitude_error']:>+7.3f}%  "
            f"{math.degrees(row['fundamental_phase_error']):>+11.3f}"
        )
    lines.append("")
    lines += [f"{name:6s} {path}" for name, path in result["files"].items()]
    return "\n".join(lines)


def _crb_text(study: CrbStudy) -> str:
    """The accuracy study against the Cramer-Rao bound, worst ratio per f0 case, SNR and method."""
    lines = [f"Accuracy against the Cramer-Rao bound: the paper's section-5 signal (1 s at 1 kHz), {study.trials} "
             f"noisy records per SNR (seed {study.seed})",
             "ratio = standard deviation of the error / CRB standard deviation, worst over the six harmonics",
             "",
             f"{'f0':<22} {'SNR':>6}  {'method':<12} {'amplitude':>9} {'phase':>7}  target"]
    for case, by_snr in study.ratios.items():
        label = f"known ({study.f0[case]:g} Hz)" if case == "known" else f"found ({study.f0[case]:g} Hz)"
        for snr in study.snrs:
            for m in by_snr[snr]:
                amp, ph = study.worst(case, snr, m)
                target = f"<= {TARGET:g} {'ok' if max(amp, ph) <= TARGET else 'MISSED'}" if m in ("sa", "ls") else ""
                lines.append(f"{label:<22} {snr:>4g} dB  {m:<12} {amp:>9.3f} {ph:>7.3f}  {target}")
    lines.append("")
    lines.append("all sa and ls ratios within the target" if study.holds() else "some sa or ls ratio MISSES the target")
    return "\n".join(lines)


def _reproduce_crb(args: argparse.Namespace) -> int:
    """``shaketable reproduce crb``."""
    trials = 1000 if args.trials is None else args.trials
    bar = JobProgress(unit="estimates", quiet=args.quiet)

    def progress(done: int, total: int) -> None:
        if bar.total != total:
            bar.start(total)
        bar.advance(done - bar.done)

    study = crb_study(trials=trials, seed=args.seed, progress=progress)
    if args.json:
        _print_json(study.to_dict())
    else:
        print(_crb_text(study))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    """``shaketable reproduce``."""
    if args.plant is not None and args.table not in ("experiment", "cancellation"):
        raise _UsageError(f"shaketable reproduce: --plant applies to experiment and cancellation, not {args.table}")
    if (args.trials is not None or args.quiet) and args.table != "crb":
        raise _UsageError(f"shaketable reproduce: --trials and --quiet apply to crb, not {args.table}")
    if args.table == "crb":
        return _reproduce_crb(args)
    if args.table == "cancellation":
        result = reproduce.cancellation(args.out, seed=args.seed, nonlinearities=_plant_file(args.plant))
        if args.json:
            _print_json(result)
        else:
            print(_cancellation_table(result))
        return 0
    if args.table == "experiment":
        nonlinearities = _plant_file(args.plant)
        result = reproduce.experiment(args.out, seed=args.seed, nonlinearities=nonlinearities)
        if args.json:
            _print_json(result)
        else:
            print(_experiment_text(result))
        return 0
    if args.table == "figures":
        result = reproduce.figures(args.out, seed=args.seed)
        if args.json:
            _print_json(result)
        else:
            for name, path in result["files"].items():
                print(f"{name:6s} {path}")
            for name, tc in result["convergence_time"].items():
                print(f"convergence {name:14s} {'never' if tc is None else f'{tc:.3f} s'} (TVE <= 1 %)")
        return 0
    if args.table == "table2":
        table2 = reproduce.table2(method=args.method, seed=args.seed)
        if args.json:
            _print_json(table2.to_dict())
        else:
            print(_table2_text(table2))
        return 0
    table3 = reproduce.table3()
    if args.json:
        _print_json(table3.to_dict())
    else:
        print(_table3_text(table3))
    return 0
