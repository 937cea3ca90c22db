"""The `sa` estimator is annealing: it moves only by accepted random moves."""

import numpy as np
import pytest

from shaketable import estimate, paper, regressor
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidParameterError
from shaketable.estimators import SimulatedAnnealing


@pytest.fixture
def quadratic(paper_record):
    t, a, fs, f0 = paper_record
    h = regressor(t, f0, 6, offset=True)
    return h.T @ h, h.T @ a, float(a @ a), np.linalg.lstsq(h, a, rcond=None)[0]


def test_reaches_least_squares_optimum_from_zero(quadratic):
    gram, b, c, x_ls = quadratic
    x, info, _ = SimulatedAnnealing().anneal(gram, b, c, seed=7)
    assert info.converged
    np.testing.assert_allclose(x, x_ls, rtol=0, atol=1e-9)


def test_optimum_is_reached_only_through_accepted_moves(quadratic):
    gram, b, c, x_ls = quadratic
    trace = np.zeros((200_000, 2))
    x, info, n_trace = SimulatedAnnealing().anneal(gram, b, c, seed=3, trace=trace)
    assert n_trace == info.accepted < trace.shape[0]
    # Starting from zero, the final point is exactly the sum of the accepted steps.
    rebuilt = np.zeros_like(x)
    for i, d in trace[:n_trace]:
        rebuilt[int(i)] += d
    np.testing.assert_allclose(rebuilt, x, rtol=0, atol=1e-12)
    assert 0 < info.accepted < info.moves
    np.testing.assert_allclose(x, x_ls, rtol=0, atol=1e-9)


def test_initial_temperature_accepts_nearly_every_move(quadratic):
    gram, b, c, _ = quadratic
    _, info, _ = SimulatedAnnealing().anneal(gram, b, c, seed=0)
    assert info.first_stage_acceptance >= 0.8
    assert info.initial_temperature > 0


def test_small_budget_does_not_reach_the_optimum_and_says_so(paper_record):
    _, a, fs, f0 = paper_record
    est = estimate(a, fs, f0=f0, method=SimulatedAnnealing(max_moves=300), seed=0)
    assert np.abs(est.amplitudes - paper.TABLE2_AMPLITUDES).max() > 1e-3
    assert WarningCode.NOT_CONVERGED in codes(est.warnings)


def test_no_linear_solver_is_called(monkeypatch, paper_record):
    _, a, fs, f0 = paper_record
    estimate(a, fs, f0=f0, method="sa", seed=0)  # compile first, outside the patch

    def forbidden(*args, **kwargs):
        raise AssertionError("sa called a linear solver")

    from shaketable.estimation import make_problem
    from shaketable.harmonics import weights_to_amplitude_phase

    problem = make_problem(a, fs, f0=f0)
    problem.design  # the regressor is built before the patch (it solves nothing)
    for name in ("lstsq", "solve", "inv", "pinv", "cholesky", "qr", "svd", "eig", "eigh"):
        monkeypatch.setattr(np.linalg, name, forbidden)
    # The estimator itself; estimate() then runs its checks on the residual (checks.py), which do solve.
    fit = SimulatedAnnealing().fit(problem, 1)
    np.testing.assert_allclose(weights_to_amplitude_phase(fit.weights)[0], paper.TABLE2_AMPLITUDES, atol=1e-9)


def test_different_seeds_take_different_paths_to_the_same_optimum(quadratic):
    gram, b, c, x_ls = quadratic
    x1, i1, _ = SimulatedAnnealing().anneal(gram, b, c, seed=1)
    x2, i2, _ = SimulatedAnnealing().anneal(gram, b, c, seed=2)
    assert not np.array_equal(x1, x2)  # different random paths end on different last bits
    np.testing.assert_allclose(x1, x2, rtol=0, atol=1e-9)


def test_random_start_is_seeded(quadratic):
    gram, b, c, x_ls = quadratic
    sa = SimulatedAnnealing(start="random")
    x1, _, _ = sa.anneal(gram, b, c, seed=5)
    x2, _, _ = sa.anneal(gram, b, c, seed=5)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_allclose(x1, x_ls, rtol=0, atol=1e-9)


def test_seed_from_generator_is_reproducible(paper_record):
    _, a, fs, f0 = paper_record
    one = estimate(a, fs, f0=f0, seed=np.random.default_rng(9))
    two = estimate(a, fs, f0=f0, seed=np.random.default_rng(9))
    assert one.seed == two.seed
    np.testing.assert_array_equal(one.weights, two.weights)
    assert estimate(a, fs, f0=f0, seed=None).seed is not None


def test_zero_signal_gives_zero_weights():
    est = estimate(np.zeros(500), 1000.0, f0=5.0, seed=0)
    np.testing.assert_allclose(est.weights, 0.0, rtol=0, atol=1e-12)
    assert codes(est.warnings) == {WarningCode.FUNDAMENTAL_MISSING} and est.residual_rms < 1e-12  # THD undefined


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"alpha": 1.0}, "alpha"),
        ({"alpha": 0.0}, "alpha"),
        ({"sweeps": 0}, "sweeps"),
        ({"initial_acceptance": 1.5}, "initial_acceptance"),
        ({"xtol": -1.0}, "xtol"),
        ({"max_moves": 0}, "max_moves"),
        ({"start": "middle"}, "start"),
    ],
)
def test_bad_options(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        SimulatedAnnealing(**kwargs)


@pytest.mark.parametrize("scale", [1e140, 1e-200, 1.0])
def test_result_does_not_depend_on_units(scale):
    a = np.sin(2 * np.pi * 5 * np.arange(1000) / 1000.0) + 0.1 * np.cos(2 * np.pi * 10 * np.arange(1000) / 1000.0)
    est = estimate(scale * a, 1000.0, f0=5.0, seed=0)
    np.testing.assert_allclose(est.amplitudes[:2] / scale, [1.0, 0.1], rtol=1e-12)
    assert est.thd == pytest.approx(0.1, rel=1e-10)


@pytest.mark.parametrize("offset", [1e3, 1e6, 1e8])
def test_large_offset_costs_no_precision(offset):
    from shaketable.signals import harmonic_signal

    amps = [4.0, 0.4, 0.3, 0.2, 0.1, 0.05]
    _, a = harmonic_signal(amps, [0, 1, 2, 3, -1, -2], f0=5.0, fs=1000.0, duration=1.37, offset=offset)
    for method in ("sa", "ls"):
        est = estimate(a, 1000.0, f0=5.0, seed=0, method=method)
        np.testing.assert_allclose(est.amplitudes, amps, rtol=0, atol=1e-9 * max(1.0, offset / 1e3))
        assert est.offset == pytest.approx(offset, rel=1e-12)


# --------------------------------------------------------------- optimize.anneal, the black-box annealer

def _bowl(x):
    return float((x[0] - 0.3) ** 2 + 4.0 * (x[1] + 1.2) ** 2)


def test_black_box_annealing_finds_the_minimum_within_the_bounds():
    from shaketable.optimize import anneal

    seen = []
    result = anneal(lambda x: seen.append(x.copy()) or _bowl(x), [2.0, 2.0], [(-1.0, 3.0), (-2.0, 2.0)], seed=4,
                    evaluations=600)
    assert result.evaluations == len(seen) == result.history.size == 600
    assert all(-1.0 <= v[0] <= 3.0 and -2.0 <= v[1] <= 2.0 for v in seen)
    assert np.all(np.diff(result.history) <= 0) and result.history[-1] == result.fun == _bowl(result.x)
    assert 0 < result.accepted < result.evaluations
    np.testing.assert_allclose(result.x, [0.3, -1.2], rtol=0, atol=2e-2)


def test_black_box_annealing_is_seeded_by_the_kernels_generator():
    from shaketable.optimize import anneal

    one, two = (anneal(_bowl, [0.0, 0.0], [(-1.0, 3.0), (-2.0, 2.0)], seed=11, evaluations=80) for _ in range(2))
    other = anneal(_bowl, [0.0, 0.0], [(-1.0, 3.0), (-2.0, 2.0)], seed=12, evaluations=80)
    assert one.x.tobytes() == two.x.tobytes() and one.history.tobytes() == two.history.tobytes()
    assert one.x.tobytes() != other.x.tobytes()


def test_random_start_draws_from_the_kernels_generator_not_numpy_random(quadratic, monkeypatch):
    gram, b, c, x_ls = quadratic
    expected = SimulatedAnnealing(start="random").anneal(gram, b, c, seed=5).x
    monkeypatch.setattr(np.random, "default_rng", None)  # the generator numpy.random would give is not used
    np.testing.assert_array_equal(SimulatedAnnealing(start="random").anneal(gram, b, c, seed=5).x, expected)
