"""Bad input to the library: a ValueError/TypeError subclass naming the value and range."""

import math

import numpy as np
import pytest

from shaketable import estimate
from shaketable.errors import (
    InvalidParameterError,
    InvalidSignalError,
    InvalidTypeError,
    ShaketableError,
)

GOOD = np.sin(2 * np.pi * 5 * np.arange(1000) / 1000.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_sample(bad):
    a = GOOD.copy()
    a[17] = bad
    with pytest.raises(InvalidSignalError, match="sample 17"):
        estimate(a, 1000.0, f0=5.0)


def test_fewer_samples_than_unknowns():
    with pytest.raises(InvalidSignalError, match="12 samples but the model has 13 unknowns"):
        estimate(GOOD[:12], 1000.0, f0=5.0)
    estimate(GOOD[:12], 1000.0, f0=25.0, offset=False, method="ls")  # 12 unknowns: enough (0.3 periods)


@pytest.mark.parametrize("f0", [0.0, -5.0, math.nan, math.inf])
def test_bad_f0(f0):
    with pytest.raises(InvalidParameterError, match="f0="):
        estimate(GOOD, 1000.0, f0=f0)


@pytest.mark.parametrize("fs", [0.0, -1.0, math.nan])
def test_bad_fs(fs):
    with pytest.raises(InvalidParameterError, match="fs="):
        estimate(GOOD, fs, f0=5.0)


@pytest.mark.parametrize("n", [0, -2])
def test_bad_harmonics(n):
    with pytest.raises(InvalidParameterError, match="harmonics"):
        estimate(GOOD, 1000.0, f0=5.0, harmonics=n)


def test_harmonics_must_be_integer():
    with pytest.raises(InvalidTypeError, match="harmonics"):
        estimate(GOOD, 1000.0, f0=5.0, harmonics=2.5)


def test_harmonic_at_or_above_nyquist():
    with pytest.raises(InvalidParameterError, match="harmonic 6 at 600 Hz, at or above Nyquist"):
        estimate(GOOD, 1000.0, f0=100.0, harmonics=6)
    with pytest.raises(InvalidParameterError, match="Nyquist"):
        estimate(GOOD, 1000.0, f0=100.0, harmonics=5)  # exactly at Nyquist


def test_unknown_method():
    with pytest.raises(InvalidParameterError, match="method='magic'.*fft, ls, sa"):
        estimate(GOOD, 1000.0, f0=5.0, method="magic")


@pytest.mark.parametrize("seed", [-1, 1.5, "x"])
def test_bad_seed(seed):
    with pytest.raises((InvalidParameterError, InvalidTypeError), match="seed"):
        estimate(GOOD, 1000.0, f0=5.0, seed=seed)


@pytest.mark.parametrize("signal", [np.zeros((10, 10)), ["a", "b"], np.ones(10, dtype=complex), 3.0])
def test_bad_signal_shape_or_type(signal):
    with pytest.raises((InvalidSignalError, InvalidTypeError), match="signal"):
        estimate(signal, 1000.0, f0=5.0)


def test_errors_are_builtin_subclasses():
    for cls in (InvalidParameterError, InvalidSignalError):
        assert issubclass(cls, ValueError) and issubclass(cls, ShaketableError)
    assert issubclass(InvalidTypeError, TypeError)


def test_samples_whose_squares_overflow_are_refused():
    with pytest.raises(InvalidSignalError, match=r"within \+-1e\+150"):
        estimate(GOOD * 1e200, 1000.0, f0=5.0)


def test_numbers_too_large_for_a_float():
    with pytest.raises(InvalidParameterError, match="too large to be a float"):
        estimate(GOOD, 10**400, f0=5.0)
    with pytest.raises((InvalidSignalError, InvalidTypeError), match="signal"):
        estimate([10**400, 1], 1000.0, f0=5.0)


def test_memory_budget():
    with pytest.raises(InvalidParameterError, match="harmonics"):
        estimate(GOOD, 1000.0, f0=1e-9, harmonics=10**9)
    with pytest.raises(InvalidParameterError, match="operations exceeds the limit"):
        estimate(np.zeros(900_000), 1e6, f0=0.1, harmonics=100)  # the whole regressor: 900,000 x 201^2


def test_long_records_are_estimated_in_chunks():
    from shaketable.estimators import _base

    t = np.arange(3_000_000) / 1000.0
    a = 4.0 * np.sin(2 * np.pi * 5.0 * t + 0.3) + 0.4 * np.sin(2 * np.pi * 15.0 * t) + 0.05
    assert _base.Problem(signal=a, fs=1000.0, f0=5.0, harmonics=6).large
    for method in ("ls", "sa", "fft"):
        est = estimate(a, 1000.0, f0=5.0, method=method, seed=0)
        np.testing.assert_allclose(est.amplitudes[[0, 2]], [4.0, 0.4], atol=1e-7)
        assert est.offset == pytest.approx(0.05, abs=1e-7)
        assert est.residual_rms < 1e-5 * est.total_rms  # from the normal equations: cancellation-limited
        assert est.total_rms == pytest.approx(np.sqrt(np.mean((a - 0.05) ** 2)), rel=1e-9)


@pytest.mark.parametrize("offset, detrend", [(True, False), (True, True), (False, False), (False, True)])
@pytest.mark.parametrize("method", ["ls", "sa"])
def test_chunked_path_equals_the_direct_one(monkeypatch, offset, detrend, method):
    from shaketable.estimators import _base

    t = np.arange(4000) / 1000.0
    rng = np.random.default_rng(3)
    a = (3 * np.sin(2 * np.pi * 5.3 * t + 1) + 0.3 * np.cos(2 * np.pi * 10.6 * t) + 0.7 + 0.2 * t
         + rng.normal(0, 0.1, t.size))
    direct = estimate(a, 1000.0, f0=5.3, method=method, seed=0, offset=offset, detrend=detrend)
    monkeypatch.setattr(_base, "LARGE_REGRESSOR", 0)
    chunked = estimate(a, 1000.0, f0=5.3, method=method, seed=0, offset=offset, detrend=detrend)
    np.testing.assert_allclose(chunked.weights, direct.weights, rtol=0, atol=1e-8)
    assert chunked.offset == pytest.approx(direct.offset, abs=1e-8)
    assert chunked.trend == pytest.approx(direct.trend, abs=1e-8)
    assert chunked.residual_rms == pytest.approx(direct.residual_rms, rel=1e-6)
    assert chunked.total_rms == pytest.approx(direct.total_rms, rel=1e-6)
