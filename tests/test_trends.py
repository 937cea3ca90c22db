"""THD over time: the windows of a long record, f0 followed, read a chunk at a time from disk."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import shaketable.trends as trend_module
from shaketable import estimate
from shaketable.cli import main
from shaketable.diagnostics import WarningCode
from shaketable.errors import InvalidParameterError
from shaketable.trends import trend

FS = 1000.0
SHARES = np.array([0.6, 0.5, 0.4, 0.3, 0.2]) / np.linalg.norm([0.6, 0.5, 0.4, 0.3, 0.2])


def _record(seconds=600.0, snr=None, seed=0, drift=1e-3):
    """4 m/s^2 at 5 Hz drifting by ``drift``, THD ramping from 5 % to 10 %, harmonics 2..6 in fixed shares."""
    n = int(seconds * FS)
    t = np.arange(n) / FS
    f = 5.0 * (1.0 + drift * t / t[-1])
    theta = 2.0 * np.pi * np.concatenate([[0.0], np.cumsum(f[:-1])]) / FS
    thd = 0.05 + 0.05 * t / t[-1]
    x = 4.0 * np.sin(theta)
    for k, share in enumerate(SHARES):
        x = x + 4.0 * thd * share * np.sin((k + 2) * theta + 0.3 * k)
    if snr is not None:
        x = x + np.random.default_rng(seed).normal(0.0, math.sqrt(np.mean(x * x) / 10 ** (snr / 10)), n)
    return x, f, thd


def _at_centres(result, values):
    return values[np.round(0.5 * (result.start + result.end) * FS).astype(int)]


def test_noiseless_thd_within_a_hundredth_of_a_point_and_f0_followed():
    x, f, thd = _record()
    r = trend(x, FS, f0=5.0, window=1.0, harmonics=6)
    assert len(r) == 600 and not r.warnings
    assert np.max(np.abs(r.thd - _at_centres(r, thd))) <= 1e-4  # 0.01 percentage points
    assert np.max(np.abs(r.f0 - _at_centres(r, f))) < 2e-5
    assert np.max(np.abs(r.amplitudes[:, 0] - 4.0)) < 1e-3


def test_unbiased_at_40_db():
    x, _, thd = _record(snr=40.0, seed=3)
    r = trend(x, FS, f0=5.0, window=1.0, harmonics=6)
    error = r.thd - _at_centres(r, thd)
    assert abs(error.mean()) <= 0.2 * error.std()


def test_each_window_is_the_least_squares_fit_estimate_gives():
    x, _, _ = _record(seconds=20.0)
    r = trend(x, FS, f0=5.0, window=2.0, hop=0.5, harmonics=6)
    for i in (0, 7, len(r) - 1):
        a, b = int(round(r.start[i] * FS)), int(round(r.end[i] * FS))
        e = estimate(x[a:b], FS, f0=5.0, refine=True, harmonics=6, method="ls", seed=0)
        assert r.f0[i] == pytest.approx(e.f0, rel=1e-9)
        np.testing.assert_allclose(r.amplitudes[i], e.amplitudes, rtol=1e-7)
        np.testing.assert_allclose(r.phases[i], e.phases, atol=1e-7)
        assert r.residual_rms[i] == pytest.approx(e.residual_rms, rel=1e-4, abs=1e-9)
    assert r.hop == 0.5 and np.allclose(np.diff(r.start), 0.5)
    fixed = trend(x, FS, f0=5.0, window=2.0, harmonics=6, follow=False)
    assert (fixed.f0 == 5.0).all()


@pytest.mark.parametrize("kind", ["npy", "hdf5"])
def test_a_file_read_a_chunk_at_a_time_gives_the_same_numbers(tmp_path, monkeypatch, kind):
    x, _, _ = _record(seconds=60.0)
    whole = trend(x, FS, f0=5.0, window=1.0, hop=0.7)
    monkeypatch.setattr(trend_module, "CHUNK_SAMPLES", 5_000)  # windows across many chunk edges
    if kind == "npy":
        path = tmp_path / "long.npy"
        np.save(path, x)
        r = trend(path, FS, f0=5.0, window=1.0, hop=0.7)
    else:
        import h5py

        path = tmp_path / "long.h5"
        with h5py.File(path, "w") as h5:
            h5["acc"] = x
        r = trend(path, FS, f0=5.0, window=1.0, hop=0.7, channel="acc")
    assert len(r) == len(whole)
    np.testing.assert_allclose(r.thd, whole.thd, rtol=1e-9)
    # the fit stops at a step of 1e-10 f0, and a chunk's edge restarts it from the f0 alone
    np.testing.assert_allclose(r.f0, whole.f0, rtol=1e-9)


def test_cli_json_table_and_plot(tmp_path, capsys):
    x, _, _ = _record(seconds=30.0)
    path = tmp_path / "run.npy"
    np.save(path, x)
    out, png = tmp_path / "trend.parquet", tmp_path / "trend.png"
    assert main(["trend", str(path), "--fs", "1000", "--f0", "5", "--json", "-o", str(out), "--plot", str(png),
                 "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["windows"]) == 30
    assert set(d["windows"][0]) == {"start", "end", "f0", "harmonics", "thd", "distortion", "residual_rms"}
    assert set(d["windows"][0]["harmonics"][0]) == {"order", "frequency", "amplitude", "phase"}
    import pandas as pd

    frame = pd.read_parquet(out)
    assert len(frame) == 30 and {"start", "f0", "thd", "A1", "phi6"} <= set(frame.columns)
    assert png.stat().st_size > 10_000
    assert main(["trend", str(path), "--fs", "1000", "--f0", "auto", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "30 windows of 1 s every 1 s" in text and "THD_F" in text


@pytest.mark.parametrize("argv, message", [
    (["--window", "0.3"], "at least 2 are needed"),
    (["--hop", "0"], "hop=0"),
    (["--hop", "-1"], "hop=-1"),
    (["--window", "100"], "longer than the record"),
    (["--harmonics", "200"], "Nyquist"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    path = tmp_path / "run.npy"
    np.save(path, _record(seconds=10.0)[0])
    out = tmp_path / "t.csv"
    assert main(["trend", str(path), "--fs", "1000", "--f0", "5", "-o", str(out), "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_a_npy_without_fs_is_refused(tmp_path):
    path = tmp_path / "run.npy"
    np.save(path, np.zeros(100))
    with pytest.raises(InvalidParameterError, match="give fs"):
        trend(path, f0=5.0)


def test_an_interrupted_trend_keeps_its_windows_and_the_same_call_finishes_it(tmp_path, monkeypatch):
    x, _, _ = _record(seconds=60.0)
    path = tmp_path / "long.npy"
    np.save(path, x)
    monkeypatch.setattr(trend_module, "CHUNK_SAMPLES", 10_000)  # six chunks
    whole = trend(path, FS, f0=5.0)
    journal = tmp_path / "t.journal"
    calls = []

    def stop_after_two(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        trend(path, FS, f0=5.0, journal=journal, progress=stop_after_two)
    assert len(journal.read_text().splitlines()) == 3  # the settings and two chunks
    seen = []
    again = trend(path, FS, f0=5.0, journal=journal, progress=lambda done, total: seen.append(done))
    assert seen[0] == calls[-1]  # started where the first run stopped
    np.testing.assert_array_equal(again.thd, whole.thd)
    np.testing.assert_array_equal(again.f0, whole.f0)
    with pytest.raises(InvalidParameterError, match="other settings"):
        trend(path, FS, f0=5.0, window=2.0, journal=journal)


def test_cli_output_journal_is_removed_when_done_and_workers(tmp_path, capsys):
    path = tmp_path / "run.npy"
    np.save(path, _record(seconds=40.0)[0])
    out = tmp_path / "t.csv"
    assert main(["trend", str(path), "--fs", "1000", "--f0", "5", "-o", str(out), "--quiet", "--workers", "1"]) == 0
    assert out.exists() and not (tmp_path / "t.csv.journal").exists()
    capsys.readouterr()
    one = trend(path, FS, f0=5.0, workers=1)
    two = trend(path, FS, f0=5.0, workers=2)  # 40 s: too short for a pool, fitted here as with one
    np.testing.assert_array_equal(one.thd, two.thd)
    assert main(["trend", str(path), "--fs", "1000", "--f0", "5", "--workers", "0"]) == 2


def test_noise_has_no_fundamental_and_json_survives_nan(tmp_path, capsys):
    noise = np.random.default_rng(0).normal(size=20_000)
    r = trend(noise, FS, f0=5.0)
    assert np.isnan(r.thd).all() and "fundamental_missing" in [w.code.value for w in r.warnings]
    json.dumps(r.to_dict(), allow_nan=False)  # NaN as null
    # f0 steps from 5 to 7 Hz at 10 s: a step, not a drift, that windows following f0 from 5 Hz cannot fit
    stepped = np.concatenate([np.sin(2 * np.pi * 5 * np.arange(10_000) / FS),
                              np.sin(2 * np.pi * 7 * np.arange(10_000) / FS)])
    s = trend(stepped, FS, f0=5.0)
    json.dumps(s.to_dict(), allow_nan=False)
    failed = np.isnan(s.f0)
    assert failed.any() and not failed[s.end <= 10.0].any()  # the windows before the step are fitted
    (note,) = [w for w in s.warnings if w.code == WarningCode.NOT_CONVERGED]
    assert f"{failed.sum()} of {len(s)} windows could not be fitted (the first at {s.start[failed][0]:g} s)" \
        in note.message


def test_a_large_offset_costs_no_digits():
    x, _, _ = _record(seconds=10.0, snr=60.0, seed=2)
    plain = trend(x, FS, f0=5.0)
    offset = trend(x + 1e4, FS, f0=5.0)
    np.testing.assert_allclose(offset.residual_rms, plain.residual_rms, rtol=1e-3)
    np.testing.assert_allclose(offset.thd, plain.thd, rtol=1e-9)


def test_a_journal_cut_mid_line_and_a_stale_one(tmp_path, monkeypatch):
    x, _, _ = _record(seconds=60.0)
    monkeypatch.setattr(trend_module, "CHUNK_SAMPLES", 10_000)
    journal = tmp_path / "t.journal"
    whole = trend(x, FS, f0=5.0)
    trend(x, FS, f0=5.0, journal=journal)
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join(lines[:3]) + "\n" + lines[3][: len(lines[3]) // 2])  # cut mid-line
    again = trend(x, FS, f0=5.0, journal=journal)
    np.testing.assert_array_equal(again.thd, whole.thd)
    assert all(json.loads(line) for line in journal.read_text().splitlines())  # every line whole again
    with pytest.raises(InvalidParameterError, match="another record"):
        trend(x * 1.01, FS, f0=5.0, journal=journal)  # the same length, other samples


def test_nan_in_a_later_chunk_names_its_sample_and_leaves_no_journal(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(trend_module, "CHUNK_SAMPLES", 10_000)
    x, _, _ = _record(seconds=40.0)
    x[30_123] = np.nan
    path = tmp_path / "bad.npy"
    np.save(path, x)
    out = tmp_path / "t.csv"
    assert main(["trend", str(path), "--fs", "1000", "--f0", "5", "-o", str(out), "--quiet"]) == 2
    assert "sample 30123" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "t.csv.journal").exists()
