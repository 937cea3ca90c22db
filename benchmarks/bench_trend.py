"""THD over time on a 24-hour record (issue 16): 8.64e7 samples at 1 kHz, 1 s windows, hop 1 s, THD ramping
from 5 % to 10 % and f0 drifting 0.1 %. The record is written to a .npy file a chunk at a time, then
``shaketable trend`` runs on it in a fresh process, in one process and on its default pool (one process a
CPU); the time, the peak memory (one process's RSS; the pool's: every process's proportional set size,
summed) and the worst per-window THD error are the figures (targets: <= 60 s, <= 300 MB, <= 0.01 percentage
points noiseless). Then the pool of 2 processes against 1 process on the same file, in a warm process,
alternating rounds (target >= 1.7x), and the pool's windows against one process's (f0 within 1e-12).

``BENCH_TREND_HOURS`` shortens the record (default 24); ``BENCH_TREND_ROUNDS`` sets the rounds (default 3).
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
ROUNDS = int(os.environ.get("BENCH_TREND_ROUNDS", "3"))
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


def _fresh_run(record, out, workers):
    """``shaketable trend`` on ``record`` in a fresh process: (wall s, s in main, its peak RSS MB, the peak of the
    whole process tree's proportional set size MB, sampled every 0.2 s: the pool's workers and fork server too)."""
    import threading

    import psutil

    extra = [] if workers is None else ["--workers", str(workers)]
    code = ("import resource, sys, time\n"
            "from shaketable.cli import main\n"
            "t0 = time.perf_counter()\n"
            f"rc = main(['trend', {record!r}, '--fs', '1000', '--f0', '5', '-o', {out!r}, '--quiet'] + {extra!r})\n"
            "print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, rc)\n")
    peak = [0.0]
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def sample():
        root = psutil.Process(proc.pid)
        while proc.poll() is None:
            total = 0
            try:
                for p in [root] + root.children(recursive=True):
                    try:
                        total += p.memory_full_info().pss
                    except psutil.Error:
                        pass
            except psutil.Error:
                break
            peak[0] = max(peak[0], total / 2 ** 20)
            time.sleep(0.2)

    watcher = threading.Thread(target=sample, daemon=True)
    watcher.start()
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - t0
    watcher.join()
    if proc.returncode != 0:
        raise RuntimeError(f"shaketable trend failed ({proc.returncode}): {stderr.strip()[-500:]}")
    inner, rss_kb, rc = stdout.strip().splitlines()[-1].split()
    return wall, float(inner), int(rss_kb) / 1024, peak[0]


def main() -> int:
    hours = float(os.environ.get("BENCH_TREND_HOURS", "24"))
    n = int(hours * 3600 * FS)
    total = (n - 1) / FS
    scale = 24.0 / hours
    scaled = f"measured on {hours:g} h, scaled to 24 h" if scale != 1 else ""
    report = Reporter("trend")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "day.npy")
        out = os.path.join(folder, "trend.parquet")
        _write(path, n, total)
        small = os.path.join(folder, "small.npy")
        np.save(small, 4.0 * np.sin(2 * math.pi * F0 * np.arange(20_000) / FS))
        _fresh_run(small, out, 1)  # compile the kernels into the cache
        # The command in a fresh process: by default (this process alone), then on a pool of two processes.
        # pandas is imported here only after both: its libraries in the page cache would raise the child's RSS
        # (the kernel maps cached neighbours of a page on a fault), by 40 MB measured.
        fresh = {}
        for workers in (None, 2):
            fresh[workers] = _fresh_run(path, out, workers)
            wall, inner, rss, pss = fresh[workers]
            print(f"shaketable trend over {hours:g} h at 1 kHz ({n} samples), --workers {workers or 'default (1)'}:"
                  f" {wall:.1f} s wall ({inner:.1f} s in main), peak RSS {rss:.0f} MB, the process tree's peak PSS "
                  f"{pss:.0f} MB", flush=True)
        import pandas as pd

        frame = pd.read_parquet(out)
        centre = (frame["start"].to_numpy() + frame["end"].to_numpy()) / 2
        _, thd = _truth(centre, total)
        error = float(np.max(np.abs(frame["thd"].to_numpy() - thd))) * 100
        print(f"worst per-window THD error {error:.2g} percentage points")
        wall, _, rss, pss = fresh[None]
        report.add("trend, 24 h at 1 kHz, 1 s windows: time (default: one process)", ours=wall * scale, unit="s",
                   target="<= 60 s", holds=wall * scale <= 60,
                   note=f"fresh process; --workers 2: {fresh[2][0] * scale:.1f} s" + (f"; {scaled}" if scaled else ""))
        report.add("trend, 24 h at 1 kHz: peak memory (default: one process, RSS)", ours=rss, unit="MB",
                   target="<= 300 MB", holds=rss <= 300)
        report.add("trend, 24 h at 1 kHz: peak memory, --workers 2 (all processes, PSS)", ours=fresh[2][3], unit="MB",
                   target="informative",
                   note=f"this process's RSS {fresh[2][2]:.0f} MB; the workers and the fork server load numpy and "
                        "numba each")
        report.add("trend, noiseless: worst per-window THD error", ours=error, unit="pp", target="<= 0.01",
                   holds=error <= 0.01)
        # The pool against one process, in this (warm) process: alternating rounds, the best of each, as the
        # 2-core machine's speed drifts from run to run. Every pool run starts its workers; the fork server they
        # are forked from starts in the first round only (it lives as long as this process, as in a notebook).
        from shaketable.trends import trend

        trend(small, FS, f0=F0)
        times, results = {1: [], 2: []}, {}
        for _ in range(ROUNDS):
            for workers in (1, 2):
                t0 = time.perf_counter()
                results[workers] = trend(path, FS, f0=F0, workers=workers)
                times[workers].append(time.perf_counter() - t0)
                print(f"  {workers} process(es): {times[workers][-1]:.2f} s", flush=True)
    speedup = min(times[1]) / min(times[2])
    ratios = [a / b for a, b in zip(times[1], times[2])]
    from bench_batch import machine_scaling

    ceiling = machine_scaling()
    print(f"{hours:g} h from the .npy: 1 process {min(times[1]):.2f} s, a pool of 2 {min(times[2]):.2f} s (best of "
          f"{ROUNDS}): {speedup:.2f}x (round by round {', '.join(f'{r:.2f}' for r in ratios)}); two independent "
          f"CPU-bound processes get {ceiling:.2f}x one on this machine")
    report.add("trend, 24 h: a pool of 2 processes against 1 process", ours=min(times[2]) * scale,
               anchor=min(times[1]) * scale, anchor_name="one process", unit="s", ratio=speedup, target=">= 1.7x",
               holds=speedup >= 1.7,
               note=f"best of {ROUNDS} each, the pool's start in each (its fork server's in the first only); "
                    f"rounds {', '.join(f'{r:.2f}' for r in ratios)}; "
                    f"machine ceiling (2 independent processes) {ceiling:.2f}x" + (f"; {scaled}" if scaled else ""))
    one, two = results[1], results[2]
    same = np.array_equal(one.start, two.start)
    f0_error = float(np.max(np.abs(two.f0 - one.f0) / one.f0))
    thd_error = float(np.max(np.abs(two.thd - one.thd) / one.thd))
    print(f"the pool's windows against one process's: the same {len(one)} windows: {same}; f0 within {f0_error:.2g} "
          f"relative, THD within {thd_error:.2g}")
    report.add("trend, 24 h: the pool's windows against one process's (f0, relative)", ours=f0_error,
               target="<= 1e-12", holds=same and f0_error <= 1e-12,
               note=f"the same windows: {same}; THD within {thd_error:.2g} relative")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
