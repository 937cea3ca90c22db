"""Robust estimation (M-estimators by IRLS) on records with sensor glitches."""

from __future__ import annotations

import json

import numpy as np
import pytest

import shaketable as st
from shaketable import paper
from shaketable.cli import main
from shaketable.diagnostics import WarningCode
from shaketable.errors import InvalidParameterError
from shaketable.signals import harmonic_signal

A = np.array(paper.TABLE2_AMPLITUDES)
PHI = np.array(paper.TABLE2_PHASES)


def _spiky(snr=None, share=0.01, seed=1):
    """The section-5 signal, 2 s at 1 kHz, with ``share`` of the samples replaced by spikes of 20 x A1."""
    _, a = harmonic_signal(A, PHI, f0=5.0, fs=1000.0, duration=2.0, snr_db=snr, seed=seed)
    clean = a.copy()
    rng = np.random.default_rng(seed + 100)
    idx = rng.choice(a.size, int(share * a.size), replace=False)
    a[idx] = 20 * A[0] * rng.choice([-1.0, 1.0], idx.size)
    return a, clean, idx


@pytest.mark.parametrize("snr", [None, 60.0], ids=["noiseless", "60dB"])
@pytest.mark.parametrize("robust", ["huber", "hampel"])
def test_spikes_leave_every_amplitude_within_half_a_percent(robust, snr):
    a, _, idx = _spiky(snr)
    plain = st.estimate(a, 1000.0, f0=5.0, method="ls")
    assert np.abs(plain.amplitudes / A - 1).max() > 0.05  # least squares is thrown off
    assert WarningCode.OUTLIERS in [w.code for w in plain.warnings]
    e = st.estimate(a, 1000.0, f0=5.0, method="ls", robust=robust)
    assert np.abs(e.amplitudes / A - 1).max() < 0.005
    assert np.abs(np.angle(np.exp(1j * (e.phases - PHI)))).max() < 0.005
    assert WarningCode.OUTLIERS not in [w.code for w in e.warnings]
    assert e.method == f"ls+{robust}" and e.robust["estimator"] == robust and e.robust["converged"]
    assert e.robust["downweighted"] >= idx.size
    if robust == "hampel":
        assert e.robust["rejected"] == idx.size  # every spike, and nothing else, has no weight


@pytest.mark.parametrize("robust", ["huber", "hampel"])
def test_clean_records_give_least_squares(robust):
    _, clean, _ = _spiky(snr=40.0)
    ls = st.estimate(clean, 1000.0, f0=5.0, method="ls")
    e = st.estimate(clean, 1000.0, f0=5.0, method="ls", robust=robust)
    np.testing.assert_allclose(e.amplitudes, ls.amplitudes, rtol=1e-3)
    np.testing.assert_allclose(e.amplitude_u, ls.amplitude_u, rtol=0.1)  # Huber's covariance ~ least squares'
    _, noiseless, _ = _spiky(snr=None)
    exact = st.estimate(noiseless, 1000.0, f0=5.0, method="ls", robust=robust)
    np.testing.assert_allclose(exact.amplitudes, A, rtol=1e-10)


def test_refined_f0_is_fitted_robustly():
    """The frequency search alone is thrown off by the spikes (5.005 Hz); the M-estimate of f0 with the harmonics
    comes back to 5 Hz."""
    a, _, _ = _spiky(snr=60.0)
    e = st.estimate(a, 1000.0, f0=5.02, refine=True, method="sa", seed=0, robust="hampel")
    assert e.f0_source == "refined" and e.f0 == pytest.approx(5.0, abs=2e-5)
    assert abs(e.f0 - 5.0) < 4 * e.f0_u
    assert np.abs(e.amplitudes / A - 1).max() < 0.005
    found = st.estimate(a, 1000.0, f0="auto", band=(3, 8), method="ls", seed=0, robust="hampel")
    assert found.f0 == pytest.approx(5.0, abs=2e-5)


def test_robust_uncertainty_covers_the_truth():
    hits = np.zeros(6)
    trials = 200
    for i in range(trials):
        a, _, _ = _spiky(snr=40.0, seed=i)
        e = st.estimate(a, 1000.0, f0=5.0, method="ls", robust="hampel")
        hits += np.abs(e.amplitudes - A) <= 2 * e.amplitude_u
    assert ((hits / trials >= 0.91) & (hits / trials <= 0.99)).all(), hits / trials


def test_cli(tmp_path, capsys):
    a, _, _ = _spiky(snr=60.0)
    path = tmp_path / "spiky.npy"
    np.save(path, a)
    assert main(["estimate", str(path), "--fs", "1000", "--f0", "5", "--robust", "--json", "--seed", "0"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["robust"]["estimator"] == "hampel" and d["robust"]["rejected"] == 20 and d["method"] == "sa+hampel"
    assert main(["estimate", str(path), "--fs", "1000", "--f0", "5", "--robust", "huber", "--seed", "0"]) == 0
    out = capsys.readouterr().out
    assert "robust          huber M-estimate from sa:" in out and "down-weighted" in out
    assert main(["estimate", str(path), "--fs", "1000", "--f0", "5", "--robust", "tukey"]) == 2
    assert "invalid choice: 'tukey'" in capsys.readouterr().err


def test_bad_input():
    a, _, _ = _spiky()
    with pytest.raises(InvalidParameterError, match="robust='lad' is not an M-estimator"):
        st.estimate(a, 1000.0, f0=5.0, robust="lad")


def test_an_offset_the_model_has_no_term_for_is_not_outliers():
    """The scale is taken about zero (the fit is the centre): a record with a DC offset analysed without an offset
    term is not "all outliers", and the M-estimate then agrees with least squares."""
    t = np.arange(2000) / 1000.0
    a = 0.2 + np.sin(2 * np.pi * 5 * t) + 0.1 * np.sin(2 * np.pi * 10 * t)
    a = a + np.random.default_rng(0).normal(0.0, 0.01, t.size)
    ls = st.estimate(a, 1000.0, f0=5.0, harmonics=3, method="ls", offset=False)
    assert WarningCode.OUTLIERS not in [w.code for w in ls.warnings]
    for robust in ("huber", "hampel"):
        e = st.estimate(a, 1000.0, f0=5.0, harmonics=3, method="ls", offset=False, robust=robust)
        assert e.robust["converged"] and e.robust["iterations"] < 10
        np.testing.assert_allclose(e.amplitudes, ls.amplitudes, atol=0.02)
        assert np.isfinite(e.amplitude_u).all()


def test_the_noise_measures_of_a_robust_fit_leave_the_spikes_out():
    a, _, _ = _spiky(snr=60.0)
    e = st.estimate(a, 1000.0, f0=5.0, method="ls", robust="hampel")
    assert e.residual_rms == pytest.approx(e.robust["scale"]) and e.robust["residual_rms_all"] > 100 * e.residual_rms
    clean = st.estimate(_spiky(snr=60.0)[1], 1000.0, f0=5.0, method="ls")
    assert e.snr_db == pytest.approx(clean.snr_db, abs=0.5) and e.sinad_db == pytest.approx(clean.sinad_db, abs=0.01)


def test_too_few_samples_for_a_robust_scale_are_refused():
    t = np.arange(20) / 1000.0
    a = np.sin(2 * np.pi * 40 * t)
    with pytest.raises(InvalidParameterError, match="at least twice as many samples as unknowns"):
        st.estimate(a, 1000.0, f0=40.0, method="ls", robust="hampel")
