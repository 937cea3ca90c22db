import numpy as np
import pytest

from shaketable import paper, reproduce


def test_table2_sa_reaches_exact_values():
    result = reproduce.table2()
    assert result.estimate.method == "sa" and result.estimate.seed == 0
    assert result.amplitude_errors.max() <= 1e-9
    assert result.phase_errors.max() <= 1e-9
    # The paper's own errors, for scale (Table 2): about 7e-4 and 2.7e-4.
    assert result.paper_amplitude_errors.max() == pytest.approx(7.16e-4, abs=1e-6)
    assert result.paper_phase_errors.max() == pytest.approx(2.72e-4, abs=1e-6)


def test_table2_dict_shape():
    d = reproduce.table2(seed=4).to_dict()
    assert [r["order"] for r in d["rows"]] == [1, 2, 3, 4, 5, 6]
    assert {"given_amplitude", "given_phase", "amplitude", "phase"} <= set(d["rows"][0])
    assert d["max_amplitude_error"] <= 1e-9 and d["seed"] == 4 and d["method"] == "sa"


def test_table3_thd():
    result = reproduce.table3()
    assert result.thd == pytest.approx(paper.TABLE3_THD, abs=1e-4)
    np.testing.assert_allclose(result.thd_r, result.thd / np.sqrt(1 + result.thd**2), rtol=1e-12)
