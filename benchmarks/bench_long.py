"""A 1e7-sample in-memory estimate (6 harmonics + offset, known f0) against one numpy ``x @ np.sin(w * t)`` over
the same record, in one process (issue 16's target: at most 0.5x). Both methods, their checks included."""

from __future__ import annotations

import math
import time

import numpy as np

import shaketable as st
from _report import Reporter


def main() -> int:
    n, fs = 10_000_000, 1000.0
    t = np.arange(n) / fs
    x = 4.0 * np.sin(2 * math.pi * 5.0 * t) + 0.3 * np.sin(2 * math.pi * 10.0 * t + 1.0)
    x += 0.01 * np.random.default_rng(0).normal(size=n)
    for method in ("ls", "sa", "sa", "sa", "sa", "sa"):  # compile and warm; sa past its interpreted start (the
        st.estimate(x[:2_000_000], fs, f0=5.0, method=method, seed=0)  # first 20,000 moves of a fresh process)
    report = Reporter("long")

    def best(fn, repeats=5):
        out = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            out = min(out, time.perf_counter() - t0)
        return out

    anchor = best(lambda: x @ np.sin(2 * math.pi * 5.0 * t))
    for method in ("ls", "sa"):
        ours = best(lambda: st.estimate(x, fs, f0=5.0, method=method, seed=0))
        ratio = ours / anchor
        print(f"estimate 1e7 samples, {method}: {ours * 1e3:.0f} ms; x @ np.sin(w t) {anchor * 1e3:.0f} ms; "
              f"ratio {ratio:.2f} (target <= 0.5)")
        report.add(f"estimate 1e7 samples ({method}) / one x @ np.sin(w t)", ours=ours * 1e3, anchor=anchor * 1e3,
                   anchor_name="numpy x @ np.sin(w * t)", unit="ms", ratio=ratio, target="<= 0.5x",
                   holds=ratio <= 0.5, note="block moments (one matrix product, both cores); the checks included")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
