"""The CLI through main([...]): output formats and every bad input."""

import ast
import importlib
import json
import subprocess
import sys

import numpy as np
import pytest

from shaketable import paper
from shaketable.cli import main
from shaketable.signals import harmonic_signal


@pytest.fixture
def record(tmp_path):
    t, a = harmonic_signal(paper.TABLE3_AMPLITUDES, [0.1, 0.2, 0.3, -0.4, 0.5, -0.6], f0=5.0, fs=1000.0,
                           duration=1.0, offset=0.25)
    p = tmp_path / "rec.csv"
    np.savetxt(p, np.column_stack([t, a]), delimiter=",", header="time,accel", comments="", fmt="%.10f")
    return p


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_estimate_json(capsys, record):
    code, out, err = run(capsys, "estimate", str(record), "--f0", "5", "--json", "--seed", "3")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert set(d) >= {"method", "f0", "fs", "n_samples", "offset", "harmonics", "thd", "thd_r", "residual_rms"}
    assert d["method"] == "sa" and d["n_samples"] == 1000 and d["fs"] == pytest.approx(1000.0)
    assert d["offset"] == pytest.approx(0.25, abs=1e-8)
    assert [h["order"] for h in d["harmonics"]] == [1, 2, 3, 4, 5, 6]
    assert set(d["harmonics"][0]) == {"order", "frequency", "amplitude", "phase", "relative_phase", "dbc",
                                      "amplitude_u", "phase_u", "relative_phase_u"}
    np.testing.assert_allclose([h["amplitude"] for h in d["harmonics"]], paper.TABLE3_AMPLITUDES, atol=1e-8)
    assert d["thd"] == pytest.approx(0.22227, abs=1e-5)  # a fraction, not percent


@pytest.mark.parametrize("method", ["sa", "ls", "fft"])
def test_estimate_table(capsys, record, method):
    code, out, err = run(capsys, "estimate", str(record), "--f0", "5", "--method", method)
    assert code == 0
    assert "order" in out and "phase +- u [rad]" in out and "THD_F (eq. 14)  22.23 %" in out
    assert len([line for line in out.splitlines() if line.strip()[:1].isdigit()]) == 6


def test_estimate_npy_with_fs_and_harmonics(capsys, tmp_path):
    t = np.arange(2000) / 2000.0
    p = tmp_path / "x.npy"
    np.save(p, 2.0 * np.sin(2 * np.pi * 10 * t) + 0.2 * np.sin(2 * np.pi * 20 * t))
    code, out, _ = run(capsys, "estimate", str(p), "--f0", "10", "--fs", "2000", "--harmonics", "3", "--method", "ls",
                       "--json", "--no-offset")
    d = json.loads(out)
    assert code == 0 and len(d["harmonics"]) == 3 and d["offset"] == 0.0
    assert d["thd"] == pytest.approx(0.1, abs=1e-10)


def test_estimate_plot(capsys, record, tmp_path):
    out_png = tmp_path / "fig" / "e.png"
    code, _, _ = run(capsys, "estimate", str(record), "--f0", "5", "--plot", str(out_png), "--seed", "0")
    assert code == 0
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image

    image = matplotlib.image.imread(out_png)
    assert image.shape[0] > 500 and image.shape[1] > 500  # a real figure, not an empty canvas
    assert image[..., :3].std() > 0.05


def test_estimate_warning_goes_to_stderr(capsys, record):
    code, out, err = run(capsys, "estimate", str(record), "--f0", "4.7", "--method", "fft", "--json")
    assert code == 0 and "leakage" in err
    assert json.loads(out)["warnings"]


def test_reproduce_table2_json(capsys):
    code, out, _ = run(capsys, "reproduce", "table2", "--json")
    d = json.loads(out)
    assert code == 0 and d["method"] == "sa" and d["seed"] == 0
    assert d["max_amplitude_error"] <= 1e-9 and d["max_phase_error"] <= 1e-9
    assert set(d["rows"][0]) >= {"order", "given_amplitude", "given_phase", "amplitude", "phase"}


def test_reproduce_table2_text(capsys):
    code, out, _ = run(capsys, "reproduce", "table2")
    assert code == 0 and "max amplitude error" in out and "9.999816" in out


def test_reproduce_table3(capsys):
    code, out, _ = run(capsys, "reproduce", "table3", "--json")
    d = json.loads(out)
    assert code == 0 and d["thd"] == pytest.approx(0.2222, abs=1e-4)
    code, out, _ = run(capsys, "reproduce", "table3")
    assert "22.227 %" in out


def test_help_and_version(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "estimate" in out and "reproduce" in out
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.startswith("shaketable ")


def test_top_level_api_is_there_without_loading_numba():
    code = ("import sys, shaketable; assert callable(shaketable.tracker) and callable(shaketable.track); "
            "assert callable(shaketable.simulate) and callable(shaketable.cancel); print('numba' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "False"


def test_help_loads_no_compiler():
    code = "import sys; from shaketable.cli import main; main(['--help']); print('numba' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip().splitlines()[-1] == "False"


def test_every_command_has_its_module_and_handler():
    from shaketable.cli import COMMANDS
    from shaketable.cli._parser import build_parser

    parser = build_parser()
    (commands,) = [a for a in parser._actions if a.dest == "command"]
    assert set(commands.choices) == set(COMMANDS)
    for command, module in COMMANDS.items():
        assert callable(getattr(importlib.import_module(f"shaketable.cli.{module}"), f"_cmd_{command}"))


def test_a_command_loads_only_its_own_modules(record):
    # estimate's process imports no other command's module, and none of the simulator, trackers or reports.
    code = ("import sys; from shaketable.cli import main; main(['estimate', sys.argv[1], '--f0', '5', '--method', "
            "'ls']); print(sorted(m for m in sys.modules if m.startswith('shaketable')))")
    proc = subprocess.run([sys.executable, "-c", code, str(record)], capture_output=True, text=True, check=True)
    loaded = set(ast.literal_eval(proc.stdout.strip().splitlines()[-1]))
    assert "shaketable.cli.estimate" in loaded
    assert not {m for m in loaded if m.startswith("shaketable.cli.")} - {
        "shaketable.cli._arguments", "shaketable.cli._parser", "shaketable.cli._common", "shaketable.cli.estimate"}
    for heavy in ("shaketable.plant", "shaketable.tracking", "shaketable.report", "shaketable.batch",
                  "shaketable.plotting", "shaketable.cancellation", "shaketable.reproduce"):
        assert heavy not in loaded


def test_python_dash_m(record):
    proc = subprocess.run([sys.executable, "-m", "shaketable", "estimate", str(record), "--f0", "5", "--method", "ls",
                           "--json"], capture_output=True, text=True)
    assert proc.returncode == 0 and json.loads(proc.stdout)["method"] == "ls"


def _bad(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


BAD_CASES = {
    "nan sample": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n0.1,nan\n0.2,3\n"), "--f0", "1"], "finite"),
    "too few samples": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n0.001,2\n0.002,3\n"), "--f0", "5"],
                        "unknowns"),
    "f0 zero": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n0.1,2\n"), "--f0", "0"], "f0="),
    "f0 negative": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n0.1,2\n"), "--f0", "-3"], "f0="),
    "f0 not a number": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n"), "--f0", "five"], "--f0"),
    "harmonics zero": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n0.1,2\n"), "--f0", "1", "--harmonics", "0"],
                       "harmonics"),
    "above nyquist": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n0.1,2\n"), "--f0", "1", "--harmonics", "5"],
                      "Nyquist"),
    "missing column": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n"), "--f0", "1", "--column", "b"],
                       "no column named"),
    "non-numeric column": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n1,x\n"), "--f0", "1"], "not numeric"),
    "non-uniform time": (lambda d: ["estimate", _bad(d, "a.csv", "t,a\n0,1\n1,2\n3,3\n4,4\n"), "--f0", "0.1"],
                         "uniformly"),
    "empty file": (lambda d: ["estimate", _bad(d, "a.csv", ""), "--f0", "1"], "empty"),
    "missing file": (lambda d: ["estimate", str(d / "nope.csv"), "--f0", "1"], "no such file"),
    "no fs": (lambda d: ["estimate", _bad(d, "a.csv", "a\n1\n2\n"), "--f0", "1"], "fs"),
    "bad method": (lambda d: ["estimate", _ramp(d), "--f0", "1", "--method", "x"], "method"),
    "bad plot format": (lambda d: ["estimate", _ramp(d),
                                   "--f0", "1", "--method", "ls", "--plot", str(d / "f.xyz")], "format"),
    "pickled npy": (lambda d: ["estimate", _pickled(d), "--f0", "1", "--fs", "100"], "npy"),
    "no command": (lambda d: [], "required"),
    "unknown table": (lambda d: ["reproduce", "table9"], "invalid choice"),
    "missing f0": (lambda d: ["estimate", "x.csv"], "--f0"),
    "negative seed": (lambda d: ["estimate", _ramp(d),
                                 "--f0", "1", "--seed", "-4"], "seed"),
}


def _directory(d, name):
    (d / name).mkdir()
    return str(d / name)


def _ramp(d):
    return _bad(d, "a.csv", "t,a\n" + "".join(f"{k / 100},{k % 7 + k / 1000}\n" for k in range(99)))


def _pickled(d):
    p = d / "p.npy"
    np.save(p, np.array([object()], dtype=object), allow_pickle=True)
    return str(p)


@pytest.fixture
def drifted(tmp_path, capsys):
    p = tmp_path / "drift.csv"
    assert main(["generate", str(p), "--f0", "5.07", "--duration", "2.3", "--snr", "40", "--seed", "1",
                 "--offset", "0.2"]) == 0
    capsys.readouterr()
    return p


def test_generate_writes_a_readable_record(capsys, tmp_path):
    p = tmp_path / "g.csv"
    code, out, _ = run(capsys, "generate", str(p), "--amplitudes", "2", "0.2", "--phases", "0", "1", "--f0", "10",
                       "--fs", "2000", "--duration", "0.75")
    assert code == 0 and "1500 samples" in out
    code, out, _ = run(capsys, "estimate", str(p), "--f0", "10", "--harmonics", "2", "--method", "ls", "--json")
    d = json.loads(out)
    assert d["thd"] == pytest.approx(0.1, abs=1e-8) and d["harmonics"][1]["phase"] == pytest.approx(1.0, abs=1e-7)
    q = tmp_path / "g.npy"
    assert main(["generate", str(q)]) == 0 and np.load(q).size == 1000


def test_estimate_f0_auto_json(capsys, drifted):
    code, out, _ = run(capsys, "estimate", str(drifted), "--f0", "auto", "--json", "--seed", "0")
    d = json.loads(out)
    assert code == 0 and d["f0_source"] == "found" and d["f0_nominal"] is None
    assert abs(d["f0"] - 5.07) < 5 * d["f0_std"]


def test_estimate_refine_table_and_segment(capsys, drifted):
    code, out, _ = run(capsys, "estimate", str(drifted), "--f0", "5", "--refine", "--start", "0.3", "--end", "2.0",
                       "--seed", "0")
    assert code == 0 and "refined from nominal 5 Hz" in out and "1700 samples" in out
    code, out, _ = run(capsys, "estimate", str(drifted), "--f0", "5", "--json")
    d = json.loads(out)
    assert d["f0_source"] == "given" and d["f0_nominal"] == 5.0 and d["f0_std"] is None


def test_estimate_detrend(capsys, tmp_path):
    p = tmp_path / "t.csv"
    main(["generate", str(p), "--offset", "50", "--trend", "30", "--f0", "5.2", "--duration", "1.3"])
    capsys.readouterr()
    code, out, _ = run(capsys, "estimate", str(p), "--f0", "5", "--refine", "--detrend", "--json", "--seed", "0")
    d = json.loads(out)
    assert code == 0 and d["f0"] == pytest.approx(5.2, rel=1e-9) and d["trend"] == pytest.approx(30.0, rel=1e-9)


def test_track_json_and_table(capsys, record, tmp_path):
    code, out, _ = run(capsys, "track", str(record), "--f0", "5", "--method", "rls", "--json")
    d = json.loads(out)
    # What the result holds, and no wall-clock figure (a tracker's cost is bench_tracking's).
    assert code == 0 and set(d) == {"method", "f0", "f0_source", "unit", "convergence_time",
                                    "amplitude_error_at_convergence", "n_samples", "final", "warnings"}
    assert d["method"] == "rls" and 0 < d["convergence_time"] < 0.3
    assert d["final"]["harmonics"][0]["amplitude"] == pytest.approx(paper.TABLE3_AMPLITUDES[0], rel=1e-6)
    png = tmp_path / "t.png"
    code, out, _ = run(capsys, "track", str(record), "--f0", "5", "--seed", "1", "--forgetting", "0.99",
                       "--plot", str(png))
    assert code == 0 and "convergence" in out and "sa" in out and png.stat().st_size > 10_000


def test_compare_table(capsys, record):
    code, out, _ = run(capsys, "compare", str(record), "--f0", "5", "--methods", "sa,rls", "--seed", "0")
    assert code == 0
    rows = [line.split() for line in out.splitlines() if line.strip().split()[:1] in (["sa"], ["rls"])]
    assert [r[0] for r in rows] == ["sa", "rls"]
    code, out, _ = run(capsys, "compare", str(record), "--f0", "5", "--json")
    assert [t["method"] for t in json.loads(out)["tracks"]] == ["sa", "rls", "nlms", "kalman"]


def test_reproduce_figures(capsys, tmp_path):
    code, out, _ = run(capsys, "reproduce", "figures", "--out", str(tmp_path / "figs"), "--json")
    d = json.loads(out)
    assert code == 0 and sorted(d["files"]) == ["fig11", "fig12", "fig13", "fig6", "fig7", "fig8"]
    for path in d["files"].values():
        assert (tmp_path / "figs" / path.split("/")[-1]).stat().st_size > 10_000
    assert d["convergence_time"]["sa_simulation"] < 0.4  # the paper's SA: about 0.4 s


def test_simulate_then_estimate(capsys, tmp_path):
    out = tmp_path / "response.csv"
    code, text, err = run(capsys, "simulate", "--f0", "5", "--amplitude", "4", "--duration", "2", "--seed", "1",
                          "-o", str(out), "--plot", str(tmp_path / "sim.png"))
    assert code == 0 and "2000 samples" in text and err == ""
    assert (tmp_path / "sim.png").stat().st_size > 10_000
    code, text, _ = run(capsys, "estimate", str(out), "--f0", "5", "--start", "1", "--json", "--method", "ls")
    d = json.loads(text)
    assert code == 0 and 3.5 < d["harmonics"][0]["amplitude"] < 4.3 and 0.1 < d["thd"] < 0.4


def test_simulate_linear_and_saturation(capsys, tmp_path):
    code, text, _ = run(capsys, "simulate", "--f0", "5", "--amplitude", "4", "--duration", "1.5", "--linear",
                        "-o", str(tmp_path / "lin.csv"), "--json")
    assert code == 0 and json.loads(text)["saturated"] is False
    code, text, err = run(capsys, "simulate", "--f0", "1", "--amplitude", "10", "--duration", "2",
                          "-o", str(tmp_path / "sat.csv"), "--json")
    d = json.loads(text)
    assert code == 0 and d["saturated"] and d["flags"]["stroke"] and "stroke" in err


def test_reproduce_experiment(capsys, tmp_path):
    code, text, _ = run(capsys, "reproduce", "experiment", "--out", str(tmp_path), "--json")
    d = json.loads(text)
    assert code == 0 and len(d["amplitudes"]) == 6 and d["paper_thd"] == pytest.approx(0.2222)
    # The shipped calibration (docs/plant.md): A1 within 5 %, THD within 2 points of the paper's 22.2 %.
    assert abs(d["thd"] - 0.2222) < 0.02
    assert abs(d["amplitudes"][0] - 3.983) / 3.983 < 0.05
    assert (tmp_path / "fig9.png").exists() and (tmp_path / "fig10.png").exists()


def test_calibrate_writes_a_plant_file_that_simulate_reads(capsys, tmp_path):
    plant = tmp_path / "plant.json"
    code, text, _ = run(capsys, "calibrate", "--evaluations", "8", "--seed", "1", "-o", str(plant), "--json")
    d = json.loads(text)
    assert code == 0 and set(d) >= {"amplitudes", "thd", "target_amplitudes", "target_thd", "nonlinearities"}
    assert d["target_amplitudes"] == list(paper.TABLE3_AMPLITUDES)
    code, _, _ = run(capsys, "simulate", "--f0", "5", "--amplitude", "4", "--duration", "0.5", "--plant", str(plant),
                     "-o", str(tmp_path / "r.csv"))
    assert code == 0


def test_cancel_json_and_table(capsys, tmp_path):
    code, out, _ = run(capsys, "cancel", "--f0", "5", "--amplitude", "4", "--duration", "5", "--seed", "0", "--json")
    d = json.loads(out)
    assert code == 0 and d["total_distortion_before"] > 0.2 and d["total_distortion_after"] < 0.02
    assert d["thd_after"] < 0.01 and d["settling_time"] <= 3.0 and abs(d["fundamental_phase_error"]) < 0.02
    assert len(d["harmonics_after"]) == len(d["driven"]) == int(d["limit"] // 5) and all(d["driven"])
    assert abs(d["peak_after"] / 4 - 1) < 0.05 and d["peak_before"] > d["peak_after"]
    png, csv = tmp_path / "c.png", tmp_path / "run.csv"
    code, out, err = run(capsys, "cancel", "--f0", "20", "--amplitude", "4", "--duration", "5", "--plot", str(png),
                         "-o", str(csv))
    assert code == 0 and "total distortion" in out and "loop's -3 dB bandwidth" in err and png.stat().st_size > 10_000
    assert csv.read_text().splitlines()[0] == "time [s],command [m/s^2],drive [m/s^2],acceleration [m/s^2]"
    code, out, _ = run(capsys, "cancel", "--f0", "5", "--amplitude", "4", "--duration", "4", "--limit", "30", "--json")
    assert code == 0 and json.loads(out)["driven"] == [True] * 6


def test_reproduce_cancellation(capsys, tmp_path):
    code, out, _ = run(capsys, "reproduce", "cancellation", "--out", str(tmp_path), "--json")
    d = json.loads(out)
    assert code == 0 and [r["f0"] for r in d["runs"]] == [2.0, 5.0, 10.0, 20.0, 40.0]
    assert all(r["total_distortion_after"] < r["total_distortion_before"] for r in d["runs"])
    assert all(r["total_distortion_after"] <= 0.03 for r in d["runs"] if r["f0"] in (5.0, 10.0, 20.0))
    assert (tmp_path / "cancellation_5Hz.png").exists()


def _noise(d):
    p = d / "noise.npy"
    np.save(p, np.random.default_rng(0).normal(size=1000))
    return str(p)


def _garbage(d, name):
    p = d / name
    p.write_bytes(b"\x00\x01garbage" * 10)
    return str(p)


def _npz(d):
    p = d / "x.npz"
    np.savez(p, accel=np.zeros(100))
    return str(p)


def _wav(d):
    from scipy.io import wavfile

    p = d / "x.wav"
    wavfile.write(p, 1000, np.zeros(100, dtype=np.int16))
    return str(p)


BAD_CASES.update({
    "corrupt tdms": (lambda d: ["estimate", _garbage(d, "x.tdms"), "--f0", "5"], "not a readable TDMS"),
    "corrupt hdf5": (lambda d: ["estimate", _garbage(d, "x.h5"), "--f0", "5"], "not a readable HDF5"),
    "corrupt mat": (lambda d: ["estimate", _garbage(d, "x.mat"), "--f0", "5"], "not a readable"),
    "corrupt lvm": (lambda d: ["estimate", _garbage(d, "x.lvm"), "--f0", "5"], "not a LabVIEW measurement file"),
    "wav without scale": (lambda d: ["estimate", _wav(d), "--f0", "5"], "full scale"),
    "npz missing channel": (lambda d: ["estimate", _npz(d), "--f0", "5", "--fs", "100", "--channel", "force"],
                            "the channels are 'accel'"),
    "unknown extension": (lambda d: ["estimate", _garbage(d, "x.xyz"), "--f0", "5"], "readable: .csv"),
    "report bad input": (lambda d: ["report", _garbage(d, "y.tdms"), "--f0", "5", "-o", str(d / "r.html")],
                         "not a readable TDMS"),
    "plot under a file": (lambda d: ["estimate", _ramp(d), "--f0", "1", "--plot", _bad(d, "f.txt", "x") + "/x.png"],
                          "is a file"),
    "calibrate output under a file": (lambda d: ["calibrate", "--evaluations", "2", "-o",
                                                 _bad(d, "g.txt", "x") + "/p.json"], "is a file"),
    "calibrate low f0": (lambda d: ["calibrate", "--f0", "0.01", "--evaluations", "2", "-o", str(d / "p.json")], "f0="),
    "reproduce table2 with plant": (lambda d: ["reproduce", "table2", "--plant", "x.json"], "--plant applies"),
    "simulate diverging plant": (lambda d: ["simulate", "--f0", "5", "--amplitude", "4", "--duration", "1", "--plant",
                                            _bad(d, "s.json", '{"nonlinearities": {"contact_stiffness": 1e30}}'),
                                            "-o", str(d / "x.csv"), "--allow-out-of-range"], "diverged"),
    "simulate out-of-range plant": (lambda d: ["simulate", "--f0", "5", "--amplitude", "4", "--duration", "1",
                                               "--plant",
                                               _bad(d, "o.json", '{"nonlinearities": {"flow_asymmetry": 0.3}}'),
                                               "-o", str(d / "x.csv")], "flow_asymmetry=0.3"),
    "cancel limit at Nyquist": (lambda d: ["cancel", "--f0", "5", "--amplitude", "4", "--limit", "500"], "Nyquist"),
    "cancel output onto plant": (lambda d: ["cancel", "--f0", "5", "--amplitude", "4", "--plant",
                                            _bad(d, "c.csv", '{"nonlinearities": {}}'), "-o", str(d / "c.csv")],
                                 "input"),
    "cancel bad gain": (lambda d: ["cancel", "--f0", "5", "--amplitude", "4", "--mu", "3"], "stable range"),
    "cancel above range": (lambda d: ["cancel", "--f0", "70", "--amplitude", "1"], "above the table's range"),
    "cancel too short": (lambda d: ["cancel", "--f0", "5", "--amplitude", "4", "--duration", "1"], "no time to adapt"),
    "simulate above range": (lambda d: ["simulate", "--f0", "80", "--amplitude", "1", "-o", str(d / "x.csv")],
                             "above the table's range"),
    "simulate negative amplitude": (lambda d: ["simulate", "--f0", "5", "--amplitude", "-1", "-o", str(d / "x.csv")],
                                    "amplitude"),
    "simulate missing plant": (lambda d: ["simulate", "--f0", "5", "--amplitude", "1", "--plant", str(d / "no.json"),
                                          "-o", str(d / "x.csv")], "no such plant file"),
    "simulate bad plant file": (lambda d: ["simulate", "--f0", "5", "--amplitude", "1", "--plant",
                                           _bad(d, "p.json", '{"nonlinearities": {"dead_zone": -1}}'),
                                           "-o", str(d / "x.csv")], "dead_zone"),
    "calibrate bad target": (lambda d: ["calibrate", "--target", "1,x", "-o", str(d / "p.json")], "--target"),
    "calibrate negative target": (lambda d: ["calibrate", "--target", "1,-2", "-o", str(d / "p.json")], "target"),
    "track bad forgetting": (lambda d: ["track", _ramp(d), "--f0", "1", "--forgetting", "2"], "forgetting"),
    "track unknown method": (lambda d: ["track", _ramp(d), "--f0", "1", "--method", "lms"], "not a tracker"),
    "track forgetting for nlms": (lambda d: ["track", _ramp(d), "--f0", "1", "--method", "nlms", "--forgetting",
                                             "0.9"], "--forgetting applies"),
    "compare unknown method": (lambda d: ["compare", _ramp(d), "--f0", "1", "--methods", "sa,foo"], "foo"),
    "track nan": (lambda d: ["track", _bad(d, "n.csv", "t,a\n0,1\n0.1,nan\n0.2,3\n"), "--f0", "1"], "finite"),
    "harmonics too many": (lambda d: ["estimate", _ramp(d), "--f0", "1", "--harmonics", "9" * 400], "harmonics"),
    "huge csv cell": (lambda d: ["estimate", _bad(d, "h.csv", "time,accel\n0," + "1" * 200_000 + "\n0.001,1\n"),
                                 "--f0", "1"], "must be finite"),
    "duplicate header": (lambda d: ["estimate", _bad(d, "dup.csv", "t,a,a\n0,1,1\n1,2,2\n"), "--f0", "1"],
                         "more than once"),
    "generate into a directory": (lambda d: ["generate", _directory(d, "isdir.csv"), "--duration", "0.1"], "directory"),
    "generate negative seed": (lambda d: ["generate", str(d / "g.csv"), "--snr", "20", "--seed", "-1"], "seed"),
    "generate overflow": (lambda d: ["generate", str(d / "g.csv"), "--offset", "1e308", "--trend", "1e308"],
                          "overflow"),
    "generate too long": (lambda d: ["generate", str(d / "g.csv"), "--fs", "1e9", "--duration", "1"], "at most"),
    "auto on pure noise": (lambda d: ["estimate", _noise(d), "--fs", "1000", "--f0", "auto"],
                           "no fundamental found in the searched band"),
    "auto on a constant": (lambda d: ["estimate", _bad(d, "c.csv", "a\n" + "3\n" * 500), "--fs", "1000", "--f0",
                                      "auto"],
                           "constant"),
    "refine without f0": (lambda d: ["estimate", _ramp(d), "--f0", "auto", "--refine"], "--refine needs --f0 HZ"),
    "start beyond record": (lambda d: ["estimate", _ramp(d), "--f0", "1", "--start", "5"], "beyond the record"),
    "end before start": (lambda d: ["estimate", _ramp(d), "--f0", "1", "--start", "0.5", "--end", "0.2"], "empty"),
    "band past nyquist": (lambda d: ["estimate", _noise(d), "--fs", "1000", "--f0", "auto", "--band", "10", "90"],
                          "Nyquist"),
    "refine past nyquist": (lambda d: ["estimate", _noise(d), "--fs", "1000", "--f0", "80", "--refine"], "Nyquist"),
    "band without auto": (lambda d: ["estimate", _ramp(d), "--f0", "1", "--band", "1", "2"], "--band is for --f0 auto"),
    "generate bad phases": (lambda d: ["generate", str(d / "x.csv"), "--amplitudes", "1", "2", "--phases", "0"],
                            "phases"),
    "generate bad suffix": (lambda d: ["generate", str(d / "x.txt")], ".csv or .npy"),
    "generate nyquist": (lambda d: ["generate", str(d / "x.csv"), "--f0", "100"], "Nyquist"),
})


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_is_one_line_on_stderr_and_exit_2(capsys, tmp_path, case):
    argv, expected = BAD_CASES[case]
    code, out, err = run(capsys, *argv(tmp_path))
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert expected in lines[0]
    assert "Traceback" not in err


def test_unwritable_plot_is_one_line_and_exit_2(capsys, record):
    code, out, err = run(capsys, "estimate", str(record), "--f0", "5", "--method", "ls", "--plot",
                         "/proc/no/such/x.png")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "order" in out  # the result was printed before the figure failed


def test_generate_keeps_full_precision(capsys, tmp_path):
    p = tmp_path / "p.csv"
    assert main(["generate", str(p), "--offset", "1e6", "--amplitudes", "0.001", "0.0001", "--phases", "0.3",
                 "1.0"]) == 0
    capsys.readouterr()
    code, out, _ = run(capsys, "estimate", str(p), "--f0", "5", "--harmonics", "2", "--method", "ls", "--json")
    d = json.loads(out)
    assert d["harmonics"][1]["phase"] == pytest.approx(1.0, abs=1e-5)
    assert d["harmonics"][0]["amplitude"] == pytest.approx(1e-3, rel=1e-6)


def test_report_writes_nothing_on_bad_input(capsys, tmp_path):
    out = tmp_path / "r.html"
    assert main(["report", _garbage(tmp_path, "z.tdms"), "--f0", "5", "-o", str(out)]) == 2
    assert not out.exists()
