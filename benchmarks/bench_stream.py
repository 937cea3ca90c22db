"""A record larger than memory's budget: a 1e8-sample float64 HDF5 dataset (800 MB), estimated a chunk at a time
with known f0 and with --refine, each in a fresh process (its peak RSS: target <= 250 MB), against h5py reading
the whole dataset in a fresh process (target: estimate <= 2x the read), and the numbers against the in-memory
estimate of the same samples (target: 1e-9 of A1). Issue 16."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _report import Reporter

N, FS, F0 = 100_000_000, 1000.0, 5.0003
AMPLITUDES = [3.9830, 0.4162, 0.3510, 0.1971, 0.5824, 0.3306]
PHASES = [-0.12, 0.9, -2.1, 0.4, 2.6, -1.3]

# Each child prints one JSON line: its timed call's seconds, its peak RSS [MB] and what it found.
_CHILD = r"""
import json, resource, sys, time
path, what = sys.argv[1], sys.argv[2]
if what == "h5py":
    import h5py
    t0 = time.perf_counter()
    with h5py.File(path, "r") as f:
        x = f["acc"][...]
    seconds, out = time.perf_counter() - t0, {"sum": float(x[:10].sum())}
else:
    import shaketable as st
    refine = what == "refine"
    st.estimate(path, f0=5.0, refine=refine, method="ls", seed=0, channel="acc", stream=True)  # warm: compile, cache
    t0 = time.perf_counter()
    e = st.estimate(path, f0=5.0 if refine else 5.0003, refine=refine, method="ls", seed=0, channel="acc",
                    stream=True)
    seconds = time.perf_counter() - t0
    out = {"f0": e.f0, "weights": e.weights.tolist(), "offset": e.offset, "streamed": e.streamed}
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"seconds": seconds, "rss_mb": rss, **out}))
"""


def _child(path: Path, what: str) -> dict:
    done = subprocess.run([sys.executable, "-c", _CHILD, str(path), what], capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _write(path: Path) -> None:
    import h5py

    step = 1 << 22
    rng = np.random.default_rng(0)
    with h5py.File(path, "w") as f:
        d = f.create_dataset("acc", shape=(N,), dtype="f8", chunks=(1 << 20,))
        d.attrs["fs"] = FS
        for a in range(0, N, step):
            t = np.arange(a, min(a + step, N)) / FS
            x = 0.05 + sum(A * np.sin(2 * math.pi * F0 * (k + 1) * t + p)
                           for k, (A, p) in enumerate(zip(AMPLITUDES, PHASES)))
            d[a:a + t.size] = x + 0.02 * rng.normal(size=t.size)


def main() -> int:
    import h5py

    import shaketable as st

    report = Reporter("stream")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "long.h5"
        _write(path)
        # Alternating runs, so a busy spell of the machine falls on both; the best of each.
        runs = {"h5py": [], "known": [], "refine": []}
        for _ in range(3):
            for what in runs:
                runs[what].append(_child(path, what))
        best = {what: min(rows, key=lambda r: r["seconds"]) for what, rows in runs.items()}
        read = best["h5py"]
        with h5py.File(path, "r") as f:  # after the children: Linux counts a parent's pages in a child's peak RSS
            x = f["acc"][...]
        for what in ("known", "refine"):
            ours = best[what]
            ratio = ours["seconds"] / read["seconds"]
            refine = what == "refine"
            mem = st.estimate(x, FS, f0=5.0 if refine else F0, refine=refine, method="ls", seed=0)
            za = mem.amplitudes * np.exp(1j * mem.phases)
            w = np.asarray(ours["weights"])
            zb = np.hypot(w[0::2], w[1::2]) * np.exp(1j * np.arctan2(w[1::2], w[0::2]))
            error = float(np.abs(za - zb).max() / mem.amplitudes[0])
            label = "known f0" if not refine else "--refine"
            print(f"1e8-sample HDF5, {label}: {ours['seconds']:.2f} s, peak RSS {ours['rss_mb']:.0f} MB; h5py read "
                  f"{read['seconds']:.2f} s (RSS {read['rss_mb']:.0f} MB); ratio {ratio:.2f} (target <= 2); "
                  f"against in memory {error:.1e} of A1 (f0 {ours['f0']:.9f} vs {mem.f0:.9f}); {ours['streamed']}")
            report.add(f"1e8-sample HDF5 estimate, {label} / h5py reading the dataset", ours=ours["seconds"],
                       anchor=read["seconds"], anchor_name="h5py File[...][...]", unit="s", ratio=ratio,
                       target="<= 2x", holds=ratio <= 2.0, note="fresh processes, the file in the page cache")
            report.add(f"1e8-sample HDF5 estimate, {label}: peak RSS", ours=ours["rss_mb"], unit="MB",
                       target="<= 250 MB", holds=ours["rss_mb"] <= 250.0, note="the interpreter with numba included")
            report.add(f"1e8-sample HDF5 estimate, {label}: against in memory", ours=error, unit="of A1",
                       target="<= 1e-9", holds=error <= 1e-9 and abs(ours["f0"] - mem.f0) <= 1e-9 * mem.f0)
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
