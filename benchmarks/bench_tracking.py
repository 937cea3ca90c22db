"""Online trackers against padasip's FilterRLS, in one process, on the paper's signal at 1 kHz.

Prints, each on its own line:
* per-sample update cost of our `sa` and `rls` over padasip's `FilterRLS` on the same
  12-weight problem (target <= 0.2 each), and against a 1 kHz control period;
* convergence time (TVE within 1 % for the rest of the record) of `sa`, `rls`, padasip's
  RLS (same criterion) and least squares over the growing record, noiseless and at
  40 dB SNR (targets for sa and rls: <= 0.05 s and <= 0.15 s);
* re-convergence after a +50 % step in the 5th harmonic at t = 1 s (target <= 0.2 s);
* a soak of 1e7 samples at forgetting 0.999 for `rls` and `sa`: finite, TVE within 1 % at the end.

`--quick` skips the soak. Exit status 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import padasip

import shaketable
from _report import Reporter
from shaketable import paper
from shaketable.harmonics import amplitude_phase_to_weights, synthesize
from shaketable.signals import noise_rms_for_snr, paper_signal
from shaketable.tracking import convergence_time, total_vector_error, track, tracker

FS, F0 = paper.TABLE2_FS, paper.TABLE2_F0
TRUTH = amplitude_phase_to_weights(paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES)


def padasip_track(a, h, prior=10.0, forgetting=0.999):
    """padasip's FilterRLS sample by sample: weights after each update, and its time per sample."""
    f = padasip.filters.FilterRLS(h.shape[1], mu=forgetting, eps=1.0 / prior, w="zeros")
    out = np.empty_like(h)
    t0 = time.perf_counter()
    for k in range(a.size):
        f.adapt(a[k], h[k])
        out[k] = f.w
    return out, (time.perf_counter() - t0) / a.size


def growing_ls(a, h, start=12):
    """Least squares over the growing record (the limit of any tracker)."""
    out = np.zeros_like(h)
    for k in range(start, a.size):
        out[k] = np.linalg.lstsq(h[: k + 1], a[: k + 1], rcond=None)[0]
    return out


def cost_us(method, a, repeat=5, **options):
    times = []
    for _ in range(repeat):
        tr = tracker(method, fs=FS, f0=F0, offset=False, **options)
        tr.update(a[:10])
        t0 = time.perf_counter()
        tr.update(a)
        times.append((time.perf_counter() - t0) / a.size * 1e6)
    return statistics.median(times)


def soak(method, n=10_000_000, chunk=500_000, **options):
    tr = tracker(method, fs=FS, f0=F0, offset=False, forgetting=0.999, **options)
    sigma = noise_rms_for_snr(paper.TABLE2_AMPLITUDES, 40.0)
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    for start in range(0, n, chunk):
        t = (start + np.arange(chunk)) / FS
        tr.update(synthesize(t, TRUTH, F0) + rng.normal(0.0, sigma, chunk))
    elapsed = time.perf_counter() - t0
    w = tr.weights
    return bool(np.isfinite(w).all()), float(total_vector_error(w, TRUTH)[0]), elapsed / n * 1e6, tr


def seconds(value) -> str:
    return "never" if value is None else f"{value:.3f} s"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 1e7-sample soak")
    args = parser.parse_args(argv)
    report = Reporter("tracking")

    t, clean = paper_signal(duration=2.0)
    h = shaketable.regressor(t, F0, 6)
    _, pad_time = padasip_track(clean, h)
    sa_us, rls_us = cost_us("sa", clean, seed=0), cost_us("rls", clean)
    print("benchmark: paper signal at 1 kHz, 6 harmonics, 12 weights (no offset)")
    print(f"padasip FilterRLS per sample:        {pad_time * 1e6:.2f} us")
    print(f"sa tracker per sample:               {sa_us:.2f} us = "
          f"{sa_us / (pad_time * 1e6):.3f}x padasip  (target <= 0.2x)")
    print(f"rls tracker per sample:              {rls_us:.2f} us = "
          f"{rls_us / (pad_time * 1e6):.3f}x padasip  (target <= 0.2x)")
    print(f"share of a 1 kHz control period:     sa {sa_us / 1000:.2%}, rls {rls_us / 1000:.2%}")
    for name, us in (("sa", sa_us), ("rls", rls_us)):
        report.add(f"{name} tracker cost per sample / padasip", ours=us, anchor=pad_time * 1e6,
                   anchor_name="padasip FilterRLS", unit="us", ratio=us / (pad_time * 1e6), target="<= 0.2x",
                   holds=us <= 0.2 * pad_time * 1e6, note=f"{us / 1000:.2%} of a 1 kHz control period")

    for label, snr, target in (("noiseless", None, 0.05), ("40 dB", 40.0, 0.15)):
        seeds = range(5) if snr else range(1)
        results = {"sa": [], "rls": [], "sa (coordinate moves)": [], "padasip rls": [], "padasip rls, best prior": [],
                   "growing-window ls": []}
        for seed in seeds:
            _, a = paper_signal(duration=2.0, snr_db=snr, seed=100 + seed) if snr else (t, clean)
            results["sa"].append(
                track(a, FS, f0=F0, method="sa", offset=False, reference=TRUTH, seed=seed).convergence_time)
            results["rls"].append(track(a, FS, f0=F0, method="rls", offset=False, reference=TRUTH).convergence_time)
            results["sa (coordinate moves)"].append(
                track(a, FS, f0=F0, method="sa", offset=False, reference=TRUTH, seed=seed, proposal="coordinate",
                      moves=24).convergence_time)
            results["padasip rls"].append(convergence_time(t, padasip_track(a, h)[0], TRUTH))
            results["padasip rls, best prior"].append(convergence_time(t, padasip_track(a, h, prior=1e6)[0], TRUTH))
            results["growing-window ls"].append(convergence_time(t, growing_ls(a[:400], h[:400]), TRUTH))
        worst = {name: None if None in values else max(values) for name, values in results.items()}
        for name, values in results.items():
            goal = f"(target <= {target} s)" if name in ("sa", "rls") else ""
            print(f"convergence {label:9s} {name:24s} {seconds(worst[name]):>9}  worst of {len(values)} {goal}")
        anchor = worst["padasip rls, best prior"]
        others = "; ".join(f"{name} {seconds(worst[name])}" for name in
                           ("padasip rls", "sa (coordinate moves)", "growing-window ls"))
        for name in ("sa", "rls"):
            ours = worst[name]
            report.add(f"{name} tracker convergence (TVE < 1 %), {label}", ours=ours, anchor=anchor,
                       anchor_name="padasip FilterRLS, prior 1e6", unit="s",
                       ratio=None if ours is None or not anchor else ours / anchor, target=f"<= {target} s",
                       holds=ours is not None and ours <= target,
                       note=f"worst of {len(seeds)}; {others}")

    amps = np.array(paper.TABLE2_AMPLITUDES)
    stepped = amps.copy()
    stepped[4] *= 1.5
    w2 = amplitude_phase_to_weights(stepped, paper.TABLE2_PHASES)
    a = np.where(t < 1.0, synthesize(t, TRUTH, F0), synthesize(t, w2, F0))
    ref = np.where((t < 1.0)[:, None], TRUTH, w2)
    for method in ("sa", "rls"):
        extra = {"seed": 0} if method == "sa" else {}
        delay = track(a, FS, f0=F0, method=method, offset=False, reference=ref, forgetting=0.98,
                      **extra).convergence_after(1.0)
        print(f"step +50 % in A5 at 1 s, {method:3s}:       re-converged after "
              f"{seconds(delay)}  (forgetting 0.98; target <= 0.2 s)")
        report.add(f"{method} tracker re-convergence after a +50 % step in A5", ours=delay, unit="s",
                   target="<= 0.2 s", holds=delay is not None and delay <= 0.2, note="forgetting 0.98")

    if not args.quick:
        for method, extra in (("rls", {}), ("sa", {"seed": 0})):
            finite, tve, us, tr = soak(method, **extra)
            note = ""
            if method == "rls":
                eig = np.linalg.eigvalsh(tr.covariance)
                note = f", covariance eigenvalues {eig.min():.2e}..{eig.max():.2e}"
            print(f"soak 1e7 samples, {method:3s}, forgetting 0.999: finite {finite}, final TVE {tve:.2e}{note}, "
                  f"{us:.2f} us/sample")
            report.add(f"{method} tracker soak 1e7 samples: final TVE", ours=tve, target="<= 0.01",
                       holds=finite and tve <= 0.01,
                       note=f"forgetting 0.999, weights finite {finite}, {us:.2f} us/sample{note}")

    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
