"""batch and map: the table, resuming, faults (killed batch, killed workers, corrupt files) and bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from shaketable import estimate
from shaketable.batch import SchedulerError, batch, discover, grid, thd_map
from shaketable.cli import main
from shaketable.diagnostics import WarningCode
from shaketable.errors import InputFileError, InvalidParameterError, MissingFileError
from shaketable.io import read_signal
from shaketable.signals import harmonic_signal

AMPS = [4.0, 0.4, 0.3, 0.2, 0.5, 0.3]
PHASES = [0.1, 0.9, -2.1, 0.4, 2.6, -1.3]


def write_csv(path: Path, f0: float, seed: int, fs: float = 1000.0, duration: float = 1.0) -> Path:
    t, a = harmonic_signal(AMPS, PHASES, f0=f0, fs=fs, duration=duration, snr_db=40, seed=seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([t, a]), delimiter=",", header="time,accel", comments="", fmt="%.17g")
    return path


@pytest.fixture
def recordings(tmp_path):
    """Ten CSV recordings at several f0 and two sampling rates, in two folders."""
    folder = tmp_path / "data"
    for i in range(10):
        write_csv(folder / ("a" if i % 2 else "b") / f"r{i:02d}.csv", 4.0 + 0.3 * i, seed=i,
                  fs=1000.0 if i % 3 else 2000.0)
    return folder


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# -- the table ------------------------------------------------------------------------------------


def test_one_row_per_channel_with_the_columns_and_the_values_of_estimate(recordings, tmp_path):
    r = batch(recordings, tmp_path / "out.parquet", workers=1, method="ls", harmonics=4)
    t = r.table
    assert list(t.columns[:8]) == ["file", "channel", "f0", "fs", "n_samples", "thd", "thd_r", "status"]
    assert [c for c in t.columns if c[0] in "Ap" and c[1:].isdigit() or c.startswith("phi")] == \
        ["A1", "A2", "A3", "A4", "phi1", "phi2", "phi3", "phi4", "phi1_u", "phi2_u", "phi3_u", "phi4_u"]
    assert {"A1_u", "A4_u", "f0_u", "thd_u", "thd_dbc", "sinad_db", "snr_db", "sfdr_db", "enob"} <= set(t.columns)
    assert len(t) == 10 and (t["status"] == "ok").all() and r.computed == 10 and r.reused == 0
    assert sorted(t["fs"].unique()) == [1000.0, 2000.0]  # mixed sampling rates are fine
    for _, row in t.iterrows():
        ch = read_signal(row["file"])
        est = estimate(ch.values, ch.fs, f0="auto", harmonics=4, method="ls", seed=0)
        assert row["f0"] == est.f0 and row["thd"] == est.thd and row["n_samples"] == est.n_samples
        np.testing.assert_array_equal(row[["A1", "A2", "A3", "A4"]].to_numpy(float), est.amplitudes)
        np.testing.assert_array_equal(row[["phi1", "phi2", "phi3", "phi4"]].to_numpy(float), est.phases)
        np.testing.assert_array_equal(row[["A1_u", "A2_u", "A3_u", "A4_u"]].to_numpy(float), est.amplitude_u)
        assert row["sinad_db"] == est.sinad_db and row["thd_u"] == est.thd_u and row["f0_u"] == est.f0_u
    on_disk = pd.read_parquet(tmp_path / "out.parquet")
    pd.testing.assert_frame_equal(on_disk, t)
    assert not (tmp_path / "out.parquet.journal").exists()


def test_multichannel_files_mixed_units_and_a_corrupt_file(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    t, a = harmonic_signal(AMPS, PHASES, f0=5.0, fs=1000.0, duration=1.0)
    folder = tmp_path / "in"
    folder.mkdir()
    with TdmsWriter(folder / "table.tdms") as writer:
        writer.write_segment([
            ChannelObject("g", "x", a, properties={"wf_increment": 1e-3, "unit_string": "m/s^2"}),
            ChannelObject("g", "y", a / 9.80665, properties={"wf_increment": 1e-3, "unit_string": "g"}),
            ChannelObject("g", "flat", np.zeros(1000), properties={"wf_increment": 1e-3, "unit_string": "g"}),
        ])
    (folder / "broken.npz").write_bytes(b"PK\x03\x04 this is not a zip archive")
    write_csv(folder / "good.csv", 5.0, seed=1)
    r = batch(folder, tmp_path / "out.csv", workers=1, f0=5.0, method="ls")
    t = r.table.set_index(["file", "channel"])
    assert len(r.table) == 5 and r.errors == 2
    broken = t.loc[(str(folder / "broken.npz"), "")]
    assert "broken.npz" in broken["status"] and "\n" not in broken["status"] and np.isnan(broken["thd"])
    flat = t.loc[(str(folder / "table.tdms"), "g/flat")]
    assert "constant" in flat["status"] and np.isnan(flat["thd"])
    assert t.loc[(str(folder / "table.tdms"), "g/x"), "unit"] == "m/s^2"
    assert t.loc[(str(folder / "table.tdms"), "g/y"), "unit"] == "g"  # units are reported per row, not mixed
    assert t.loc[(str(folder / "good.csv"), "accel"), "status"] == "ok"


def test_channel_option_selects_one_channel_and_a_missing_one_is_an_error_row(tmp_path):
    p = tmp_path / "two.npz"
    t, a = harmonic_signal(AMPS, PHASES, f0=5.0, fs=1000.0, duration=1.0)
    np.savez(p, x=a, y=2 * a, fs=1000.0)
    r = batch(p, tmp_path / "o.csv", workers=1, f0=5.0, method="ls", channel="y")
    assert list(r.table["channel"]) == ["y"] and r.table["A1"][0] == pytest.approx(8.0)
    r = batch(p, tmp_path / "o2.csv", workers=1, f0=5.0, method="ls", channel="nope")
    assert len(r.table) == 1 and "nope" in r.table["status"][0]


def test_csv_output_reads_back_exactly(recordings, tmp_path):
    a = batch(recordings, tmp_path / "o.parquet", workers=1, method="ls").table
    b = batch(recordings, tmp_path / "o.csv", workers=1, method="ls").table
    back = pd.read_csv(tmp_path / "o.csv")
    np.testing.assert_array_equal(back["thd"].to_numpy(), a["thd"].to_numpy())
    np.testing.assert_array_equal(back["phi3"].to_numpy(), a["phi3"].to_numpy())
    pd.testing.assert_frame_equal(a, b)


def test_a_local_pool_gives_the_same_table_as_one_process(recordings, tmp_path):
    one = batch(recordings, tmp_path / "one.parquet", workers=1).table
    two = batch(recordings, tmp_path / "two.parquet", workers=2).table
    pd.testing.assert_frame_equal(one, two)


# -- inputs ---------------------------------------------------------------------------------------


def test_discover_files_folders_globs_once_each_in_order(recordings, tmp_path):
    (recordings / ".hidden.csv").write_text("t,a\n0,1\n")
    (recordings / "notes.md").write_text("not a recording")
    found = discover([recordings / "b", str(recordings / "**" / "r0[13].csv"), recordings / "b" / "r00.csv"])
    names = [p.name for p in found]
    assert names == ["r00.csv", "r02.csv", "r04.csv", "r06.csv", "r08.csv", "r01.csv", "r03.csv"]
    assert all(p.is_absolute() for p in found)
    assert len(discover(recordings)) == 10  # hidden files and unknown types in folders are skipped


def test_a_symlink_loop_does_not_trap_the_walk(recordings):
    os.symlink(recordings, recordings / "a" / "loop")
    assert len(discover(recordings)) == 10


def test_the_output_is_never_its_own_input(recordings, tmp_path):
    out = recordings / "results.csv"
    batch(recordings, out, workers=1, method="ls")
    r = batch(recordings, out, workers=1, method="ls")
    assert len(r.table) == 10 and str(out) not in set(r.table["file"]) and r.reused == 10


@pytest.mark.parametrize("inputs, error, match", [
    (["nothing-here-*.csv"], InputFileError, "matches no file"),
    (["no-such-file.csv"], MissingFileError, "no such file or folder"),
    ([], InvalidParameterError, "no INPUT"),
])
def test_inputs_that_match_nothing(tmp_path, inputs, error, match):
    with pytest.raises(error, match=match):
        batch([str(tmp_path / i) for i in inputs], tmp_path / "o.csv")
    assert not (tmp_path / "o.csv").exists()


def test_an_empty_folder_is_an_error(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputFileError, match="holds no readable recording"):
        batch(tmp_path / "empty", tmp_path / "o.csv")


@pytest.mark.parametrize("name, match", [
    ("missing/o.parquet", "does not exist"),
    ("o.xlsx", "is not one of .parquet, .csv"),
    ("o", "is not one of"),
])
def test_bad_output_paths_fail_before_any_work(recordings, tmp_path, name, match):
    with pytest.raises(InvalidParameterError, match=match):
        batch(recordings, tmp_path / name)
    assert not (tmp_path / "missing").exists()


def test_an_output_that_is_not_ours_is_left_alone(recordings, tmp_path):
    theirs = write_csv(tmp_path / "theirs.csv", 5.0, seed=0)
    before = theirs.read_bytes()
    with pytest.raises(InputFileError, match="not a shaketable batch table"):
        batch(recordings, theirs, workers=1)
    assert theirs.read_bytes() == before


@pytest.mark.parametrize("kwargs, match", [
    ({"harmonics": 0}, "harmonics"),
    ({"harmonics": 201}, "harmonics"),
    ({"method": "magic"}, "magic"),
    ({"f0": -5.0}, "f0"),
    ({"f0": "auto", "refine": True}, "refine"),
    ({"seed": None}, "seed"),
    ({"workers": 0}, "workers"),
    ({"unit": "furlong"}, "furlong"),
    ({"scheduler": "localhost:8786"}, "tcp://HOST:PORT"),
])
def test_bad_settings_are_named(recordings, tmp_path, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        batch(recordings, tmp_path / "o.csv", **kwargs)
    assert not (tmp_path / "o.csv").exists()


# -- nothing lost ---------------------------------------------------------------------------------


def test_a_rerun_skips_what_is_done_and_redoes_changed_files_and_settings(recordings, tmp_path):
    out = tmp_path / "o.parquet"
    first = batch(recordings, out, workers=1, method="ls")
    again = batch(recordings, out, workers=1, method="ls")
    assert (again.computed, again.reused) == (0, 10)
    pd.testing.assert_frame_equal(first.table, again.table)
    changed = recordings / "a" / "r03.csv"
    write_csv(changed, 9.0, seed=99)
    os.utime(changed, ns=(time.time_ns(), time.time_ns() + 10**9))
    third = batch(recordings, out, workers=1, method="ls")
    assert (third.computed, third.reused) == (1, 9)
    assert third.table.set_index("file").loc[str(changed), "f0"] == pytest.approx(9.0, rel=1e-3)
    other = batch(recordings, out, workers=1, method="ls", harmonics=3)
    assert (other.computed, other.reused) == (10, 0) and "A4" not in other.table.columns
    assert len(other.table) == 10


def test_a_torn_journal_line_is_ignored_and_the_rest_completed(recordings, tmp_path):
    out = tmp_path / "o.parquet"
    full = batch(recordings, out, workers=1, method="ls").table
    out.unlink()
    # What a crash leaves: three journalled jobs and half a line.
    from shaketable.batch._jobs import FILE_COLUMNS

    lines = []
    for _, row in full.head(3).iterrows():
        rec = {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in row.items()}
        rec = {k: (int(v) if hasattr(v, "item") and not isinstance(v, float) else v) for k, v in rec.items()}
        lines.append(json.dumps({"rows": [rec]}, default=int))
    torn = json.dumps({"rows": [{c: 1 for c in FILE_COLUMNS}]})[:40]
    (tmp_path / "o.parquet.journal").write_text("\n".join(lines) + "\n" + torn)
    r = batch(recordings, out, workers=1, method="ls")
    assert (r.computed, r.reused) == (7, 3)
    pd.testing.assert_frame_equal(r.table, full)


def test_a_failed_write_never_replaces_a_good_output(recordings, tmp_path, monkeypatch):
    out = tmp_path / "o.parquet"
    batch(recordings, out, workers=1, method="ls")
    good = out.read_bytes()

    def broken(self, path, *a, **k):
        Path(path).write_bytes(b"PAR1 half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", broken)
    write_csv(recordings / "new.csv", 6.0, seed=5)
    with pytest.raises(OSError, match="No space"):
        batch(recordings, out, workers=1, method="ls")
    assert out.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data", "o.parquet", "o.parquet.journal"]
    monkeypatch.undo()
    r = batch(recordings, out, workers=1, method="ls")
    assert (r.computed, r.reused) == (0, 11)  # the journal kept the new file's row


def test_a_file_that_changes_while_it_is_read_is_an_error_row(recordings, tmp_path, monkeypatch):
    from shaketable.batch import _jobs

    real = _jobs._analyse_channel

    def touching(job, params, column, reference=None):
        row = real(job, params, column, reference)
        os.utime(job["path"], ns=(time.time_ns(), time.time_ns() + 5 * 10**9))
        return row

    monkeypatch.setattr(_jobs, "_analyse_channel", touching)
    r = batch(recordings / "a" / "r01.csv", tmp_path / "o.csv", workers=1, method="ls")
    assert len(r.table) == 1 and "changed while it was read" in r.table["status"][0]


def _clean_table(recordings, tmp_path):
    return batch(recordings, tmp_path / "clean.parquet", workers=1).table


@pytest.fixture
def many(tmp_path):
    folder = tmp_path / "many"
    for i in range(160):
        write_csv(folder / f"r{i:03d}.csv", 3.0 + 0.05 * i, seed=i)
    return folder


def test_sigkill_halfway_then_rerun_gives_every_input_exactly_once(many, tmp_path):
    out = tmp_path / "o.parquet"
    journal = tmp_path / "o.parquet.journal"
    cmd = [sys.executable, "-m", "shaketable", "batch", str(many), "-o", str(out), "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 20:
            break
        time.sleep(0.02)
    assert proc.poll() is None, proc.stderr.read().decode()
    import psutil

    helpers = psutil.Process(proc.pid).children(recursive=True)  # fork server, workers, resource tracker
    assert len(helpers) >= 3
    os.kill(proc.pid, signal.SIGKILL)  # the batch process only: its workers must not outlive it
    proc.wait()
    gone, alive = psutil.wait_procs(helpers, timeout=60)
    assert not alive, f"orphaned worker processes: {alive}"
    done_before = journal.read_text().count("\n")
    assert 20 <= done_before < 160
    if out.exists():  # a checkpoint may have been written: it must be a whole table
        assert pd.read_parquet(out)["status"].eq("ok").all()
    result = subprocess.run(cmd + ["--json"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["rows"] == 160 and summary["reused"] >= 20 and summary["computed"] + summary["reused"] == 160
    table = pd.read_parquet(out)
    assert len(table) == 160 and table["file"].is_unique and (table["status"] == "ok").all()
    assert sorted(table["file"]) == sorted(str(p) for p in many.iterdir())
    pd.testing.assert_frame_equal(table, batch(many, tmp_path / "clean.parquet", workers=1).table)


def _descendant_workers():
    import psutil

    me = psutil.Process()
    return [p for p in me.children(recursive=True) if p.ppid() != me.pid]  # forked by the forkserver


def test_a_pool_worker_killed_mid_run_loses_nothing(many, tmp_path):
    class KillOnce:
        killed = 0

        def start(self, total, already=0):
            pass

        def advance(self, n=1):
            if not self.killed:
                workers = _descendant_workers()
                if workers:
                    workers[0].kill()
                    self.killed = 1

    progress = KillOnce()
    r = batch(many, tmp_path / "o.parquet", workers=2, progress=progress)
    assert progress.killed == 1
    assert len(r.table) == 160 and r.table["file"].is_unique
    pd.testing.assert_frame_equal(r.table, batch(many, tmp_path / "clean.parquet", workers=1).table)


# -- Dask -----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_dask_gives_the_same_table_row_for_row(recordings, tmp_path, cluster):
    local = batch(recordings, tmp_path / "local.parquet", workers=2).table
    dask = batch(recordings, tmp_path / "dask.parquet", scheduler=cluster.scheduler_address).table
    pd.testing.assert_frame_equal(local, dask)


def test_a_dask_worker_killed_mid_run_has_its_jobs_rerun(many, tmp_path, cluster):
    from distributed import Client

    with Client(cluster.scheduler_address) as client:
        pids = list(client.run(os.getpid).values())

    class KillOnce:
        killed = 0

        def start(self, total, already=0):
            pass

        def advance(self, n=1):
            if not self.killed:
                os.kill(pids[0], signal.SIGKILL)
                self.killed = 1

    progress = KillOnce()
    r = batch(many, tmp_path / "dask.parquet", scheduler=cluster.scheduler_address, progress=progress)
    assert progress.killed == 1
    assert len(r.table) == 160 and r.table["file"].is_unique and (r.table["status"] == "ok").all()
    pd.testing.assert_frame_equal(r.table, batch(many, tmp_path / "clean.parquet", workers=2).table)


def test_an_unreachable_scheduler_is_a_clear_error_within_the_timeout(recordings, tmp_path):
    import socket

    with socket.socket() as s:  # a port that nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    result = subprocess.run([sys.executable, "-m", "shaketable", "batch", str(recordings), "-o",
                             str(tmp_path / "o.csv"), "--scheduler", f"tcp://127.0.0.1:{port}", "--timeout", "1"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "did not answer within 1 s" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "o.csv").exists()
    with pytest.raises(SchedulerError):
        batch(recordings, tmp_path / "o.csv", scheduler=f"tcp://127.0.0.1:{port}", timeout=0.5)


# -- the THD map ----------------------------------------------------------------------------------


@pytest.mark.parametrize("spec, values", [
    ("1:50:50", list(np.linspace(1, 50, 50))),
    ("5", [5.0]),
    ("2,4,8", [2.0, 4.0, 8.0]),
    ("3:3:1", [3.0]),
])
def test_grid_specs(spec, values):
    assert grid(spec, "f0", "Hz") == pytest.approx(values)


@pytest.mark.parametrize("spec", ["1:50", "a:b:c", "1:50:2.5", "1:50:0", "0:10:3", "-1", "", "1::3"])
def test_bad_grid_specs_are_named(spec):
    with pytest.raises((ValueError, TypeError), match="f0"):
        grid(spec, "f0", "Hz")


def test_map_rows_flags_and_errors(tmp_path):
    r = thd_map("1,5,60", "0.5,4", tmp_path / "map.parquet", workers=1)
    t = r.table.set_index(["f0", "amplitude"])
    assert len(t) == 6
    at5 = t.loc[(5.0, 4.0)]
    assert at5["status"] == "ok" and 0.15 < at5["thd"] < 0.3 and not at5["saturated"]  # the paper's 22 %
    from shaketable.calibration import response_amplitudes

    np.testing.assert_allclose(at5[["A1", "A2", "A3"]].to_numpy(float),
                               response_amplitudes(None, f0=5.0, amplitude=4.0)[:3], rtol=0.05)
    assert t.loc[(1.0, 4.0), "saturated"] and "stroke" in t.loc[(1.0, 4.0), "flags"]
    assert "above the table's range" in t.loc[(60.0, 4.0), "status"]
    again = thd_map("1,5,60", "0.5,4", tmp_path / "map.parquet", workers=1)
    assert (again.computed, again.reused) == (0, 6)


def test_map_on_dask_is_the_same_as_local(tmp_path, cluster):
    local = thd_map("4:6:2", "2,4", tmp_path / "a.parquet", workers=2).table
    dask = thd_map("4:6:2", "2,4", tmp_path / "b.parquet", scheduler=cluster.scheduler_address).table
    pd.testing.assert_frame_equal(local, dask)


def test_map_linear_plant_has_almost_no_distortion(tmp_path):
    from shaketable.plant import Nonlinearities

    r = thd_map("5", "4", tmp_path / "m.csv", nonlinearities=Nonlinearities.linear(), workers=1)
    assert r.table["thd"][0] < 0.01


# -- the CLI ----------------------------------------------------------------------------------------


def test_cli_batch_table_and_json(capsys, recordings, tmp_path):
    (recordings / "bad.csv").write_text("time,accel\n0,1\n0.001,oops\n")
    code, out, err = run_cli(capsys, "batch", recordings, "-o", tmp_path / "o.csv", "--workers", "1", "--method", "ls")
    assert code == 0 and "11 rows (10 ok, 1 error)" in out and "oops" in out
    code, out, err = run_cli(capsys, "batch", recordings, "-o", tmp_path / "o.csv", "--json", "--method", "ls")
    d = json.loads(out)
    assert code == 0 and d["rows"] == 11 and d["reused"] == 11 and d["errors"] == 1 and d["files"] == 11


def test_cli_map_with_plot(capsys, tmp_path):
    png = tmp_path / "thd_map.png"
    code, out, err = run_cli(capsys, "map", "--f0", "4:6:2", "--amplitude", "2:4:2", "-o", tmp_path / "m.parquet",
                             "--plot", png, "--workers", "1")
    assert code == 0, err
    assert "4 rows (4 ok, 0 errors)" in out and png.stat().st_size > 10_000
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert len(pd.read_parquet(tmp_path / "m.parquet")) == 4


@pytest.mark.parametrize("argv, match", [
    (["batch", "{tmp}/none*.csv", "-o", "{tmp}/o.csv"], "matches no file"),
    (["batch", "{data}", "-o", "{tmp}/no/such/folder/o.csv"], "does not exist"),
    (["batch", "{data}", "-o", "{tmp}/o.csv", "--scheduler", "nonsense"], "not an address"),
    (["batch", "{data}", "-o", "{tmp}/o.csv", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers"),
    (["batch", "{data}", "-o", "{tmp}/o.csv", "--refine"], "--refine"),
    (["batch", "{data}", "-o", "{tmp}/o.csv", "--tls-cert", "c.pem"], "tls://"),
    (["map", "--f0", "1:50", "--amplitude", "1", "-o", "{tmp}/m.csv"], "START:STOP:COUNT"),
    (["map", "--f0", "5", "--amplitude", "-1", "-o", "{tmp}/m.csv"], "amplitude"),
    (["map", "--f0", "5", "--amplitude", "1", "-o", "{tmp}/m.csv", "--plot", "{tmp}/m.xyz"], "format"),
    (["map", "--f0", "5", "--amplitude", "1", "-o", "{tmp}/m.csv", "--linear", "--plant", "p.json"], "exclude"),
])
def test_cli_bad_input_is_one_line_and_exit_2(capsys, recordings, tmp_path, argv, match):
    argv = [a.format(tmp=tmp_path, data=recordings) for a in argv]
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and match in err and "Traceback" not in err
    assert not (tmp_path / "o.csv").exists() and not (tmp_path / "m.csv").exists()


def test_a_pool_that_cannot_start_falls_back_to_this_process_with_a_warning(recordings, tmp_path, monkeypatch):
    from concurrent.futures.process import BrokenProcessPool

    from shaketable.batch import _execute

    class NoPool:
        def __init__(self, *a, **k):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, *a, **k):
            raise BrokenProcessPool("cannot fork")

    monkeypatch.setattr(_execute, "ProcessPoolExecutor", NoPool)
    r = batch(recordings, tmp_path / "o.parquet", workers=2, method="ls")
    assert len(r.table) == 10 and (r.table["status"] == "ok").all()
    assert r.warnings and r.warnings[0].code == WarningCode.POOL_FALLBACK


def test_a_pool_from_a_script_read_on_stdin(recordings, tmp_path):
    script = (f"import shaketable.batch as b; r = b.batch({str(recordings)!r}, {str(tmp_path / 'o.csv')!r}, "
              f"workers=2, method='ls'); print(r.rows, r.errors, r.warnings)")
    result = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["10", "0", "()"] and "Traceback" not in result.stderr


def test_a_job_that_kills_its_worker_becomes_one_error_row(recordings, tmp_path, monkeypatch):
    """The pool's recovery, with a pool that breaks whenever it runs the poisoned file."""
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    from shaketable.batch import _execute
    from shaketable.batch._jobs import run_chunk

    poison = str(recordings / "a" / "r05.csv")
    pools = []

    class PoisonedPool:
        def __init__(self, *a, **k):
            self.broken = False
            pools.append(self)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, fn, kind, chunk, params):
            if self.broken:
                raise BrokenProcessPool("a worker died")
            f = Future()
            if any(job["path"] == poison for job in chunk):
                self.broken = True
                f.set_exception(BrokenProcessPool("a worker died"))
            else:
                f.set_result(run_chunk(kind, chunk, params))
            return f

    monkeypatch.setattr(_execute, "ProcessPoolExecutor", PoisonedPool)
    monkeypatch.setattr(_execute, "chunk_size", lambda n, w: 4)
    r = batch(recordings, tmp_path / "o.parquet", workers=2, method="ls")
    t = r.table.set_index("file")
    assert len(t) == 10 and t.index.is_unique
    assert t.loc[poison, "status"] == _execute.CRASH
    assert (t.drop(index=poison)["status"] == "ok").all()
    assert len(pools) >= 2 and not r.warnings


@pytest.mark.skipif(__import__("shutil").which("openssl") is None, reason="needs the openssl command for a certificate")
def test_a_tls_scheduler_with_certificates_from_the_command_line(capsys, recordings, tmp_path):
    from distributed import LocalCluster
    from distributed.security import Security

    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert),
                    "-days", "1", "-subj", "/CN=localhost", "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1"],
                   check=True, capture_output=True)
    files = {"tls_ca_file": str(cert), "tls_scheduler_cert": str(cert), "tls_scheduler_key": str(key),
             "tls_worker_cert": str(cert), "tls_worker_key": str(key), "tls_client_cert": str(cert),
             "tls_client_key": str(key)}
    with LocalCluster(n_workers=1, threads_per_worker=1, protocol="tls", host="127.0.0.1", dashboard_address=None,
                      security=Security(require_encryption=True, **files)) as c:
        assert c.scheduler_address.startswith("tls://")
        code, out, err = run_cli(capsys, "batch", recordings, "-o", tmp_path / "o.parquet", "--method", "ls",
                                 "--scheduler", c.scheduler_address, "--tls-ca-file", cert, "--tls-cert", cert,
                                 "--tls-key", key, "--json")
        assert code == 0, err
        assert json.loads(out)["rows"] == 10
        plain = c.scheduler_address.replace("tls://", "tcp://")
        code, out, err = run_cli(capsys, "batch", recordings, "-o", tmp_path / "p.parquet", "--scheduler", plain,
                                 "--timeout", "2")
        assert code == 2 and err.count("\n") == 1 and "did not answer" in err
    local = batch(recordings, tmp_path / "local.parquet", workers=1, method="ls").table
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "o.parquet"), local)
