"""The HTML report: contents, and rendering in headless Chromium."""

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from shaketable import paper
from shaketable._tables import significant
from shaketable.cli import main
from shaketable.signals import harmonic_signal

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture
def record(tmp_path):
    t, a = harmonic_signal(paper.TABLE3_AMPLITUDES, [0.1, 0.9, -2.1, 0.4, 2.6, -1.3], f0=5.0, fs=1000.0, duration=2.0,
                           offset=0.05, noise_rms=0.02, seed=1)
    p = tmp_path / "rec.csv"
    np.savetxt(p, np.column_stack([t, a]), delimiter=",", header="time,accel", comments="", fmt="%.17g")
    return p


def test_report_contents(capsys, record, tmp_path):
    out = tmp_path / "r" / "report.html"
    assert main(["report", str(record), "--f0", "5", "-o", str(out), "--figures", str(tmp_path / "figs")]) == 0
    text = out.read_text()
    assert "http://" not in text and "https://" not in text  # self-contained
    assert text.count("data:image/png;base64,") == 6
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted(
        f"{n}.png" for n in ("signal", "spectrum", "amplitudes", "phases", "harmonics", "residual"))
    capsys.readouterr()
    main(["estimate", str(record), "--f0", "5", "--json", "--seed", "0"])
    thd = json.loads(capsys.readouterr().out)["thd"]
    shown = float(re.search(r'id="thd" data-value="([^"]+)"', text).group(1))
    assert shown == pytest.approx(thd, rel=1e-12)
    assert f'data-value="{thd!r}">{significant(100 * thd)}<' in text  # in %, to 5 significant digits


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (.ci/run installs it)")
def test_report_renders_in_headless_chromium(capsys, record, tmp_path):
    out = tmp_path / "report.html"
    assert main(["report", str(record), "--f0", "5", "-o", str(out)]) == 0
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
             "--virtual-time-budget=5000"]
    dom = subprocess.run(flags + ["--dump-dom", out.as_uri()], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert 'data-loaded="yes"' in dom.stdout
    sizes = re.findall(r'data-rendered="(\d+)x(\d+)"', dom.stdout)
    assert len(sizes) == 6 and all(int(w) > 100 and int(h) > 100 for w, h in sizes)
    console = [line for line in dom.stderr.splitlines() if "CONSOLE" in line and ("rror" in line or "Uncaught" in line)]
    assert console == []
    shot = tmp_path / "report.png"
    subprocess.run(flags + ["--window-size=1200,2400", f"--screenshot={shot}", out.as_uri()], capture_output=True,
                   timeout=120, check=True)
    assert shot.stat().st_size > 20_000
    shutil.copy(shot, tmp_path.parent / "report-screenshot.png")  # kept beside the test's folder for a look
    thd_page = float(re.search(r'id="thd" data-value="([^"]+)"', dom.stdout).group(1))
    capsys.readouterr()
    main(["estimate", str(record), "--f0", "5", "--json", "--seed", "0"])
    assert thd_page == pytest.approx(json.loads(capsys.readouterr().out)["thd"], rel=1e-12)


def test_report_with_f0_found_and_refined(capsys, record, tmp_path):
    for extra, word in ((["--f0", "auto"], "found"), (["--f0", "5", "--refine"], "refined from 5 Hz")):
        out = tmp_path / f"{word[:5]}.html"
        assert main(["report", str(record), *extra, "-o", str(out), "--quiet"]) == 0
        assert word in out.read_text()


def test_report_figures_path_is_checked_first(capsys, record, tmp_path):
    assert main(["report", str(record), "--f0", "5", "-o", str(tmp_path / "r.html"), "--figures", str(record)]) == 2
    assert "is a file" in capsys.readouterr().err


def test_the_result_and_report_modules_load_neither_matplotlib_nor_numba():
    """plotting imports matplotlib inside the functions that draw, the kernels load when they run: importing the
    report, the figures and the analyses they show stays cheap (a fresh process, so nothing else loaded them)."""
    code = ("import sys, shaketable.plotting, shaketable.report, shaketable.verdict, shaketable.sweeps, "
            "shaketable.stepped, shaketable.trends; "
            "print(sorted(m for m in ('matplotlib', 'numba') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
