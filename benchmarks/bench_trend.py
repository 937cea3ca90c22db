"""THD over time on a 24-hour record (issue 16): 8.64e7 samples at 1 kHz, 1 s windows, hop 1 s, THD ramping
from 5 % to 10 % and f0 drifting 0.1 %. The record is written to a .npy file a chunk at a time, then
``shaketable trend`` runs on it in a fresh process; its time, its peak RSS and the worst per-window THD error
are the figures (targets: <= 60 s, <= 300 MB, <= 0.01 percentage points noiseless).

``BENCH_TREND_HOURS`` shortens the record (default 24).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from _report import Reporter

FS = 1000.0
F0 = 5.0
DRIFT = 1e-3
SHARES = np.array([0.6, 0.5, 0.4, 0.3, 0.2]) / np.linalg.norm([0.6, 0.5, 0.4, 0.3, 0.2])


def _truth(t, total):
    """f(t) = F0 (1 + DRIFT t / T), theta = 2 pi integral of f, THD 5 % -> 10 %."""
    theta = 2.0 * math.pi * F0 * (t + 0.5 * DRIFT * t * t / total)
    return theta, 0.05 + 0.05 * t / total


def _write(path, n, total):
    header_array = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n,))
    del header_array  # the header written; the samples go in chunk by chunk below
    offset = os.path.getsize(path) - n * 8
    chunk = 1 << 22
    with open(path, "r+b") as f:
        f.seek(offset)
        for a in range(0, n, chunk):
            t = np.arange(a, min(n, a + chunk)) / FS
            theta, thd = _truth(t, total)
            x = 4.0 * np.sin(theta)
            for k, share in enumerate(SHARES):
                x += 4.0 * thd * share * np.sin((k + 2) * theta + 0.3 * k)
            f.write(x.tobytes())


def main() -> int:
    hours = float(os.environ.get("BENCH_TREND_HOURS", "24"))
    n = int(hours * 3600 * FS)
    total = (n - 1) / FS
    report = Reporter("trend")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "day.npy")
        out = os.path.join(folder, "trend.parquet")
        _write(path, n, total)
        small = os.path.join(folder, "small.npy")
        np.save(small, 4.0 * np.sin(2 * math.pi * F0 * np.arange(20_000) / FS))

        def command(record):
            return ("import resource, sys, time\n"
                    "from shaketable.cli import main\n"
                    "t0 = time.perf_counter()\n"
                    f"rc = main(['trend', {record!r}, '--fs', '1000', '--f0', '5', '-o', {out!r}, '--quiet'])\n"
                    "print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, rc)\n")

        # Once on a small record to compile the kernels into the cache, then the measured run (fresh processes).
        subprocess.run([sys.executable, "-c", command(small)], check=True, capture_output=True)
        code = command(path)
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        inner, rss_kb, rc = done.stdout.strip().splitlines()[-1].split()
        import pandas as pd

        frame = pd.read_parquet(out)
    centre = (frame["start"].to_numpy() + frame["end"].to_numpy()) / 2
    _, thd = _truth(centre, total)
    error = float(np.max(np.abs(frame["thd"].to_numpy() - thd))) * 100
    rss = int(rss_kb) / 1024
    print(f"trend over {hours:g} h at 1 kHz ({n} samples, {len(frame)} windows): {wall:.1f} s wall "
          f"({float(inner):.1f} s in main), peak RSS {rss:.0f} MB, worst THD error {error:.2g} percentage points")
    scale = 24.0 / hours
    report.add("trend, 24 h at 1 kHz, 1 s windows: time", ours=wall * scale, unit="s", target="<= 60 s",
               holds=wall * scale <= 60, note=f"measured on {hours:g} h, scaled to 24 h" if scale != 1 else "")
    report.add("trend, 24 h at 1 kHz: peak RSS", ours=rss, unit="MB", target="<= 300 MB", holds=rss <= 300)
    report.add("trend, noiseless: worst per-window THD error", ours=error, unit="pp", target="<= 0.01",
               holds=error <= 0.01)
    # Both cores: the same two hours in memory, one run of windows against two.
    from shaketable.trends import trend

    t = np.arange(int(2 * 3600 * FS)) / FS
    theta, thd = _truth(t, t[-1])
    x = 4.0 * np.sin(theta) + 4.0 * thd * 0.5 * np.sin(2 * theta)
    trend(x[:20_000], FS, f0=F0)
    times = {}
    for workers in (1, 2):
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            trend(x, FS, f0=F0, workers=workers)
            best = min(best, time.perf_counter() - t0)
        times[workers] = best
    speedup = times[1] / times[2]
    print(f"2 h in memory: 1 run {times[1]:.2f} s, 2 runs {times[2]:.2f} s: {speedup:.2f}x on {os.cpu_count()} CPUs")
    report.add("trend, 2 runs of windows against 1 (2 cores)", ours=times[2], anchor=times[1],
               anchor_name="one run", unit="s", ratio=speedup, target=">= 1.7x", holds=speedup >= 1.7,
               note="threads of the compiled kernel, not processes")
    return report.finish() or int(rc)


if __name__ == "__main__":
    raise SystemExit(main())
