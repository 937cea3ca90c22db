"""Commands on files that estimate nothing: ``generate`` (a test signal) and ``channels`` (what a file holds)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .. import paper
from ..diagnostics import as_json
from ..errors import InvalidParameterError
from ..io import list_channels
from ..signals import harmonic_signal
from ._common import _print_json, print_warnings


def _cmd_generate(args: argparse.Namespace) -> int:
    """``shaketable generate``."""
    amplitudes = paper.TABLE2_AMPLITUDES if args.amplitudes is None else args.amplitudes
    if args.phases is None:
        phases = paper.TABLE2_PHASES if args.amplitudes is None else [0.0] * len(amplitudes)
    else:
        phases = args.phases
    if len(phases) != len(amplitudes):
        raise InvalidParameterError(f"{len(amplitudes)} amplitudes but {len(phases)} phases; give one phase per "
                                    "amplitude")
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
    noise = (f", SNR {args.snr:g} dB" if args.snr is not None
             else (f", noise RMS {args.noise_rms:g}" if args.noise_rms else ""))
    print(f"wrote {out}: {t.size} samples at {args.fs:g} Hz, f0 {args.f0:g} Hz, {len(amplitudes)} harmonics{noise}")
    return 0


def _cmd_channels(args: argparse.Namespace) -> int:
    """``shaketable channels``."""
    channels = list_channels(args.input, time_column=args.time_column, skip_rows=args.skip_rows)
    if args.json:
        _print_json({"file": args.input, "channels": list(channels), "warnings": as_json(channels.warnings)})
        print_warnings(channels.warnings)
        return 0
    print(f"{'channel':<30}  {'fs [Hz]':>10}  {'samples':>9}  unit")
    for ch in channels:
        fs = "-" if ch["fs"] is None else f"{ch['fs']:.6g}"
        print(f"{ch['name']:<30}  {fs:>10}  {ch['samples']:>9}  {ch['unit']}")
    print_warnings(channels.warnings)
    return 0
