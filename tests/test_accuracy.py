"""The Cramer-Rao bound and the Monte Carlo study of `reproduce crb`."""

import json
import math

import numpy as np
import pytest

from shaketable.accuracy import crb, crb_study
from shaketable.cli import main
from shaketable.errors import InvalidParameterError

N, FS, F0, A, SIGMA = 1000, 1000.0, 5.0, 2.0, 0.3


def test_single_tone_bounds_are_the_textbook_ones():
    amp_std, ph_std = crb([A], [0.7], f0=F0, fs=FS, n_samples=N, noise_std=SIGMA)
    # Whole periods, offset estimated: var(A) = 2 sigma^2 / N, var(phi) = 2 sigma^2 / (N A^2).
    assert amp_std[0] == pytest.approx(math.sqrt(2 / N) * SIGMA, rel=1e-3)
    assert ph_std[0] == pytest.approx(math.sqrt(2 / N) * SIGMA / A, rel=1e-3)


def test_unknown_f0_bound_on_f0_is_the_textbook_one():
    _, _, f0_std = crb([A], [0.0], f0=F0, fs=FS, n_samples=N, noise_std=SIGMA, f0_known=False)
    omega_var = 24 * SIGMA**2 / (A**2 * N * (N**2 - 1))  # rad^2 / sample^2, real tone (Kay 1993, eq. 3.41)
    assert f0_std == pytest.approx(math.sqrt(omega_var) * FS / (2 * math.pi), rel=0.02)


def test_unknown_f0_only_widens_the_bounds():
    known = crb([4.0, 0.5, 0.2], [0.1, 1.0, -2.0], f0=F0, fs=FS, n_samples=N, noise_std=SIGMA)
    unknown = crb([4.0, 0.5, 0.2], [0.1, 1.0, -2.0], f0=F0, fs=FS, n_samples=N, noise_std=SIGMA, f0_known=False)
    assert np.all(unknown[0] >= known[0] * (1 - 1e-12)) and np.all(unknown[1] > known[1])


@pytest.mark.parametrize("kwargs, match", [
    ({"amplitudes": [1.0, 0.0], "phases": [0.0, 0.0]}, "amplitude > 0"),
    ({"amplitudes": [1.0], "phases": [0.0, 1.0]}, "same length"),
    ({"noise_std": 0.0}, "noise_std"),
    ({"n_samples": 3}, "n_samples"),
])
def test_bad_bound_arguments(kwargs, match):
    args = {"amplitudes": [1.0], "phases": [0.0], "f0": F0, "fs": FS, "n_samples": N, "noise_std": SIGMA} | kwargs
    with pytest.raises(InvalidParameterError, match=match):
        crb(args.pop("amplitudes"), args.pop("phases"), **args)


def test_least_squares_scatter_meets_the_bound():
    study = crb_study(trials=300, snrs=(20.0,), methods={"known": ("ls", "sa"), "unknown": ("ls",)})
    for case, method in (("known", "ls"), ("known", "sa"), ("unknown", "ls")):
        amp, ph = study.ratios[case][20.0][method]
        # 300 trials: the ratio of standard deviations scatters by about 4 %.
        assert np.all((amp > 0.85) & (amp < 1.15)) and np.all((ph > 0.85) & (ph < 1.15)), (case, method, amp, ph)
    np.testing.assert_allclose(study.ratios["known"][20.0]["sa"][0], study.ratios["known"][20.0]["ls"][0], rtol=1e-6)


def test_the_study_is_repeatable():
    a = crb_study(trials=12, snrs=(10.0,), methods={"known": ("sa tracker",)}, seed=4)
    b = crb_study(trials=12, snrs=(10.0,), methods={"known": ("sa tracker",)}, seed=4)
    np.testing.assert_array_equal(a.ratios["known"][10.0]["sa tracker"][1], b.ratios["known"][10.0]["sa tracker"][1])


def test_cli_reproduce_crb(capsys):
    assert main(["reproduce", "crb", "--trials", "12", "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["trials"] == 12 and d["snr_db"] == [10.0, 20.0, 40.0] and d["target"] == 1.1
    assert set(d["cases"]) == {"known", "unknown"}
    assert set(d["cases"]["known"]["40.0"]) == {"sa", "ls", "fft", "rls tracker", "sa tracker"}
    assert len(d["cases"]["unknown"]["10.0"]["sa"]["phase_ratio"]) == 6
    assert main(["reproduce", "crb", "--trials", "12", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "Cramer-Rao" in out and "found (5.07 Hz)" in out


@pytest.mark.parametrize("argv, match", [
    (["reproduce", "crb", "--trials", "0"], "trials"),
    (["reproduce", "table2", "--trials", "10"], "apply to crb"),
])
def test_cli_reproduce_crb_bad_input(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err
