"""Tolerances and a verdict: the specification, its checks on estimates, dwells and sweeps, the CLI and batch."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from shaketable import HarmonicEstimate, Spec, Verdict, dwells, estimate, evaluate, sweep
from shaketable.batch import batch
from shaketable.cli import main
from shaketable.errors import InvalidParameterError, InvalidTypeError, MissingFileError
from shaketable.sweeps import sweep_phase

FS = 1000.0
AMPS = [4.0, 0.2, 0.1]  # THD_F = sqrt(0.05) / 4 = 5.59 %; A2 = 5 % of A1
CHECK_KEYS = {"name", "measured", "limit", "unit", "passed", "expected", "note"}


def _record(phase=0.5, n=2000, start=0):
    k = start + np.arange(n)
    w = 2 * np.pi * 5.0 * k / FS
    drive = 1.5 * np.sin(w + 0.2)
    accel = AMPS[0] * np.sin(w + phase) + AMPS[1] * np.sin(2 * w + 1.1) + AMPS[2] * np.sin(3 * w - 0.4)
    return drive, accel


@pytest.fixture(scope="module")
def est():
    drive, accel = _record()
    return estimate(accel, FS, f0=5.0, harmonics=3, method="ls", reference=drive)  # phase against drive: 0.3 rad


def _exact(a1, a2, phase=None, residual_rms=0.0):
    """An estimate with exactly these amplitudes (weights x_n1 = A_n, x_n2 = 0), for the boundaries."""
    ref = None if phase is None else {"channel": "drive", "gain": 1.0, "phase": phase}
    return HarmonicEstimate(weights=[a1, 0.0, a2, 0.0], f0=5.0, fs=FS, n_samples=1000, residual_rms=residual_rms,
                            reference=ref)


def _csv(path, columns: dict):
    n = len(next(iter(columns.values())))
    names = ",".join(["time [s]", *columns])
    np.savetxt(path, np.column_stack([np.arange(n) / FS, *columns.values()]), delimiter=",", header=names,
               comments="", fmt="%.17g")
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# -- the checks --------------------------------------------------------------------------------------------------


def test_every_check_passes_within_its_limit(est):
    spec = Spec(expect_amplitude=4.0, amplitude_tolerance=1.0, max_thd=6.0,
                max_harmonic={2: (6.0, True), 3: (0.11, False)}, phase_tolerance=1.0, expect_phase=math.degrees(0.3))
    v = evaluate(est, spec)
    assert isinstance(v, Verdict) and v.passed and v.outcome == "pass"
    assert [c.name for c in v.checks] == ["amplitude", "thd", "harmonic_2", "harmonic_3", "phase"]
    by = {c.name: c for c in v.checks}
    assert by["amplitude"].measured == pytest.approx(4.0, rel=1e-12) and by["amplitude"].limit == pytest.approx(0.04)
    assert by["amplitude"].expected == 4.0
    assert by["thd"].measured == pytest.approx(100 * math.sqrt(0.05) / 4, rel=1e-10) and by["thd"].unit == "%"
    assert by["harmonic_2"].measured == pytest.approx(5.0, rel=1e-10) and by["harmonic_2"].unit == "% of A1"
    assert by["harmonic_3"].measured == pytest.approx(0.1, rel=1e-10) and by["harmonic_3"].unit == ""
    assert by["phase"].measured == pytest.approx(math.degrees(0.3), abs=1e-9) and by["phase"].unit == "deg"
    d = v.to_dict()
    assert d["verdict"] == "pass" and len(d["checks"]) == 5 and all(set(c) == CHECK_KEYS for c in d["checks"])
    json.dumps(d, allow_nan=False)


@pytest.mark.parametrize("limits, failing", [
    ({"expect_amplitude": 4.2, "amplitude_tolerance": 4.0}, "amplitude"),    # 4 is 4.8 % under 4.2
    ({"expect_amplitude": 3.9, "amplitude_tolerance": 2.0}, "amplitude"),    # 2.6 % over
    ({"max_thd": 5.5}, "thd"),                                               # 5.59 %
    ({"max_harmonic": {2: (4.9, True)}}, "harmonic_2"),                      # 5 % of A1
    ({"max_harmonic": {3: (0.099, False)}}, "harmonic_3"),                   # 0.1
    ({"phase_tolerance": 5.0}, "phase"),                                     # 17.19 deg against 0
    ({"phase_tolerance": 5.0, "expect_phase": -30.0}, "phase"),
])
def test_each_kind_of_check_fails_beyond_its_limit(est, limits, failing):
    v = evaluate(est, Spec(**limits))
    assert not v.passed and v.outcome == "fail" and [c.name for c in v.failed] == [failing]
    assert v.to_dict()["verdict"] == "fail" and v.summary.startswith("FAIL: 1 of 1 check failed")


def test_a_limit_equal_to_the_measured_value_passes():
    # exactly representable: A1 = 5, A2 = 1.25: THD 25 %, A2 25 % of A1; deviations of exactly 1.0 and 90 deg
    on = _exact(5.0, 1.25, phase=math.pi / 2)
    spec = Spec(expect_amplitude=4.0, amplitude_tolerance=25.0, max_thd=25.0,
                max_harmonic={2: (25.0, True)}, phase_tolerance=90.0)
    v = evaluate(on, spec)
    assert [c.measured for c in v.checks] == [5.0, 25.0, 25.0, 90.0] and v.passed
    above = _exact(5.0 + 1e-12, 1.25 + 1e-12, phase=math.pi / 2 + 1e-12)
    assert [c.passed for c in evaluate(above, spec).checks] == [False] * 4
    assert not evaluate(_exact(5.0, 1.25 + 1e-12), Spec(max_harmonic={2: (1.25, False)})).passed
    assert evaluate(_exact(5.0, 1.25), Spec(max_harmonic={2: (1.25, False)})).passed


def test_the_phase_difference_is_wrapped():
    near_pi = _exact(1.0, 0.0, phase=math.radians(179.0))
    assert evaluate(near_pi, Spec(phase_tolerance=3.0, expect_phase=-179.0)).passed  # 358 deg apart = -2 deg
    assert not evaluate(near_pi, Spec(phase_tolerance=1.0, expect_phase=-179.0)).passed
    assert evaluate(_exact(1.0, 0.0, phase=-0.1), Spec(phase_tolerance=6.0, expect_phase=360.0)).passed


def test_thd_without_a_fundamental_fails_with_no_measured_value():
    none = _exact(0.0, 1.0, residual_rms=0.01)
    assert none.fundamental_missing
    v = evaluate(none, Spec(max_thd=1000.0, max_harmonic={2: (1000.0, True)}))
    assert not v.passed
    assert all(c.measured is None and not c.passed and "undefined" in c.note for c in v.checks)
    assert v.to_dict()["checks"][0]["measured"] is None
    assert evaluate(none, Spec(max_harmonic={2: (2.0, False)})).passed  # an absolute limit still applies


def test_no_limits_no_verdict(est):
    assert Spec().empty and evaluate(est, Spec()) is None
    assert Spec.from_options().empty


def test_what_the_estimate_cannot_check_is_refused(est):
    with pytest.raises(InvalidParameterError, match=r"harmonic 4.*only 3.*raise --harmonics to 4"):
        evaluate(est, Spec(max_harmonic={4: (1.0, True)}))
    _, accel = _record()
    plain = estimate(accel, FS, f0=5.0, harmonics=3, method="ls")
    with pytest.raises(InvalidParameterError, match="--phase-tolerance needs --reference CH"):
        evaluate(plain, Spec(phase_tolerance=5.0))
    with pytest.raises(InvalidTypeError):
        evaluate(plain, {"max_thd": 5})


@pytest.mark.parametrize("kwargs, message", [
    ({"max_thd": -1.0}, r"max_thd=-1 %.*> 0 and <= 1000 %"),
    ({"max_thd": math.nan}, r"max_thd=nan"),
    ({"max_thd": 0.0}, r"max_thd=0"),
    ({"max_thd": 1000.5}, r"<= 1000"),
    ({"amplitude_tolerance": 5.0}, r"amplitude_tolerance .*needs expect_amplitude"),
    ({"expect_amplitude": 4.0}, r"expect_amplitude .*needs amplitude_tolerance"),
    ({"expect_amplitude": -4.0, "amplitude_tolerance": 5.0}, r"expect_amplitude=-4"),
    ({"expect_amplitude": 4.0, "amplitude_tolerance": 1e4}, r"amplitude_tolerance=10000"),
    ({"max_harmonic": {1: (5.0, True)}}, r"order 1 is out of range; orders run from 2"),
    ({"max_harmonic": {3: (1001.0, True)}}, r"max_harmonic 3=1001 %"),
    ({"max_harmonic": {3: (-0.1, False)}}, r"max_harmonic 3=-0.1"),
    ({"max_harmonic": {3: (math.inf, False)}}, r"max_harmonic 3=inf"),
    ({"phase_tolerance": 181.0}, r"phase_tolerance=181 deg.*<= 180"),
    ({"phase_tolerance": 5.0, "expect_phase": 400.0}, r"expect_phase=400"),
    ({"expect_phase": 10.0}, r"expect_phase .*needs phase_tolerance"),
])
def test_impossible_limits_are_refused_naming_the_value_and_the_range(kwargs, message):
    with pytest.raises(InvalidParameterError, match=message):
        Spec(**kwargs)


def test_wrong_types_are_refused():
    with pytest.raises(InvalidTypeError):
        Spec(max_thd=True)
    with pytest.raises(InvalidTypeError):
        Spec(max_thd="5%")


# -- the specification file and the options ------------------------------------------------------------------------


def test_a_toml_specification(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text('name = "acceptance, 5 Hz"\ndescription = "table 2"\nexpect_amplitude = 4\n'
                    'amplitude_tolerance = 2.5\nmax_thd = 10\nmax_harmonic = { 2 = "5%", 3 = 0.2, 4 = "0.1" }\n'
                    'phase_tolerance = 10\nexpect_phase = -90\n')
    s = Spec.from_toml(path)
    assert (s.name, s.description, s.expect_amplitude, s.amplitude_tolerance, s.max_thd) == \
        ("acceptance, 5 Hz", "table 2", 4.0, 2.5, 10.0)
    assert dict(s.max_harmonic) == {2: (5.0, True), 3: (0.2, False), 4: (0.1, False)}
    assert (s.phase_tolerance, s.expect_phase) == (10.0, -90.0)
    assert Spec.from_dict(s.to_dict()) == s  # plain data, back
    path.write_text('max_harmonic = ["3=5%", "5 = 0.1"]\n')
    assert dict(Spec.from_toml(path).max_harmonic) == {3: (5.0, True), 5: (0.1, False)}


@pytest.mark.parametrize("text, message", [
    ("max_thd = 5\nmax_thd_pct = 3\n", (r"unknown key 'max_thd_pct'; the valid keys are expect_amplitude, "
                                         r"amplitude_tolerance, max_thd, max_harmonic, phase_tolerance, "
                                         r"expect_phase, name, description")),
    ("[limits]\nmax_thd = 5\n", r"unknown key 'limits'"),
    ("max_thd = -5\n", r"spec .*spec.toml: max_thd=-5"),
    ("max_thd = nan\n", r"max_thd=nan"),
    ("max_harmonic = { 1 = \"5%\" }\n", r"order 1 is out of range"),
    ("max_harmonic = { x = \"5%\" }\n", r"harmonic order 'x' is not an integer"),
    ("max_harmonic = { 3 = \"5%%\" }\n", r"not N=LIMIT or N=LIMIT%"),
    ("max_harmonic = [\"3=5%\", \"3=0.1\"]\n", r"harmonic 3 is given twice"),
    ("max_harmonic = [\"3=2000%\"]\n", r"3=2000 %.*<= 1000"),
    ("amplitude_tolerance = 5\n", r"needs expect_amplitude"),
    ("expect_phase = 10\n", r"expect_phase needs phase_tolerance"),
    ("name = \"nothing\"\n", r"sets no limit"),
    ("", r"sets no limit"),
    ("max_thd = \n", r"not valid TOML"),
])
def test_a_bad_specification_file_is_refused(tmp_path, text, message):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises(InvalidParameterError, match=message):
        Spec.from_toml(path)


def test_a_missing_specification_file(tmp_path):
    with pytest.raises(MissingFileError, match="no such file"):
        Spec.from_toml(tmp_path / "nope.toml")


def test_options_and_a_file_join_and_may_not_set_the_same_key(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text('max_thd = 10\nmax_harmonic = { 3 = "5%" }\n')
    s = Spec.from_options(expect_amplitude=4.0, amplitude_tolerance=5.0, max_harmonic=["5=0.1"], spec=path)
    assert (s.max_thd, s.expect_amplitude, dict(s.max_harmonic)) == (10.0, 4.0, {3: (5.0, True), 5: (0.1, False)})
    with pytest.raises(InvalidParameterError, match=r"--max-thd and max_thd in spec .* set the same limit"):
        Spec.from_options(max_thd=10.0, spec=path)  # even with the same value
    with pytest.raises(InvalidParameterError, match=r"--max-harmonic 3=... and max_harmonic 3 in spec"):
        Spec.from_options(max_harmonic=["3=1%"], spec=path)
    with pytest.raises(InvalidParameterError, match="harmonic 5 is given twice"):
        Spec.from_options(max_harmonic=["5=1%", "5=0.2"])
    with pytest.raises(InvalidParameterError, match="--expect-phase needs --phase-tolerance"):
        Spec.from_options(expect_phase=0.0)
    with pytest.raises(InvalidParameterError, match="not N=LIMIT"):
        Spec.from_options(max_harmonic=["3:5%"])


# -- dwells and sweeps -------------------------------------------------------------------------------------------


def _stepped():
    """Two dwells, 5 Hz (A1 4) and 10 Hz (A1 3), each with 5 % A2, joined phase-continuously; and a drive."""
    parts, drive, phase = [], [], 0.0
    for f, a in ((5.0, 4.0), (10.0, 3.0)):
        t = np.arange(int(3 * FS)) / FS
        th = phase + 2 * np.pi * f * t
        parts.append(a * np.sin(th + 0.3) + 0.05 * a * np.sin(2 * th))
        drive.append(np.sin(th))
        phase = th[-1] + 2 * np.pi * f / FS
    return np.concatenate(parts), np.concatenate(drive)


def test_each_dwell_is_checked_and_one_failing_dwell_fails_the_verdict():
    x, d = _stepped()
    r = dwells(x, FS, harmonics=2, reference=d)
    v = evaluate(r, Spec(expect_amplitude=4.0, amplitude_tolerance=5.0, max_harmonic={2: (5.01, True)},
                         phase_tolerance=1.0, expect_phase=math.degrees(0.3)))
    assert [p.label for p in v.parts] == ["dwell 1 (5 Hz)", "dwell 2 (10 Hz)"]
    assert [p.outcome for p in v.parts] == ["pass", "fail"] and v.outcome == "fail"
    assert [c.name for c in v.parts[1].failed] == ["amplitude"] and len(v.all_checks) == 6
    assert "in 1 of 2 parts" in v.summary
    assert evaluate(r, Spec(max_thd=5.01)).passed
    with pytest.raises(InvalidParameterError, match="no dwell has one"):
        evaluate(dwells(x, FS, harmonics=2), Spec(phase_tolerance=1.0))


def test_sweep_points_are_checked_one_by_one():
    t = np.arange(int(4 * FS)) / FS
    theta, _ = sweep_phase(t, f_start=5.0, f_end=25.0, rate=5.0, law="linear", start_time=0.0)
    x = 2.0 * np.sin(theta + 0.2) + 0.1 * np.sin(2 * theta)
    r = sweep(x, FS, drive=np.sin(theta), harmonics=2, points=5)
    v = evaluate(r, Spec(max_thd=5.01, phase_tolerance=0.5, expect_phase=math.degrees(0.2)))
    assert len(v.parts) == len(r.points) and v.passed
    assert not evaluate(r, Spec(max_harmonic={2: (4.99, True)})).passed
    law = sweep(x, FS, f_start=5.0, f_end=25.0, rate=5.0, law="linear", harmonics=2, points=5, start_time=0.0)
    with pytest.raises(InvalidParameterError, match="--drive"):
        evaluate(law, Spec(phase_tolerance=1.0))


# -- batch ---------------------------------------------------------------------------------------------------------


@pytest.fixture
def campaign(tmp_path):
    """Three files: two with a drive and an accelerometer (THD 5.59 % and 11.2 %), one without a drive."""
    folder = tmp_path / "in"
    folder.mkdir()
    for name, a2 in (("a.csv", 0.2), ("b.csv", 0.4)):
        drive, accel = _record()
        accel = accel + (a2 - 0.2) * np.sin(2 * (2 * np.pi * 5.0 * np.arange(accel.size) / FS) + 1.1)
        _csv(folder / name, {"drive [V]": drive, "accel [m/s^2]": accel})
    _, accel = _record()
    _csv(folder / "c.csv", {"accel [m/s^2]": accel})
    return folder


def test_batch_reference_gain_and_phase_and_a_file_without_it(campaign, tmp_path):
    r = batch(campaign, tmp_path / "r.parquet", f0=5.0, method="ls", harmonics=3, workers=1, reference="drive",
              spec=Spec(phase_tolerance=1.0, expect_phase=math.degrees(0.3)))
    t = r.table
    assert list(t["channel"]) == ["accel", "accel", "accel"]  # the reference is not a row against itself
    ok = t[t["status"] == "ok"]
    assert len(ok) == 2 and list(ok["verdict"]) == ["pass", "pass"]
    np.testing.assert_allclose(ok["reference_gain"], 4.0 / 1.5, rtol=1e-9)
    np.testing.assert_allclose(ok["reference_phase"], 0.3, atol=1e-9)
    bad = t[t["file"].str.endswith("c.csv")].iloc[0]
    assert bad["status"].startswith("reference channel 'drive': ") and "no column named 'drive'" in bad["status"]
    assert bad["verdict"] == "" and math.isnan(bad["reference_gain"])
    assert r.verdict == "pass" and r.errors == 1
    # without --reference every channel is a row and the reference columns are NaN
    plain = batch(campaign, tmp_path / "p.parquet", f0=5.0, method="ls", harmonics=3, workers=1).table
    assert len(plain) == 5 and plain["reference_gain"].isna().all() and (plain["verdict"] == "").all()


def test_batch_reference_edge_cases(tmp_path):
    drive, _ = _record()
    only = _csv(tmp_path / "only.csv", {"drive [V]": drive})
    t = batch([only], tmp_path / "r.csv", f0=5.0, method="ls", workers=1, reference="drive").table
    assert len(t) == 1 and "holds only the reference channel 'drive'" in t["status"].iloc[0]
    with pytest.raises(InvalidParameterError, match="not analysed against itself"):
        batch([only], tmp_path / "s.csv", f0=5.0, workers=1, channel="drive", reference="drive")
    with pytest.raises(InvalidParameterError, match="raise --harmonics"):
        batch([only], tmp_path / "s.csv", f0=5.0, workers=1, harmonics=3, spec=Spec(max_harmonic={5: (1.0, True)}))
    with pytest.raises(InvalidParameterError, match="needs --reference"):
        batch([only], tmp_path / "s.csv", f0=5.0, workers=1, spec=Spec(phase_tolerance=1.0))
    assert not (tmp_path / "s.csv").exists()


def test_a_batch_with_limits_is_computed_again_and_without_them_keeps_its_rows(campaign, tmp_path):
    out = tmp_path / "r.parquet"
    first = batch(campaign, out, f0=5.0, method="ls", harmonics=3, workers=1)
    again = batch(campaign, out, f0=5.0, method="ls", harmonics=3, workers=1)
    assert (again.computed, again.reused) == (0, 3)
    pd.testing.assert_frame_equal(again.table, first.table)
    judged = batch(campaign, out, f0=5.0, method="ls", harmonics=3, workers=1, spec=Spec(max_thd=8.0))
    assert (judged.computed, judged.reused) == (3, 0) and judged.verdict == "fail"
    renamed = batch(campaign, out, f0=5.0, method="ls", harmonics=3, workers=1, spec=Spec(max_thd=8.0, name="x"))
    assert (renamed.computed, renamed.reused) == (0, 3)  # the name is no limit


# -- the command line ----------------------------------------------------------------------------------------------


@pytest.fixture
def recording(tmp_path):
    drive, accel = _record()
    return _csv(tmp_path / "rec.csv", {"drive [V]": drive, "accel [m/s^2]": accel})


def test_estimate_exit_status_pass_fail_and_bad_input(recording, capsys):
    base = ["estimate", recording, "--channel", "accel", "--f0", "5", "--method", "ls", "--harmonics", "3"]
    code, out, _ = run(capsys, *base, "--max-thd", "6", "--max-harmonic", "2=5.5%", "--max-harmonic", "3=0.2",
                       "--expect-amplitude", "4", "--amplitude-tolerance", "1")
    assert code == 0
    lines = out.splitlines()
    assert lines[lines.index(next(x for x in lines if x.startswith("check"))) + 1].split()[:5] == \
        ["A1", "4", "m/s^2", "4", "+-"]
    assert any(x.startswith("THD_F") and x.rstrip().endswith("pass") for x in lines)
    assert sum(x.rstrip().endswith("pass") for x in lines) == 4 and "verdict   pass (4 checks)" in out
    code, out, _ = run(capsys, *base, "--max-thd", "5")
    assert code == 1 and "FAIL" in out and "verdict   FAIL: 1 of 1 check failed (THD_F)" in out
    code, out, err = run(capsys, *base, "--max-thd", "-5")
    assert code == 2 and out == "" and err.count("\n") == 1 and "max_thd=-5" in err
    code, _, err = run(capsys, *base, "--max-harmonic", "4=1%")
    assert code == 2 and "raise --harmonics to 4" in err
    code, _, err = run(capsys, *base, "--phase-tolerance", "5")
    assert code == 2 and "--phase-tolerance needs --reference CH" in err


def test_estimate_json_has_the_verdict_and_every_check(recording, capsys):
    base = ["estimate", recording, "--channel", "accel", "--f0", "5", "--method", "ls", "--harmonics", "3", "--json"]
    code, out, _ = run(capsys, *base, "--reference", "drive", "--phase-tolerance", "1", "--expect-phase", "17.19",
                       "--max-thd", "5")
    d = json.loads(out)
    assert code == 1 and d["verdict"] == "fail" and [c["name"] for c in d["checks"]] == ["thd", "phase"]
    assert [c["passed"] for c in d["checks"]] == [False, True] and all(set(c) == CHECK_KEYS for c in d["checks"])
    assert d["checks"][1]["measured"] == pytest.approx(math.degrees(0.3), abs=1e-9) and d["checks"][1]["unit"] == "deg"
    code, out, _ = run(capsys, *base)
    assert code == 0 and "verdict" not in json.loads(out) and "checks" not in json.loads(out)  # no limits, no verdict


def test_a_spec_file_on_the_command_line(recording, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('expect_amplitude = 4.0\namplitude_tolerance = 1\nmax_harmonic = { 2 = "5.5%" }\n')
    base = ["estimate", recording, "--channel", "accel", "--f0", "5", "--method", "ls", "--harmonics", "3"]
    code, out, _ = run(capsys, *base, "--spec", spec, "--max-thd", "6")
    assert code == 0 and "verdict   pass (3 checks)" in out
    code, out, err = run(capsys, *base, "--spec", spec, "--max-harmonic", "2=9%")
    assert code == 2 and out == "" and "set the same limit" in err and err.count("\n") == 1
    spec.write_text("max_thd = 5\nthd_max = 3\n")
    code, _, err = run(capsys, *base, "--spec", spec)
    assert code == 2 and "unknown key 'thd_max'" in err


def test_nothing_is_written_when_the_specification_is_bad(recording, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("max_thd = -1\n")
    plot, table, out = tmp_path / "fig.png", tmp_path / "dwells.csv", tmp_path / "batch.csv"
    assert run(capsys, "estimate", recording, "--channel", "accel", "--f0", "5", "--plot", plot, "--spec", bad)[0] == 2
    assert run(capsys, "dwells", recording, "--channel", "accel", "-o", table, "--max-harmonic", "9=1%")[0] == 2
    assert run(capsys, "batch", recording, "-o", out, "--f0", "5", "--workers", "1", "--quiet", "--spec", bad)[0] == 2
    assert run(capsys, "batch", recording, "-o", out, "--f0", "5", "--workers", "1", "--quiet",
               "--phase-tolerance", "3")[0] == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "rec.csv"]
    # an output that would replace the specification file
    limits = tmp_path / "limits.csv"
    limits.write_text("max_thd = 5\n")
    code, _, err = run(capsys, "batch", recording, "-o", limits, "--workers", "1", "--quiet", "--spec", limits)
    assert code == 2 and "would replace" in err and limits.read_text() == "max_thd = 5\n"


def test_dwells_cli_checks_every_dwell(tmp_path, capsys):
    x, d = _stepped()
    path = _csv(tmp_path / "step.csv", {"drive [V]": d, "accel [m/s^2]": x})
    table = tmp_path / "dw.csv"
    base = ["dwells", path, "--channel", "accel", "--harmonics", "2", "--reference", "drive"]
    code, out, _ = run(capsys, *base, "--expect-amplitude", "4", "--amplitude-tolerance", "5", "-o", table)
    assert code == 1 and "dwell 1 (5 Hz): pass" in out and "dwell 2 (10 Hz): FAIL" in out
    assert list(pd.read_csv(table)["verdict"]) == ["pass", "fail"]
    code, out, _ = run(capsys, *base, "--max-thd", "5.01", "--phase-tolerance", "1", "--expect-phase", "17.19",
                       "--json")
    d = json.loads(out)
    assert code == 0 and d["verdict"] == "pass"
    assert [[c["name"] for c in dw["checks"]] for dw in d["dwells"]] == [["thd", "phase"]] * 2
    assert all(dw["verdict"] == "pass" for dw in d["dwells"])


def test_batch_verdict_column_and_exit_status(campaign, tmp_path, capsys):
    out = tmp_path / "r.csv"
    common = ["batch", campaign, "-o", out, "--f0", "5", "--method", "ls", "--harmonics", "3", "--workers", "1",
              "--quiet", "--channel", "accel"]
    code, text, _ = run(capsys, *common, "--max-thd", "8")
    t = pd.read_csv(out, keep_default_na=False)
    assert code == 1 and list(t["verdict"]) == ["pass", "fail", "pass"]
    assert "verdict fail: 2 of 3 rows pass, 1 fail" in text and f"fail   {campaign / 'b.csv'} [accel]" in text
    assert list(t.columns[:9]) == ["file", "channel", "f0", "fs", "n_samples", "thd", "thd_r", "status", "verdict"]
    code, text, _ = run(capsys, *common, "--max-thd", "12", "--json")
    d = json.loads(text)
    assert code == 0 and (d["verdict"], d["passed"], d["failed"]) == ("pass", 3, 0)
    code, text, _ = run(capsys, *common)
    assert code == 0 and "verdict " not in text  # no limits: no verdict line
    assert list(pd.read_csv(out, keep_default_na=False)["verdict"]) == ["", "", ""]


# -- the report and the sweep ----------------------------------------------------------------------------------


def test_report_shows_the_verdict_and_exits_with_it(recording, tmp_path, capsys):
    base = ["report", recording, "--channel", "accel", "--f0", "5", "--method", "ls", "--harmonics", "3", "--quiet",
            "--reference", "drive"]
    code, out, _ = run(capsys, *base, "-o", tmp_path / "pass.html", "--max-thd", "6", "--phase-tolerance", "1",
                       "--expect-phase", str(math.degrees(0.3)))
    assert code == 0 and "verdict   pass (2 checks)" in out
    text = (tmp_path / "pass.html").read_text()
    assert 'data-outcome="pass"' in text and '<table id="checks">' in text and "THD_F" in text
    code, out, _ = run(capsys, *base, "-o", tmp_path / "fail.html", "--max-harmonic", "2=4.9%")
    assert code == 1 and "FAIL" in out
    assert 'data-outcome="fail"' in (tmp_path / "fail.html").read_text()
    code, _, err = run(capsys, "report", recording, "--channel", "accel", "--f0", "5", "-o", tmp_path / "no.html",
                       "--phase-tolerance", "1", "--quiet")
    assert code == 2 and "--reference" in err and not (tmp_path / "no.html").exists()
    code, _, err = run(capsys, *base, "-o", tmp_path / "high.html", "--max-harmonic", "5=1%")
    assert code == 2 and "--harmonics" in err and not (tmp_path / "high.html").exists()


def test_report_api_takes_a_spec():
    from shaketable.io import Channel
    from shaketable.report import build_report

    drive, accel = _record()
    channel = Channel(values=accel, fs=FS, name="accel", unit_str="m/s^2")
    text = build_report(channel, f0=5.0, harmonics=3, method="ls", spec=Spec(max_thd=5.0))
    assert 'data-outcome="fail"' in text
    with pytest.raises(InvalidParameterError, match="not both"):
        build_report(channel, f0=5.0, harmonics=3, spec=Spec(max_thd=5.0), verdict=object())


def test_sweep_cli_checks_every_point_and_its_report_shows_it(tmp_path, capsys):
    t = np.arange(int(4 * FS)) / FS
    theta, _ = sweep_phase(t, f_start=5.0, f_end=25.0, rate=5.0, law="linear", start_time=0.0)
    x = 2.0 * np.sin(theta + 0.2) + 0.1 * np.sin(2 * theta)
    path = _csv(tmp_path / "sweep.csv", {"accel [m/s^2]": x, "drive [V]": np.sin(theta)})
    base = ["sweep", path, "--channel", "accel", "--drive", "drive", "--harmonics", "2", "--points", "5"]
    code, out, _ = run(capsys, *base, "--max-thd", "5.01", "--report", tmp_path / "s.html")
    assert code == 0 and "verdict" in out
    assert 'data-outcome="pass"' in (tmp_path / "s.html").read_text()
    code, out, _ = run(capsys, *base, "--max-thd", "4.99", "--json")
    d = json.loads(out)
    assert code == 1 and d["verdict"] == "fail" and len(d["parts"]) == len(d["points"]) >= 4
    law = ["sweep", path, "--channel", "accel", "--from", "5", "--to", "25", "--rate", "5", "--law", "linear"]
    code, _, err = run(capsys, *law, "--phase-tolerance", "1")
    assert code == 2 and ("--drive" in err or "--reference" in err)


def test_a_thd_limit_on_the_fundamental_alone_is_refused(est):
    with pytest.raises(InvalidParameterError, match="max_thd needs harmonics above the fundamental"):
        Spec(max_thd=1.0).require(harmonics=1, reference=False)
