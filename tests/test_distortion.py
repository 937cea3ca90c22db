import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from shaketable import paper, sine_distortion, thd_f, thd_r
from shaketable.errors import InvalidParameterError


def test_thd_of_pure_sine_is_zero():
    assert thd_f([3.0, 0.0, 0.0]) == 0.0
    assert thd_r([3.0]) == 0.0


def test_thd_table3_from_paper_amplitudes():
    # eq. (14) on the printed A1..A6 gives 22.227 %; the paper prints 22.22 % (truncated).
    assert thd_f(paper.TABLE3_AMPLITUDES) == pytest.approx(0.222270, abs=1e-6)
    assert thd_f(paper.TABLE3_AMPLITUDES) == pytest.approx(paper.TABLE3_THD, abs=1e-4)


@given(st.lists(st.floats(min_value=0.0, max_value=1e3), min_size=1, max_size=10))
def test_thd_r_relation_and_range(amps):
    amps[0] = amps[0] + 1e-3
    f, r = thd_f(amps), thd_r(amps)
    assert 0.0 <= r <= 1.0
    assert r == pytest.approx(f / math.sqrt(1.0 + f * f), rel=1e-12, abs=1e-15)


def test_zero_fundamental():
    assert thd_f([0.0, 1.0]) == math.inf
    assert math.isnan(thd_f([0.0, 0.0]))


def test_sine_distortion_of_pure_sine_is_zero_and_counts_noise():
    a1 = 2.0
    assert sine_distortion(a1 / math.sqrt(2.0), a1) == 0.0
    # A harmonic of amplitude 0.2 and noise of RMS 0.05 on top of A1 = 2:
    total = math.sqrt((a1**2 + 0.2**2) / 2.0 + 0.05**2)
    expected = math.sqrt(0.2**2 / 2.0 + 0.05**2) / (a1 / math.sqrt(2.0))
    assert sine_distortion(total, a1) == pytest.approx(expected, rel=1e-12)


def test_sine_distortion_from_a_sampled_record():
    t = np.arange(10000) / 1000.0
    a = 1.0 * np.sin(2 * np.pi * 5 * t) + 0.1 * np.sin(2 * np.pi * 15 * t)
    d = sine_distortion(np.sqrt(np.mean(a**2)), 1.0)
    assert d == pytest.approx(0.1, rel=1e-9)


@pytest.mark.parametrize("bad", [[], [[1.0, 2.0]], [1.0, -0.1], [1.0, math.nan]])
def test_bad_amplitudes(bad):
    with pytest.raises(InvalidParameterError, match="amplitudes"):
        thd_f(bad)


def test_bad_rms():
    with pytest.raises(InvalidParameterError, match="total_rms"):
        sine_distortion(-1.0, 1.0)


def test_estimate_distortion_agrees_with_textbook_form_on_whole_periods():
    from shaketable import estimate
    from shaketable.signals import harmonic_signal

    _, a = harmonic_signal([2.0, 0.3, 0.1], [0.0, 1.0, 2.0], f0=5.0, fs=1000.0, duration=2.0, noise_rms=0.05, seed=1)
    est = estimate(a, 1000.0, f0=5.0, harmonics=3, method="ls")
    assert est.distortion == pytest.approx(sine_distortion(est.total_rms, est.amplitudes[0]), rel=1e-9)
    assert est.distortion > est.thd  # noise adds to it


def test_estimate_distortion_is_not_biased_by_partial_periods():
    from shaketable import estimate
    from shaketable.signals import harmonic_signal

    amps = [2.0, 0.3, 0.1]
    _, a = harmonic_signal(amps, [0.0, 1.0, 2.0], f0=5.0, fs=1000.0, duration=2.3)
    est = estimate(a, 1000.0, f0=5.0, harmonics=3, method="ls")
    # Noiseless: the distortion incl. noise is the THD.
    assert est.distortion == pytest.approx(thd_f(amps), rel=1e-9)
