"""Readers for container formats: round trips through each format's own library."""

import json

import numpy as np
import pytest

from shaketable.cli import main
from shaketable.errors import InputFileError
from shaketable.io import list_channels, read_signal

FS = 1000.0
DATA = np.sin(2 * np.pi * 5 * np.arange(2000) / FS) * 3.0


def test_npz_round_trip(tmp_path):
    p = tmp_path / "a.npz"
    np.savez(p, accel=DATA, force=2 * DATA, fs=FS)
    ch = read_signal(p)
    assert ch.name == "accel" and ch.fs == FS
    np.testing.assert_array_equal(ch.data, DATA)
    assert read_signal(p, column="force").values[5] == 2 * DATA[5]
    assert [c["name"] for c in list_channels(p)] == ["accel", "force"]


def test_mat_round_trip_v5_and_v73(tmp_path):
    import h5py
    import scipy.io

    p = tmp_path / "a.mat"
    scipy.io.savemat(p, {"accel": DATA, "fs": FS})
    ch = read_signal(p)
    assert ch.name == "accel" and ch.fs == FS
    np.testing.assert_allclose(ch.values, DATA)
    q = tmp_path / "b.mat"  # v7.3 is HDF5
    with h5py.File(q, "w") as f:
        f.attrs["fs"] = FS
        f.create_dataset("accel", data=DATA)
    ch = read_signal(q)
    assert ch.fs == FS
    np.testing.assert_array_equal(ch.values, DATA)


def test_hdf5_round_trip_with_attributes(tmp_path):
    import h5py

    p = tmp_path / "a.h5"
    with h5py.File(p, "w") as f:
        d = f.create_dataset("table/accel", data=DATA)
        d.attrs["fs"] = FS
        d.attrs["unit"] = "m/s^2"
    ch = read_signal(p)
    assert ch.name == "table/accel" and ch.fs == FS and ch.unit_str == "m/s^2"
    np.testing.assert_array_equal(ch.values, DATA)


def test_tdms_round_trip(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    p = tmp_path / "a.tdms"
    with TdmsWriter(p) as writer:
        writer.write_segment([ChannelObject("table", "accel", DATA, properties={"wf_increment": 1 / FS,
                                                                                 "unit_string": "m/s^2"})])
    ch = read_signal(p)
    assert ch.name == "table/accel" and ch.fs == pytest.approx(FS) and ch.unit_str == "m/s^2"
    np.testing.assert_array_equal(ch.values, DATA)
    assert list_channels(p)[0]["unit"] == "m/s^2"


def test_wav_round_trip_needs_a_scale(tmp_path):
    from scipy.io import wavfile

    p = tmp_path / "a.wav"
    wavfile.write(p, 1000, np.clip(np.round(DATA / 4.0 * 32768), -32768, 32767).astype(np.int16))
    with pytest.raises(InputFileError, match="full scale"):
        read_signal(p)
    ch = read_signal(p, scale=4.0)
    assert ch.fs == FS
    np.testing.assert_allclose(ch.values, DATA, rtol=0, atol=4.0 / 32768)  # half an LSB of rounding, and one at the top


@pytest.mark.parametrize("suffix", [".npz", ".mat", ".h5", ".tdms", ".wav"])
def test_corrupt_files_are_one_clear_error(tmp_path, suffix):
    p = tmp_path / f"bad{suffix}"
    p.write_bytes(b"\x00\x01garbage" * 10)
    with pytest.raises(InputFileError, match="not a readable|no numeric"):
        read_signal(p, fs=1.0, scale=1.0)


def test_missing_channel_lists_the_others(tmp_path):
    p = tmp_path / "a.npz"
    np.savez(p, accel=DATA)
    with pytest.raises(InputFileError, match="no channel named 'x'; the channels are 'accel'"):
        read_signal(p, column="x", fs=FS)


def test_cli_channels_and_estimate_on_tdms(tmp_path, capsys):
    from nptdms import ChannelObject, TdmsWriter

    p = tmp_path / "a.tdms"
    with TdmsWriter(p) as writer:
        writer.write_segment([ChannelObject("g", "accel", DATA + 0.3 * np.sin(2 * np.pi * 15 * np.arange(2000) / FS),
                                            properties={"wf_increment": 1 / FS})])
    assert main(["channels", str(p), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["channels"][0]["name"] == "g/accel" and d["channels"][0]["samples"] == 2000
    assert main(["estimate", str(p), "--f0", "5", "--channel", "g/accel", "--method", "ls", "--json"]) == 0
    est = json.loads(capsys.readouterr().out)
    assert est["thd"] == pytest.approx(0.1, abs=1e-9)
    assert main(["channels", str(tmp_path / "x.npz")]) == 2


def test_unit_g_is_converted(tmp_path, capsys):
    p = tmp_path / "a.npz"
    np.savez(p, accel=DATA / 9.80665, fs=FS)
    ch = read_signal(p, unit="g")
    np.testing.assert_allclose(ch.values, DATA, rtol=1e-12)
    assert ch.unit_str == "m/s^2"
    with pytest.raises(InputFileError, match="unit"):
        read_signal(p, unit="mm")
    assert main(["estimate", str(p), "--f0", "5", "--unit", "g", "--method", "ls", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["harmonics"][0]["amplitude"] == pytest.approx(3.0, rel=1e-9)
    assert main(["track", str(p), "--f0", "5", "--unit", "g", "--method", "rls", "--start", "0.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_samples"] == 1500
