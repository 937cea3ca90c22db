"""Stepped sine: the dwells of a record found from its frequency track, each estimated."""

import json

import numpy as np
import pytest

from shaketable import dwells, estimate
from shaketable.cli import main
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidParameterError, InvalidSignalError

FS = 1000.0
STEPS = [(5.0, 4.0, 3.0), (10.0, 3.0, 3.0), (20.0, 2.0, 2.5), (40.0, 1.0, 2.0)]  # f0, A1, seconds


def _stepped(ring=0.5, noise=0.0, seed=0):
    """Dwells joined phase-continuously, each starting with a decaying 13 Hz ring (the settling after a step)."""
    parts, phase = [], 0.0
    for f, a, d in STEPS:
        t = np.arange(int(d * FS)) / FS
        th = phase + 2 * np.pi * f * t
        parts.append(a * np.sin(th) + 0.05 * a * np.sin(2 * th) + 0.1 * a * np.sin(3 * th + 0.4)
                     + ring * np.exp(-t / 0.1) * np.sin(2 * np.pi * 13 * t))
        phase = th[-1] + 2 * np.pi * f / FS
    x = np.concatenate(parts)
    return x + noise * np.random.default_rng(seed).normal(size=x.size)


def test_every_dwell_found_and_estimated():
    r = dwells(_stepped(), FS, harmonics=3)
    assert [round(d.f0, 6) for d in r.dwells] == [5.0, 10.0, 20.0, 40.0]
    edges = np.cumsum([0.0] + [d for _, _, d in STEPS])
    for d, (f, a, _), step, nxt in zip(r.dwells, STEPS, edges[:-1], edges[1:]):
        assert step + max(0.5, 5 / f) - 0.05 <= d.start and d.end <= nxt - 0.2 * (nxt < edges[-1])  # settled, clear
        np.testing.assert_allclose(d.estimate.amplitudes, [a, 0.05 * a, 0.1 * a], rtol=1e-4)
        assert abs(d.estimate.thd - np.hypot(0.05, 0.1)) < 1e-5
    assert codes(r.warnings) == set()


def test_a_dwell_too_short_after_settling_is_left_out_and_said():
    # 1.2 s of settling leaves the 40 Hz dwell (1.5 s before the record ends) under 0.4 s
    r = dwells(_stepped(), FS, harmonics=3, settle=1.2, min_dwell=0.4)
    kept = [round(d.f0) for d in r.dwells]
    assert 5 in kept and 40 not in kept and WarningCode.POINTS_LEFT_OUT in codes(r.warnings)
    assert "40 Hz" in " ".join(w.message for w in r.warnings)


def test_one_tone_is_one_dwell_equal_to_estimate():
    t = np.arange(4000) / FS
    x = 2.0 * np.sin(2 * np.pi * 7.3 * t) + 0.2 * np.sin(2 * np.pi * 14.6 * t)
    r = dwells(x, FS, harmonics=2)
    assert len(r.dwells) == 1
    d = r.dwells[0]
    ref = estimate(x[int(round(d.start * FS)): int(round(d.end * FS))], FS, f0=7.3, harmonics=2, method="ls",
                   refine=True, seed=0)
    np.testing.assert_allclose(d.estimate.amplitudes, ref.amplitudes, rtol=1e-12)
    assert abs(d.f0 - 7.3) < 1e-9


def test_noisy_dwells():
    r = dwells(_stepped(noise=0.02), FS, harmonics=3)
    assert [round(d.f0, 2) for d in r.dwells] == [5.0, 10.0, 20.0, 40.0]


@pytest.mark.parametrize("kwargs, match", [
    ({"tolerance": 0.0}, "tolerance"),
    ({"tolerance": 0.6}, "tolerance"),
    ({"frame": 100.0}, "frame"),
    ({"settle": -1.0}, "settle"),
    ({"min_dwell": float("nan")}, "min_dwell"),
])
def test_bad_dwell_options(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        dwells(_stepped(), FS, **kwargs)


def test_noise_has_no_dwell():
    with pytest.raises(InvalidSignalError, match="no dwell"):
        dwells(np.random.default_rng(0).normal(size=5000), FS)


def test_cli_dwells(tmp_path, capsys):
    x = _stepped()
    path = tmp_path / "stepped.csv"
    np.savetxt(path, np.column_stack([np.arange(x.size) / FS, x]), delimiter=",", header="time [s],accel [m/s^2]",
               comments="", fmt="%.17g")
    assert main(["dwells", str(path), "--harmonics", "3"]) == 0
    out = capsys.readouterr().out
    assert "4 dwells" in out and "m/s^2" in out and "40.00000" in out
    assert main(["dwells", str(path), "--json", "-o", str(tmp_path / "d.csv")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [round(w["f0"]) for w in d["dwells"]] == [5, 10, 20, 40]
    assert set(d["dwells"][0]) >= {"start", "end", "f0", "harmonics", "thd", "distortion", "warnings"}
    assert (tmp_path / "d.csv").read_text().startswith("start,end,f0,thd,distortion,A1")
    assert main(["dwells", str(path), "--tolerance", "0"]) == 2
    assert main(["dwells", str(path), "-o", str(tmp_path / "d.txt")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "tolerance" in err[0] and ".csv or .parquet" in err[1]


def test_each_dwell_against_a_reference():
    x = _stepped(ring=0.0)
    parts, phase = [], 0.0
    for f, a, d in STEPS:  # the drive: the same phase, amplitude 1, 0.25 rad ahead
        t = np.arange(int(d * FS)) / FS
        th = phase + 2 * np.pi * f * t
        parts.append(np.sin(th + 0.25))
        phase = th[-1] + 2 * np.pi * f / FS
    r = dwells(x, FS, harmonics=3, reference=np.concatenate(parts))
    for d, (_, a, _) in zip(r.dwells, STEPS):
        assert abs(d.estimate.reference["gain"] - a) < 1e-6 and abs(d.estimate.reference["phase"] + 0.25) < 1e-6
    with pytest.raises(InvalidParameterError, match="samples"):
        dwells(x, FS, reference=x[:-3])


def test_a_reference_without_the_dwells_tone_is_said_not_measured():
    t = np.arange(int(sum(d for _, _, d in STEPS) * FS)) / FS
    r = dwells(_stepped(), FS, harmonics=3, reference=np.sin(2 * np.pi * 5.0 * t))
    assert r.dwells[0].estimate.reference is not None  # 5 Hz: the reference has it
    later = r.dwells[1].estimate
    assert later.reference is None and WarningCode.FUNDAMENTAL_MISSING in codes(later.warnings)
