"""Large recordings: a 1e7-sample HDF5 and TDMS channel read and estimated, time and peak memory.

Each measurement runs in a fresh child process (so its peak resident memory is its own):
read the channel with `shaketable.io.read_signal`, then `shaketable.estimate(f0=5, method="sa")`.
Targets: < 2 s and < 500 MB peak. Exit status 1 when a target is missed.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _report import Reporter

N, FS, F0 = 10_000_000, 10_000.0, 5.0

CHILD = r"""
import json, resource, sys, time
import shaketable
from shaketable.io import read_signal
shaketable.estimate([0.0] * 40, 1000.0, f0=5.0, harmonics=2)  # compile / load the kernel outside the timing
t0 = time.perf_counter()
ch = read_signal(sys.argv[1])
t1 = time.perf_counter()
est = shaketable.estimate(ch.values, ch.fs, f0=5.0, method="sa", seed=0)
t2 = time.perf_counter()
print(json.dumps({"read": t1 - t0, "estimate": t2 - t1,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "a1": float(est.amplitudes[0]), "n": ch.n_samples}))
"""


def main() -> int:
    t = np.arange(N) / FS
    a = (4.0 * np.sin(2 * np.pi * F0 * t) + 0.4 * np.sin(2 * np.pi * 3 * F0 * t + 0.5)
         + np.random.default_rng(0).normal(0, 0.02, N))
    report = Reporter("io")
    with tempfile.TemporaryDirectory() as tmp:
        import h5py
        from nptdms import ChannelObject, TdmsWriter

        h5 = Path(tmp) / "big.h5"
        with h5py.File(h5, "w") as f:
            d = f.create_dataset("accel", data=a)
            d.attrs["fs"] = FS
        tdms = Path(tmp) / "big.tdms"
        with TdmsWriter(tdms) as w:
            w.write_segment([ChannelObject("table", "accel", a, properties={"wf_increment": 1 / FS})])
        del a, t
        print(f"benchmark: {N:.0e}-sample channel at {FS:g} Hz, 6 harmonics, method sa, known f0")
        for path in (h5, tdms):
            out = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True, text=True, check=True)
            r = json.loads(out.stdout.strip().splitlines()[-1])
            total = r["read"] + r["estimate"]
            print(f"{path.suffix:6s} read {r['read']:.2f} s + estimate {r['estimate']:.2f} s = {total:.2f} s "
                  f"(target < 2 s), peak {r['peak_mb']:.0f} MB (target < 500 MB), A1 = {r['a1']:.6f}")
            kind = {".h5": "HDF5", ".tdms": "TDMS"}[path.suffix]
            report.add(f"{kind} 1e7 samples: read + estimate time", ours=total, unit="s", target="< 2 s",
                       holds=total < 2.0, note=f"read {r['read']:.2f} s + estimate {r['estimate']:.2f} s")
            report.add(f"{kind} 1e7 samples: peak memory", ours=r["peak_mb"], unit="MB", target="< 500 MB",
                       holds=r["peak_mb"] < 500, note=f"fresh child process, A1 = {r['a1']:.6f}")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
