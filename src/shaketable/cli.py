"""Command line: ``shaketable estimate | track | compare | generate | reproduce``.

A thin layer over the public API: parse, call, print. ``main(argv) -> int``;
errors are one line on stderr and exit status 2. Heavy modules (numba, the
estimators, matplotlib) are imported only inside the commands, so ``--help``
is fast.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys

__all__ = ["main"]

EXIT_USAGE = 2


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised instead of exiting."""

    def error(self, message):
        raise _UsageError(f"{self.prog}: {message}")


def _build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(
        prog="shaketable",
        description="Harmonic distortion of hydraulic servo shaking tables.",
    )
    parser.add_argument("--version", action="version", version=f"shaketable {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    est = commands.add_parser(
        "estimate",
        help="amplitude and phase of every harmonic in a recording",
        description="Estimate the harmonics of f0 in one channel of a CSV or .npy file.",
    )
    est.add_argument("input", metavar="INPUT", help="CSV file (header row; 'time'/'t' column) or .npy file")
    est.add_argument("--f0", type=_f0_value, required=True, metavar="HZ|auto",
                     help="fundamental frequency [Hz], or 'auto' to search the whole band")
    est.add_argument("--refine", action="store_true", help="take --f0 as nominal and search within +-10 %% of it")
    est.add_argument("--band", type=float, nargs=2, metavar=("LO", "HI"), help="with --f0 auto: band to search [Hz]")
    est.add_argument("--detrend", action="store_true", help="estimate a linear trend alongside the harmonics")
    est.add_argument("--start", type=float, metavar="S", help="segment start, seconds from the first sample")
    est.add_argument("--end", type=float, metavar="S", help="segment end, seconds from the first sample")
    est.add_argument("--fs", type=float, metavar="HZ", help="sampling frequency [Hz] (when the file has no time column)")
    est.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    est.add_argument("--method", default="sa", metavar="NAME", help="estimator: sa (default), ls or fft")
    est.add_argument("--column", metavar="NAME|INDEX", help="signal column (default: first non-time column)")
    est.add_argument("--seed", type=int, metavar="S", help="seed of a stochastic method (default: fresh entropy)")
    est.add_argument("--no-offset", dest="offset", action="store_false", help="do not estimate an offset (DC) term")
    est.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    est.add_argument("--plot", metavar="FILE.png", help="write a figure: record, reconstruction, harmonics, spectrum")
    est.set_defaults(handler=_cmd_estimate)

    trk = commands.add_parser(
        "track",
        help="follow the harmonics sample by sample (online trackers)",
        description="Run an online tracker over a recording; convergence is measured against the batch "
                    "least-squares estimate of the whole record (TVE within 1 %%).",
    )
    _add_track_arguments(trk)
    trk.add_argument("--method", default="sa", metavar="NAME", help="tracker: sa (default), rls, nlms or kalman")
    trk.add_argument("--forgetting", type=float, metavar="F", help="forgetting factor in (0, 1] (sa, rls)")
    trk.set_defaults(handler=_cmd_track)

    cmp_ = commands.add_parser(
        "compare",
        help="trackers side by side: convergence time and cost per sample",
        description="Run several trackers over one recording, as the paper's Figures 11-12.",
    )
    _add_track_arguments(cmp_)
    cmp_.add_argument("--methods", default="sa,rls,nlms,kalman", metavar="LIST", help="comma-separated trackers")
    cmp_.set_defaults(handler=_cmd_compare)

    sim = commands.add_parser(
        "simulate",
        help="simulate the shaking table driven by a sine acceleration command",
        description="Simulate the table (valve, cylinder, three-variable controller, nonlinearities) and write "
                    "its response to a CSV file with time, acceleration and every other signal.",
    )
    sim.add_argument("--f0", type=float, required=True, metavar="HZ", help="command frequency [Hz]")
    sim.add_argument("--amplitude", type=float, required=True, metavar="A", help="command amplitude [m/s^2]")
    sim.add_argument("--duration", type=float, default=3.0, metavar="S", help="length [s] (default 3)")
    sim.add_argument("--fs", type=float, metavar="HZ", help="output sampling [Hz] (default: the 1 kHz control rate)")
    sim.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise")
    sim.add_argument("--plant", metavar="FILE", help="plant file from 'shaketable calibrate' (default: built-in model)")
    sim.add_argument("--linear", action="store_true", help="switch every nonlinearity off")
    sim.add_argument("--allow-out-of-range", action="store_true", help="permit a frequency above the table's 50 Hz")
    sim.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="where to write the response")
    sim.add_argument("--plot", metavar="FILE.png", help="write the response in time and frequency")
    sim.add_argument("--json", action="store_true", help="print a JSON summary")
    sim.set_defaults(handler=_cmd_simulate)

    cal = commands.add_parser(
        "calibrate",
        help="fit the nonlinearities so the simulated spectrum matches a measured one",
        description="Anneal the dead zone, friction, backlash and flow asymmetry until the simulated response's "
                    "A1..AN match the target (default: the paper's Table 3).",
    )
    cal.add_argument("--target", metavar="A1,A2,...", help="target amplitudes [m/s^2] (default Table 3)")
    cal.add_argument("--f0", type=float, default=5.0, metavar="HZ", help="command frequency (default 5)")
    cal.add_argument("--amplitude", type=float, default=4.0, metavar="A", help="command amplitude (default 4)")
    cal.add_argument("--evaluations", type=int, default=300, metavar="N", help="simulations to spend (default 300)")
    cal.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    cal.add_argument("-o", "--output", default="build/calibrated-plant.json", metavar="FILE",
                     help="plant file to write (default build/calibrated-plant.json)")
    cal.add_argument("--json", action="store_true", help="print the fitted parameters and amplitudes as JSON")
    cal.set_defaults(handler=_cmd_calibrate)

    can = commands.add_parser(
        "cancel",
        help="cancel the table's harmonics in closed loop (simulated)",
        description="Run the simulated table with the harmonic canceller: counter-harmonics are injected into "
                    "the command until the response is a clean sine of the commanded amplitude and phase.",
    )
    can.add_argument("--f0", type=float, required=True, metavar="HZ", help="command frequency [Hz]")
    can.add_argument("--amplitude", type=float, required=True, metavar="A", help="command amplitude [m/s^2]")
    can.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time [s] (default 10)")
    can.add_argument("--harmonics", type=int, default=6, metavar="N", help="harmonics to cancel (default 6)")
    can.add_argument("--mu", type=float, default=0.7, help="adaptation gain per fundamental period, (0, 1] (default 0.7)")
    can.add_argument("--plant", metavar="FILE", help="plant file (default: the Table 3 calibration)")
    can.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise")
    can.add_argument("--json", action="store_true", help="print a JSON summary")
    can.add_argument("--plot", metavar="FILE.png", help="waveform, spectrum and harmonics before and after")
    can.set_defaults(handler=_cmd_cancel)

    gen = commands.add_parser(
        "generate",
        help="write a test signal (the paper's, or any harmonic set) to a file",
        description="Write offset + trend t + sum A_n sin(2 pi n f0 t + phi_n) + noise to a CSV (time,accel) or .npy file.",
    )
    gen.add_argument("output", metavar="OUTPUT", help="file to write: .csv (with a time column) or .npy")
    gen.add_argument("--amplitudes", type=float, nargs="+", metavar="A",
                     help="peak amplitudes A_1..A_N (default: the paper's section-5 signal)")
    gen.add_argument("--phases", type=float, nargs="+", metavar="PHI", help="phases [rad] (default 0)")
    gen.add_argument("--f0", type=float, default=5.0, metavar="HZ", help="fundamental [Hz] (default 5)")
    gen.add_argument("--fs", type=float, default=1000.0, metavar="HZ", help="sampling frequency [Hz] (default 1000)")
    gen.add_argument("--duration", type=float, default=1.0, metavar="S", help="length [s] (default 1)")
    gen.add_argument("--offset", type=float, default=0.0, help="constant offset (default 0)")
    gen.add_argument("--trend", type=float, default=0.0, help="linear trend per second (default 0)")
    noise = gen.add_mutually_exclusive_group()
    noise.add_argument("--snr", type=float, metavar="DB", help="signal-to-noise ratio of white Gaussian noise [dB]")
    noise.add_argument("--noise-rms", type=float, default=0.0, metavar="RMS", help="RMS of white Gaussian noise")
    gen.add_argument("--seed", type=int, metavar="S", help="seed of the noise")
    gen.set_defaults(handler=_cmd_generate)

    rep = commands.add_parser(
        "reproduce",
        help="reproduce a table of the paper",
        description="Reproduce the paper's Table 2 (simulation), Table 3 (THD of the experiment) or "
                    "Figures 6-8 and 11-13 (tracking over time).",
    )
    rep.add_argument("table", choices=("table2", "table3", "figures", "experiment", "cancellation"),
                     help="which table, the figures, or the experiment of section 6 in simulation")
    rep.add_argument("--plant", metavar="FILE",
                     help="experiment, cancellation: plant file (default: the shipped Table 3 calibration)")
    rep.add_argument("--out", default="build/figures", metavar="DIR", help="figures: output folder (default build/figures)")
    rep.add_argument("--method", default="sa", metavar="NAME", help="estimator for table2 (default sa)")
    rep.add_argument("--seed", type=int, default=0, metavar="S", help="seed for table2 (default 0)")
    rep.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    rep.set_defaults(handler=_cmd_reproduce)
    return parser


def _add_track_arguments(p) -> None:
    p.add_argument("input", metavar="INPUT", help="CSV file (header row; 'time'/'t' column) or .npy file")
    p.add_argument("--f0", type=float, required=True, metavar="HZ", help="fundamental frequency [Hz]")
    p.add_argument("--fs", type=float, metavar="HZ", help="sampling frequency [Hz] (when the file has no time column)")
    p.add_argument("--harmonics", type=int, default=6, metavar="N", help="number of harmonics (default 6)")
    p.add_argument("--column", metavar="NAME|INDEX", help="signal column (default: first non-time column)")
    p.add_argument("--seed", type=int, metavar="S", help="seed of the sa tracker")
    p.add_argument("--no-offset", dest="offset", action="store_false", help="do not track an offset (DC) term")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", help="write amplitudes, phases, TVE and error against time")


def _tracker_options(method: str, args) -> dict:
    options = {"offset": args.offset}
    if method == "sa" and args.seed is not None:
        options["seed"] = args.seed
    if getattr(args, "forgetting", None) is not None:
        if method not in ("sa", "rls"):
            raise _UsageError(f"shaketable track: --forgetting applies to sa and rls, not {method}")
        options["forgetting"] = args.forgetting
    return options


def _f0_value(text: str):
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid f0 {text!r}: give a frequency in Hz or 'auto'") from None


def _f0_line(est) -> str:
    if est.f0_source == "given":
        return f"{est.f0:.10g} Hz (given)"
    how = f"refined from nominal {est.f0_nominal:g} Hz" if est.f0_source == "refined" else "found"
    return f"{est.f0:.9g} Hz ({how}, std {est.f0_std:.2g} Hz)"


def _percent(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:.2f} %"


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _estimate_table(est, source: str) -> str:
    lines = [
        f"record        {source}: {est.n_samples} samples at {est.fs:g} Hz ({est.duration:g} s)",
        f"method        {est.method}" + (f" (seed {est.seed})" if est.seed is not None else ""),
        f"f0            {_f0_line(est)}",
        f"offset        {est.offset:.6g}" + (f"   trend {est.trend:.6g} /s" if est.trend else ""),
        "",
        f"{'order':>5}  {'frequency [Hz]':>14}  {'amplitude':>12}  {'phase [rad]':>11}",
    ]
    for n, f, a, p in zip(est.orders, est.frequencies, est.amplitudes, est.phases):
        lines.append(f"{n:>5}  {f:>14.6g}  {a:>12.6g}  {p:>11.6f}")
    lines += [
        "",
        f"THD_F (eq. 14)  {_percent(est.thd)}",
        f"THD_R           {_percent(est.thd_r)}",
        f"distortion      {_percent(est.distortion)}  (incl. noise)",
        f"residual RMS    {est.residual_rms:.6g}",
    ]
    return "\n".join(lines)


def _cmd_estimate(args) -> int:
    from .estimation import estimate
    from .io import read_signal
    from .records import segment

    if args.refine and args.f0 == "auto":
        raise _UsageError("shaketable estimate: --refine needs --f0 HZ (a nominal frequency), not --f0 auto")
    if args.band is not None and args.f0 != "auto":
        raise _UsageError("shaketable estimate: --band is for --f0 auto; with --refine the band is f0 +-10 %")
    _check_plot_path(args.plot)
    channel = read_signal(args.input, column=args.column, fs=args.fs)
    values = segment(channel.values, channel.fs, start=args.start, end=args.end)
    est = estimate(
        values, channel.fs, f0=args.f0, harmonics=args.harmonics, method=args.method, seed=args.seed,
        offset=args.offset, refine=args.refine, detrend=args.detrend, band=args.band,
    )
    if args.json:
        _print_json(est.to_dict())
    else:
        where = ""
        if args.start is not None or args.end is not None:
            end = channel.duration if args.end is None else min(args.end, channel.duration)
            where = f", {args.start or 0:g} s to {end:g} s"
        print(_estimate_table(est, f"{channel.source}, column '{channel.name}'{where}"))
    for warning in est.warnings:
        print(f"shaketable: warning: {warning}", file=sys.stderr)
    if args.plot:
        from .plotting import save_estimate_figure

        save_estimate_figure(est, values, args.plot)
    return 0


def _cmd_track(args) -> int:
    from .io import read_signal
    from .tracking import track

    _check_plot_path(args.plot)
    channel = read_signal(args.input, column=args.column, fs=args.fs)
    tr = track(channel.values, channel.fs, f0=args.f0, method=args.method, harmonics=args.harmonics,
               **_tracker_options(args.method, args))
    if args.json:
        _print_json(tr.to_dict())
        if args.plot:
            tr.plot(path=args.plot)
        return 0
    tc = tr.convergence_time
    print(f"record        {channel.source}, column '{channel.name}': {channel.n_samples} samples at {channel.fs:g} Hz")
    print(f"tracker       {tr.method}   {tr.per_sample_us:.3f} us per sample")
    print(f"convergence   {'never (TVE stays above 1 %)' if tc is None else f'{tc:.4f} s'}   (TVE <= 1 % against batch LS)")
    if tc is not None:
        print(f"worst amplitude error at convergence  {tr.amplitude_error_at_convergence:.4g}")
    print()
    print(_estimate_table(tr.final, f"{channel.source} (final estimate)"))
    if args.plot:
        tr.plot(path=args.plot)
    return 0


def _cmd_compare(args) -> int:
    from .io import read_signal
    from .tracking import TRACKERS, track

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in TRACKERS]
    if not methods or unknown:
        raise _UsageError(f"shaketable compare: unknown tracker(s) {', '.join(unknown) or '(none given)'}; "
                          f"choose from {', '.join(sorted(TRACKERS))}")
    _check_plot_path(args.plot)
    channel = read_signal(args.input, column=args.column, fs=args.fs)
    tracks = [track(channel.values, channel.fs, f0=args.f0, method=m, harmonics=args.harmonics,
                    **_tracker_options(m, args)) for m in methods]
    if args.json:
        _print_json({"tracks": [tr.to_dict() for tr in tracks]})
    else:
        _compare_table(tracks, channel)
    if args.plot:
        from .plotting import track_figure

        track_figure(tracks, path=args.plot)
    return 0


def _compare_table(tracks, channel) -> None:
    print(f"record  {channel.source}, column '{channel.name}': {channel.n_samples} samples at {channel.fs:g} Hz")
    print()
    print(f"{'method':>8}  {'convergence [s]':>15}  {'amp. error':>10}  {'us/sample':>9}  {'final THD':>9}")
    for tr in tracks:
        tc = tr.convergence_time
        err = tr.amplitude_error_at_convergence
        print(f"{tr.method:>8}  {'never' if tc is None else f'{tc:.4f}':>15}  {'-' if err is None else f'{err:.3g}':>10}  "
              f"{tr.per_sample_us:>9.3f}  {_percent(tr.final.thd):>9}")


def _cmd_generate(args) -> int:
    from pathlib import Path

    import numpy as np

    from . import paper
    from .errors import InvalidParameterError
    from .signals import harmonic_signal

    amplitudes = paper.TABLE2_AMPLITUDES if args.amplitudes is None else args.amplitudes
    if args.phases is None:
        phases = paper.TABLE2_PHASES if args.amplitudes is None else [0.0] * len(amplitudes)
    else:
        phases = args.phases
    if len(phases) != len(amplitudes):
        raise InvalidParameterError(f"{len(amplitudes)} amplitudes but {len(phases)} phases; give one phase per amplitude")
    out = Path(args.output)
    if out.suffix.lower() not in (".csv", ".npy"):
        raise InvalidParameterError(f"output {out}: give a .csv or .npy file name")
    t, a = harmonic_signal(
        amplitudes, phases, f0=args.f0, fs=args.fs, duration=args.duration, offset=args.offset, trend=args.trend,
        noise_rms=args.noise_rms, snr_db=args.snr, seed=args.seed,
    )
    if not np.isfinite(a).all():
        raise InvalidParameterError("the generated signal overflows (offset, trend or amplitudes too large)")
    if out.is_dir():
        raise InvalidParameterError(f"output {out} is a directory")
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".npy":
        np.save(out, a)
    else:
        # 17 significant digits: the file holds the generated doubles exactly.
        np.savetxt(out, np.column_stack([t, a]), delimiter=",", header="time,accel", comments="", fmt="%.17g")
    noise = f", SNR {args.snr:g} dB" if args.snr is not None else (f", noise RMS {args.noise_rms:g}" if args.noise_rms else "")
    print(f"wrote {out}: {t.size} samples at {args.fs:g} Hz, f0 {args.f0:g} Hz, {len(amplitudes)} harmonics{noise}")
    return 0


def _cmd_cancel(args) -> int:
    from .cancellation import cancel
    from .plant import Sine

    _check_plot_path(args.plot)
    result = cancel(Sine(args.amplitude, args.f0), args.duration, harmonics=args.harmonics, mu=args.mu,
                    nonlinearities=_plant_file(args.plant), seed=args.seed)
    d = result.to_dict()
    if args.json:
        _print_json(d)
    else:
        print(f"cancellation at {args.f0:g} Hz, {args.amplitude:g} m/s^2, {args.duration:g} s simulated")
        print(f"THD before    {100 * result.thd_before:.2f} %")
        print(f"THD after     {100 * result.thd_after:.2f} %   (driven harmonics only: {100 * result.thd_after_driven:.2f} %)")
        st = result.settling_time
        print(f"settling      {'not reached' if st is None else f'{st:.1f} s'} (THD <= {100 * result.target_thd:g} % "
              "over 1 s windows, for good)")
        print(f"fundamental   amplitude error {100 * result.fundamental_amplitude_error:+.3f} %, phase error "
              f"{math.degrees(result.fundamental_phase_error):+.3f} deg")
        print(f"{'order':>5}  {'before':>9}  {'after':>9}  driven")
        for n, (b, a, on) in enumerate(zip(result.harmonics_before, result.harmonics_after, result.active), start=1):
            print(f"{n:>5}  {b:>9.4f}  {a:>9.4f}  {'yes' if on else 'no'}")
    for warning in result.warnings:
        print(f"shaketable: warning: {warning}", file=sys.stderr)
    if args.plot:
        result.plot(path=args.plot)
    return 0


def _cancellation_table(result) -> str:
    lines = [f"{'f0 [Hz]':>7}  {'A [m/s^2]':>9}  {'THD before':>10}  {'THD after':>9}  {'driven only':>11}  "
             f"{'settling [s]':>12}  {'dA1':>8}  {'dphi1 [deg]':>11}"]
    for row in result["runs"]:
        st = row["settling_time"]
        lines.append(
            f"{row['f0']:>7g}  {row['amplitude']:>9g}  {100 * row['thd_before']:>9.2f}%  {100 * row['thd_after']:>8.2f}%  "
            f"{100 * row['thd_after_driven']:>10.2f}%  {'-' if st is None else f'{st:.1f}':>12}  "
            f"{100 * row['fundamental_amplitude_error']:>+7.3f}%  {math.degrees(row['fundamental_phase_error']):>+11.3f}"
        )
    lines.append("")
    lines += [f"{name:6s} {path}" for name, path in result["files"].items()]
    return "\n".join(lines)


def _plant_file(path):
    if path is None:
        return None
    from .plant.calibration import load

    return load(path)


def _cmd_simulate(args) -> int:
    from .plant import Nonlinearities, Sine, simulate

    _check_plot_path(args.plot)
    _check_output_parent(args.output)
    nonlinearities = Nonlinearities.linear() if args.linear else _plant_file(args.plant)
    if args.linear and args.plant:
        raise _UsageError("shaketable simulate: --linear and --plant exclude each other")
    result = simulate(Sine(args.amplitude, args.f0), args.duration, nonlinearities=nonlinearities, fs=args.fs,
                      seed=args.seed, allow_out_of_range=args.allow_out_of_range)
    result.to_csv(args.output)
    summary = {"file": args.output, "n_samples": int(result.t.size), "fs": result.fs, "saturated": result.saturated,
               "flags": result.flags, "warnings": list(result.warnings)}
    if args.json:
        _print_json(summary)
    else:
        print(f"wrote {args.output}: {result.t.size} samples at {result.fs:g} Hz, command {args.amplitude:g} sin(2 pi "
              f"{args.f0:g} t) m/s^2{'; SATURATED' if result.saturated else ''}")
    for warning in result.warnings:
        print(f"shaketable: warning: {warning}", file=sys.stderr)
    if args.plot:
        result.plot(path=args.plot)
    return 0


def _progress_bar(done, total, best):
    width = 30
    filled = int(width * done / total)
    print(f"\rcalibrating [{'#' * filled}{' ' * (width - filled)}] {done}/{total}  best {best:.3g}", end="",
          file=sys.stderr, flush=True)
    if done == total:
        print(file=sys.stderr)


def _cmd_calibrate(args) -> int:
    from . import paper
    from .errors import InvalidParameterError
    from .plant.calibration import calibrate, save

    target = paper.TABLE3_AMPLITUDES
    if args.target is not None:
        try:
            target = [float(v) for v in args.target.split(",")]
        except ValueError:
            raise InvalidParameterError(f"--target {args.target!r} must be comma-separated amplitudes A1,A2,...") from None
    _check_output_parent(args.output)
    progress = _progress_bar if sys.stderr.isatty() else None
    result = calibrate(target, f0=args.f0, amplitude=args.amplitude, seed=args.seed, evaluations=args.evaluations,
                       progress=progress)
    save(result.nonlinearities, args.output, extra={"calibration": {k: v for k, v in result.to_dict().items()
                                                                    if k != "nonlinearities"}})
    if args.json:
        out = result.to_dict()
        out["file"] = args.output
        _print_json(out)
        return 0
    print(f"{'order':>5}  {'target':>9}  {'simulated':>9}")
    for n, (t, a) in enumerate(zip(result.target_amplitudes, result.amplitudes), start=1):
        print(f"{n:>5}  {t:>9.4f}  {a:>9.4f}")
    print(f"THD     {100 * result.target_thd:>7.2f} %  {100 * result.thd:>7.2f} %")
    print(f"plant file written to {args.output} ({result.evaluations} simulations)")
    return 0


def _experiment_text(result) -> str:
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


def _table2_text(result) -> str:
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
        f"max amplitude error  ours {result.amplitude_errors.max():.2e}   paper {result.paper_amplitude_errors.max():.2e}",
        f"max phase error      ours {result.phase_errors.max():.2e}   paper {result.paper_phase_errors.max():.2e} rad",
    ]
    return "\n".join(lines)


def _table3_text(result) -> str:
    from . import paper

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


def _cmd_reproduce(args) -> int:
    from . import reproduce

    if args.plant is not None and args.table not in ("experiment", "cancellation"):
        raise _UsageError(f"shaketable reproduce: --plant applies to experiment and cancellation, not {args.table}")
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
        result = reproduce.table2(method=args.method, seed=args.seed)
        text = _table2_text
    else:
        result = reproduce.table3()
        text = _table3_text
    if args.json:
        _print_json(result.to_dict())
    else:
        print(text(result))
    return 0


def main(argv=None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    from .errors import ShaketableError

    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        return args.handler(args)
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    except _UsageError as exc:
        print(f"{exc} (see 'shaketable --help')", file=sys.stderr)
        return EXIT_USAGE
    except (ShaketableError, ValueError, OverflowError, csv.Error) as exc:
        # User errors; a TypeError from a bug still shows its traceback.
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"shaketable: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print("shaketable: error: out of memory: use a shorter record or duration, or fewer harmonics", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"shaketable: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE


def main_entry() -> None:
    """Console-script entry point."""
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. piped into `head`: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    sys.exit(code)


def _check_plot_path(path) -> None:
    """Fail before any work if a figure could not be written to ``path``."""
    from pathlib import Path

    from .errors import InvalidParameterError

    if path is None:
        return
    path = Path(path)
    formats = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp", "pgf", "raw", "rgba", "svgz")
    if path.suffix.lstrip(".").lower() not in formats:
        raise InvalidParameterError(f"plot file {path}: format {path.suffix or '(none)'!r} is not one of {', '.join(formats)}")
    if path.is_dir():
        raise InvalidParameterError(f"plot file {path} is a directory")
    _check_output_parent(path)


def _check_output_parent(path) -> None:
    """Fail before any work if no file can be created at ``path``."""
    from pathlib import Path

    from .errors import InvalidParameterError

    for parent in Path(path).parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidParameterError(f"output {path}: {parent} is a file, not a directory")
            if not os.access(parent, os.W_OK):
                raise InvalidParameterError(f"output {path}: {parent} is not writable")
            return
