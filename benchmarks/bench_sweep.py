"""Swept-sine analysis speed: a 10-minute log sweep (2-50 Hz, 0.464 octave/min) at 2 kHz with 6 harmonics,
analysed from its law (the start time found from the record) at the default 50 points, against one numpy
``np.sin`` over the same record (target: under 10x), both in this process (best of 5).
"""

from __future__ import annotations

import math
import time

import numpy as np

from _report import Reporter
from shaketable import sweep
from shaketable.sweeps import sweep_duration, sweep_phase

FS, F1, F2 = 2000.0, 2.0, 50.0
RATE = math.log2(F2 / F1) / 10.0  # octaves/min: ten minutes


def main() -> int:
    pre = 2.0
    n = int((pre + sweep_duration(F1, F2, RATE, "log") + 1.0) * FS)
    t = np.arange(n) / FS
    theta, _ = sweep_phase(t, f_start=F1, f_end=F2, rate=RATE, law="log", start_time=pre)
    x = sum(a * np.sin((k + 1) * theta + 0.3 * k) for k, a in enumerate([4.0, 0.4, 0.35, 0.2, 0.58, 0.33]))
    x = x + 0.01 * np.random.default_rng(0).normal(size=n)
    sweep(x[: 200_000], FS, f_start=F1, f_end=F2, rate=RATE)  # warm the imports
    ours, anchor = [], []
    for _ in range(5):
        t0 = time.perf_counter()
        np.sin(2.0 * math.pi * 5.0 * t)
        anchor.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        result = sweep(x, FS, f_start=F1, f_end=F2, rate=RATE)
        ours.append(time.perf_counter() - t0)
    best, sine = min(ours), min(anchor)
    print(f"10-minute sweep at 2 kHz ({n} samples), 6 harmonics, {len(result.points)} points: {best * 1e3:.0f} ms; "
          f"np.sin over the record {sine * 1e3:.1f} ms; ratio {best / sine:.1f} (target < 10); start found at "
          f"{result.start_time:.9f} s (true {pre:g})")
    report = Reporter("sweep")
    report.add("sweep, 10 min at 2 kHz, 6 harmonics / one np.sin", ours=best * 1e3, anchor=sine * 1e3,
               anchor_name="numpy np.sin over the record", unit="ms", ratio=best / sine, target="< 10x",
               holds=best / sine < 10, note=f"{len(result.points)} points, start time found")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
