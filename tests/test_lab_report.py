"""The lab report: metadata, units, significant digits, dBc, the harmonic table file, the reference, the verdict,
the figures (150 dpi, units, grid, legends outside, the spectrum to N f0) and the sweep report."""

import base64
import html
import json
import math
import os
import re
import shlex
import shutil
import struct
import subprocess
from datetime import datetime
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import shaketable
from shaketable._tables import significant
from shaketable.cli import main
from shaketable.harmonics import wrap_phase
from shaketable.signals import harmonic_signal
from shaketable.sweeps import sweep_duration, sweep_phase

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

FS = 1000.0
AMPS = [4.0, 0.4, 0.3, 0.2, 0.1, 4e-5]  # a 6th harmonic a fixed-decimal table shows as 0.0000
PHASES = [0.1, 0.9, -2.1, 0.4, 2.6, -1.3]
DRIVE_GAIN, DRIVE_PHASE = 2.0, 0.3  # the drive is A1 / 2 at phi_1 - 0.3
NOTES = "Table 2, run 3 <script>alert('x')</script>\nsecond line & more"
COLUMNS = ["order", "frequency [Hz]", "amplitude [m/s^2]", "amplitude_u [m/s^2]", "percent_of_a1 [%]", "dbc [dB]",
           "phase [deg]", "phase_u [deg]", "relative_phase [deg]"]


def _record(folder):
    t, a = harmonic_signal(AMPS, PHASES, f0=5.0, fs=FS, duration=2.0, noise_rms=1e-8, seed=2)
    drive = AMPS[0] / DRIVE_GAIN * np.sin(2 * np.pi * 5.0 * t + PHASES[0] - DRIVE_PHASE)
    path = folder / "rec.csv"
    np.savetxt(path, np.column_stack([t, a, drive]), delimiter=",", header="time [s],accel [m/s^2],drive [V]",
               comments="", fmt="%.17g")
    return path


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """One report made by the CLI with every metadata option, a reference and --table; and the estimate's JSON."""
    folder = tmp_path_factory.mktemp("lab")
    record = _record(folder)
    argv = ["report", str(record), "--channel", "accel", "--f0", "5", "--method", "ls", "--reference", "drive",
            "--test-id", "T-42 <b>", "--operator", "J. O'Neil & Sons", "--notes", NOTES,
            "-o", str(folder / "report.html"), "--table", str(folder / "harmonics.csv"), "--quiet"]
    assert main(argv) == 0
    est = shaketable.estimate(shaketable.read_signal(record, column="accel"), f0=5.0, method="ls",
                              reference=shaketable.read_signal(record, column="drive"))
    return SimpleNamespace(folder=folder, record=record, argv=argv, text=(folder / "report.html").read_text(),
                           table=folder / "harmonics.csv", est=est)


def _cells(text, table_id):
    """The rows of ``<table id=table_id>`` as lists of cell texts (header cells excluded)."""
    table = re.search(rf'<table id="{table_id}">(.*?)</table>', text, re.DOTALL).group(1)
    rows = re.findall(r"<tr[^>]*>(.*?)</tr>", table, re.DOTALL)
    return [[html.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<td[^>]*>(.*?)</td>", r, re.DOTALL)]
            for r in rows if "<td" in r]


def _metadata(text):
    return {k: html.unescape(v) for k, v in
            re.findall(r'<tr data-key="([^"]+)"><th scope="row">[^<]*</th><td[^>]*>(.*?)</td></tr>', text, re.DOTALL)}


# -- significant digits ---------------------------------------------------------------------------------------------

def test_significant_digits_keep_five_figures_over_every_decade():
    rng = np.random.default_rng(5)
    for v in np.concatenate([10.0 ** rng.uniform(-9, 9, 300), -(10.0 ** rng.uniform(-9, 9, 50))]):
        text = significant(v)
        assert float(text) == pytest.approx(v, rel=5e-5, abs=0)  # rounded to 5 figures, not to fixed decimals
        digits = re.sub(r"e.*$", "", text).lstrip("-").replace(".", "").lstrip("0")
        assert len(digits) == 5, (v, text)
    assert [significant(v) for v in (4.00021, 4.0123e-5, 22.21934, 9.99996, 1.0, 123456.7, 4.0123e-6)] == [
        "4.0002", "0.000040123", "22.219", "10.000", "1.0000", "1.2346e+05", "4.0123e-06"]
    assert [significant(v) for v in (0.0, math.nan, None, math.inf, -math.inf)] == ["0", "n/a", "n/a", "inf", "-inf"]


# -- the report's contents ------------------------------------------------------------------------------------------

def test_metadata_is_shown_as_given_and_escaped(made):
    text, meta = made.text, _metadata(made.text)
    assert "<script>alert" not in text and "<b>" not in text  # the user's text is never markup
    assert meta["test_id"] == "T-42 <b>" and meta["operator"] == "J. O'Neil & Sons" and meta["notes"] == NOTES
    when = datetime.fromisoformat(meta["created"])
    assert when.tzinfo is not None and re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d[+-]\d\d:\d\d", meta["created"])
    assert abs((datetime.now(when.tzinfo) - when).total_seconds()) < 3600
    assert meta["version"] == shaketable.__version__
    assert shlex.split(meta["command"]) == ["shaketable", *made.argv]  # the command line as given
    assert meta["f0_setting"] == "5 Hz, taken as exact" and meta["harmonics"] == "6" and meta["method"] == "ls"
    assert meta["seed"] == "none (deterministic)" and meta["reference"] == "drive"
    assert meta["segment"] == "the whole record, 0 s to 2 s" and meta["unit"] == "m/s^2"
    assert text.index('id="metadata"') < text.index('id="harmonics"')


def test_harmonic_table_headers_units_and_significant_digits(made):
    head = re.search(r'<table id="harmonics"><tr>(.*?)</tr>', made.text, re.DOTALL).group(1)
    assert [re.sub(r"<sup>.*?</sup>", "", h) for h in re.findall(r"<th>(.*?)</th>", head)] == [
        "Harmonic", "Frequency [Hz]", "Amplitude [m/s^2]", "% of A1", "dBc", "Phase [deg]",
        "Phase re fundamental [deg]", "u(Amplitude) [m/s^2]", "u(Phase) [deg]"]
    rows = _cells(made.text, "harmonics")
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5, 6]
    a6 = rows[5][2]
    assert a6 != "0.0000" and float(a6) == pytest.approx(4e-5, rel=1e-3)
    assert len(re.sub(r"e.*$", "", a6).replace(".", "").lstrip("0")) >= 3  # at least 3 significant digits
    for row, a, p in zip(rows, made.est.amplitudes, made.est.phases):
        assert float(row[2]) == pytest.approx(a, rel=1e-4)
        assert float(row[5]) == pytest.approx(math.degrees(p), rel=1e-4, abs=1e-9)


def test_dbc_and_percent_read_back_from_the_page_are_the_amplitude_ratios(made):
    rows = _cells(made.text, "harmonics")
    shown = np.array([float(r[2]) for r in rows])
    dbc = np.array([float(r[4]) for r in rows])
    percent = np.array([float(r[3]) for r in rows])
    a = made.est.amplitudes
    np.testing.assert_allclose(dbc, 20 * np.log10(a / a[0]), rtol=5e-5, atol=1e-9)
    np.testing.assert_allclose(percent, 100 * a / a[0], rtol=5e-5, atol=0)
    np.testing.assert_allclose(dbc, 20 * np.log10(shown / shown[0]), rtol=0, atol=1e-3)  # the page agrees with itself
    assert dbc[5] == pytest.approx(20 * math.log10(AMPS[5] / AMPS[0]), abs=1e-3)  # -100 dBc


def test_thd_in_percent_and_dbc_with_its_equation_as_a_footnote(made):
    est, text = made.est, made.text
    thd = float(re.search(r'id="thd" data-value="([^"]+)"', text).group(1))
    assert thd == pytest.approx(est.thd, rel=1e-12)
    thd_row, thd_r_row, _ = _cells(text, "distortion")
    assert thd_row[0].startswith("THD") and "eq. 14" in thd_row[0]
    assert float(thd_row[1]) == pytest.approx(100 * est.thd, rel=5e-5)
    assert float(thd_row[2]) == pytest.approx(20 * math.log10(est.thd), rel=5e-5)
    assert float(thd_r_row[1]) == pytest.approx(100 * est.thd_r, rel=5e-5)
    notes = re.search(r'<ol id="footnotes".*?</ol>', text, re.DOTALL).group(0)
    assert "eq. (12)" in notes and "atan2" in notes and "eq. (14)" in notes


def test_table_file_holds_the_estimate_with_every_digit(made, capsys):
    frame = pd.read_csv(made.table)
    est = made.est
    assert list(frame.columns) == COLUMNS
    np.testing.assert_array_equal(frame["order"], est.orders)
    np.testing.assert_allclose(frame["frequency [Hz]"], est.frequencies, rtol=1e-15)
    np.testing.assert_allclose(frame["amplitude [m/s^2]"], est.amplitudes, rtol=1e-14)
    np.testing.assert_allclose(frame["percent_of_a1 [%]"], 100 * est.amplitudes / est.amplitudes[0], rtol=1e-14)
    np.testing.assert_allclose(frame["dbc [dB]"], 20 * np.log10(est.amplitudes / est.amplitudes[0]), rtol=1e-13,
                               atol=1e-13)
    np.testing.assert_allclose(frame["phase [deg]"], np.degrees(est.phases), rtol=1e-14)
    np.testing.assert_allclose(frame["relative_phase [deg]"], np.degrees(est.relative_phases), rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(frame["amplitude_u [m/s^2]"], est.amplitude_u, rtol=1e-14)
    np.testing.assert_allclose(frame["phase_u [deg]"], np.degrees(est.phase_u), rtol=1e-14)
    # estimate --table writes the same table; as Parquet too.
    out = made.folder / "est.csv"
    assert main(["estimate", str(made.record), "--channel", "accel", "--f0", "5", "--method", "ls", "--table",
                 str(out)]) == 0
    capsys.readouterr()
    assert out.read_text() == made.table.read_text()
    parquet = made.folder / "h.parquet"
    shaketable.report.write_harmonic_table(est, parquet)
    pd.testing.assert_frame_equal(pd.read_parquet(parquet), frame)


def test_reference_gain_phase_and_relative_phases_in_the_report(made):
    text = made.text
    gain = float(re.search(r'id="reference_gain" data-value="([^"]+)"', text).group(1))
    phase = float(re.search(r'id="reference_phase" data-value="([^"]+)"', text).group(1))
    assert gain == pytest.approx(DRIVE_GAIN, rel=1e-7) and phase == pytest.approx(DRIVE_PHASE, abs=1e-7)
    (row,) = _cells(text, "reference")
    assert row[0] == "drive" and float(row[1]) == pytest.approx(DRIVE_GAIN, rel=5e-5)
    assert float(row[3]) == pytest.approx(math.degrees(DRIVE_PHASE), rel=5e-5)
    assert "[m/s^2 / V]" in text  # the gain's unit: the record's over the reference's
    relative = [float(r[6]) for r in _cells(text, "harmonics")]
    given = np.degrees(wrap_phase(np.array(PHASES) - np.arange(1, 7) * PHASES[0]))
    np.testing.assert_allclose(relative, given, atol=2e-3)  # phi_n - n phi_1, in degrees


class _Check(SimpleNamespace):
    pass


def test_verdict_banner_and_checks(made):
    from shaketable.report import build_report

    verdict = SimpleNamespace(outcome="fail", checks=[
        _Check(name="THD", measured=13.6, limit=5.0, unit="%", passed=False),
        _Check(name="A1 <amplitude>", measured=4.0000123, limit=3.5, unit="m/s^2", passed=True)])
    channel = shaketable.read_signal(made.record, column="accel")
    text = build_report(channel, f0=5.0, method="ls", harmonics=3, verdict=verdict)
    banner = re.search(r'<div id="verdict" class="verdict (\w+)" data-outcome="(\w+)"><strong>(\w+)</strong>', text)
    assert banner.groups() == ("fail", "fail", "FAIL")
    assert text.index('id="verdict"') < text.index('id="metadata"')  # at the top
    assert ".verdict.fail { background: #b3261e; }" in text and ".verdict.pass { background: #1b7a3a; }" in text
    assert _cells(text, "checks") == [["THD", "13.600", "5.0000", "%", "FAIL"],
                                      ["A1 <amplitude>", "4.0000", "3.5000", "m/s^2", "pass"]]
    assert "A1 &lt;amplitude&gt;" in text
    assert _metadata(text)["command"] == "(not given: made through the Python API)"
    assert 'id="verdict"' not in made.text  # no verdict given, no banner


# -- figures ----------------------------------------------------------------------------------------------------------

def _png_dpi(data: bytes) -> float:
    """The resolution a PNG declares (its pHYs chunk, pixels per metre)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at = data.index(b"pHYs")
    x, y, unit = struct.unpack(">IIB", data[at + 4: at + 13])
    assert unit == 1 and x == y
    return x * 0.0254


def test_report_figures_are_150_dpi(made, tmp_path, capsys):
    images = [base64.b64decode(b) for b in re.findall(r'src="data:image/png;base64,([^"]+)"', made.text)]
    assert len(images) == 6
    for data in images:
        assert _png_dpi(data) == pytest.approx(150, abs=0.5)
        width = struct.unpack(">I", data[16:20])[0]
        assert width >= 8.0 * 150 - 1  # 8-inch figures at 150 dpi
    plot = tmp_path / "e.png"
    assert main(["estimate", str(made.record), "--channel", "accel", "--f0", "5", "--method", "ls", "--plot",
                 str(plot)]) == 0
    capsys.readouterr()
    assert _png_dpi(plot.read_bytes()) == pytest.approx(150, abs=0.5)


def test_report_figures_have_units_a_grid_legends_outside_and_the_spectrum_to_n_f0(made):
    from shaketable.plotting import estimate_figure, report_figures

    part = shaketable.read_signal(made.record, column="accel")
    tracks = [shaketable.track(part, f0=5.0, method="rls", harmonics=6, reference=made.est.weights)]
    figures = dict(report_figures(made.est, part.values, tracks))
    figures["estimate"] = estimate_figure(made.est, part.values)
    for name, fig in figures.items():
        fig.draw_without_rendering()  # lays out the legends
        for ax in fig.axes:
            assert re.search(r"\[.+\]", ax.get_xlabel()) and re.search(r"\[.+\]", ax.get_ylabel()), (name, ax)
            assert ax.xaxis.get_gridlines()[0].get_visible() and ax.yaxis.get_gridlines()[0].get_visible(), name
            legend = ax.get_legend()
            if legend is not None:  # beside the data, not on it
                assert legend.get_window_extent().x0 >= ax.get_window_extent().x1, name
    for fig in (figures["spectrum"], figures["estimate"]):
        spectrum = fig.axes[0] if fig is figures["spectrum"] else fig.axes[2]
        assert spectrum.get_xlim()[1] >= made.est.harmonics * made.est.f0


# -- bad input: one line, exit 2, nothing written ---------------------------------------------------------------------

def _h5(folder):
    import h5py

    _, a = harmonic_signal(AMPS[:3], PHASES[:3], f0=5.0, fs=FS, duration=2.0)
    path = folder / "rec.h5"
    with h5py.File(path, "w") as f:
        for name, data, fs in (("acc", a, FS), ("short", a[:-10], FS), ("fast", a, 2 * FS)):
            d = f.create_dataset(name, data=data)
            d.attrs["fs"] = fs
    return path


BAD = {
    "table suffix": (["--table", "{d}/t.txt"], "give a .csv or .parquet"),
    "table is a directory": (["--table", "{d}/folder.csv"], "is a directory"),
    "table is the report": (["--table", "{d}/r.csv", "-o", "{d}/r.csv"], "same file"),
    "output is a directory": (["-o", "{d}/folder.csv"], "is a directory"),
    "reference is the channel": (["--reference", "acc"], "itself"),
    "reference of another length": (["--reference", "short"], "samples"),
    "reference of another rate": (["--reference", "fast"], "sampled at 2000 Hz"),
    "refine with auto": (["--f0", "auto", "--refine"], "--refine needs"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_report_input_is_one_line_exit_2_and_writes_nothing(case, tmp_path, capsys):
    path = _h5(tmp_path)
    (tmp_path / "folder.csv").mkdir()
    extra, message = BAD[case]
    extra = [a.format(d=tmp_path) for a in extra]
    argv = ["report", str(path), "--channel", "acc", "--method", "ls", "--quiet"]
    argv += ([] if "--f0" in extra else ["--f0", "5"]) + extra
    argv += [] if "-o" in extra else ["-o", str(tmp_path / "r.html")]
    argv += [] if "--table" in extra else ["--table", str(tmp_path / "t.csv")]
    before = sorted(os.listdir(tmp_path))
    assert main(argv + ["--figures", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err, err
    assert sorted(os.listdir(tmp_path)) == before


def test_bad_estimate_table_writes_nothing(tmp_path, capsys):
    path = _h5(tmp_path)
    assert main(["estimate", str(path), "--channel", "acc", "--f0", "5", "--table", str(tmp_path / "t.json"),
                 "--plot", str(tmp_path / "p.png")]) == 2
    assert "give a .csv or .parquet" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == ["rec.h5"]


# -- the sweep report -------------------------------------------------------------------------------------------------

SWEEP_FS = 2000.0


@pytest.fixture(scope="module")
def sweep_record(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    n = int((0.5 + sweep_duration(2.0, 50.0, 8.0, "log") + 0.5) * SWEEP_FS)
    t = np.arange(n) / SWEEP_FS
    theta, _ = sweep_phase(t, f_start=2.0, f_end=50.0, rate=8.0, law="log", start_time=0.5)
    x = 4 * np.sin(theta) + 0.4 * np.sin(2 * theta + 0.9) + 0.2 * np.sin(3 * theta - 0.4)
    path = folder / "sweep.csv"
    np.savetxt(path, np.column_stack([t, x, np.sin(theta)]), delimiter=",", header="time [s],accel [m/s^2],drive [V]",
               comments="", fmt="%.17g")
    return path


def test_sweep_report_holds_the_metadata_the_plot_and_every_point(sweep_record, tmp_path, capsys):
    report, table = tmp_path / "sweep.html", tmp_path / "points.csv"
    argv = ["sweep", str(sweep_record), "--channel", "accel", "--from", "2", "--to", "50", "--rate", "8",
            "--harmonics", "3", "--points", "10", "-o", str(table), "--report", str(report), "--test-id", "S-1",
            "--operator", "<op>", "--notes", "after the valve change"]
    assert main(argv) == 0
    assert f"report written to {report}" in capsys.readouterr().out
    text = report.read_text()
    meta = _metadata(text)
    assert meta["test_id"] == "S-1" and meta["operator"] == "<op>" and "&lt;op&gt;" in text
    assert shlex.split(meta["command"]) == ["shaketable", *argv]
    assert meta["phase"] == "the log sweep law" and meta["rate"] == "8" and meta["harmonics"] == "3"
    assert "http://" not in text and "https://" not in text and text.count("data:image/png;base64,") == 1
    (image,) = re.findall(r'src="data:image/png;base64,([^"]+)"', text)
    assert _png_dpi(base64.b64decode(image)) == pytest.approx(150, abs=0.5)
    points = pd.read_csv(table)
    rows = _cells(text, "points")
    assert len(rows) == len(points) >= 8
    for row, (_, p) in zip(rows, points.iterrows()):
        assert float(row[1]) == pytest.approx(p["f0"], rel=1e-5)
        assert [float(c) for c in row[2:5]] == pytest.approx([p["A1"], p["A2"], p["A3"]], rel=5e-5)
        assert float(row[5]) == pytest.approx(100 * p["thd"], rel=5e-5)
        assert float(row[6]) == pytest.approx(20 * math.log10(p["thd"]), rel=5e-5)
    assert "A1 [m/s^2]" in text and "THD [dBc]" in text


def test_sweep_report_api_with_a_passing_verdict(sweep_record):
    from shaketable.report import build_sweep_report

    result = shaketable.sweep(shaketable.read_signal(sweep_record, column="accel"),
                              drive=shaketable.read_signal(sweep_record, column="drive"), harmonics=3, points=6)
    verdict = SimpleNamespace(outcome="pass",
                              checks=[_Check(name="THD", measured=11.2, limit=15, unit="%", passed=True)])
    text = build_sweep_report(result, verdict=verdict, test_id="S-2")
    assert re.search(r'<div id="verdict" class="verdict pass" data-outcome="pass"><strong>PASS</strong> all 1 checks',
                     text)
    assert _metadata(text)["phase"] == "from the drive channel 'drive'"
    rows = _cells(text, "points")
    assert len(rows) == len(result.points)
    for row, p in zip(rows, result.points):  # gain and phase lag against the drive
        assert float(row[-2]) == pytest.approx(p.gain, rel=5e-5)
        assert float(row[-1]) == pytest.approx(math.degrees(p.phase_lag), rel=5e-5, abs=1e-9)


def test_sweep_report_options_are_checked_first(sweep_record, tmp_path, capsys):
    law = ["sweep", str(sweep_record), "--channel", "accel", "--from", "2", "--to", "50", "--rate", "8"]
    for extra, message in ((["--report", str(tmp_path / "same.png"), "--plot", str(tmp_path / "same.png")],
                            "same file"),
                           (["--test-id", "S-3"], "are for --report"),
                           (["--report", str(tmp_path)], "is a directory")):
        assert main(law + extra) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (.ci/run installs it)")
def test_sweep_report_renders_in_headless_chromium(sweep_record, tmp_path, capsys):
    out = tmp_path / "sweep.html"
    assert main(["sweep", str(sweep_record), "--channel", "accel", "--drive", "drive", "--harmonics", "3",
                 "--points", "8", "--report", str(out), "--json"]) == 0
    points = json.loads(capsys.readouterr().out)["points"]  # --json stays one JSON object with --report
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
             "--virtual-time-budget=5000"]
    dom = subprocess.run(flags + ["--dump-dom", out.as_uri()], capture_output=True, text=True, timeout=120,
                         check=False)
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert 'data-loaded="yes"' in dom.stdout
    sizes = re.findall(r'data-rendered="(\d+)x(\d+)"', dom.stdout)
    assert len(sizes) == 1 and int(sizes[0][0]) >= 9 * 150 - 1 and int(sizes[0][1]) >= 7 * 150 - 1
    console = [line for line in dom.stderr.splitlines() if "CONSOLE" in line and ("rror" in line or "Uncaught" in line)]
    assert console == []
    table = re.search(r'<table id="points">.*?</table>', dom.stdout, re.DOTALL).group(0)
    assert len(re.findall(r"<tr><td>", table)) == len(points) >= 6


def test_report_shows_the_measures_and_uncertainties(made):
    est = made.est
    for key in ("sinad_db", "snr_db", "sfdr_db", "enob"):
        value = float(re.search(rf'id="{key}" data-value="([^"]+)"', made.text).group(1))
        assert value == pytest.approx(getattr(est, key), rel=1e-12), key
    assert "u(THD)" in made.text and "k = 1" in made.text
    body = re.search(r'<table id="harmonics">.*?</tr>(.*?)</table>', made.text, re.DOTALL).group(1)
    first = re.findall(r"<td>(.*?)</td>", body.split("</tr>")[0])
    assert float(first[-2]) == pytest.approx(est.amplitude_u[0], rel=1e-4)  # 5 significant digits
