"""Long runs: memory must stay flat.

- trackers (rls, sa) over 1e7 samples of the paper's signal at 40 dB, fed in blocks of 1e5;
- the canceller over 600 s of simulated time (5 Hz, 4 m/s^2, Table 3 plant), twice: it records every
  signal, so its memory grows with the simulated time; a second run must peak where the first did;
- batch over 10,000 small CSV files (0.5 s at 1 kHz) on two local workers.

For each, the resident memory (current and peak, of this process and, for the batch, of its
workers) is read after a warm-up and at the end. Flat means the end is within 10 % + 20 MB of
the start, after discounting what the run must keep (the canceller's recorded signals, the
batch's table). Run with `make soak` (minutes); rows go to the same report as `make bench`.
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _report import Reporter  # noqa: E402

MB = 1024 * 1024


def rss() -> tuple[float, float]:
    """(current, peak) resident memory of this process [MB]."""
    import psutil

    current = psutil.Process().memory_info().rss / MB
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return current, peak


def flat(start: float, end: float, kept_mb: float = 0.0) -> bool:
    return end - kept_mb <= 1.1 * start + 20.0


def soak_trackers(report: Reporter) -> None:
    from shaketable import tracker
    from shaketable.signals import paper_signal

    n, block = 10_000_000, 100_000
    _, a = paper_signal(duration=block / 1000.0, snr_db=40, seed=0)
    for method in ("rls", "sa"):
        options = {"seed": 0} if method == "sa" else {}
        tr = tracker(method, fs=1000.0, f0=5.0, harmonics=6, forgetting=0.999, **options)
        tr.update(a)
        start = rss()
        t0 = time.perf_counter()
        for _ in range(n // block - 1):
            est = tr.update(a)  # the same block again: whole periods, so the signal continues seamlessly
        seconds = time.perf_counter() - t0
        end = rss()
        err = float(np.max(np.abs(est.amplitudes - np.array([10, 8, 6, 4, 2, 1], float))))
        print(f"{method} tracker, 1e7 samples: {seconds:.1f} s, RSS {start[0]:.0f} -> {end[0]:.0f} MB (peak "
              f"{start[1]:.0f} -> {end[1]:.0f} MB), final max amplitude error {err:.2g}")
        report.add(f"soak: {method} tracker 1e7 samples, peak RSS start -> end", ours=end[1], anchor=start[1],
                   anchor_name="peak RSS after warm-up (MB)", unit="MB", ratio=end[1] / start[1],
                   target="flat (<= 1.1x + 20 MB)", holds=flat(start[1], end[1]) and err < 0.05,
                   note=f"{seconds:.1f} s; final max amplitude error {err:.2g}")


def soak_canceller(report: Reporter) -> None:
    """The canceller keeps every signal it simulates (the result holds them), so its memory grows with
    the simulated time by design; what must not grow is anything beyond that: a second 600 s run in the
    same process must peak where the first did."""
    from shaketable import Sine, cancel

    base = rss()
    peaks, seconds = [], []
    for _ in range(2):
        t0 = time.perf_counter()
        result = cancel(Sine(4.0, 5.0), 600.0, seed=0)
        seconds.append(time.perf_counter() - t0)
        kept = sum(v.nbytes for v in vars(result).values() if isinstance(v, np.ndarray)) / MB
        del result
        peaks.append(rss()[1])
    print(f"canceller, 600 s simulated (twice): {seconds[0]:.1f} s and {seconds[1]:.1f} s; peak RSS {base[1]:.0f} MB "
          f"before, {peaks[0]:.0f} MB after the first run, {peaks[1]:.0f} MB after the second (the result of one run "
          f"holds {kept:.0f} MB of signals)")
    report.add("soak: canceller 600 s simulated, peak RSS after run 1 -> run 2", ours=peaks[1], anchor=peaks[0],
               anchor_name="peak RSS after the first 600 s run (MB)", unit="MB", ratio=peaks[1] / peaks[0],
               target="flat (<= 1.1x + 20 MB)", holds=flat(peaks[0], peaks[1]),
               note=f"{seconds[0]:.1f} s per run; one result holds {kept:.0f} MB of recorded signals; "
                    f"peak before {base[1]:.0f} MB")


def soak_batch(report: Reporter) -> None:
    import psutil

    from shaketable.batch import batch
    from shaketable.signals import harmonic_signal

    n_files = 10_000
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "many"
        folder.mkdir()
        for i in range(n_files):
            t, a = harmonic_signal([4.0, 0.4, 0.3], [0.1, 0.9, -2.1], f0=5.0, fs=1000.0, duration=0.5, snr_db=40,
                                   seed=i)
            np.savetxt(folder / f"r{i:05d}.csv", np.column_stack([t, a]), delimiter=",", header="time,accel",
                       comments="", fmt="%.10g")
        samples = {}

        class Sampler:
            def start(self, total, already=0):
                self.done = 0

            def advance(self, k=1):
                self.done += k
                procs = [psutil.Process()] + psutil.Process().children(recursive=True)
                total = sum(p.memory_info().rss for p in procs if p.is_running()) / MB
                key = "start" if "start" not in samples and self.done >= 500 else "end"
                samples[key] = (total, rss()[0])

        t0 = time.perf_counter()
        r = batch(folder, Path(tmp) / "out.parquet", f0=5.0, method="ls", workers=2, progress=Sampler())
        seconds = time.perf_counter() - t0
    (tree0, self0), (tree1, self1) = samples["start"], samples["end"]
    table_mb = r.table.memory_usage(deep=True).sum() / MB
    ok = len(r.table) == n_files and r.table["file"].is_unique and r.errors == 0
    print(f"batch, {n_files} files on 2 workers: {seconds:.1f} s ({n_files / seconds:.0f} files/s), {r.errors} errors; "
          f"RSS of batch + workers {tree0:.0f} -> {tree1:.0f} MB, of the batch process {self0:.0f} -> {self1:.0f} MB "
          f"(its table {table_mb:.1f} MB)")
    report.add("soak: batch 10,000 files, RSS of batch + workers after 500 -> at the end", ours=tree1, anchor=tree0,
               anchor_name="RSS after 500 files (MB)", unit="MB", ratio=tree1 / tree0,
               target="flat (<= 1.1x + 20 MB beyond the table), every file once",
               holds=ok and flat(tree0, tree1, table_mb),
               note=f"{seconds:.0f} s; {len(r.table)} rows, {r.errors} errors; "
                    f"batch process {self0:.0f} -> {self1:.0f} MB")


def main() -> int:
    report = Reporter("soak")
    soak_trackers(report)
    soak_canceller(report)
    soak_batch(report)
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
