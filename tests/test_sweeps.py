"""Swept-sine analysis: the harmonics through a sweep, from its law or from a drive channel."""

import json
import math

import numpy as np
import pytest

from shaketable import sweep
from shaketable.cli import main
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidParameterError, InvalidSignalError
from shaketable.sweeps import sweep_duration, sweep_phase

FS = 2000.0
PHASES = (0.1, 0.9, -2.1, 0.4, 2.6, -1.3)


def _resonance(f, f0=20.0, q=3.0):
    return 1.0 / np.sqrt((1.0 - (f / f0) ** 2) ** 2 + (f / (q * f0)) ** 2)


def _record(rate, law="log", f1=2.0, f2=50.0, pre=1.5, post=1.0, noise=0.0, seed=0):
    """A sweep whose harmonics vary with frequency as a resonance makes them (A3 and A5 pass one at 20 Hz)."""
    n = int((pre + sweep_duration(f1, f2, rate, law) + post) * FS)
    t = np.arange(n) / FS
    theta, f = sweep_phase(t, f_start=f1, f_end=f2, rate=rate, law=law, start_time=pre)
    amps = [4.0 + 0 * f, 0.4 + 0 * f, 0.1 * _resonance(3 * f), 0.2 + 0 * f, 0.15 * _resonance(5 * f), 0.3 * f / 50]
    x = 0.05 + sum(a * np.sin((k + 1) * theta + PHASES[k]) for k, a in enumerate(amps))
    x = x + noise * np.random.default_rng(seed).normal(size=n)
    return x, theta, np.array(amps)


def _errors(result, amps):
    worst_a = worst_thd = 0.0
    for p in result.points:
        k = int(round(p.time * FS))
        true = amps[:, k]
        worst_a = max(worst_a, float(np.nanmax(np.abs(p.amplitudes - true))) / true[0])
        worst_thd = max(worst_thd, abs(p.thd - math.sqrt(np.sum(true[1:] ** 2)) / true[0]))
    return worst_a, worst_thd


@pytest.mark.parametrize("rate", [1.0, 4.0])
def test_log_sweep_from_its_law_noiseless(rate):
    x, _, amps = _record(rate)
    r = sweep(x, FS, f_start=2.0, f_end=50.0, rate=rate)
    assert r.start_time == pytest.approx(1.5, abs=1e-6)  # found from the record
    worst_a, worst_thd = _errors(r, amps)
    assert worst_a <= 1e-3 and worst_thd <= 5e-4  # within 1e-3 of A1, THD within 0.05 points
    assert len(r.points) >= 45 and r.f0.min() < 2.3 and r.f0.max() > 45
    np.testing.assert_allclose([p.phases[0] for p in r.points], PHASES[0], atol=1e-4)  # relative to theta(t_c)


@pytest.mark.parametrize("rate", [1.0, 4.0])
def test_log_sweep_from_a_drive_noiseless(rate):
    x, theta, amps = _record(rate)
    r = sweep(x, FS, drive=2.0 * np.sin(theta + 0.3))
    worst_a, worst_thd = _errors(r, amps)
    assert worst_a <= 1e-3 and worst_thd <= 5e-4
    assert all(abs(p.gain - 2.0) < 1e-3 and abs(p.phase_lag - (PHASES[0] - 0.3)) < 1e-3 for p in r.points)
    assert r.source == "drive" and r.start_time is None and len(r.points) >= 45


def test_linear_law():
    x, _, amps = _record(0.5, law="linear", f1=5.0, f2=40.0)
    r = sweep(x, FS, f_start=5.0, f_end=40.0, rate=0.5, law="linear", step=5.0)
    # 5 and 40 Hz are left out: their windows reach over the sweep's start and end
    assert [round(p.f0, 6) for p in r.points] == [10, 15, 20, 25, 30, 35]
    assert WarningCode.POINTS_LEFT_OUT in codes(r.warnings)
    assert _errors(r, amps)[0] <= 1e-3


def test_noisy_sweep_is_as_good_as_the_attainable():
    # At 40 dB against the fundamental: each point's errors within 3x those of plain least squares with the
    # true phase law over the same window (what could be had knowing the law exactly).
    x, theta, amps = _record(1.0, noise=4.0 / math.sqrt(2) / 100, seed=3)
    r = sweep(x, FS, f_start=2.0, f_end=50.0, rate=1.0, points=30)
    ours, attainable = [], []
    for p in r.points:
        a, b, k = int(round(p.start * FS)), int(round(p.end * FS)), int(round(p.time * FS))
        th = theta[a:b]
        h = np.column_stack([np.ones(b - a)] + [f(n * th) for n in range(1, 7) for f in (np.sin, np.cos)])
        c, *_ = np.linalg.lstsq(h, x[a:b], rcond=None)
        ls = np.hypot(c[1::2], c[2::2])
        attainable.append(ls - amps[:, k])
        ours.append(p.amplitudes - amps[:, k])
    rms_ours = float(np.sqrt(np.mean(np.square(ours))))
    rms_ls = float(np.sqrt(np.mean(np.square(attainable))))
    assert rms_ours <= 3.0 * rms_ls


def test_result_table_and_plot(tmp_path):
    x, _, _ = _record(4.0)
    r = sweep(x, FS, f_start=2.0, f_end=50.0, rate=4.0, points=12)
    frame = r.to_dataframe()
    assert list(frame.columns[:7]) == ["time", "f0", "thd", "thd_u", "distortion", "gain", "phase_lag"]
    assert {"A1", "A6", "phi1", "phi6"} <= set(frame.columns) and len(frame) == len(r.points)
    d = r.to_dict()
    assert set(d["points"][0]) >= {"f0", "harmonics", "thd", "distortion", "gain", "phase_lag"}
    assert set(d["points"][0]["harmonics"][0]) == {"order", "frequency", "amplitude", "amplitude_u", "phase", "phase_u"}
    json.dumps(d, allow_nan=False)
    r.plot(path=tmp_path / "s.png")
    assert (tmp_path / "s.png").stat().st_size > 10_000
    r.write(tmp_path / "p.csv")
    r.write(tmp_path / "p.parquet")
    import pandas as pd

    assert len(pd.read_parquet(tmp_path / "p.parquet")) == len(r.points)


def test_a_sweep_that_leaves_the_record_and_points_that_do_not_fit_are_said():
    x, _, _ = _record(4.0)
    cut = x[: x.size // 2]
    r = sweep(cut, FS, f_start=2.0, f_end=50.0, rate=4.0, start_time=1.5)
    assert {WarningCode.SWEEP_OUTSIDE_RECORD, WarningCode.POINTS_LEFT_OUT} <= codes(r.warnings)
    assert max(p.end for p in r.points) <= cut.size / FS


@pytest.mark.parametrize("kwargs, match", [
    ({}, "sweep law"),
    ({"f_start": 2.0, "f_end": 50.0, "rate": 0.0}, "rate"),
    ({"f_start": 2.0, "f_end": 50.0, "rate": -1.0}, "rate"),
    ({"f_start": 2.0, "f_end": 2.0, "rate": 1.0}, "dwell"),
    ({"f_start": 2.0, "f_end": 50.0, "rate": 1.0, "law": "cubic"}, "law"),
    ({"f_start": 2.0, "f_end": 50.0, "rate": 1.0, "periods": 1.0}, "periods"),
    ({"f_start": 2.0, "f_end": 50.0, "rate": 1.0, "points": 5, "step": 1.0}, "not both"),
    ({"drive": np.ones(10), "f_start": 2.0}, "leave f_start"),
    ({"drive": np.ones(10)}, "samples"),
])
def test_bad_sweep_options(kwargs, match):
    x, _, _ = _record(4.0)
    with pytest.raises(InvalidParameterError, match=match):
        sweep(x, FS, **kwargs)


def test_bad_sweep_signals():
    x, _, _ = _record(4.0)
    with pytest.raises(InvalidSignalError, match="no tone"):
        sweep(x, FS, drive=np.zeros(x.size))
    with pytest.raises(InvalidSignalError, match="sweeps between"):
        sweep(x, FS, f_start=100.0, f_end=200.0, rate=1.0)


def _file(tmp_path):
    x, theta, _ = _record(4.0)
    path = tmp_path / "sweep.csv"
    t = np.arange(x.size) / FS
    np.savetxt(path, np.column_stack([t, 2.0 * np.sin(theta), x]), delimiter=",",
               header="time [s],drive [V],accel [m/s^2]", comments="", fmt="%.17g")
    return path


def test_cli_law_and_drive(tmp_path, capsys):
    path = _file(tmp_path)
    assert main(["sweep", str(path), "--channel", "accel", "--from", "2", "--to", "50", "--rate", "4",
                 "--points", "5"]) == 0
    out = capsys.readouterr().out
    assert "log sweep 2 -> 50 Hz at 4 oct/min, starting at 1.5 s" in out and "THD_F" in out and "m/s^2" in out
    assert main(["sweep", str(path), "--channel", "accel", "--drive", "drive", "--json", "-o",
                 str(tmp_path / "t.csv"), "--plot", str(tmp_path / "s.png")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["source"] == "drive" and d["drive_channel"] == "drive" and d["unit"] == "m/s^2"
    assert all(abs(p["gain"] - 2.0) < 1e-3 for p in d["points"])
    assert (tmp_path / "t.csv").read_text().startswith("time,f0,thd,thd_u,distortion,gain,phase_lag,A1")


@pytest.mark.parametrize("extra, match", [
    ([], "give --drive"),
    (["--drive", "drive", "--from", "2"], "leave out"),
    (["--from", "2", "--to", "50", "--rate", "4", "--points", "3", "--step", "1"], "not both"),
    (["--from", "2", "--to", "50", "--rate", "4", "-o", "x.txt"], ".csv or .parquet"),
    (["--from", "2", "--to", "50", "--rate", "0"], "rate"),
    (["--drive", "accel"], "analysed channel itself"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, match):
    path = _file(tmp_path)
    assert main(["sweep", str(path), "--channel", "accel"] + extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]


def test_each_point_carries_its_standard_uncertainty():
    """Over 16 noisy sweeps (40 dB, 4 octave/min), the truth of every harmonic's amplitude lies within +-2u at
    92-98 % of the points (the window's least-squares covariance; the phase law is found from the record)."""
    hits = total = 0
    thd_hits = 0
    for seed in range(16):
        x, _, amps = _record(4.0, noise=4.0 / math.sqrt(2) / 100, seed=100 + seed)
        r = sweep(x, FS, f_start=2.0, f_end=50.0, rate=4.0, points=20)
        for p in r.points:
            true = amps[:, int(round(p.time * FS))]
            ok = np.isfinite(p.amplitude_u)
            hits += int(np.sum(np.abs(p.amplitudes[ok] - true[ok]) <= 2 * p.amplitude_u[ok]))
            total += int(ok.sum())
            thd_hits += abs(p.thd - math.sqrt(np.sum(true[1:] ** 2)) / true[0]) <= 2 * p.thd_u
    assert 0.92 <= hits / total <= 0.98, hits / total
    assert 0.90 <= thd_hits / (16 * len(r.points)) <= 0.99
    d = r.to_dict()["points"][0]
    assert d["harmonics"][0]["amplitude_u"] == pytest.approx(r.points[0].amplitude_u[0]) and d["thd_u"] > 0
    assert {"A1_u", "phi6_u", "thd_u"} <= set(r.to_dataframe().columns)


def test_point_uncertainty_survives_a_large_offset():
    x, _, amps = _record(4.0, noise=1e-3, seed=5)
    plain = sweep(x, FS, f_start=2.0, f_end=50.0, rate=4.0, points=6)
    offset = sweep(x + 1e5, FS, f_start=2.0, f_end=50.0, rate=4.0, points=6)
    for p, q in zip(plain.points, offset.points):
        np.testing.assert_allclose(q.amplitude_u, p.amplitude_u, rtol=0.05)
