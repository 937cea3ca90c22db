"""Long records in memory: the normal equations' pass split over the cores gives the same numbers."""

from __future__ import annotations

import numpy as np
import pytest

import shaketable as st
from shaketable._kernels import projection
from shaketable.estimators._base import PARALLEL_SAMPLES


@pytest.mark.parametrize("offset, trend", [(1, 0), (1, 1), (0, 0)])
def test_the_parallel_pass_equals_the_serial_one(offset, trend):
    x = np.random.default_rng(0).normal(size=300_001) + 0.3
    theta = 2 * np.pi * 5.013 / 1000.0
    serial = projection.normal_equations(x, theta, 6, offset, trend)
    for blocks in (1, 3, 8):
        parallel = projection.normal_equations_parallel(x, theta, 6, offset, trend, blocks)
        np.testing.assert_allclose(parallel[0], serial[0], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(parallel[1], serial[1], rtol=1e-11, atol=1e-9)
        assert parallel[2] == pytest.approx(serial[2], rel=1e-13)


def test_a_long_record_equals_the_dense_least_squares():
    """1.6e6 samples x 13 unknowns: beyond the dense path (2e7 elements), so the normal equations' parallel pass;
    the same amplitudes and phases as numpy's lstsq on the whole regressor to 1e-10."""
    n, fs = 1_600_000, 1000.0
    assert n >= PARALLEL_SAMPLES
    t = np.arange(n) / fs
    amplitudes = np.array([4.0, 0.4, 0.35, 0.2, 0.58, 0.33])
    phases = np.array([0.1, 0.9, -2.1, 0.4, 2.6, -1.3])
    x = 0.05 + sum(a * np.sin(2 * np.pi * 5.0 * (k + 1) * t + p) for k, (a, p) in enumerate(zip(amplitudes, phases)))
    x = x + 0.01 * np.random.default_rng(1).normal(size=n)
    e = st.estimate(x, fs, f0=5.0, method="ls")
    h = st.regressor(t, 5.0, 6, offset=True)
    w = np.linalg.lstsq(h, x, rcond=None)[0][:12]
    dense_a, dense_p = st.weights_to_amplitude_phase(w)
    np.testing.assert_allclose(e.amplitudes, dense_a, rtol=1e-10)
    np.testing.assert_allclose(e.phases, dense_p, atol=1e-10)
