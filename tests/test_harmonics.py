import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from shaketable import (
    HarmonicEstimate,
    amplitude_phase_to_weights,
    regressor,
    synthesize,
    weights_to_amplitude_phase,
    wrap_phase,
)
from shaketable.errors import InvalidParameterError

from .conftest import assert_phase_close


def test_regressor_columns_follow_eq9():
    t = np.linspace(0, 1.3, 777)
    h = regressor(t, 5.3, 4)
    for n in range(1, 5):
        np.testing.assert_allclose(h[:, 2 * n - 2], np.sin(2 * np.pi * 5.3 * n * t), rtol=0, atol=1e-13)
        np.testing.assert_allclose(h[:, 2 * n - 1], np.cos(2 * np.pi * 5.3 * n * t), rtol=0, atol=1e-13)
    assert h.shape == (777, 8)


def test_regressor_offset_column_is_last_and_ones():
    h = regressor(np.arange(10) / 100.0, 3.0, 2, offset=True)
    assert h.shape == (10, 5)
    np.testing.assert_array_equal(h[:, -1], 1.0)


amplitude = st.floats(min_value=1e-3, max_value=1e3)
phase = st.floats(min_value=-math.pi, max_value=math.pi, exclude_min=True)


@given(st.lists(st.tuples(amplitude, phase), min_size=1, max_size=8))
def test_amplitude_phase_weight_round_trip(pairs):
    amps = np.array([p[0] for p in pairs])
    phis = np.array([p[1] for p in pairs])
    w = amplitude_phase_to_weights(amps, phis)
    a2, p2 = weights_to_amplitude_phase(w)
    np.testing.assert_allclose(a2, amps, rtol=1e-12, atol=0)
    assert_phase_close(p2, phis, atol=1e-12)
    assert np.all(p2 > -math.pi) and np.all(p2 <= math.pi)


def test_phase_is_quadrant_safe_atan2_not_tan():
    # Phases in all four quadrants: tan(x2/x1) (eq. 12 as printed) would get these wrong.
    phis = np.array([0.3, 2.5, -2.5, -0.3])
    _, p = weights_to_amplitude_phase(amplitude_phase_to_weights(np.ones(4), phis))
    np.testing.assert_allclose(p, phis, rtol=0, atol=1e-15)


def test_phase_minus_pi_is_reported_as_pi():
    _, p = weights_to_amplitude_phase(np.array([-1.0, -0.0]))
    assert p[0] == math.pi


def test_wrap_phase_interval():
    x = np.array([-3 * math.pi, -math.pi, 0.0, math.pi, 3 * math.pi + 0.1])
    np.testing.assert_allclose(wrap_phase(x), [math.pi, math.pi, 0.0, math.pi, -math.pi + 0.1], atol=1e-12)


def test_synthesize_is_sum_of_sines_of_eq5():
    t = np.arange(500) / 1000.0
    amps, phis = np.array([2.0, 0.5, 0.25]), np.array([0.1, -1.0, 2.0])
    expected = 0.7 + sum(a * np.sin(2 * np.pi * 7.0 * n * t + p) for n, (a, p) in enumerate(zip(amps, phis), 1))
    got = synthesize(t, amplitude_phase_to_weights(amps, phis), 7.0, offset=0.7)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)


def test_synthesize_single_orders_add_up_to_the_whole():
    t = np.arange(300) / 1000.0
    w = amplitude_phase_to_weights([3.0, 1.0, 0.5], [0.0, 1.0, -1.0])
    parts = sum(synthesize(t, w, 5.0, order=n) for n in (1, 2, 3))
    np.testing.assert_allclose(parts, synthesize(t, w, 5.0), rtol=0, atol=1e-13)
    np.testing.assert_allclose(
        synthesize(t, w, 5.0, order=[1, 3]), synthesize(t, w, 5.0, order=1) + synthesize(t, w, 5.0, order=3), atol=1e-13
    )


@pytest.mark.parametrize("order", [0, 4, [1, 7], 1.5])
def test_synthesize_rejects_bad_order(order):
    with pytest.raises(InvalidParameterError, match="order"):
        synthesize(np.zeros(3), np.ones(6), 5.0, order=order)


def _estimate(**kw):
    args = dict(weights=amplitude_phase_to_weights([4.0, 0.4], [0.2, -1.0]), f0=5.0, fs=1000.0, n_samples=1000)
    args.update(kw)
    return HarmonicEstimate(**args)


def test_estimate_is_frozen_and_weights_read_only():
    est = _estimate()
    with pytest.raises(AttributeError):
        est.f0 = 6.0
    with pytest.raises(ValueError):
        est.weights[0] = 1.0


def test_estimate_derived_quantities():
    est = _estimate(offset=0.1)
    np.testing.assert_allclose(est.amplitudes, [4.0, 0.4], rtol=1e-14)
    np.testing.assert_allclose(est.phases, [0.2, -1.0], rtol=1e-14)
    np.testing.assert_allclose(est.frequencies, [5.0, 10.0])
    assert est.thd == pytest.approx(0.1, rel=1e-14)
    assert est.reconstruct().shape == (1000,)
    t = np.array([0.0])
    assert est.reconstruct(t)[0] == pytest.approx(0.1 + 4 * math.sin(0.2) + 0.4 * math.sin(-1.0), rel=1e-14)
    d = est.to_dict()
    assert [h["order"] for h in d["harmonics"]] == [1, 2]
    assert d["thd"] == pytest.approx(0.1)


def test_estimate_rejects_odd_weights():
    with pytest.raises(InvalidParameterError, match="even length"):
        _estimate(weights=np.ones(3))


# --- one layout of h(k): every implementation of eq. (9) against harmonics.regressor -------------------------------
# The sin/cos order of the regressor is written in harmonics.py (SIN, COS, COLUMN_PHASORS) and implemented again
# where speed asks for it: the kernels' harmonic_row, the Dirichlet-kernel normal equations of the frequency search,
# the block moments of long records, the FFT's bins. Each path below builds h(k) (or H'H, H'a, or the weights they
# give) its own way; a change of order in any one of them fails here.
LAYOUT_N, LAYOUT_FS, LAYOUT_F0, LAYOUT_HARMONICS = 3001, 1000.0, 5.013, 4


def _layout_record(n=LAYOUT_N, f0=LAYOUT_F0):
    t = np.arange(n) / LAYOUT_FS
    weights = np.array([1.0, 0.2, -0.3, 0.05, 0.1, -0.07, 0.02, 0.03])
    noise = 0.01 * np.random.default_rng(7).normal(size=n)
    return t, weights, regressor(t, f0, LAYOUT_HARMONICS) @ weights + 0.4 + noise


def _compiled_rows(t, offset):
    from numba import njit

    from shaketable._kernels.primitives import harmonic_row

    @njit
    def rows(n, ratio, nh, offset):
        out = np.empty((n, 2 * nh + offset))
        for k in range(n):
            harmonic_row(k, ratio, nh, offset, out[k])
        return out

    return rows(t.size, LAYOUT_F0 / LAYOUT_FS, LAYOUT_HARMONICS, int(offset))


def _dense_normal_equations(x, offset, trend):
    from shaketable.estimators import Problem

    h = Problem(signal=x, fs=LAYOUT_FS, f0=LAYOUT_F0, harmonics=LAYOUT_HARMONICS, offset=offset, detrend=trend).design
    return h.T @ h, h.T @ x


def _projection_normal_equations(x, offset, trend):
    from shaketable._kernels import projection

    G, b, _ = projection.normal_equations(x, 2 * np.pi * LAYOUT_F0 / LAYOUT_FS, LAYOUT_HARMONICS, int(offset),
                                          int(trend))
    if trend:  # the kernel's ramp is u in [-1, 1]; the design's is t - t_mid
        scale = (x.size - 1) / (2.0 * LAYOUT_FS)
        G[-1, :] *= scale
        G[:, -1] *= scale
        b[-1] *= scale
    return G, b


def _blocksums_normal_equations(x, offset, trend, block=1024):
    from shaketable import blocksums

    theta = 2 * np.pi * LAYOUT_F0 / LAYOUT_FS
    moments = blocksums.chunk_moments(x, 0, x.size, theta, LAYOUT_HARMONICS, int(trend), block)
    sums = blocksums.sums_at(moments, theta, derivative=trend)
    G, b, _ = blocksums.normal_equations(sums, LAYOUT_HARMONICS, offset, trend, LAYOUT_FS)
    return G, b


def _blocksums_one_block(x, offset, trend):
    return _blocksums_normal_equations(x, offset, trend, block=4096)  # the record is one partial block


@pytest.mark.parametrize("offset", [False, True])
def test_compiled_harmonic_row_is_the_regressor(offset):
    t, _, _ = _layout_record()
    np.testing.assert_allclose(_compiled_rows(t, offset), regressor(t, LAYOUT_F0, LAYOUT_HARMONICS, offset=offset),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("path", [_projection_normal_equations, _blocksums_normal_equations, _blocksums_one_block],
                         ids=["projection", "blocksums", "blocksums-one-block"])
@pytest.mark.parametrize("offset, trend", [(False, False), (True, False), (True, True)])
def test_both_gram_implementations_are_the_regressors_normal_equations(path, offset, trend):
    """The compiled Dirichlet-kernel Gram (frequency search, short records) and the block moments' (long
    records) are H'H and H'a of the design harmonics.regressor builds, and so each other."""
    _, _, x = _layout_record()
    G_ref, b_ref = _dense_normal_equations(x, offset, trend)
    G, b = path(x, offset, trend)
    scale = np.abs(G_ref).max()  # entries that cancel (a ramp against a sine) are exact to the matrix's scale
    np.testing.assert_allclose(G, G_ref, rtol=1e-11, atol=1e-13 * scale)
    np.testing.assert_allclose(b, b_ref, rtol=1e-10, atol=1e-13 * np.abs(b_ref).max())
    other = _blocksums_normal_equations if path is _projection_normal_equations else _projection_normal_equations
    np.testing.assert_allclose(G, other(x, offset, trend)[0], rtol=1e-11, atol=1e-13 * scale)


def test_blocksums_f0_column_is_the_models_derivative():
    """The d/df0 column of the joint fit (block moments' f0 terms, from harmonics.weights_to_phasors) is the
    derivative of eq. (9)'s model, written out with sines and cosines."""
    from shaketable import blocksums

    t, weights, x = _layout_record()
    theta = 2 * np.pi * LAYOUT_F0 / LAYOUT_FS
    sums = blocksums.sums_at(blocksums.chunk_moments(x, 0, x.size, theta, LAYOUT_HARMONICS, 1, 1024), theta,
                             derivative=True)
    J = blocksums.augmented_gram(sums, weights, LAYOUT_HARMONICS, True, False, LAYOUT_FS)
    h = regressor(t, LAYOUT_F0, LAYOUT_HARMONICS, offset=True)
    w = 2 * np.pi * LAYOUT_F0 * t
    column = sum(2 * np.pi * n * t * (weights[2 * n - 2] * np.cos(n * w) - weights[2 * n - 1] * np.sin(n * w))
                 for n in range(1, LAYOUT_HARMONICS + 1))
    dense = np.column_stack([h, column])
    np.testing.assert_allclose(J, dense.T @ dense, rtol=1e-10, atol=1e-12 * np.abs(J).max())


def test_fft_bins_give_the_least_squares_weights():
    """On a record of whole periods the FFT estimator's bin-to-weight mapping gives the least-squares weights
    over harmonics.regressor's columns."""
    from shaketable.estimators import FourierBins, LeastSquares, Problem

    _, _, x = _layout_record(n=2000, f0=5.0)  # 10 periods: every harmonic on a bin
    problem = Problem(signal=x, fs=LAYOUT_FS, f0=5.0, harmonics=LAYOUT_HARMONICS, offset=True)
    fft, ls = FourierBins().fit(problem), LeastSquares().fit(problem)
    assert not fft.warnings
    np.testing.assert_allclose(fft.weights, ls.weights, rtol=0, atol=1e-12)
    assert fft.offset == pytest.approx(ls.offset, abs=1e-12)


def test_phasors_follow_the_regressors_columns():
    """Re(z_n e^{j n w t}) with z = weights_to_phasors(w) is harmonic n of regressor @ w; phasors_to_weights
    inverts it, and column() names the regressor's columns."""
    from shaketable.harmonics import COS, SIN, column, phasors_to_weights, weights_to_phasors

    t, weights, _ = _layout_record()
    h = regressor(t, LAYOUT_F0, LAYOUT_HARMONICS)
    z = weights_to_phasors(weights)
    for n in range(1, LAYOUT_HARMONICS + 1):
        part = h[:, [column(n, SIN), column(n, COS)]] @ weights[[column(n, SIN), column(n, COS)]]
        np.testing.assert_allclose((z[n - 1] * np.exp(1j * n * 2 * np.pi * LAYOUT_F0 * t)).real, part,
                                   rtol=0, atol=1e-13)
        np.testing.assert_allclose(h[:, column(n, SIN)], np.sin(2 * np.pi * n * LAYOUT_F0 * t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(phasors_to_weights(z), weights)
