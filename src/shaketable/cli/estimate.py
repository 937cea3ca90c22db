"""The ``estimate`` command: the harmonics of one channel, read whole or a chunk at a time."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from typing import TYPE_CHECKING

from .._numbers import with_uncertainty
from .._tables import harmonic_table, write_table
from ..errors import InvalidSignalError
from ..estimation import estimate, streamed_record
from ..harmonics import HarmonicEstimate
from ..io.stream import RecordStream
from ..progress import JobProgress
from ..records import clipped_outcome, clipping_from_counts
from ..units import label
from ._common import (
    EXIT_FAIL,
    _check_plot_path,
    _percent,
    _print_json,
    _UsageError,
    build_spec,
    check_distinct_outputs,
    check_table_output,
    print_warnings,
    read_companion,
    read_input,
    verdict_lines,
)

if TYPE_CHECKING:
    from ..verdict import Spec, Verdict


def _f0_line(est: HarmonicEstimate) -> str:
    """How f0 was had: given, refined from a nominal value, or found (with its uncertainty)."""
    if est.f0_source == "given":
        return f"{est.f0:.10g} Hz (given)"
    how = f"refined from nominal {est.f0_nominal:g} Hz" if est.f0_source == "refined" else "found"
    return f"{with_uncertainty(est.f0, est.f0_std)} Hz ({how})"


def _estimate_table(est: HarmonicEstimate, source: str) -> str:
    """The estimate as the table ``estimate`` prints: the record, f0, each harmonic, THD and the noise measures."""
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
                     f"down-weighted, {r['rejected']} rejected, scale {r['scale']:.4g}{unit}, {r['iterations']} "
                     "iterations")
    if u is not None:
        lines.append("uncertainties   standard (k = 1), GUM first order; see docs/conventions.md")
    if est.reference is not None:
        ref = est.reference
        gain = with_uncertainty(ref["gain"], ref.get("gain_u"))
        phase = with_uncertainty(math.degrees(ref["phase"]),
                                 None if "phase_u" not in ref else math.degrees(ref["phase_u"]))
        lines.append(f"reference       '{ref['channel']}': gain {gain}, phase {phase} deg "
                     "(the fundamental against the reference's)")
    return "\n".join(lines)


def _cmd_estimate(args: argparse.Namespace) -> int:
    """``shaketable estimate``."""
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
        write_table(harmonic_table(est), args.table)  # report.write_harmonic_table, without loading report
    return EXIT_FAIL if verdict is not None and not verdict.passed else 0


def _streamed_clipping(est: HarmonicEstimate, *, allow: bool) -> HarmonicEstimate:
    """The clipping rule of ``check_record`` on a record read a chunk at a time.

    Its extremes and the samples at each are counted chunk by chunk: refused unless ``allow``, then the CLIPPED
    warning.
    """
    s = est.streamed
    assert s is not None  # an estimate of a record read a chunk at a time
    if s["min"] == s["max"]:
        raise InvalidSignalError(f"the record is constant (every sample is {s['min']:g}): it holds no harmonics to "
                                 "estimate")
    notes = clipped_outcome(clipping_from_counts(est.n_samples, s["min"], s["max"], s["at_min"], s["at_max"]),
                            allow_clipped=allow)  # raises unless allowed
    return replace(est, warnings=est.warnings + notes) if notes else est


def _print_estimate(args: argparse.Namespace, est: HarmonicEstimate, spec: Spec | None,
                    where: str) -> Verdict | None:
    """The estimate as JSON or a table, with its verdict against ``spec`` and its warnings; returns the verdict."""
    verdict = None
    if spec is not None:
        from ..verdict import evaluate  # judged only when a limit is given (docs/architecture.md)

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


def _long_record(args: argparse.Namespace) -> RecordStream | None:
    """The input as a RecordStream when it is read a chunk at a time, else None.

    A chunk at a time: ``--stream``, ``--scheduler``, a long .npy/raw/HDF5/TDMS file. Else it is read whole as any
    file; a short raw binary file as a Channel is analysed from memory like the others, through its samples.
    """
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


def _estimate_long(args: argparse.Namespace, record: RecordStream, spec: Spec | None) -> int:
    """``estimate`` of a record read a chunk at a time."""
    bar = JobProgress(unit="chunks", quiet=args.quiet)

    def progress(done: int, total: int) -> None:
        if bar.total != total or done < bar.done:  # a new pass over the record starts the bar again
            bar.start(total)
        bar.advance(done - bar.done)

    record.close()
    est = estimate(args.input, fs=args.fs, channel=args.column, f0=args.f0, harmonics=args.harmonics,
                   method=args.method, seed=args.seed, offset=args.offset, refine=args.refine, detrend=args.detrend,
                   band=args.band, dtype=args.dtype, header_bytes=args.header_bytes, stream=True,
                   scheduler=args.scheduler, timeout=args.timeout, progress=progress)
    s = est.streamed
    assert s is not None  # stream=True
    est = _streamed_clipping(est, allow=args.allow_clipped)
    verdict = _print_estimate(args, est, spec, f"{est.file}, channel '{est.channel}' ({est.n_samples} samples read in "
                              f"{s['chunks']} chunks, {s['passes']} pass(es)"
                              + (f" on {s['scheduler']}" if s["scheduler"] else "") + ")")
    if args.table:
        write_table(harmonic_table(est), args.table)  # report.write_harmonic_table, without loading report
    return EXIT_FAIL if verdict is not None and not verdict.passed else 0
