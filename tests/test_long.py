"""Long records: the block moments give the normal equations and the joint fit of f0 the dense regressor gives."""

from __future__ import annotations

import numpy as np
import pytest

import shaketable as st
from shaketable import blocksums
from shaketable.estimators._base import PARALLEL_SAMPLES


def test_moments_of_chunks_are_the_moments_of_the_record():
    """A record read in chunks on block boundaries has the moments it has whole (to rounding of the matrix
    product: 1e-15), so a streamed or distributed estimate is the in-memory one."""
    n, fs = 1_000_003, 1000.0
    x = np.random.default_rng(2).normal(size=n)
    theta = 2 * np.pi * 5.0 / fs
    whole = blocksums.chunk_moments(x, 0, n, theta, 6, 3, 1024)
    parts = blocksums.concatenate(blocksums.chunk_moments(x[a:a + 300 * 1024], a, n, theta, 6, 3, 1024)
                                  for a in range(0, n, 300 * 1024))
    assert parts.length == n and parts.energy == pytest.approx(whole.energy, rel=1e-14)
    np.testing.assert_allclose(parts.C, whole.C, rtol=0, atol=1e-14 * np.abs(whole.C).max())
    with pytest.raises(ValueError, match="block boundary"):
        blocksums.chunk_moments(x[5:100], 5, n, theta, 6, 0, 1024)


def test_gauss_newton_on_moments_is_the_dense_gauss_newton():
    """The joint fit of f0 on the block moments (Taylor's series from a theta0 1e-5 Hz off) reaches the f0 the
    dense Gauss-Newton on the whole regressor reaches, to 1e-14 relative."""
    from shaketable.frequency import gauss_newton_f0

    n, fs, f0 = 400_003, 1000.0, 5.0031
    t = np.arange(n) / fs
    x = 0.3 + 4 * np.sin(2 * np.pi * f0 * t + 0.2) + 0.4 * np.sin(4 * np.pi * f0 * t + 1) + 0.001 * t
    x += 0.01 * np.random.default_rng(1).normal(size=n)
    start = f0 - 1e-5
    moments = blocksums.chunk_moments(x, 0, n, 2 * np.pi * start / fs, 6, 3, 1024)
    found, iterations, reach = blocksums.gauss_newton(moments, start, fs, harmonics=6, offset=True, detrend=True)
    dense, _ = gauss_newton_f0(x, fs, start, harmonics=6, offset=True, detrend=True)
    assert found == pytest.approx(dense, rel=1e-14)
    assert abs(found - f0) < 1e-5 and iterations < 10 and reach < blocksums.TAYLOR_LIMIT


def test_a_long_record_equals_the_dense_least_squares():
    """1.6e6 samples x 13 unknowns: beyond the dense path (2e7 elements), so the block moments;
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
