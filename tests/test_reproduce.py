"""The reproductions computed by the code against the paper's tables, each within a stated tolerance."""

import numpy as np
import pytest

from shaketable import paper, reproduce
from shaketable.harmonics import wrap_phase


@pytest.mark.parametrize("method", ["sa", "ls"])
def test_table2_is_reproduced(method):
    result = reproduce.table2(method=method)
    e = result.estimate
    assert e.method == method and e.n_samples == 1000 and e.fs == paper.TABLE2_FS
    # The noiseless section-5 signal: our estimate is the given harmonics to 1e-9 (SA reaches the LS optimum) ...
    np.testing.assert_allclose(e.amplitudes, paper.TABLE2_AMPLITUDES, rtol=0, atol=1e-9)
    assert np.abs(wrap_phase(e.phases - np.asarray(paper.TABLE2_PHASES))).max() <= 1e-9
    assert result.amplitude_errors.max() <= 1e-9 and result.phase_errors.max() <= 1e-9
    # ... so it agrees with the paper's printed estimates within the paper's own errors (at most 7.2e-4 in
    # amplitude, 2.8e-4 rad in phase, Table 2), and is at least 1e5 times closer to the given values.
    np.testing.assert_allclose(e.amplitudes, paper.TABLE2_PAPER_AMPLITUDES, rtol=0, atol=7.2e-4)
    assert np.abs(wrap_phase(e.phases - np.asarray(paper.TABLE2_PAPER_PHASES))).max() <= 2.8e-4
    assert result.amplitude_errors.max() <= 1e-5 * result.paper_amplitude_errors.max()


def test_table2_dict_is_the_estimate():
    result = reproduce.table2(seed=4)
    d = result.to_dict()
    assert [r["order"] for r in d["rows"]] == [1, 2, 3, 4, 5, 6]
    np.testing.assert_array_equal([r["amplitude"] for r in d["rows"]], result.estimate.amplitudes)
    np.testing.assert_array_equal([r["phase"] for r in d["rows"]], result.estimate.phases)
    assert d["max_amplitude_error"] == result.amplitude_errors.max() <= 1e-9
    assert d["seed"] == 4 and d["method"] == "sa"


def test_table3_thd_is_the_papers_truncated():
    result = reproduce.table3()
    # Eq. (14) of the paper's A1..A6 gives 22.227 %; the paper prints 22.22 %: truncated to 0.01 %, not rounded.
    assert result.thd == pytest.approx(np.sqrt(np.sum(np.square(paper.TABLE3_AMPLITUDES[1:]))) /
                                       paper.TABLE3_AMPLITUDES[0], rel=1e-12)
    assert 0 <= result.thd - paper.TABLE3_THD < 1e-4
    np.testing.assert_allclose(result.thd_r, result.thd / np.sqrt(1 + result.thd**2), rtol=1e-12)
    assert [h["amplitude"] for h in result.to_dict()["harmonics"]] == list(paper.TABLE3_AMPLITUDES)
