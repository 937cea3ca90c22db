"""Commands of the simulated table: ``simulate``, ``calibrate`` and ``cancel``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .. import paper
from ..calibration import calibrate
from ..cancellation import cancel
from ..diagnostics import as_json
from ..errors import InvalidParameterError
from ..plant import Nonlinearities, Sine, simulate
from ..plant.calibration import save
from ..progress import Progress
from ._common import _check_output_parent, _check_plot_path, _print_json, _UsageError, print_warnings
from ._plantfile import _plant_file


def _cmd_simulate(args: argparse.Namespace) -> int:
    _check_plot_path(args.plot, inputs=[args.plant, args.output])
    _check_output_parent(args.output, inputs=[args.plant])
    nonlinearities = Nonlinearities.linear() if args.linear else _plant_file(args.plant)
    if args.linear and args.plant:
        raise _UsageError("shaketable simulate: --linear and --plant exclude each other")
    result = simulate(Sine(args.amplitude, args.f0), args.duration, nonlinearities=nonlinearities, fs=args.fs,
                      seed=args.seed, allow_out_of_range=args.allow_out_of_range)
    result.to_csv(args.output)
    summary = {"file": args.output, "n_samples": int(result.t.size), "fs": result.fs, "saturated": result.saturated,
               "flags": result.flags, "warnings": as_json(result.warnings)}
    if args.json:
        _print_json(summary)
    else:
        print(f"wrote {args.output}: {result.t.size} samples at {result.fs:g} Hz, command {args.amplitude:g} sin(2 pi "
              f"{args.f0:g} t) m/s^2{'; SATURATED' if result.saturated else ''}")
    print_warnings(result.warnings)
    if args.plot:
        result.plot(path=args.plot)
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    target: tuple[float, ...] | list[float] = paper.TABLE3_AMPLITUDES
    if args.target is not None:
        try:
            target = [float(v) for v in args.target.split(",")]
        except ValueError:
            raise InvalidParameterError(
                f"--target {args.target!r} must be comma-separated amplitudes A1,A2,...") from None
    _check_output_parent(args.output)
    progress = Progress(args.evaluations, quiet=args.quiet).callback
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


def _cmd_cancel(args: argparse.Namespace) -> int:
    _check_plot_path(args.plot, inputs=[args.plant, args.output])
    if args.output is not None:
        if Path(args.output).suffix.lower() != ".csv":
            raise InvalidParameterError(f"output {args.output}: give a .csv file name")
        _check_output_parent(args.output, inputs=[args.plant])
    if not (args.target > 0 and math.isfinite(args.target)):
        raise _UsageError(f"shaketable cancel: --target {args.target:g} must be a percentage > 0")
    result = cancel(Sine(args.amplitude, args.f0), args.duration, harmonics=args.harmonics, limit=args.limit,
                    mu=args.mu, nonlinearities=_plant_file(args.plant), seed=args.seed, target=args.target / 100.0,
                    allow_out_of_range=args.allow_out_of_range)
    if args.output is not None:
        result.to_csv(args.output)
    d = result.to_dict()
    if args.json:
        _print_json(d)
    else:
        k = result.driven_count
        print(f"cancellation at {args.f0:g} Hz, {args.amplitude:g} m/s^2, {args.duration:g} s simulated; harmonics "
              f"driven up to {result.limit:g} Hz ({k})")
        print(f"{'':22}{'before':>10}  {'after':>10}")
        print(f"{'total distortion':22}{100 * result.total_distortion_before:>9.2f}%  "
              f"{100 * result.total_distortion_after:>9.2f}%   (all harmonics and noise, from the RMS)")
        print(f"{f'THD_F, harmonics 2..{k}':22}{100 * result.thd_before:>9.2f}%  {100 * result.thd_after:>9.2f}%")
        print(f"{'peak [m/s^2]':22}{result.before.peak:>10.3f}  {result.after.peak:>10.3f}")
        print(f"{'crest factor':22}{result.before.crest_factor:>10.3f}  {result.after.crest_factor:>10.3f}   "
              f"(a sine: {math.sqrt(2):.3f})")
        st = result.settling_time
        print(f"settling      {'not reached' if st is None else f'{st:.1f} s'} (total distortion <= {args.target:g} % "
              "over 1 s windows, for good)")
        print(f"fundamental   amplitude error {100 * result.fundamental_amplitude_error:+.3f} %, phase error "
              f"{math.degrees(result.fundamental_phase_error):+.3f} deg (on the command's clock)")
        print(f"{'order':>5}  {'before':>9}  {'after':>9}  driven")
        shown = 12  # the rest as one line (--json has them all)
        for n, (b, a, on) in enumerate(zip(result.harmonics_before, result.harmonics_after, result.driven), start=1):
            if n > shown:
                break
            print(f"{n:>5}  {b:>9.4f}  {a:>9.4f}  {'yes' if on else 'no'}")
        if result.harmonics > shown:
            rest_b = math.sqrt(float((result.harmonics_before[shown:] ** 2).sum()))
            rest_a = math.sqrt(float((result.harmonics_after[shown:] ** 2).sum()))
            print(f"{shown + 1}..{result.harmonics}  {rest_b:>9.4f}  {rest_a:>9.4f}  (RSS; every one in --json)")
    print_warnings(result.warnings)
    if args.output is not None and not args.json:
        print(f"run written to {args.output}")
    if args.plot:
        result.plot(path=args.plot)
    return 0
