"""trend on a process pool and on a Dask cluster: the same windows as one process, a killed worker, a resumed
journal, bad settings."""

from __future__ import annotations

import json
import os
import signal
import socket

import numpy as np
import pytest

import shaketable.trends as trend_module
from shaketable.batch import SchedulerError
from shaketable.cli import main
from shaketable.errors import InvalidParameterError
from shaketable.trends import trend

from .test_trends import FS, _record

# The pool's windows against one process's (docs/trend.md): a range of the pool starts from a spectral peak
# where one process starts from the neighbour's f0, and Gauss-Newton stops at a step of 1e-10 f0, so the two
# agree to the fit's convergence (measured at 40 dB: 2e-14 in f0, 2e-13 in THD, 2e-12 in the amplitudes).
F0_RTOL, THD_RTOL, AMPLITUDE_RTOL, PHASE_ATOL = 1e-12, 1e-12, 1e-11, 1e-10


def assert_same_windows(a, b):
    """Bit for bit: the same chunks from the same seeds, wherever they were fitted."""
    for name in ("start", "f0", "amplitudes", "phases", "thd", "distortion", "residual_rms"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def assert_close_windows(a, b):
    np.testing.assert_array_equal(a.start, b.start)
    np.testing.assert_allclose(a.f0, b.f0, rtol=F0_RTOL, atol=0)
    np.testing.assert_allclose(a.thd, b.thd, rtol=THD_RTOL, atol=0)
    np.testing.assert_allclose(a.amplitudes, b.amplitudes, rtol=AMPLITUDE_RTOL, atol=0)
    np.testing.assert_allclose(a.phases, b.phases, rtol=0, atol=PHASE_ATOL)


def pool_workers():
    """The pool's worker processes: forked by the fork server, a child of this process."""
    import psutil

    me = psutil.Process()
    found = []
    for p in me.children(recursive=True):
        try:
            if p.ppid() != me.pid and "forkserver" in " ".join(p.cmdline()):
                found.append(p)
        except psutil.Error:
            pass
    return found


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """240 s at 40 dB, in memory and as a .npy file."""
    x, _, _ = _record(seconds=240.0, snr=40.0, seed=3)
    path = tmp_path_factory.mktemp("trend") / "run.npy"
    np.save(path, x)
    return x, path


@pytest.fixture
def small_chunks(monkeypatch):
    monkeypatch.setattr(trend_module, "CHUNK_SAMPLES", 10_000)  # 24 chunks: two ranges of 12 with 2 workers


@pytest.fixture(scope="module")
def serial(record):
    x, _ = record
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(trend_module, "CHUNK_SAMPLES", 10_000)
        return trend(x, FS, f0=5.0, workers=1)


@pytest.fixture(scope="module")
def pooled(record, tmp_path_factory):
    """The file on a pool of two, every chunk fitted by a worker: the result, its journal's lines, and how many
    workers there were at each chunk."""
    _, path = record
    journal = tmp_path_factory.mktemp("pooled") / "t.journal"
    seen = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(trend_module, "CHUNK_SAMPLES", 10_000)
        mp.setattr(trend_module, "FIT_WHILE_POOL_STARTS", False)
        r = trend(path, FS, f0=5.0, workers=2, journal=journal, progress=lambda d, t: seen.append(len(pool_workers())))
    return r, [json.loads(line) for line in journal.read_text().splitlines()], seen


def test_a_pool_gives_the_windows_of_one_process(record, serial, pooled, small_chunks):
    x, _ = record
    r, lines, seen = pooled
    assert max(seen) == 2  # two worker processes ran
    assert lines[0]["plan"] == [0, 12]  # two ranges; the second starts from its spectral peak
    assert [e["spectral"] for e in lines[1:] if e["chunk"] == 12] == [True]
    assert sorted(e["chunk"] for e in lines[1:]) == list(range(24))  # each chunk once
    assert_close_windows(r, serial)
    assert not np.array_equal(r.f0, serial.f0)  # the second range did start elsewhere
    # the same chunks from the same seeds: fitted here while the pool starts, or from memory (shared memory)
    assert_same_windows(trend(x, FS, f0=5.0, workers=2), r)


def test_a_pool_worker_killed_mid_run_loses_nothing(record, pooled, small_chunks, monkeypatch):
    _, path = record
    monkeypatch.setattr(trend_module, "FIT_WHILE_POOL_STARTS", False)
    killed = []

    def kill_once(done, total):
        workers = pool_workers()
        if not killed and workers:
            workers[0].kill()
            killed.append(done)

    r = trend(path, FS, f0=5.0, workers=2, progress=kill_once)
    assert killed and killed[0] < len(r)
    assert not r.warnings
    assert_same_windows(r, pooled[0])


def test_an_interrupted_pool_resumes_with_its_plan_and_leaves_no_worker(record, pooled, small_chunks, tmp_path,
                                                                        monkeypatch):
    _, path = record
    monkeypatch.setattr(trend_module, "FIT_WHILE_POOL_STARTS", False)
    journal = tmp_path / "t.journal"
    calls = []

    def stop_after_four(done, total):
        calls.append(done)
        if len(calls) == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        trend(path, FS, f0=5.0, workers=2, journal=journal, progress=stop_after_four)
    import psutil

    psutil.wait_procs(pool_workers(), timeout=30)
    assert not pool_workers()  # ended with the interrupted run
    assert len(journal.read_text().splitlines()) == 5  # the plan and four chunks
    seen = []
    # resumed in this process alone: the interrupted run's two ranges are kept, so its numbers come out
    again = trend(path, FS, f0=5.0, workers=1, journal=journal, progress=lambda d, t: seen.append(d))
    assert seen[0] == calls[-1]
    assert_same_windows(again, pooled[0])


def test_a_range_started_on_the_wrong_line_is_refitted_from_its_neighbour(tmp_path, monkeypatch):
    """A sweep 5 -> 12 Hz: the second range starts where f0 is 8.5 Hz, and its spectral search (within 25 % of
    5 Hz) starts it on the wrong line; it disagrees with its neighbour and is refitted from it, to the windows of
    one process."""
    t = np.arange(int(2100 * FS)) / FS
    f = 5.0 + 7.0 * t / t[-1]
    theta = 2 * np.pi * np.cumsum(f) / FS
    x = 4.0 * np.sin(theta) + 0.2 * np.sin(2 * theta)
    monkeypatch.setattr(trend_module, "CHUNK_SAMPLES", 50_000)  # 42 chunks of 50 windows; two ranges of 21
    one = trend(x, FS, f0=5.0, workers=1, harmonics=3)
    journal = tmp_path / "t.journal"
    two = trend(x, FS, f0=5.0, workers=2, harmonics=3, journal=journal)
    entries = [json.loads(line) for line in journal.read_text().splitlines()]
    assert entries[0]["plan"] == [0, 21]
    head = [e for e in entries[1:] if e["chunk"] == 21]
    assert len(entries) > 43 and [e["spectral"] for e in head] == [True, False]  # fitted again from chunk 20
    assert not abs(head[0]["f0"][0] - entries[1:][20]["f0"][-1]) <= trend_module.JUMP * head[1]["f0"][0]
    np.testing.assert_allclose(two.f0, one.f0, rtol=F0_RTOL)
    np.testing.assert_allclose(two.thd, one.thd, rtol=THD_RTOL)


# -- Dask ----------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_dask_gives_the_windows_of_the_pool_and_survives_a_killed_worker(record, serial, pooled, small_chunks,
                                                                           cluster):
    from distributed import Client

    _, path = record
    assert cluster.scheduler_address.startswith("tcp://")
    local = pooled[0]
    dask = trend(path, FS, f0=5.0, scheduler=cluster.scheduler_address)
    assert_same_windows(dask, local)  # the same two ranges, each chunk from the same seed
    assert_close_windows(dask, serial)
    with Client(cluster.scheduler_address) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def kill_once(done, total):
        if not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(done)

    again = trend(path, FS, f0=5.0, scheduler=cluster.scheduler_address, progress=kill_once)
    assert killed and killed[0] < len(again)
    assert_same_windows(again, local)


# -- bad settings --------------------------------------------------------------------------------------------


def _closed_port() -> int:
    with socket.socket() as s:  # a port that nothing listens on
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("argv, message", [
    (["--workers", "0"], "workers=0"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers is for the local pool"),
    (["--scheduler", "nonsense"], "not an address"),
    (["--scheduler", "tcp://127.0.0.1:{port}", "--timeout", "1"], "did not answer within 1 s"),
    (["--scheduler", "tcp://127.0.0.1:1", "--timeout", "0"], "timeout=0"),
    (["--scheduler", "tcp://127.0.0.1:1", "--start", "1"], "--scheduler needs INPUT"),
])
def test_bad_execution_settings_are_one_line_and_write_nothing(tmp_path, capsys, argv, message):
    path = tmp_path / "run.npy"
    np.save(path, _record(seconds=10.0)[0])
    out = tmp_path / "t.csv"
    argv = [a.replace("{port}", str(_closed_port())) for a in argv]
    assert main(["trend", str(path), "--fs", "1000", "--f0", "5", "-o", str(out), "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert sorted(os.listdir(tmp_path)) == ["run.npy"]  # no table, no journal


def test_bad_execution_settings_in_python(record):
    x, path = record
    with pytest.raises(InvalidParameterError, match="samples held in memory are not sent"):
        trend(x, FS, f0=5.0, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(InvalidParameterError, match="workers=2 is for the local process pool"):
        trend(path, FS, f0=5.0, workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(SchedulerError, match="did not answer within 0.5 s"):
        trend(path, FS, f0=5.0, scheduler=f"tcp://127.0.0.1:{_closed_port()}", timeout=0.5)
    with pytest.raises(InvalidParameterError, match="workers=300"):
        trend(path, FS, f0=5.0, workers=300)
