"""Unknown fundamental: accuracy against the Cramer-Rao bound, and time against the anchors.

On the paper's six-harmonic signal (1 s at 1 kHz, f0 = 5.07 Hz, nominal 5 Hz):

* Monte Carlo, 200 records at 40 dB and at 20 dB SNR, for `refine=True` and `f0="auto"`:
  the standard deviation of the f0 error over its Cramer-Rao bound (target <= 1.2) and the
  largest error in bound standard deviations (target <= 5: no wrong peak picked);
* time of `estimate(f0="auto")` over a known-f0 `estimate(method="ls")` (target <= 20x);
* the relative f0 error of `f0="auto"` on the noiseless signal (target <= 1e-9);
* beside it, `scipy.optimize.dual_annealing` over f0 (seeded, +-10 % of nominal) with the
  same inner least squares (`shaketable.frequency.projected_residual`): its error and time.

Run with `make bench`.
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
from shaketable.frequency import projected_residual
from shaketable.signals import noise_rms_for_snr, paper_signal

FS, F0, NOMINAL = paper.TABLE2_FS, 5.07, 5.0


def crb_f0(t, f0, amplitudes, phases, noise_rms):
    """Cramer-Rao bound of f0 [Hz^2] for white Gaussian noise, weights and offset unknown."""
    x = shaketable.amplitude_phase_to_weights(amplitudes, phases)
    h = shaketable.regressor(t, f0, len(amplitudes), offset=True)
    orders = np.arange(1, len(amplitudes) + 1)
    jac = 2 * np.pi * t * ((h[:, 1:-1:2] * x[0::2] - h[:, 0:-1:2] * x[1::2]) @ orders)
    full = np.column_stack([h, jac])
    return noise_rms**2 * np.linalg.inv(full.T @ full)[-1, -1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--number", type=int, default=20)
    args = parser.parse_args(argv)

    t, clean = paper_signal(f0=F0)
    report = Reporter("f0")
    print(f"benchmark: paper signal, {t.size} samples at {FS:g} Hz, f0 = {F0} Hz, nominal {NOMINAL} Hz")
    for snr in (40.0, 20.0):
        sigma = noise_rms_for_snr(paper.TABLE2_AMPLITUDES, snr)
        bound = np.sqrt(crb_f0(t, F0, paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES, sigma))
        for mode, kw in (("refine", {"f0": NOMINAL, "refine": True}), ("auto", {"f0": "auto"})):
            errors = []
            for k in range(args.records):
                _, a = paper_signal(f0=F0, snr_db=snr, seed=10_000 + k)
                errors.append(shaketable.estimate(a, FS, method="ls", seed=k, **kw).f0 - F0)
            errors = np.array(errors)
            std, worst = errors.std(), np.abs(errors).max()
            print(f"{snr:.0f} dB {mode:6s} f0 error std / CRB std:    {std / bound:.3f}   (target <= 1.2; "
                  f"CRB std {bound:.3g} Hz, {args.records} records)")
            print(f"{snr:.0f} dB {mode:6s} worst |f0 error| / CRB std: {worst / bound:.2f}   (target <= 5)")
            for figure, ours, limit in (("f0 error std / CRB std", std, 1.2), ("worst |f0 error| / CRB std", worst, 5)):
                report.add(f"{figure}, {snr:.0f} dB, {mode}", ours=ours, anchor=bound,
                           anchor_name="Cramer-Rao bound std", unit="Hz", ratio=ours / bound,
                           target=f"<= {limit:g}", holds=ours / bound <= limit,
                           note=f"{args.records} records")

    _, a = paper_signal(f0=F0, snr_db=40.0, seed=1)
    shaketable.estimate(a, FS, f0="auto", seed=0)  # compile / load caches
    t_ls = median_time(lambda: shaketable.estimate(a, FS, f0=F0, method="ls"), args.repeat, args.number)
    t_auto = median_time(lambda: shaketable.estimate(a, FS, f0="auto", seed=0), args.repeat, args.number)
    t_refine = median_time(lambda: shaketable.estimate(a, FS, f0=NOMINAL, refine=True, seed=0), args.repeat,
                           args.number)
    _, noiseless = paper_signal(f0=F0)
    est = shaketable.estimate(noiseless, FS, f0="auto", seed=0)
    print(f"known-f0 ls estimate, median:        {t_ls * 1e3:.3f} ms")
    print(f"f0='auto' estimate (sa), median:     {t_auto * 1e3:.3f} ms")
    print(f"auto time / known-f0 ls time:        {t_auto / t_ls:.1f}x   (target <= 20x)")
    print(f"refine=True estimate (sa), median:   {t_refine * 1e3:.3f} ms   ({t_refine / t_ls:.1f}x)")
    print(f"noiseless auto relative f0 error:    {abs(est.f0 - F0) / F0:.1e}   (target <= 1e-9)")

    def objective(f):
        return projected_residual(noiseless, FS, float(f[0]))

    da_times, da_errs = [], []
    for seed in range(3):
        t0 = time.perf_counter()
        res = dual_annealing(objective, [(0.9 * NOMINAL, 1.1 * NOMINAL)], seed=seed)
        da_times.append(time.perf_counter() - t0)
        da_errs.append(abs(res.x[0] - F0) / F0)
    t_da = statistics.median(da_times)
    print(f"dual_annealing over f0, median time: {t_da * 1e3:.1f} ms   (same inner least squares)")
    print(f"dual_annealing relative f0 error:    {statistics.median(da_errs):.1e}")
    print(f"auto speed-up over dual_annealing:   {t_da / t_auto:.0f}x")
    report.add("f0='auto' estimate time / known-f0 ls time", ours=t_auto * 1e3, anchor=t_ls * 1e3,
               anchor_name="shaketable ls, known f0", unit="ms", ratio=t_auto / t_ls, target="<= 20x",
               holds=t_auto / t_ls <= 20, note=f"refine=True: {t_refine * 1e3:.3f} ms ({t_refine / t_ls:.1f}x)")
    f0_err = abs(est.f0 - F0) / F0
    report.add("f0='auto' noiseless relative f0 error", ours=f0_err, anchor=statistics.median(da_errs),
               anchor_name="scipy dual_annealing over f0", target="<= 1e-9", holds=f0_err <= 1e-9,
               note="anchor: same inner least squares, median of 3 seeds")
    report.add("f0='auto' speed-up over dual_annealing", ours=t_auto * 1e3, anchor=t_da * 1e3,
               anchor_name="scipy dual_annealing over f0", unit="ms", ratio=t_da / t_auto,
               note="informative, no target")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
