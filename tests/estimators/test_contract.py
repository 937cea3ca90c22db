"""One contract every registered estimator must pass (scikit-learn style)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import shaketable
from shaketable import available_methods, estimate
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidSignalError
from shaketable.estimators import Estimator, get_estimator
from shaketable.signals import harmonic_signal

from ..conftest import assert_phase_close

# Methods that recover the least-squares optimum on any record; fft only on whole periods.
EXACT = {"ls", "sa"}
FS = 1000.0


def test_registry_holds_the_three_methods():
    assert set(available_methods()) == {"ls", "sa", "fft"}
    for name in available_methods():
        est = get_estimator(name)
        assert isinstance(est, Estimator) and est.name == name


@st.composite
def harmonic_sets(draw, coherent):
    n = draw(st.integers(min_value=1, max_value=6))
    amps = draw(st.lists(st.floats(0.05, 20.0), min_size=n, max_size=n))
    phis = draw(st.lists(st.floats(-3.1, 3.1), min_size=n, max_size=n))
    offset = draw(st.floats(-2.0, 2.0))
    if coherent:
        cycles = draw(st.integers(min_value=2, max_value=12))
        n_samples = draw(st.sampled_from([400, 500, 800, 1000]))
        f0 = cycles * FS / n_samples
    else:
        f0 = draw(st.floats(2.0, 20.0))
        n_samples = draw(st.integers(min_value=int(2.2 * FS / f0) + 1, max_value=1500))
    return np.array(amps), np.array(phis), offset, f0, n_samples


def _check_recovery(method, case, atol):
    amps, phis, offset, f0, n_samples = case
    _, a = harmonic_signal(amps, phis, f0=f0, fs=FS, duration=n_samples / FS, offset=offset)
    est = estimate(a, FS, f0=f0, harmonics=amps.size, method=method, seed=1)
    np.testing.assert_allclose(est.amplitudes, amps, rtol=0, atol=atol)
    assert_phase_close(est.phases, phis, atol=atol / amps.min())
    assert est.offset == pytest.approx(offset, abs=atol)
    assert est.residual_rms < 10 * atol
    assert est.n_samples == n_samples and est.method == method


@pytest.mark.parametrize("method", sorted(EXACT))
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=harmonic_sets(coherent=False))
def test_exact_methods_recover_any_record(method, case):
    _check_recovery(method, case, atol=1e-9)


@pytest.mark.parametrize("method", available_methods())
@settings(max_examples=25, deadline=None)
@given(case=harmonic_sets(coherent=True))
def test_every_method_recovers_whole_period_records(method, case):
    _check_recovery(method, case, atol=1e-9)


@pytest.mark.parametrize("method", available_methods())
def test_time_shift_is_phase_shift(method):
    f0, shift, n = 5.0, 37, 800  # 800 samples are 4 whole periods, so fft is exact too
    amps, phis = np.array([4.0, 0.4, 0.3]), np.array([0.3, -2.0, 1.1])
    _, a = harmonic_signal(amps, phis, f0=f0, fs=FS, duration=(n + shift) / FS)
    first = estimate(a[:n], FS, f0=f0, harmonics=3, method=method, seed=0)
    later = estimate(a[shift:], FS, f0=f0, harmonics=3, method=method, seed=0)
    # Moving the time origin by dt = shift / fs adds n w dt to phase n.
    assert_phase_close(later.phases, first.phases + first.orders * 2 * math.pi * f0 * shift / FS, atol=1e-9)
    np.testing.assert_allclose(later.amplitudes, first.amplitudes, rtol=1e-10)


@pytest.mark.parametrize("method", available_methods())
def test_offset_is_separate_from_weights(method, paper_record):
    t, a, fs, f0 = paper_record
    with_dc = estimate(a + 0.75, fs, f0=f0, method=method, seed=3)
    assert with_dc.offset == pytest.approx(0.75, abs=1e-9)
    assert with_dc.weights.size == 12
    plain = estimate(a, fs, f0=f0, method=method, seed=3, offset=False)
    assert plain.offset == 0.0
    np.testing.assert_allclose(plain.weights, with_dc.weights, rtol=0, atol=1e-9)


@pytest.mark.parametrize("method", available_methods())
def test_thd_of_pure_sine_is_zero(method):
    t = np.arange(1000) / FS
    est = estimate(3.0 * np.sin(2 * np.pi * 5 * t + 0.4), FS, f0=5.0, method=method, seed=0)
    assert est.thd == pytest.approx(0.0, abs=1e-10)
    assert est.amplitudes[0] == pytest.approx(3.0, abs=1e-10)


@pytest.mark.parametrize("method", available_methods())
def test_same_seed_same_bits(method, paper_record):
    _, a, fs, f0 = paper_record
    noisy = a + np.random.default_rng(5).normal(0, 0.3, a.size)
    one = estimate(noisy, fs, f0=f0, method=method, seed=11)
    two = estimate(noisy, fs, f0=f0, method=method, seed=11)
    np.testing.assert_array_equal(one.weights, two.weights)
    assert one.offset == two.offset and one.seed == two.seed


def test_sa_equals_ls_on_noisy_records():
    rng = np.random.default_rng(0)
    for trial in range(10):
        f0 = rng.uniform(3.0, 12.0)
        n = int(rng.integers(500, 3000))
        _, a = harmonic_signal(rng.uniform(0.1, 10, 6), rng.uniform(-3, 3, 6), f0=f0, fs=FS, duration=n / FS,
                               offset=rng.normal(), noise_rms=0.5, seed=trial)
        ls = estimate(a, FS, f0=f0, method="ls")
        sa = estimate(a, FS, f0=f0, method="sa", seed=trial)
        np.testing.assert_allclose(sa.weights, ls.weights, rtol=0, atol=1e-9)
        assert sa.offset == pytest.approx(ls.offset, abs=1e-9)
        assert sa.residual_rms == pytest.approx(ls.residual_rms, rel=1e-9)


def test_fft_warns_about_leakage_on_partial_periods(paper_record):
    _, a, fs, f0 = paper_record
    est = estimate(a[:937], fs, f0=f0, method="fft")
    assert WarningCode.LEAKAGE in codes(est.warnings)
    # The Hann window keeps the error small but not exact.
    err = np.abs(est.amplitudes - shaketable.paper.TABLE2_AMPLITUDES).max()
    assert 1e-6 < err < 0.05
    assert estimate(a, fs, f0=f0, method="fft").warnings == ()


def test_an_estimator_instance_can_be_passed(paper_record):
    from shaketable.estimators import SimulatedAnnealing

    _, a, fs, f0 = paper_record
    est = estimate(a, fs, f0=f0, method=SimulatedAnnealing(alpha=0.5, sweeps=2), seed=0)
    np.testing.assert_allclose(est.amplitudes, shaketable.paper.TABLE2_AMPLITUDES, atol=1e-9)


def test_a_record_far_shorter_than_a_period_is_refused():
    # 13 unknowns from 20 samples of a fundamental so slow that the columns coincide.
    a = np.ones(20)
    with pytest.raises(InvalidSignalError, match="only 0.0002 periods"):
        estimate(a, 100.0, f0=0.001, harmonics=6, method="ls")


def test_short_ill_conditioned_records_are_flagged():
    _, a = harmonic_signal([4, 0.4, 0.3, 0.2, 0.1, 0.05], [0] * 6, f0=5.0, fs=FS, duration=0.05, noise_rms=1e-3, seed=0)
    ls = estimate(a, FS, f0=5.0, method="ls")
    assert WarningCode.ILL_CONDITIONED in codes(ls.warnings)
    for method in available_methods():
        assert WarningCode.SHORT_RECORD in codes(estimate(a, FS, f0=5.0, method=method, seed=0).warnings)
