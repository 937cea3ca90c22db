"""Batch throughput: 1,000 synthetic recordings (1 s at 1 kHz, CSV) with one and with two local workers,
and the same batch on a Dask LocalCluster (two worker processes), which must give the same table row for row.

Every run is end to end (`shaketable.batch`: listing, reading, f0 search, SA estimate, journal, Parquet),
pool start-up included; numba's kernels are compiled (cached) once before the timing.
Target: throughput with 2 workers >= 1.8x one worker. Exit status 1 when a target is missed.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _report import Reporter  # noqa: E402

N_FILES, FS, DURATION = 1000, 1000.0, 1.0


def write_recordings(folder: Path) -> None:
    from shaketable.signals import harmonic_signal

    for i in range(N_FILES):
        t, a = harmonic_signal([4.0, 0.4, 0.35, 0.2, 0.58, 0.33], [0.1 * (i % 30), 0.9, -2.1, 0.4, 2.6, -1.3],
                               f0=3.0 + 0.02 * i, fs=FS, duration=DURATION, snr_db=40, seed=i)
        np.savetxt(folder / f"r{i:04d}.csv", np.column_stack([t, a]), delimiter=",", header="time,accel",
                   comments="", fmt="%.17g")


SPIN = ("import time\nt = time.perf_counter()\nx = 0\nfor i in range(10_000_000):\n    x += i\n"
        "print(time.perf_counter() - t)")


def machine_scaling() -> float:
    """What this machine gives two processes: a pure-Python loop alone, then two at once (best of 3)."""
    import subprocess

    one, two = [], []
    for _ in range(3):
        one.append(float(subprocess.run([sys.executable, "-c", SPIN], capture_output=True, text=True).stdout))
        procs = [subprocess.Popen([sys.executable, "-c", SPIN], stdout=subprocess.PIPE, text=True) for _ in range(2)]
        two.append(max(float(p.communicate()[0]) for p in procs))
    return min(one) * 2 / min(two)


def main() -> int:
    from shaketable.batch import batch

    report = Reporter("batch")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        data = tmp / "data"
        data.mkdir()
        write_recordings(data)
        batch(sorted(data.iterdir())[:3], tmp / "warm.parquet", workers=1)  # compile the kernels (cached on disk)
        # Two alternating rounds, best of each: the machine's speed drifts between runs.
        times, tables = {1: [], 2: []}, {}
        for _ in range(3):
            for workers in (1, 2):
                out = tmp / f"w{workers}.parquet"
                out.unlink(missing_ok=True)
                t0 = time.perf_counter()
                r = batch(data, out, workers=workers)
                times[workers].append(time.perf_counter() - t0)
                tables[workers] = r.table
                print(f"{workers} worker(s): {N_FILES} files in {times[workers][-1]:.2f} s = "
                      f"{N_FILES / times[workers][-1]:.1f} files/s ({r.errors} errors)")
        times = {w: min(v) for w, v in times.items()}
        speedup = times[1] / times[2]
        ceiling = machine_scaling()
        print(f"throughput 2 workers / 1 worker = {speedup:.2f} (target >= 1.8; this machine has "
              f"{len(os.sched_getaffinity(0))} cores, and gives two independent CPU-bound processes {ceiling:.2f}x "
              "one process)")
        report.add("batch throughput, 2 workers / 1 worker (1,000 x 1 s CSV)", ours=N_FILES / times[2],
                   anchor=N_FILES / times[1], anchor_name="shaketable, 1 worker", unit="files/s", ratio=speedup,
                   target=">= 1.8", holds=speedup >= 1.8,
                   note=f"machine ceiling (2 independent processes) {ceiling:.2f}x")
        same_local = tables[1].equals(tables[2])
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            t0 = time.perf_counter()
            r = batch(data, tmp / "dask.parquet", scheduler=cluster.scheduler_address)
            t_dask = time.perf_counter() - t0
        same = r.table.equals(tables[2])
        print(f"Dask LocalCluster (2 workers): {t_dask:.2f} s = {N_FILES / t_dask:.1f} files/s; table identical to the "
              f"local one row for row: {same}; 1-worker and 2-worker tables identical: {same_local}")
        report.add("batch on Dask LocalCluster: same table as local, row for row", ours=N_FILES / t_dask,
                   anchor=N_FILES / times[2], anchor_name="local pool, 2 workers", unit="files/s",
                   target="identical table", holds=same and same_local,
                   note=f"identical to the local table: {same}; 1- and 2-worker tables identical: {same_local}")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
