"""SINAD, SNR, SFDR, ENOB and THD in dBc, as IEEE 1241 and MATLAB's sinad/snr/sfdr define them.

The truth of a synthetic record is known exactly (the harmonics' amplitudes and the noise's variance);
an independent FFT over whole periods (power in the harmonic bins against the rest) checks the same
figures without the least-squares model.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import shaketable as st
from shaketable.cli import main
from shaketable.distortion import decibels, enob, sfdr_db, sinad_db, snr_db

AMPLITUDES = np.array([2.0, 0.1, 0.05, 0.02])
FS, N, F0 = 10_000.0, 100_000, 50.0  # 500 whole periods: every harmonic on an FFT bin


def _record(sigma, seed=0, spur=None):
    t = np.arange(N) / FS
    a = 0.3 + sum(A * np.sin(2 * np.pi * (k + 1) * F0 * t + 0.2 * k) for k, A in enumerate(AMPLITUDES))
    if spur is not None:
        a = a + spur[1] * np.sin(2 * np.pi * spur[0] * t)
    return a + np.random.default_rng(seed).normal(0.0, sigma, N)


def _fft_measures(a):
    """SNR and SINAD from the periodogram: power in the harmonic bins, everything else is noise."""
    spectrum = np.fft.rfft(a - a.mean()) / N
    power = 2.0 * np.abs(spectrum) ** 2  # mean square of each line (bins 1 .. N/2 - 1)
    power[0] = 0.0
    step = int(F0 * N / FS)
    bins = step * np.arange(1, AMPLITUDES.size + 1)
    p1 = power[bins[0]]
    harm = power[bins[1:]].sum()
    noise = power.sum() - p1 - harm
    return 10 * math.log10(p1 / noise), 10 * math.log10(p1 / (noise + harm))


@pytest.mark.parametrize("sigma", [0.002, 0.02, 0.2])
def test_snr_and_sinad_within_a_tenth_of_a_db_of_the_truth(sigma):
    a = _record(sigma, seed=int(sigma * 1e4))
    e = st.estimate(a, FS, f0=F0, harmonics=4, method="ls")
    p1 = AMPLITUDES[0] ** 2 / 2
    snr_true = 10 * math.log10(p1 / sigma**2)
    sinad_true = 10 * math.log10(p1 / (sigma**2 + np.sum(AMPLITUDES[1:] ** 2) / 2))
    assert e.snr_db == pytest.approx(snr_true, abs=0.1)
    assert e.sinad_db == pytest.approx(sinad_true, abs=0.1)
    snr_fft, sinad_fft = _fft_measures(a)
    assert e.snr_db == pytest.approx(snr_fft, abs=0.01)
    assert e.sinad_db == pytest.approx(sinad_fft, abs=0.01)
    assert e.enob == pytest.approx((e.sinad_db - 1.76) / 6.02)
    assert e.thd_dbc == pytest.approx(20 * math.log10(e.thd))
    assert e.sinad_db == pytest.approx(-20 * math.log10(e.distortion), abs=2e-3)  # the same power, n vs n - p


def test_sfdr_is_the_largest_spur_harmonic_or_not():
    quiet = st.estimate(_record(1e-4), FS, f0=F0, harmonics=4, method="ls")
    assert quiet.sfdr_db == pytest.approx(20 * math.log10(2.0 / 0.1), abs=1e-3)  # the 2nd harmonic
    spurred = st.estimate(_record(1e-4, spur=(437.37, 0.3)), FS, f0=F0, harmonics=4, method="ls")
    assert spurred.spur[0] == pytest.approx(437.37, abs=0.05)
    assert spurred.sfdr_db == pytest.approx(20 * math.log10(2.0 / 0.3), abs=0.05)


def test_pure_functions():
    assert decibels(0.1) == pytest.approx(-20) and decibels(0.01, power=True) == pytest.approx(-20)
    assert decibels(0.0) == -math.inf and math.isnan(decibels(math.nan))
    assert sinad_db([1.0, 0.1], 0.0) == pytest.approx(20.0)
    assert snr_db([1.0, 0.1], 0.005) == pytest.approx(20.0)
    assert sfdr_db([1.0, 0.1, 0.2]) == pytest.approx(-20 * math.log10(0.2))
    assert sfdr_db([1.0, 0.1], 0.5) == pytest.approx(-20 * math.log10(0.5))
    assert enob(1.76 + 6.02 * 12) == pytest.approx(12)


def test_no_fundamental_means_no_measures():
    t = np.arange(2000) / 1000.0
    a = np.sin(2 * np.pi * 10 * t)  # analysed at 5 Hz: the fundamental is missing
    e = st.estimate(a, 1000.0, f0=5.0, method="ls")
    assert e.fundamental_missing
    assert all(math.isnan(v) for v in (e.sinad_db, e.snr_db, e.sfdr_db, e.enob, e.thd_dbc))


def test_json_and_table(tmp_path, capsys):
    path = tmp_path / "r.npy"
    np.save(path, _record(0.02)[:20_000])
    assert main(["estimate", str(path), "--fs", str(FS), "--f0", str(F0), "--harmonics", "4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    e = st.estimate(np.load(path), FS, f0=F0, harmonics=4, seed=d["seed"])
    for key in ("thd_dbc", "sinad_db", "snr_db", "sfdr_db", "enob"):
        assert d[key] == pytest.approx(getattr(e, key)), key
    assert [h["dbc"] for h in d["harmonics"]] == pytest.approx(list(e.amplitudes_dbc))
    assert main(["estimate", str(path), "--fs", str(FS), "--f0", str(F0), "--harmonics", "4"]) == 0
    out = capsys.readouterr().out
    assert f"SINAD {e.sinad_db:.2f} dB" in out and f"ENOB {e.enob:.2f} bits" in out and "dBc" in out
