"""Records read a chunk at a time (.npy, raw binary, HDF5, TDMS; on a Dask cluster): the numbers of the record held
in memory, memory independent of length, and one clear line for every bad input."""

from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

import shaketable as st
from shaketable import blocksums, longrecord
from shaketable.cli import main
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InputFileError, InvalidParameterError, InvalidSignalError
from shaketable.io.stream import open_stream

FS = 1000.0
F0 = 5.0007
N = 400_000


def _record(n=N, seed=0, f0=F0):
    t = np.arange(n) / FS
    x = 0.05 + 4 * np.sin(2 * np.pi * f0 * t + 0.1) + 0.4 * np.sin(4 * np.pi * f0 * t + 0.9)
    x += 0.2 * np.sin(10 * np.pi * f0 * t - 1.3) + 0.0002 * t
    return x + 0.02 * np.random.default_rng(seed).normal(size=n)


@pytest.fixture(scope="module")
def signal_():
    return _record()


@pytest.fixture(scope="module")
def files(signal_, tmp_path_factory):
    import h5py
    from nptdms import ChannelObject, TdmsWriter

    d = tmp_path_factory.mktemp("long")
    np.save(d / "rec.npy", signal_)
    (d / "rec.bin").write_bytes(b"HEADER--" + signal_.astype("<f8").tobytes())
    with h5py.File(d / "rec.h5", "w") as f:
        f.create_dataset("acc", data=signal_, chunks=(65536,)).attrs["fs"] = FS
        f.create_dataset("drive", data=signal_[:10])
    with TdmsWriter(str(d / "rec.tdms")) as w:
        for a in range(0, N, 100_000):  # several segments, as a DAQ writes them
            w.write_segment([ChannelObject("g", "acc", signal_[a:a + 100_000],
                                           properties={"wf_increment": 1 / FS, "unit_string": "m/s^2"})])
    return d


@pytest.fixture
def small_chunks(monkeypatch):
    """Chunks of 64 blocks, so the test records are read in several."""
    monkeypatch.setattr(longrecord, "CHUNK_SAMPLES", 1 << 16)


def _close(a, b, rel):
    """Two estimates' harmonics as complex amplitudes, within ``rel`` of A1."""
    za = a.amplitudes * np.exp(1j * a.phases)
    zb = b.amplitudes * np.exp(1j * b.phases)
    assert np.abs(za - zb).max() <= rel * a.amplitudes[0]
    assert a.offset == pytest.approx(b.offset, rel=rel, abs=rel * a.amplitudes[0])


@pytest.mark.parametrize("method", ["ls", "sa"])
def test_a_streamed_npy_is_the_in_memory_estimate(files, signal_, small_chunks, method):
    mem = st.estimate(signal_, FS, f0=F0, method=method, seed=3, detrend=True)
    streamed = st.estimate(files / "rec.npy", FS, f0=F0, method=method, seed=3, detrend=True, stream=True)
    assert streamed.streamed["chunks"] == 7 and streamed.streamed["passes"] == 1
    _close(mem, streamed, 1e-12)
    assert streamed.trend == pytest.approx(mem.trend, rel=1e-9)
    assert streamed.residual_rms == pytest.approx(mem.residual_rms, rel=1e-6)
    np.testing.assert_allclose(streamed.amplitude_u, mem.amplitude_u, rtol=1e-6)


def test_refine_and_auto_on_moments_are_the_dense_fit(files, signal_, small_chunks):
    """f0 refined on the moments of one pass equals the dense Gauss-Newton on the whole regressor (in memory)."""
    mem = st.estimate(signal_, FS, f0=5.0, refine=True, method="ls", seed=1)
    streamed = st.estimate(files / "rec.npy", FS, f0=5.0, refine=True, method="ls", seed=1, stream=True)
    assert streamed.f0 == pytest.approx(mem.f0, rel=1e-12) and streamed.f0_source == mem.f0_source == "refined"
    assert abs(streamed.f0 - F0) < 5 * streamed.f0_u
    _close(mem, streamed, 1e-9)
    assert streamed.f0_u == pytest.approx(mem.f0_u, rel=1e-6)
    auto = st.estimate(files / "rec.npy", FS, f0="auto", method="ls", seed=1, stream=True)
    assert auto.f0 == pytest.approx(mem.f0, rel=1e-12) and auto.f0_source == "found"


def test_a_short_streamed_record_with_f0_off_warns_as_in_memory(tmp_path):
    """A streamed record short enough for the f0 search names the fundamental as the in-memory one does.

    (The search once took the record stream for an array and stopped with InvalidTypeError.)
    """
    x = _record(n=20_000, seed=5)
    np.save(tmp_path / "short.npy", x)
    mem = st.estimate(x, FS, f0=5.0, method="ls")
    streamed = st.estimate(tmp_path / "short.npy", FS, f0=5.0, method="ls", stream=True)
    assert [w.code for w in streamed.warnings] == [w.code for w in mem.warnings]
    assert WarningCode.F0_OFF in codes(streamed.warnings)
    assert [w.message for w in streamed.warnings] == [w.message for w in mem.warnings]


def test_an_in_memory_record_beyond_the_regressor_takes_refine(signal_):
    """1.6e6 samples x 14 unknowns is beyond the whole regressor (once refused): f0 by Gauss-Newton on moments."""
    x = _record(n=1_600_000, seed=4)
    est = st.estimate(x, FS, f0=5.0, refine=True, method="ls", seed=0)
    assert est.streamed["passes"] == 1 and abs(est.f0 - F0) < 5 * est.f0_u and est.f0_u < 1e-8
    assert est.amplitudes[0] == pytest.approx(4.0, rel=1e-4)


def test_a_far_start_takes_another_pass():
    """When the f0 found on the first segment is far from the whole record's (here the segment is too short to
    tell them apart), Gauss-Newton leaves the moments' Taylor reach and a second pass is read there."""
    x = _record(n=300_000, seed=5)
    record = open_stream(x, FS)
    moments = blocksums.chunk_moments(x, 0, x.size, 2 * np.pi * (F0 + 3e-4) / FS, 6, 3, 1024)
    f0, _, reach = blocksums.gauss_newton(moments, F0 + 3e-4, FS, harmonics=6, offset=True, detrend=False)
    assert reach > blocksums.TAYLOR_LIMIT  # one pass would not do from there ...
    original = longrecord._search_start
    try:
        longrecord._search_start = lambda *a, **k: st.frequency.F0Estimate(
            f0=F0 + 3e-4, f0_std=0.0, initial=F0, band=(4.5, 5.5), nominal=5.0, evaluations=0)
        est = longrecord.estimate_stream(record, f0=5.0, refine=True, method="ls", seed=0)
    finally:
        longrecord._search_start = original
    assert est.streamed["passes"] >= 2  # ... a second pass at the f0 reached does
    dense = st.estimate(x, FS, f0=5.0, refine=True, method="ls", seed=0)
    assert est.f0 == pytest.approx(dense.f0, rel=1e-12)


def test_every_format_gives_the_same_numbers(files, small_chunks):
    ref = st.estimate(files / "rec.npy", FS, f0=F0, method="ls", stream=True)
    raw = st.estimate(files / "rec.bin", FS, f0=F0, method="ls", dtype="<f8", header_bytes=8, stream=True)
    h5 = st.estimate(files / "rec.h5", f0=F0, method="ls", channel="acc", stream=True)  # fs from the attribute
    tdms = st.estimate(files / "rec.tdms", f0=F0, method="ls", stream=True)  # fs from wf_increment
    for other in (raw, h5, tdms):
        np.testing.assert_array_equal(other.weights, ref.weights)
    assert (h5.channel, tdms.channel, tdms.unit) == ("acc", "g/acc", "m/s^2")


def test_a_short_raw_file_is_read_whole(files, signal_):
    est = st.estimate(files / "rec.bin", FS, f0=F0, method="ls", dtype="<f8", header_bytes=8)
    assert est.streamed is None and est.file.endswith("rec.bin")
    _close(est, st.estimate(signal_, FS, f0=F0, method="ls"), 1e-12)


def test_the_checks_run_on_a_streamed_record(tmp_path, small_chunks):
    """A given f0 0.2 mHz off: F0_OFF from the moments' f0 step, as in memory; a drift: DRIFT (read in spans)."""
    x = _record(n=300_000, seed=6) + 0.002 * np.arange(300_000) / FS  # a ramp of 1.5 % of A1's RMS
    np.save(tmp_path / "r.npy", x)
    codes = {}
    for f0 in (F0 + 2e-4, F0):
        mem = st.estimate(x, FS, f0=f0, method="ls")
        streamed = st.estimate(tmp_path / "r.npy", FS, f0=f0, method="ls", stream=True)
        codes[f0] = [w.code.value for w in streamed.warnings]
        assert codes[f0] == [w.code.value for w in mem.warnings]
    assert "f0_off" in codes[F0 + 2e-4] and "f0_off" not in codes[F0]
    assert "drift" in codes[F0]


def test_the_f0_step_from_moments_is_the_residuals(signal_):
    """The check's Gauss-Newton step in f0 from the block moments equals checks.f0_offset on the whole record."""
    from shaketable.checks import f0_offset
    from shaketable.estimation import least_squares
    from shaketable.estimators import Problem

    x = signal_[:300_000]
    est = least_squares(x, FS, f0=F0 + 1e-5, harmonics=6)
    problem = Problem(signal=x, fs=FS, f0=F0 + 1e-5, harmonics=6)
    step = blocksums.f0_step(problem.sums, np.r_[est.weights, est.offset], 6, True, False, FS)
    h = problem.design
    expected = f0_offset(x, est, design=h, residual=x - h @ np.r_[est.weights, est.offset])
    assert step[0] == pytest.approx(expected[0], rel=1e-8) and step[1] == pytest.approx(expected[1], rel=1e-6)


# -- on a Dask cluster --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_a_dask_cluster_gives_the_local_result(files, cluster, small_chunks):
    local = st.estimate(files / "rec.h5", f0=5.0, refine=True, method="ls", seed=2, channel="acc", stream=True)
    dask = st.estimate(files / "rec.h5", f0=5.0, refine=True, method="ls", seed=2, channel="acc",
                       scheduler=cluster.scheduler_address)
    assert dask.streamed["scheduler"] == cluster.scheduler_address and dask.streamed["chunks"] == 7
    assert dask.f0 == pytest.approx(local.f0, rel=1e-12)
    _close(local, dask, 1e-12)


def test_a_worker_killed_mid_run_loses_no_chunk(files, cluster, small_chunks):
    from distributed import Client

    with Client(cluster.scheduler_address) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def progress(done, total):
        if not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(done)

    local = st.estimate(files / "rec.npy", FS, f0=F0, method="ls", stream=True)
    dask = st.estimate(files / "rec.npy", FS, f0=F0, method="ls", scheduler=cluster.scheduler_address,
                       progress=progress)
    assert killed and dask.streamed["chunks"] == 7
    _close(local, dask, 1e-12)


def test_a_scheduler_that_does_not_answer_is_one_line(files, tmp_path, capsys):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens there once closed
    table = tmp_path / "t.csv"
    code = main(["estimate", str(files / "rec.npy"), "--fs", "1000", "--f0", "5", "--scheduler",
                 f"tcp://127.0.0.1:{port}", "--timeout", "1", "--table", str(table)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "did not answer" in err[0] and not table.exists()


# -- the CLI and bad input ----------------------------------------------------------------------------------------


def test_the_cli_streams_and_says_so(files, capsys):
    code = main(["estimate", str(files / "rec.npy"), "--fs", "1000", "--f0", "5", "--refine", "--stream",
                 "--method", "ls", "--seed", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["streamed"]["passes"] == 1 and abs(out["f0"] - F0) < 1e-6
    code = main(["estimate", str(files / "rec.bin"), "--dtype", "float64", "--header-bytes", "8", "--fs", "1000",
                 "--f0", str(F0), "--stream", "--method", "ls"])
    text = capsys.readouterr().out
    assert code == 0 and "read in 1 chunks, 1 pass(es)" in text and "rec.bin" in text


@pytest.mark.parametrize("argv, words", [
    (["rec.bin", "--f0", "5"], "give both --dtype"),
    (["rec.bin", "--dtype", "float64", "--f0", "5"], "give both --dtype"),
    (["rec.bin", "--dtype", "complex128", "--fs", "1000", "--f0", "5"], "not a real numeric"),
    (["rec.bin", "--dtype", "nonsense", "--fs", "1000", "--f0", "5"], "is not a sample type"),
    (["rec.bin", "--dtype", "float64", "--header-bytes", "3", "--fs", "1000", "--f0", "5"], "not a whole number"),
    (["rec.npy", "--fs", "1000", "--f0", "5", "--stream", "--start", "2"], "--start needs the record in memory"),
    (["rec.npy", "--fs", "1000", "--f0", "5", "--stream", "--robust"], "--robust needs the record in memory"),
    (["rec.npy", "--fs", "1000", "--f0", "5", "--stream", "--method", "fft"], "'ls' or 'sa'"),
    (["rec.npy", "--fs", "1000", "--f0", "5", "--scheduler", "nowhere"], "is not an address"),
    (["rec.h5", "--f0", "5", "--stream"], "name one with channel"),
    (["rec.h5", "--channel", "nothere", "--f0", "5", "--stream"], "no one-dimensional dataset"),
])
def test_bad_input_is_one_line(files, capsys, argv, words):
    code = main(["estimate", str(files / argv[0])] + argv[1:])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and words in err[0], err


def test_files_whose_length_disagrees_with_their_declaration_are_refused(files, signal_, tmp_path):
    import h5py

    data = (files / "rec.npy").read_bytes()
    (tmp_path / "cut.npy").write_bytes(data[: len(data) - 800])
    with pytest.raises(InvalidSignalError, match="truncated"):
        st.estimate(tmp_path / "cut.npy", FS, f0=F0, stream=True)
    tdms = (files / "rec.tdms").read_bytes()
    (tmp_path / "cut.tdms").write_bytes(tdms[: len(tdms) - 5000])
    with pytest.raises(InvalidSignalError, match="cut short"):
        st.estimate(tmp_path / "cut.tdms", f0=F0, stream=True)
    with h5py.File(tmp_path / "c.h5", "w") as f:
        f.create_dataset("acc", data=signal_)  # contiguous
    h5 = (tmp_path / "c.h5").read_bytes()
    (tmp_path / "cut.h5").write_bytes(h5[: len(h5) // 2])
    with pytest.raises((InvalidSignalError, InputFileError)):
        st.estimate(tmp_path / "cut.h5", FS, f0=F0, channel="acc", stream=True)
    with pytest.raises(InvalidParameterError, match="give its path"):
        st.estimate(signal_, FS, f0=F0, dtype="float64")
    with pytest.raises(InvalidParameterError, match="file's path"):
        st.estimate(signal_, FS, f0=F0, scheduler="tcp://127.0.0.1:1")


def test_a_non_finite_sample_in_a_later_chunk_is_named(tmp_path, small_chunks):
    x = _record(n=200_000, seed=7)
    x[150_001] = np.nan
    np.save(tmp_path / "nan.npy", x)
    with pytest.raises(InvalidSignalError, match="sample 150001 is nan"):
        st.estimate(tmp_path / "nan.npy", FS, f0=F0, stream=True)


def test_the_drift_from_moments_is_the_residuals():
    """A long record's drift check takes the residual's slope from the block moments: checks.drift's on the whole
    residual, to 1e-9."""
    from shaketable.checks import drift
    from shaketable.estimation import least_squares
    from shaketable.estimators import Problem

    x = _record(n=1_200_000, seed=8) + 0.0003 * np.arange(1_200_000) / FS
    est = least_squares(x, FS, f0=F0, harmonics=6)
    problem = Problem(signal=x, fs=FS, f0=F0, harmonics=6)
    solution = np.r_[est.weights, est.offset]
    got = problem.drift(solution)
    expected = drift(x, est, residual=x - problem.design @ solution)
    assert got[0] == pytest.approx(expected[0], rel=1e-9) and got[1] == pytest.approx(expected[1], rel=1e-6)
    assert "drift" in [w.code.value for w in st.estimate(x, FS, f0=F0, method="ls").warnings]


def test_a_clipped_streamed_record_is_refused_unless_allowed(tmp_path, capsys, small_chunks):
    """The clipping rule counts the samples at the extremes chunk by chunk: a record read a chunk at a time is
    refused as one held in memory is, and --allow-clipped analyses it with the warning."""
    x = np.clip(_record(n=300_000, seed=9), -3.5, 3.5)
    np.save(tmp_path / "clip.npy", x)
    argv = ["estimate", str(tmp_path / "clip.npy"), "--fs", "1000", "--f0", str(F0), "--method", "ls"]
    assert main(argv + ["--no-stream"]) == 2
    whole = capsys.readouterr().err.strip()
    assert main(argv + ["--stream"]) == 2
    streamed = capsys.readouterr().err.strip()
    assert "looks clipped" in streamed and streamed == whole
    assert main(argv + ["--stream", "--allow-clipped", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "clipped" in [w["code"] for w in out["warnings"]]
