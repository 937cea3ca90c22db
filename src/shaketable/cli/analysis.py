"""Commands on records: ``estimate``, ``generate`` and ``reproduce``."""

from __future__ import annotations

import argparse
import math

from .._numbers import with_uncertainty

from ._common import (
    EXIT_FAIL,
    _UsageError,
    _check_plot_path,
    _percent,
    _plant_file,
    _print_json,
    check_distinct_outputs,
    check_table_output,
    command_line,
    build_spec,
    print_warnings,
    read_companion,
    read_input,
    verdict_lines,
)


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
    return f"{with_uncertainty(est.f0, est.f0_std)} Hz ({how})"


def _estimate_table(est, source: str) -> str:
    from ..units import label

    unit = label(est.unit)
    per_second = f" [{est.unit}/s]" if est.unit else " /s"
    lines = [
        f"record        {source}: {est.n_samples} samples at {est.fs:g} Hz ({est.duration:g} s)",
        f"method        {est.method}" + (f" (seed {est.seed})" if est.seed is not None else ""),
        f"f0            {_f0_line(est)}",
        f"{'offset' + unit:<14}{' ' if unit else ''}{est.offset:.6g}"
        + (f"   trend {est.trend:.6g}{per_second}" if est.trend else ""),
        "",
        f"{'order':>5}  {'frequency [Hz]':>14}  {'amplitude +- u' + unit:>26}  {'dBc':>7}  {'phase +- u [rad]':>22}  "
        f"{'phi_n - n phi_1':>15}",
    ]
    u = est.uncertainty
    for i, (n, f, a, p, r, db) in enumerate(zip(est.orders, est.frequencies, est.amplitudes, est.phases,
                                               est.relative_phases, est.amplitudes_dbc)):
        ua, up = (None, None) if u is None else (u.amplitude[i], u.phase[i])
        lines.append(f"{n:>5}  {f:>14.6g}  {with_uncertainty(a, ua):>26}  {db:>7.2f}  {with_uncertainty(p, up):>22}  "
                     f"{r:>15.6f}")
    missing = " (undefined: no fundamental)" if est.fundamental_missing else ""
    thd_u = "" if est.thd_u is None or not math.isfinite(est.thd) else f" +- {_percent(est.thd_u)}"
    lines += [
        "",
        f"THD_F (eq. 14)  {_percent(est.thd)}{thd_u}{missing}   {est.thd_dbc:.2f} dBc",
        f"THD_R           {_percent(est.thd_r)}",
        f"distortion      {_percent(est.distortion)}  (incl. noise)",
        f"SINAD {est.sinad_db:.2f} dB   SNR {est.snr_db:.2f} dB   SFDR {est.sfdr_db:.2f} dB   ENOB {est.enob:.2f} bits",
        f"residual RMS    {est.residual_rms:.6g}{unit}",
    ]
    if est.robust is not None:
        r = est.robust
        lines.append(f"robust          {r['estimator']} M-estimate from {r['start']}: {r['downweighted']} samples "
                     f"down-weighted, {r['rejected']} rejected, scale {r['scale']:.4g}{unit}, {r['iterations']} iterations")
    if u is not None:
        lines.append("uncertainties   standard (k = 1), GUM first order; see docs/conventions.md")
    if est.reference is not None:
        ref = est.reference
        gain = with_uncertainty(ref["gain"], ref.get("gain_u"))
        phase = with_uncertainty(math.degrees(ref["phase"]), None if "phase_u" not in ref else math.degrees(ref["phase_u"]))
        lines.append(f"reference       '{ref['channel']}': gain {gain}, phase {phase} deg "
                     "(the fundamental against the reference's)")
    return "\n".join(lines)


def _cmd_estimate(args) -> int:
    from ..estimation import estimate

    if args.refine and args.f0 == "auto":
        raise _UsageError("shaketable estimate: --refine needs --f0 HZ (a nominal frequency), not --f0 auto")
    if args.band is not None and args.f0 != "auto":
        raise _UsageError("shaketable estimate: --band is for --f0 auto; with --refine the band is f0 +-10 %")
    spec = build_spec(args)  # a bad limit is refused before anything is read or written
    _check_plot_path(args.plot, inputs=[args.input])
    check_table_output(args, "table")
    check_distinct_outputs(args, {"--plot": args.plot, "--table": args.table})
    record = _long_record(args)
    if record is not None:
        return _estimate_long(args, record, spec)
    channel, part = read_input(args)
    reference = None if args.reference is None else read_companion(args, args.reference, part, "--reference")
    est = estimate(
        part, f0=args.f0, harmonics=args.harmonics, method=args.method, seed=args.seed,
        offset=args.offset, refine=args.refine, detrend=args.detrend, band=args.band, reference=reference,
        robust=args.robust,
    )
    where = ""
    if args.start is not None or args.end is not None:
        end = channel.duration if args.end is None else min(args.end, channel.duration)
        where = f", {args.start or 0:g} s to {end:g} s"
    verdict = _print_estimate(args, est, spec, f"{channel.source}, column '{channel.name}'{where}")
    if args.plot:
        from ..plotting import save_estimate_figure

        save_estimate_figure(est, part.values, args.plot)
    if args.table:
        from ..report import write_harmonic_table

        write_harmonic_table(est, args.table)
    return EXIT_FAIL if verdict is not None and not verdict.passed else 0


def _streamed_clipping(est, *, allow: bool):
    """The clipping rule of ``check_record`` on a record read a chunk at a time (its extremes and the samples at
    each, counted chunk by chunk): refused unless ``allow``, then the CLIPPED warning."""
    from dataclasses import replace

    from ..errors import InvalidSignalError
    from ..records import clipped_outcome, clipping_from_counts

    s = est.streamed
    if s["min"] == s["max"]:
        raise InvalidSignalError(f"the record is constant (every sample is {s['min']:g}): it holds no harmonics to "
                                 "estimate")
    notes = clipped_outcome(clipping_from_counts(est.n_samples, s["min"], s["max"], s["at_min"], s["at_max"]),
                            allow_clipped=allow)  # raises unless allowed
    return replace(est, warnings=est.warnings + notes) if notes else est


def _print_estimate(args, est, spec, where: str):
    """The estimate as JSON or a table, with its verdict against ``spec`` and its warnings; returns the verdict."""
    verdict = None
    if spec is not None:
        from ..verdict import evaluate

        verdict = evaluate(est, spec)
    if args.json:
        out = est.to_dict()
        if verdict is not None:
            out.update(verdict.to_dict())
        _print_json(out)
    else:
        print(_estimate_table(est, where))
        if verdict is not None:
            print("\n" + "\n".join(verdict_lines(verdict)))
    print_warnings(est.warnings)
    return verdict


# What a record read a chunk at a time cannot take: options that need its samples in memory.
_WHOLE_RECORD_OPTIONS = {"start": "--start", "end": "--end", "reference": "--reference", "robust": "--robust",
                         "plot": "--plot", "unit": "--unit", "output_unit": "--output-unit", "scale": "--scale",
                         "time_column": "--time-column", "skip_rows": "--skip-rows"}


def _long_record(args):
    """The input as a RecordStream when it is read a chunk at a time (``--stream``, ``--scheduler``, a long
    .npy/raw/HDF5/TDMS file), else None (read whole as any file; a short raw binary file as a Channel is
    analysed from memory like the others, through its samples)."""
    from ..estimation import streamed_record
    from ..io.stream import RecordStream

    record = streamed_record(args.input, args.fs, args.column, dtype=args.dtype, header_bytes=args.header_bytes,
                             stream=args.stream, scheduler=args.scheduler)
    if isinstance(record, RecordStream):
        for dest, option in _WHOLE_RECORD_OPTIONS.items():
            if getattr(args, dest, None) not in (None, False):
                record.close()
                raise _UsageError(f"shaketable estimate: {option} needs the record in memory; this one "
                                  f"({record.n} samples) is read a chunk at a time (--no-stream reads it whole)")
        return record
    if record is not None:  # a raw binary file short enough to hold
        args.raw_channel = record
    return None


def _estimate_long(args, record, spec) -> int:
    from ..estimation import estimate
    from ..progress import JobProgress

    bar = JobProgress(unit="chunks", quiet=args.quiet)

    def progress(done, total):
        if bar.total != total or done < bar.done:  # a new pass over the record starts the bar again
            bar.start(total)
        bar.advance(done - bar.done)

    record.close()
    est = estimate(args.input, fs=args.fs, channel=args.column, f0=args.f0, harmonics=args.harmonics,
                   method=args.method, seed=args.seed, offset=args.offset, refine=args.refine, detrend=args.detrend,
                   band=args.band, dtype=args.dtype, header_bytes=args.header_bytes, stream=True,
                   scheduler=args.scheduler, timeout=args.timeout, progress=progress)
    s = est.streamed
    est = _streamed_clipping(est, allow=args.allow_clipped)
    verdict = _print_estimate(args, est, spec, f"{est.file}, channel '{est.channel}' ({est.n_samples} samples read in "
                              f"{s['chunks']} chunks, {s['passes']} pass(es)"
                              + (f" on {s['scheduler']}" if s["scheduler"] else "") + ")")
    if args.table:
        from ..report import write_harmonic_table

        write_harmonic_table(est, args.table)
    return EXIT_FAIL if verdict is not None and not verdict.passed else 0


def _cmd_generate(args) -> int:
    from pathlib import Path

    import numpy as np

    from .. import paper
    from ..errors import InvalidParameterError
    from ..signals import harmonic_signal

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
        unit = args.unit.strip()
        if any(c in unit for c in ",[]\n\r"):
            raise InvalidParameterError(f"--unit {args.unit!r}: a unit for a CSV header cannot hold , [ ] or a newline")
        header = f"time [s],accel [{unit}]" if unit else "time,accel"
        np.savetxt(out, np.column_stack([t, a]), delimiter=",", header=header, comments="", fmt="%.17g")
    noise = f", SNR {args.snr:g} dB" if args.snr is not None else (f", noise RMS {args.noise_rms:g}" if args.noise_rms else "")
    print(f"wrote {out}: {t.size} samples at {args.fs:g} Hz, f0 {args.f0:g} Hz, {len(amplitudes)} harmonics{noise}")
    return 0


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
    from .. import paper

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


def _crb_text(study) -> str:
    from ..accuracy import TARGET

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


def _reproduce_crb(args) -> int:
    from ..accuracy import crb_study
    from ..progress import JobProgress

    trials = 1000 if args.trials is None else args.trials
    bar = JobProgress(unit="estimates", quiet=args.quiet)

    def progress(done, total):
        if bar.total != total:
            bar.start(total)
        bar.advance(done - bar.done)

    study = crb_study(trials=trials, seed=args.seed, progress=progress)
    if args.json:
        _print_json(study.to_dict())
    else:
        print(_crb_text(study))
    return 0


def _cmd_reproduce(args) -> int:
    from .. import reproduce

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


def _cmd_channels(args) -> int:
    from ..io import list_channels

    channels = list_channels(args.input, time_column=args.time_column, skip_rows=args.skip_rows)
    if args.json:
        from ..diagnostics import as_json

        _print_json({"file": args.input, "channels": list(channels), "warnings": as_json(channels.warnings)})
        print_warnings(channels.warnings)
        return 0
    print(f"{'channel':<30}  {'fs [Hz]':>10}  {'samples':>9}  unit")
    for ch in channels:
        fs = "-" if ch["fs"] is None else f"{ch['fs']:.6g}"
        print(f"{ch['name']:<30}  {fs:>10}  {ch['samples']:>9}  {ch['unit']}")
    print_warnings(channels.warnings)
    return 0


def _cmd_report(args) -> int:
    from ..report import write_lab_report
    from ._common import _check_output_parent

    if args.refine and args.f0 == "auto":
        raise _UsageError("shaketable report: --refine needs --f0 HZ (a nominal frequency), not --f0 auto")
    spec = build_spec(args)  # a bad limit is refused before anything is read or written
    from pathlib import Path

    from ..errors import InvalidParameterError

    if Path(args.output).is_dir():  # refused now, not after the figures and the table are written
        raise InvalidParameterError(f"output {args.output} is a directory")
    _check_output_parent(args.output, inputs=[args.input])
    check_table_output(args, "table")
    check_distinct_outputs(args, {"-o": args.output, "--table": args.table})
    if args.figures is not None:
        if Path(args.figures).exists() and not Path(args.figures).is_dir():
            raise _UsageError(f"shaketable report: --figures {args.figures} is a file, not a directory")
        from ..plotting import REPORT_FIGURES

        for name in REPORT_FIGURES:
            _check_output_parent(Path(args.figures) / f"{name}.png", inputs=[args.input])
    from ..progress import Progress

    channel, part = read_input(args)  # the report cuts the segment itself, and says so
    if part.warnings != channel.warnings:  # what checking the segment found (a clipped record allowed)
        from dataclasses import replace

        channel = replace(channel, warnings=part.warnings)
    # The whole reference channel: the report cuts it as it cuts the record.
    reference = (None if args.reference is None
                 else read_companion(args, args.reference, channel, "--reference", segment=False))
    made = write_lab_report(channel, args.output, table=args.table, f0=args.f0, refine=args.refine,
                            harmonics=args.harmonics, method=args.method, seed=args.seed, start=args.start,
                            end=args.end, reference=reference, test_id=args.test_id, operator=args.operator,
                            notes=args.notes, command=command_line(args), spec=spec, figures_dir=args.figures,
                            progress=Progress(5, quiet=args.quiet))
    print(f"report written to {made.path}")
    if args.table:
        print(f"harmonic table written to {args.table}")
    if made.verdict is not None:
        print("\n".join(verdict_lines(made.verdict)))
        return 0 if made.verdict.passed else EXIT_FAIL
    return 0
