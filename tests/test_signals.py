import numpy as np
import pytest

from shaketable import paper
from shaketable.errors import InvalidParameterError
from shaketable.records import segment
from shaketable.signals import harmonic_signal, noise_rms_for_snr, paper_signal


def test_paper_signal_is_section_5():
    t, a = paper_signal()
    assert t.size == 1000 and t[1] == pytest.approx(1e-3)
    expected = sum(A * np.sin(2 * np.pi * 5 * n * t + p)
                   for n, (A, p) in enumerate(zip(paper.TABLE2_AMPLITUDES, paper.TABLE2_PHASES), 1))
    np.testing.assert_allclose(a, expected, atol=1e-12)


def test_snr_sets_the_noise_power():
    t, clean = paper_signal(duration=20.0)
    _, noisy = paper_signal(duration=20.0, snr_db=20.0, seed=3)
    noise = noisy - clean
    signal_power = np.sum(np.square(paper.TABLE2_AMPLITUDES)) / 2
    assert 10 * np.log10(signal_power / np.mean(noise**2)) == pytest.approx(20.0, abs=0.1)
    assert noise_rms_for_snr([1.0], 0.0) == pytest.approx(np.sqrt(0.5))


def test_noise_is_seeded():
    one = paper_signal(snr_db=10, seed=5)[1]
    np.testing.assert_array_equal(one, paper_signal(snr_db=10, seed=5)[1])
    assert not np.array_equal(one, paper_signal(snr_db=10, seed=6)[1])


def test_partial_periods_offset_and_trend():
    t, a = harmonic_signal([1.0], [0.0], f0=3.0, fs=100.0, duration=1.234, offset=2.0, trend=0.5)
    assert a.size == 123
    np.testing.assert_allclose(a, 2.0 + 0.5 * t + np.sin(2 * np.pi * 3 * t), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"noise_rms": 1.0, "snr_db": 10}, "not both"),
        ({"noise_rms": -1.0}, "noise_rms"),
        ({"snr_db": float("inf")}, "snr_db"),
        ({"duration": 0.0}, "duration"),
        ({"f0": 300.0}, "Nyquist"),
    ],
)
def test_bad_generator_input(kwargs, match):
    args = {"f0": 5.0, "fs": 1000.0, "duration": 1.0}
    args.update(kwargs)
    with pytest.raises(InvalidParameterError, match=match):
        harmonic_signal([1.0, 0.5], [0.0, 0.0], **args)


def test_segment():
    a = np.arange(100.0)
    np.testing.assert_array_equal(segment(a, 10.0, start=2.0, end=5.0), np.arange(20.0, 50.0))
    np.testing.assert_array_equal(segment(a, 10.0), a)
    np.testing.assert_array_equal(segment(a, 10.0, end=50.0), a)
    with pytest.raises(InvalidParameterError, match="beyond the record"):
        segment(a, 10.0, start=10.0)
    with pytest.raises(InvalidParameterError, match="empty"):
        segment(a, 10.0, start=5.0, end=5.0)
    with pytest.raises(InvalidParameterError, match="start=-1"):
        segment(a, 10.0, start=-1.0)


def test_segment_phase_refers_to_its_first_sample():
    from shaketable import estimate

    t, a = harmonic_signal([1.0], [0.3], f0=5.0, fs=1000.0, duration=2.0)
    est = estimate(segment(a, 1000.0, start=0.05), 1000.0, f0=5.0, harmonics=1, method="ls")
    assert est.phases[0] == pytest.approx(0.3 + 2 * np.pi * 5 * 0.05, abs=1e-9)
