"""SA against its anchors on the paper's signal (1 s at 1 kHz, 6 harmonics), in one process.

Prints, each on its own line:
* SA's max |weights - LS weights| (target <= 1e-9);
* the median wall time of `shaketable.estimate(method="sa")`, everything included
  (validation, regressor, Gram matrix, annealing, conversion), and of
  `numpy.linalg.lstsq` on the same prebuilt regressor, and their ratio (target <= 5);
* `scipy.optimize.dual_annealing` on the same objective (seeded): its error, its time,
  and SA's speed-up over it (target >= 1000).

Run with `make bench`. Times are medians over repeated runs; the first (compiling)
call is excluded.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.optimize import dual_annealing

import shaketable
from _report import Reporter
from _timing import median_time
from shaketable import paper
from shaketable.signals import paper_signal


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--number", type=int, default=200)
    parser.add_argument("--da-repeat", type=int, default=3, help="dual_annealing runs (each ~1 s)")
    args = parser.parse_args(argv)

    fs, f0 = paper.TABLE2_FS, paper.TABLE2_F0
    t, a = paper_signal()
    h = shaketable.regressor(t, f0, 6, offset=True)  # the same problem: 12 weights + offset
    x_ls = np.linalg.lstsq(h, a, rcond=None)[0]

    est = shaketable.estimate(a, fs, f0=f0, method="sa", seed=0)  # compiles (or loads the cache)
    x_sa = np.append(est.weights, est.offset)
    sa_err = float(np.abs(x_sa - x_ls).max())
    worst = max(
        float(np.abs(np.append(e.weights, e.offset) - x_ls).max())
        for e in (shaketable.estimate(a, fs, f0=f0, method="sa", seed=s) for s in range(100))
    )

    t_lstsq = median_time(lambda: np.linalg.lstsq(h, a, rcond=None), args.repeat, args.number)
    t_sa = median_time(lambda: shaketable.estimate(a, fs, f0=f0, method="sa", seed=0), args.repeat, args.number)

    def objective(x):  # eq. (11) on the same regressor
        e = a - h @ x
        return float(e @ e)

    bounds = [(-20.0, 20.0)] * h.shape[1]
    da_times, da_errs = [], []
    for seed in range(args.da_repeat):
        t0 = time.perf_counter()
        res = dual_annealing(objective, bounds, seed=seed)
        da_times.append(time.perf_counter() - t0)
        da_errs.append(float(np.abs(res.x - x_ls).max()))
    t_da = statistics.median(da_times)

    print("benchmark: paper signal, 1000 samples at 1 kHz, 6 harmonics + offset (13 unknowns)")
    print(f"sa max |weights - ls weights|:      {sa_err:.2e}   (target <= 1e-9)")
    print(f"sa worst over seeds 0..99:           {worst:.2e}")
    print(f"lstsq on prebuilt regressor, median: {t_lstsq * 1e3:.4f} ms")
    print(f"sa estimate() end to end, median:    {t_sa * 1e3:.4f} ms")
    print(f"sa time / lstsq time:                {t_sa / t_lstsq:.2f}x   (target <= 5x)")
    print(f"dual_annealing max |x - ls|:         {statistics.median(da_errs):.2e}   (median of {args.da_repeat} seeds)")
    print(f"dual_annealing median time:          {t_da * 1e3:.1f} ms")
    print(f"sa speed-up over dual_annealing:     {t_da / t_sa:.0f}x   (target >= 1000x)")
    report = Reporter("sa")
    report.add("SA weights: max |SA - LS|", ours=sa_err, anchor_name="numpy lstsq weights (the reference)",
               target="<= 1e-9", holds=sa_err <= 1e-9, note=f"worst over seeds 0..99: {worst:.2e}")
    report.add("SA estimate() time / lstsq time", ours=t_sa * 1e3, anchor=t_lstsq * 1e3,
               anchor_name="numpy lstsq, prebuilt regressor", unit="ms", ratio=t_sa / t_lstsq, target="<= 5x",
               holds=t_sa / t_lstsq <= 5.0, note="SA end to end against lstsq alone")
    report.add("SA speed-up over dual_annealing", ours=t_sa * 1e3, anchor=t_da * 1e3,
               anchor_name="scipy dual_annealing", unit="ms", ratio=t_da / t_sa, target=">= 1000x",
               holds=t_da / t_sa >= 1000.0,
               note=f"dual_annealing max |x - ls| {statistics.median(da_errs):.2e} (median of {args.da_repeat} seeds)")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
