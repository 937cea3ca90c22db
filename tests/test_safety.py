"""Nothing overwritten, nothing stopped for good: outputs that are inputs, odd files in a batch, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from shaketable.batch import batch
from shaketable.cli import main
from shaketable.diagnostics import WarningCode

from ._helpers import unprivileged

FS = 1000.0
T = np.arange(1500) / FS
SINE = 3.0 * np.sin(2 * np.pi * 5 * T) + 0.4 * np.sin(2 * np.pi * 10 * T + 0.3)


def csv(path, values=SINE):
    np.savetxt(path, np.column_stack([np.arange(values.size) / FS, values]), delimiter=",", header="time,accel",
               comments="", fmt="%.17g")
    return path


def one_error_line(code, err, words):
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err and words in err, err


# -- an output that is an input -----------------------------------------------------------------


@pytest.mark.parametrize("how", ["same", "relative", "symlink", "hardlink"])
def test_report_never_replaces_its_recording(tmp_path, capsys, monkeypatch, how):
    record = csv(tmp_path / "v3.csv")
    before = record.read_bytes()
    output = {"same": record, "relative": tmp_path / "." / "v3.csv", "symlink": tmp_path / "link.html",
              "hardlink": tmp_path / "hard.html"}[how]
    if how == "symlink":
        output.symlink_to(record)
    elif how == "hardlink":
        os.link(record, output)
    code = main(["report", str(record), "--f0", "5", "-o", str(output), "--quiet"])
    one_error_line(code, capsys.readouterr().err, "is the input")
    assert record.read_bytes() == before


def test_simulate_never_replaces_its_plant_file(tmp_path, capsys):
    plant = tmp_path / "p.json"
    from shaketable.plant import Nonlinearities
    from shaketable.plant.calibration import save

    save(Nonlinearities(), plant)
    before = plant.read_bytes()
    code = main(["simulate", "--f0", "5", "--amplitude", "4", "--plant", str(plant), "-o", str(plant)])
    one_error_line(code, capsys.readouterr().err, "is the input")
    code = main(["simulate", "--f0", "5", "--amplitude", "4", "--plant", str(plant), "-o", str(tmp_path / "r.csv"),
                 "--plot", str(plant)])
    assert code == 2 and plant.read_bytes() == before and not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("command", [["estimate", "--f0", "5", "--plot"], ["track", "--f0", "5", "--plot"]])
def test_a_figure_never_replaces_its_recording(tmp_path, capsys, command):
    record = tmp_path / "r.png.csv"
    csv(record)
    link = tmp_path / "r.png"
    link.symlink_to(record)
    code = main([command[0], str(record), *command[1:], str(link)])
    one_error_line(code, capsys.readouterr().err, "is the input")


def test_batch_never_replaces_an_input_table(tmp_path, capsys):
    record = csv(tmp_path / "a.csv")
    before = record.read_bytes()
    code = main(["batch", str(record), "-o", str(record), "--f0", "5", "--workers", "1"])
    assert code == 2 and record.read_bytes() == before


# -- batch over what a folder may hold -----------------------------------------------------------


def test_a_file_name_that_is_not_utf8_is_an_ordinary_row(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    csv(folder / "good.csv")
    odd = os.fsencode(str(folder)) + b"/Messung_\xe4\xfc.csv"  # Latin-1 bytes: not UTF-8
    csv(odd.decode("utf-8", "surrogateescape"))
    for output in (tmp_path / "out.parquet", tmp_path / "out.csv"):
        result = batch([str(folder)], output, f0=5.0, method="ls", workers=1)
        assert list(result.table["status"]) == ["ok", "ok"]
        assert sorted(result.table["file"])[0].endswith("Messung_\\xe4\\xfc.csv")
        again = batch([str(folder)], output, f0=5.0, method="ls", workers=1)
        assert again.computed == 0 and again.reused == 2  # a rerun recognises it


def test_a_fifo_in_the_folder_is_an_error_row_and_nothing_hangs(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    csv(folder / "good.csv")
    os.mkfifo(folder / "pipe.csv")
    result = batch([str(folder)], tmp_path / "out.csv", f0=5.0, method="ls", workers=1)
    rows = dict(zip(result.table["file"].map(os.path.basename), result.table["status"]))
    assert rows["good.csv"] == "ok" and "FIFO" in rows["pipe.csv"] and "not a regular file" in rows["pipe.csv"]


@pytest.mark.parametrize("special", ["/dev/zero", "/dev/null"])
def test_a_device_is_refused_before_any_read(capsys, special):
    one_error_line(main(["estimate", special, "--f0", "5", "--fs", "1000"]), capsys.readouterr().err,
                   "not a regular file")


def test_an_unreadable_sub_folder_is_an_error_row(tmp_path):
    folder = tmp_path / "data"
    (folder / "locked").mkdir(parents=True)
    csv(folder / "good.csv")
    csv(folder / "locked" / "hidden.csv")
    (folder / "locked").chmod(0o000)
    try:
        code, out, err = unprivileged(["batch", folder, "-o", tmp_path / "out.csv", "--f0", "5", "--workers", "1",
                                       "--method", "ls", "--json"], tmp_path)
    finally:
        (folder / "locked").chmod(0o755)
    assert code == 0, err
    import pandas as pd

    table = pd.read_csv(tmp_path / "out.csv", keep_default_na=False)
    rows = dict(zip(table["file"].map(os.path.basename), table["status"]))
    assert rows["good.csv"] == "ok"
    assert "folder cannot be read" in rows["locked"] and "Permission denied" in rows["locked"]


def test_a_journal_line_of_the_wrong_shape_is_ignored_with_one_warning(tmp_path, capsys):
    folder = tmp_path / "data"
    folder.mkdir()
    csv(folder / "a.csv")
    csv(folder / "b.csv")
    output = tmp_path / "out.csv"
    journal = tmp_path / "out.csv.journal"
    journal.write_text('{"rows": [5]}\n[1, 2]\n{"rows": "x"}\n{"rows": [{"file": "f"}]}\nnot json\n')
    result = batch([str(folder)], output, f0=5.0, method="ls", workers=1)
    assert result.computed == 2 and list(result.table["status"]) == ["ok", "ok"]
    assert [w.code for w in result.warnings] == [WarningCode.JOURNAL_LINE_IGNORED]
    assert "5 line(s)" in result.warnings[0].message
    journal.write_text('{"rows": [5]}\n')
    os.utime(folder / "a.csv")  # changed: it is computed again, with the bad journal line beside it
    assert main(["batch", str(folder), "-o", str(output), "--f0", "5", "--workers", "1", "--method", "ls"]) == 0
    err = capsys.readouterr().err
    assert err.count("[journal_line_ignored]") == 1 and "Traceback" not in err


def test_the_table_is_written_with_the_users_umask(tmp_path):
    csv(tmp_path / "a.csv")
    old = os.umask(0o027)
    try:
        batch([str(tmp_path / "a.csv")], tmp_path / "out.parquet", f0=5.0, method="ls", workers=1)
    finally:
        os.umask(old)
    assert (tmp_path / "out.parquet").stat().st_mode & 0o777 == 0o640


# -- Ctrl-C -----------------------------------------------------------------------------------------


def test_ctrl_c_is_one_line_and_exit_130(monkeypatch, capsys):
    import shaketable.cli.analysis as analysis

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(analysis, "_cmd_generate", interrupted)  # main finds a command's handler when it runs
    assert main(["generate", "x.csv"]) == 130
    assert capsys.readouterr().err == "shaketable: interrupted\n"


def test_ctrl_c_in_a_batch_keeps_the_journal_and_a_rerun_resumes(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    for i in range(160):
        csv(folder / f"r{i:03d}.csv", SINE * (1 + i / 100))
    output = tmp_path / "out.csv"
    journal = tmp_path / "out.csv.journal"
    argv = [sys.executable, "-m", "shaketable", "batch", str(folder), "-o", str(output), "--f0", "auto",
            "--workers", "2"]
    env = dict(os.environ, MPLCONFIGDIR=str(tmp_path / "mpl"))
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                               start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 20:
            break
        time.sleep(0.05)
    assert process.poll() is None, "the batch ended before it could be interrupted"
    os.killpg(process.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130
    assert err == "shaketable: interrupted\n", err
    done = [json.loads(line) for line in journal.read_text().splitlines() if line.strip()]
    assert 20 <= len(done) < 160
    rerun = subprocess.run(argv + ["--json"], capture_output=True, text=True, env=env, timeout=300)
    summary = json.loads(rerun.stdout)
    assert rerun.returncode == 0 and summary["rows"] == 160 and summary["errors"] == 0
    assert summary["reused"] >= len(done) and summary["computed"] == 160 - summary["reused"]


def test_report_figures_never_replace_the_recording(tmp_path, capsys):
    record = tmp_path / "figs" / "spectrum.png"
    record.parent.mkdir()
    csv(tmp_path / "r.csv").rename(record)  # a recording whose name is one the report gives a figure
    before = record.read_bytes()
    code = main(["report", str(record), "--f0", "5", "-o", str(tmp_path / "r.html"), "--figures",
                 str(record.parent), "--quiet", "--fs", "1000"])
    assert code == 2 and "is the input" in capsys.readouterr().err and record.read_bytes() == before


def test_a_broken_link_in_a_batch_is_a_row_in_plain_words(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    csv(folder / "good.csv")
    (folder / "gone.csv").symlink_to(tmp_path / "nowhere.csv")
    result = batch([str(folder)], tmp_path / "out.csv", f0=5.0, method="ls", workers=1)
    rows = dict(zip(result.table["file"].map(os.path.basename), result.table["status"]))
    assert rows["good.csv"] == "ok" and rows["gone.csv"].endswith("gone.csv: a broken symbolic link")
