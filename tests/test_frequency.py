"""Fundamental-frequency estimation: identities, references and the paper's signal."""

import numpy as np
import pytest

from shaketable import estimate, paper, regressor
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidParameterError, InvalidSignalError
from shaketable.frequency import NoFundamentalError, default_band, find_f0, projected_residual, spectral_f0
from shaketable.harmonics import trend_column
from shaketable.signals import harmonic_signal, paper_signal

from .conftest import assert_phase_close

FS = 1000.0
A = np.array(paper.TABLE2_AMPLITUDES)
PHI = np.array(paper.TABLE2_PHASES)


@pytest.mark.parametrize("f0", np.linspace(4.75, 5.25, 7))
@pytest.mark.parametrize("mode", ["refine", "auto"])
def test_paper_signal_f0_amplitudes_phases(f0, mode):
    _, a = paper_signal(f0=f0)
    kw = {"f0": 5.0, "refine": True} if mode == "refine" else {"f0": "auto"}
    est = estimate(a, FS, seed=2, **kw)
    assert abs(est.f0 - f0) / f0 <= 1e-9
    np.testing.assert_allclose(est.amplitudes, A, rtol=0, atol=1e-7)
    assert_phase_close(est.phases, PHI, atol=1e-7)
    assert est.f0_source == ("refined" if mode == "refine" else "found")
    assert est.f0_nominal == (5.0 if mode == "refine" else None)
    assert 0 <= est.f0_std < 1e-9


def test_refine_with_exact_nominal_changes_nothing():
    for f0 in (4.9, 5.0, 5.123456):
        _, a = paper_signal(f0=f0, duration=1.37)
        est = estimate(a, FS, f0=f0, refine=True, seed=0, method="ls")
        assert abs(est.f0 - f0) / f0 <= 1e-12


@pytest.mark.parametrize("periods", [2.0, 2.6, 3.3, 7.9, 20.0])
def test_result_independent_of_record_length(periods):
    f0 = 5.07
    _, a = paper_signal(f0=f0, duration=periods / f0)
    est = estimate(a, FS, f0="auto", seed=1)
    assert abs(est.f0 - f0) / f0 <= 1e-9
    np.testing.assert_allclose(est.amplitudes, A, rtol=0, atol=1e-7)


def test_projected_residual_has_its_minimum_at_the_true_f0():
    f0 = 5.13
    _, a = paper_signal(f0=f0, snr_db=30, seed=4)
    grid = np.linspace(4.5, 5.5, 1001)
    r = np.array([projected_residual(a, FS, f) for f in grid])
    assert abs(grid[np.argmin(r)] - f0) <= 0.001
    assert projected_residual(a, FS, f0) < r.min() + 1e-6 * r.max()


@pytest.mark.parametrize("offset, detrend", [(True, False), (True, True), (False, False), (False, True)])
def test_projected_residual_equals_least_squares(offset, detrend):
    t, a = paper_signal(f0=5.13, offset=0.4, trend=0.3, snr_db=20, seed=1)
    for f in (4.6, 5.0, 5.13):
        h = regressor(t, f, 6, offset=offset)
        if detrend:
            h = np.column_stack([h, trend_column(t.size, FS)])
        x = np.linalg.lstsq(h, a, rcond=None)[0]
        e = a - h @ x
        assert projected_residual(a, FS, f, offset=offset, detrend=detrend) == pytest.approx(e @ e, rel=1e-9, abs=1e-9)


def test_f0_std_matches_the_scatter():
    f0, errors, stds = 5.07, [], []
    for seed in range(60):
        _, a = paper_signal(f0=f0, snr_db=20, seed=seed)
        est = estimate(a, FS, f0=5.0, refine=True, seed=seed, method="ls")
        errors.append(est.f0 - f0)
        stds.append(est.f0_std)
    assert np.std(errors) == pytest.approx(np.mean(stds), rel=0.3)
    assert np.max(np.abs(errors) / np.mean(stds)) < 5


def test_second_harmonic_larger_than_fundamental():
    amps, phis = [1.0, 3.0, 0.5, 0.2], [0.1, 0.5, -1.0, 2.0]
    for f0 in (4.8, 5.2):
        _, a = harmonic_signal(amps, phis, f0=f0, fs=FS, duration=1.3, snr_db=40, seed=0)
        for kw in ({"f0": 5.0, "refine": True}, {"f0": "auto"}):
            est = estimate(a, FS, harmonics=4, seed=0, **kw)
            assert est.f0 == pytest.approx(f0, rel=1e-4)
            np.testing.assert_allclose(est.amplitudes, amps, atol=0.02)


def test_strong_offset_and_trend_with_detrend():
    t, a = paper_signal(f0=5.2, duration=1.3, offset=50.0, trend=30.0, snr_db=40, seed=3)
    est = estimate(a, FS, f0=5.0, refine=True, detrend=True, seed=0)
    assert abs(est.f0 - 5.2) < 5 * est.f0_std
    assert est.trend == pytest.approx(30.0, rel=1e-2)
    # With a trend, the offset is the level at the record's midpoint.
    assert est.offset == pytest.approx(50.0 + 30.0 * (t.size - 1) / (2 * FS), rel=1e-3)
    np.testing.assert_allclose(est.reconstruct(), a, atol=0.5)
    np.testing.assert_allclose(est.amplitudes, A, atol=0.05)


def test_detrend_with_known_f0_is_exact():
    t, a = paper_signal(f0=5.0, duration=1.37, offset=2.0, trend=-3.0)
    for method in ("ls", "sa"):
        est = estimate(a, FS, f0=5.0, detrend=True, method=method, seed=0)
        np.testing.assert_allclose(est.amplitudes, A, atol=1e-9)
        assert est.trend == pytest.approx(-3.0, abs=1e-9)
        np.testing.assert_allclose(est.reconstruct(), a, atol=1e-9)
    assert WarningCode.FFT_TREND in codes(estimate(a, FS, f0=5.0, detrend=True, method="fft").warnings)


def test_same_seed_same_bits_for_the_search():
    _, a = paper_signal(f0=5.1, snr_db=20, seed=1)
    one = estimate(a, FS, f0="auto", seed=8)
    two = estimate(a, FS, f0="auto", seed=8)
    assert one.f0 == two.f0 and one.seed == two.seed == 8
    np.testing.assert_array_equal(one.weights, two.weights)


def test_spectral_estimate_is_close():
    _, a = paper_signal(f0=5.13)
    assert spectral_f0(a, FS, band=(4.5, 5.5)) == pytest.approx(5.13, abs=0.05)
    assert spectral_f0(a, FS, band=default_band(FS, a.size, 6), search="whole") == pytest.approx(5.13, abs=0.05)


def test_band_option_limits_the_search():
    _, a = harmonic_signal([1.0, 0.0, 0.0, 0.0, 2.0], [0, 0, 0, 0, 0], f0=4.0, fs=FS, duration=2.0)
    est = estimate(a, FS, f0="auto", harmonics=1, band=(15.0, 30.0), seed=0)
    assert est.f0 == pytest.approx(20.0, rel=1e-4)  # the unmodelled 4 Hz component biases it slightly


def test_pure_noise_and_constant_find_no_fundamental():
    rng = np.random.default_rng(0)
    for seed in range(20):
        with pytest.raises(NoFundamentalError, match="no fundamental found in the searched band"):
            estimate(rng.normal(size=1000), FS, f0="auto", seed=seed)
    with pytest.raises(NoFundamentalError, match="constant"):
        estimate(np.full(1000, 3.3), FS, f0="auto")
    with pytest.raises(NoFundamentalError, match="4.5..5.5 Hz"):
        estimate(rng.normal(size=1000), FS, f0=5.0, refine=True)
    assert issubclass(NoFundamentalError, InvalidSignalError) and issubclass(NoFundamentalError, ValueError)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"f0": "auto", "refine": True}, "refine=True needs a nominal f0"),
        ({"f0": "fast"}, "f0='fast'"),
        ({"f0": 5.0, "band": (4, 6)}, "band is only used with f0='auto'"),
        ({"f0": "auto", "band": (10, 100)}, "Nyquist"),
        ({"f0": "auto", "band": (6, 4)}, "0 < low < high"),
        ({"f0": "auto", "band": "wide"}, "two frequencies"),
        ({"f0": 80.0, "refine": True}, "Nyquist"),
        ({"f0": 5.0, "refine": "yes"}, "refine"),
    ],
)
def test_bad_frequency_options(kwargs, match):
    _, a = paper_signal()
    with pytest.raises((InvalidParameterError, TypeError), match=match):
        estimate(a, FS, **kwargs)


def test_find_f0_reports_the_search():
    _, a = paper_signal(f0=5.05)
    found = find_f0(a, FS, nominal=5.0)
    assert found.band == pytest.approx((4.5, 5.5))
    assert found.source == "refined" and found.evaluations > 10
    assert found.initial == pytest.approx(5.05, abs=0.05)


def test_missing_fundamental_is_flagged():
    _, a = harmonic_signal([0, 1, 1, 1], [0] * 4, f0=5.0, fs=FS, duration=1.0)
    est = estimate(a, FS, f0="auto", harmonics=4, seed=0)
    assert WarningCode.RESIDUAL_TONE in codes(est.warnings)
    # The same signal with its fundamental present: no such warning.
    _, b = harmonic_signal([0.5, 1, 1, 1], [0] * 4, f0=5.0, fs=FS, duration=1.0)
    assert WarningCode.RESIDUAL_TONE not in codes(estimate(b, FS, f0="auto", harmonics=4, seed=0).warnings)


def test_band_must_leave_one_and_a_half_periods():
    _, a = paper_signal()
    with pytest.raises(InvalidParameterError, match="must start at 1.5 Hz"):
        estimate(a, FS, f0="auto", band=(0.01, 80.0), harmonics=2)
