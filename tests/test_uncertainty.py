"""Standard uncertainties (GUM): the truth lies within +-2u as often as a normal distribution says.

Monte Carlo over 1,000 noisy records of the paper's section-5 signal at 20 and 40 dB, f0 given and
f0 refined from the record; correlated residuals widen u; the number format a certificate uses.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

import shaketable as st
from shaketable import paper
from shaketable._numbers import with_uncertainty
from shaketable.distortion import thd_f
from shaketable.harmonics import amplitude_phase_to_weights, synthesize
from shaketable.signals import harmonic_signal

A = np.array(paper.TABLE2_AMPLITUDES)
PHI = np.array(paper.TABLE2_PHASES)
TRIALS = 1000


def _coverage(snr, refine, trials=TRIALS, method="ls"):
    """Fraction of records whose truth lies within +-2u, per quantity."""
    hits = {"amplitude": np.zeros(6), "phase": np.zeros(6), "relative_phase": np.zeros(6), "thd": 0, "f0": 0}
    truth_rel = np.angle(np.exp(1j * (PHI - np.arange(1, 7) * PHI[0])))
    for i in range(trials):
        _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=1.0, snr_db=snr, seed=1000 + i)
        e = st.estimate(a, 1000.0, f0=5.0, harmonics=6, method=method, refine=refine, seed=i)
        u = e.uncertainty
        hits["amplitude"] += np.abs(e.amplitudes - A) <= 2 * u.amplitude
        hits["phase"] += np.abs(np.angle(np.exp(1j * (e.phases - PHI)))) <= 2 * u.phase
        hits["relative_phase"] += np.abs(np.angle(np.exp(1j * (e.relative_phases - truth_rel)))) <= 2 * u.relative_phase
        hits["thd"] += abs(e.thd - thd_f(A)) <= 2 * u.thd
        hits["f0"] += abs(e.f0 - 5.0) <= 2 * u.f0
    return {k: np.asarray(v) / trials for k, v in hits.items()}


@pytest.mark.parametrize("refine", [False, True], ids=["f0-given", "f0-refined"])
@pytest.mark.parametrize("snr", [20.0, 40.0])
def test_two_u_covers_the_truth_93_to_97_percent(snr, refine):
    cover = _coverage(snr, refine)
    for name in ("amplitude", "phase", "thd") + (("f0",) if refine else ()):
        values = np.atleast_1d(cover[name])
        assert ((values >= 0.93) & (values <= 0.97)).all(), (name, values)
    rel = cover["relative_phase"][1:]  # phi_1 - phi_1 is exactly 0
    assert ((rel >= 0.93) & (rel <= 0.97)).all(), rel


def test_refined_f0_widens_the_phases():
    """With f0 estimated from the record, the phases (origin at the first sample) carry its uncertainty. For one
    tone the joint Cramer-Rao bound puts u(phi) at twice the known-f0 value (var ratio 4 (2n - 1) / (n + 1) / 2
    -> 4); with six harmonics f0 is pinned by them all and the fundamental's phase widens less."""
    _, tone = harmonic_signal([1.0], [0.4], f0=5.0, fs=1000.0, duration=1.0, snr_db=30, seed=7)
    given = st.estimate(tone, 1000.0, f0=5.0, harmonics=1, method="ls")
    refined = st.estimate(tone, 1000.0, f0=5.0, harmonics=1, method="ls", refine=True, seed=0)
    assert given.f0_u == 0.0 and refined.f0_u > 0
    assert refined.f0_u == pytest.approx(refined.f0_std)
    assert refined.phase_u[0] / given.phase_u[0] == pytest.approx(2.0, rel=0.03)
    np.testing.assert_allclose(refined.amplitude_u, given.amplitude_u, rtol=0.02)  # amplitude and f0 barely correlate
    _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=1.0, snr_db=30, seed=7)
    ratio = (st.estimate(a, 1000.0, f0=5.0, method="ls", refine=True, seed=0).phase_u
             / st.estimate(a, 1000.0, f0=5.0, method="ls").phase_u)
    assert (ratio > 1.02).all() and ratio.max() < 2.0


def test_sa_carries_the_same_uncertainty_as_ls():
    _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=1.0, snr_db=30, seed=3)
    sa = st.estimate(a, 1000.0, f0=5.0, method="sa", seed=0)
    ls = st.estimate(a, 1000.0, f0=5.0, method="ls")
    np.testing.assert_allclose(sa.amplitude_u, ls.amplitude_u, rtol=1e-6)
    np.testing.assert_allclose(sa.phase_u, ls.phase_u, rtol=1e-6)


def test_white_noise_u_is_the_textbook_value():
    """Whole periods of white noise: u(A_n) = sigma sqrt(2 / n), u(phi_n) = u(A_n) / A_n."""
    _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=4.0, noise_rms=0.1, seed=5)
    e = st.estimate(a, 1000.0, f0=5.0, method="ls")
    sigma = math.sqrt(e.noise_power)
    np.testing.assert_allclose(e.amplitude_u, sigma * math.sqrt(2 / a.size), rtol=1e-6)
    np.testing.assert_allclose(e.phase_u, e.amplitude_u / e.amplitudes, rtol=1e-6)
    assert e.uncertainty.dof == a.size - 13


def test_correlated_residuals_widen_u():
    """AR(1) noise (rho 0.95) puts most of its power at low frequency: the white-noise u would cover the truth
    in 35-75 % of records; widened by the residual's spectrum near each harmonic it covers >= 90 %."""
    amplitudes = np.array([1.0, 0.2, 0.1, 0.05, 0.02, 0.01])
    phases = np.array([0.3, -1.0, 2.0, 0.5, 1.0, -2.0])
    t = np.arange(5000) / 1000.0
    clean = synthesize(t, amplitude_phase_to_weights(amplitudes, phases), 5.0)
    hits = np.zeros(6)
    hits_white = np.zeros(6)
    trials = 300
    for i in range(trials):
        noise = lfilter([1.0], [1.0, -0.95], np.random.default_rng(i).normal(0.0, 0.01, t.size))
        e = st.estimate(clean + noise, 1000.0, f0=5.0, method="ls")
        u = e.uncertainty
        assert (u.widening >= 1).all()
        hits += np.abs(e.amplitudes - amplitudes) <= 2 * u.amplitude
        hits_white += np.abs(e.amplitudes - amplitudes) <= 2 * u.amplitude / u.widening
    assert (hits / trials >= 0.90).all(), hits / trials
    assert (hits_white / trials)[:3].max() < 0.6  # what the white formula would have claimed
    assert "widened per harmonic" in u.method


def test_no_widening_possible_is_said():
    """1 s at 5 Hz: no residual bin near a harmonic is clear of the lines: widening is NaN and the method says so."""
    _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=1.0, snr_db=30, seed=1)
    u = st.estimate(a, 1000.0, f0=5.0, method="ls").uncertainty
    assert np.isnan(u.widening).all() and "not widened" in u.method
    assert u.to_dict()["widening"] == [None] * 6


def test_json_carries_every_u(tmp_path, capsys):
    import json

    from shaketable.cli import main

    _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=2.0, snr_db=30, seed=2)
    path = tmp_path / "r.npy"
    np.save(path, a)
    assert main(["estimate", str(path), "--fs", "1000", "--f0", "5", "--refine", "--seed", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    e = st.estimate(a, 1000.0, f0=5.0, refine=True, seed=0)
    assert d["thd_u"] == pytest.approx(e.thd_u) and d["f0_u"] == pytest.approx(e.f0_u) and d["f0_u"] > 0
    assert [h["amplitude_u"] for h in d["harmonics"]] == pytest.approx(list(e.amplitude_u))
    assert [h["phase_u"] for h in d["harmonics"]] == pytest.approx(list(e.phase_u))
    assert d["uncertainty"]["coverage"].startswith("standard uncertainty")
    assert main(["estimate", str(path), "--fs", "1000", "--f0", "5", "--method", "ls"]) == 0
    out = capsys.readouterr().out
    first = next(line for line in out.splitlines() if line.strip().startswith("1 "))
    assert " +- " in first


@pytest.mark.parametrize("value, u, text", [
    (4.000237, 0.000312, "4.00024 +- 0.00031"),
    (123.456, 1.2, "123.5 +- 1.2"),
    (123.456, 12.3, "123 +- 12"),
    (0.5, 0.0996, "0.50 +- 0.10"),
    (-0.123456, 0.00123, "-0.1235 +- 0.0012"),
    (1e-5, 3.2e-7, "(1.000 +- 0.032)e-05"),
    (1.23e7, 4.5e4, "(1.2300 +- 0.0045)e+07"),
    (2.6666666, 5.4e-16, "2.6666666 +- 5.4e-16"),
    (2.0, None, "2"),
    (2.0, math.nan, "2"),
])
def test_value_and_u_as_a_certificate_writes_them(value, u, text):
    assert with_uncertainty(value, u) == text


def test_no_sample_to_spare_means_no_uncertainty():
    """13 samples for 13 unknowns: the fit is exact whatever the noise; nothing measures it, so u and SNR are NaN
    (not the 1e-9 a residual of rounding would give)."""
    t = np.arange(13) / 1000.0
    a = np.sin(2 * np.pi * 40 * t) + np.random.default_rng(0).normal(0, 0.1, 13)
    e = st.estimate(a, 1000.0, f0=40.0, method="ls")
    assert np.isnan(e.amplitude_u).all() and math.isnan(e.snr_db) and math.isnan(e.noise_power)
    assert with_uncertainty(e.amplitudes[0], e.amplitude_u[0]) == f"{e.amplitudes[0]:.6g}"


def test_the_reference_phase_u_leaves_out_the_common_f0_error():
    """Refined f0: its error shifts both channels' phases alike; the phase difference's u must not count it
    (Monte Carlo: standard deviation of the difference over its u within 0.8-1.25)."""
    t = np.arange(1000) / 1000.0
    diffs, us = [], []
    for i in range(150):
        rng = np.random.default_rng(500 + i)
        drive = 1.5 * np.sin(2 * np.pi * 5.01 * t + 0.2) + rng.normal(0, 0.05, t.size)
        accel = 4.0 * np.sin(2 * np.pi * 5.01 * t + 0.5) + rng.normal(0, 0.05, t.size)
        e = st.estimate(accel, 1000.0, f0=5.0, refine=True, harmonics=2, method="ls", seed=i, reference=drive)
        diffs.append(e.reference["phase"] - 0.3)
        us.append(e.reference["phase_u"])
    assert 0.8 < np.std(diffs) / np.mean(us) < 1.25
