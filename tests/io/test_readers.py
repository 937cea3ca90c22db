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
        read_signal(p, fs=1.0, scale=1.0 if suffix == ".wav" else None)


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


def test_uff58_round_trip(tmp_path):
    import pyuff

    p = tmp_path / "a.uff"
    axes = {f"{axis}_{field}": value for axis in ("orddenom", "z_axis")
            for field, value in (("spec_data_type", 0), ("len_unit_exp", 0), ("force_unit_exp", 0),
                                 ("temp_unit_exp", 0), ("axis_units_lab", "NONE"))}
    dataset = pyuff.prepare_58(
        binary=0, id1="table accel", id2="NONE", id3="NONE", id4="NONE", id5="NONE", func_type=1, ver_num=0,
        load_case_id=0, rsp_ent_name="NONE", rsp_node=1, rsp_dir=3, ref_ent_name="NONE", ref_node=0, ref_dir=0,
        ord_data_type=4, num_pts=DATA.size, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1 / FS,
        z_axis_value=0.0, abscissa_spec_data_type=17, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
        abscissa_temp_unit_exp=0, abscissa_axis_units_lab="s", ordinate_spec_data_type=12, ordinate_len_unit_exp=1,
        ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0, ordinate_axis_units_lab="m/s^2", data=DATA,
        x=np.arange(DATA.size) / FS, **axes)
    pyuff.UFF(str(p)).write_sets(dataset, mode="overwrite")
    ch = read_signal(p)
    assert ch.name == "table accel" and ch.fs == pytest.approx(FS) and ch.unit_str == "m/s^2"
    np.testing.assert_allclose(ch.values, DATA, rtol=1e-6, atol=1e-9)


LVM_HEADER = """LabVIEW Measurement\t
Writer_Version\t2
Reader_Version\t2
Separator\tTab
Decimal_Separator\t.
Multi_Headings\tNo
X_Columns\t{xcols}
Time_Pref\tRelative
Operator\tlab
Date\t2026/12/12
Time\t10:00:00.0
***End_of_Header***\t
\t
Channels\t2\t\t
Samples\t{n1}\t{n2}\t
Date\t2026/12/12\t2026/12/12\t
Time\t10:00:00.0\t10:00:00.0\t
X_Dimension\tTime\tTime\t
X0\t0.0\t0.0\t
Delta_X\t{d1}\t{d2}\t
***End_of_Header***\t\t\t
X_Value\taccel\tforce\tComment
"""


def _lvm(tmp_path, name, xcols, a, b, d1, d2, empty_first=False):
    rows = []
    for k in range(max(a.size, b.size)):
        x = "" if empty_first else f"{k * d1:.6f}"
        ca = f"{a[k]:.9f}" if k < a.size else ""
        cb = f"{b[k]:.9f}" if k < b.size else ""
        rows.append(f"{x}\t{ca}\t{cb}")
    text = LVM_HEADER.format(xcols=xcols, n1=a.size, n2=b.size, d1=d1, d2=d2) + "\n".join(rows) + "\n"
    p = tmp_path / name
    p.write_text(text)
    return p


def test_lvm_simple_and_awkward_layouts(tmp_path):
    a, b = DATA[:500], 2 * DATA[:500]
    simple = _lvm(tmp_path, "a.lvm", "One", a, b, 0.001, 0.001)
    ch = read_signal(simple)
    assert ch.name == "accel" and ch.fs == pytest.approx(1000.0)
    np.testing.assert_allclose(ch.values, a, atol=1e-8)
    # Channels of different lengths and sampling, and an empty first column: lvm-read's weak spot.
    odd = _lvm(tmp_path, "b.lvm", "No", a, DATA[:250], 0.001, 0.002, empty_first=True)
    assert read_signal(odd, column="force").fs == pytest.approx(500.0)
    assert read_signal(odd, column="force").n_samples == 250
    assert read_signal(odd).n_samples == 500
    assert not list(tmp_path.glob("*.pkl")) and not list(tmp_path.glob("*.pickle"))  # no cache written


def test_lvm_and_uff_bad_files(tmp_path):
    bad = tmp_path / "bad.lvm"
    bad.write_text("LabVIEW Measurement\t\nWriter_Version\t2\n***End_of_Header***\n")
    with pytest.raises(InputFileError, match="truncated|no numeric|X_Value"):
        read_signal(bad)
    junk = tmp_path / "bad.uff"
    junk.write_text("    -1\n  58\nnot really\n")
    with pytest.raises(InputFileError, match="not a readable UFF|no numeric"):
        read_signal(junk)


def test_review_cases(tmp_path):
    import h5py
    from scipy.io import wavfile

    bad_zip = tmp_path / "g.npz"
    bad_zip.write_bytes(b"PK\x03\x04garbage")
    with pytest.raises(InputFileError, match="not a readable .npz"):
        read_signal(bad_zip, fs=1.0)
    odd = tmp_path / "odd.h5"
    with h5py.File(odd, "w") as f:
        f.create_dataset("good", data=DATA).attrs["unit"] = np.bytes_(b"g")
        f.create_dataset("badfs", data=DATA).attrs["fs"] = "abc"
    with pytest.raises(InputFileError, match="badfs.*fs='abc'"):
        read_signal(odd, column="good", fs=FS)
    v73 = tmp_path / "v73.mat"
    with h5py.File(v73, "w") as f:
        f.create_dataset("fs", data=np.array([[FS]]))
        f.create_dataset("acc", data=DATA[None, :])
    assert read_signal(v73).fs == FS
    st = tmp_path / "st.wav"
    wavfile.write(st, 1000, np.zeros((100, 2), dtype=np.int16))
    names = [c["name"] for c in list_channels(st)]
    assert read_signal(st, scale=1.0, column=names[1]).name == "st[1]"
    npz = tmp_path / "o.npz"
    np.savez(npz, a=DATA, b=DATA)
    with pytest.raises(InputFileError, match="whole number"):
        read_signal(npz, column=1.5, fs=FS)
    short = tmp_path / "short.csv"
    short.write_text("time,acc\n0,1\n")
    with pytest.raises(InputFileError, match="at least 2 samples"):
        list_channels(short)


def test_matrices_give_one_channel_per_column(tmp_path):
    import h5py
    import scipy.io

    block = np.column_stack([DATA, 2 * DATA])
    p = tmp_path / "m.h5"
    with h5py.File(p, "w") as f:
        f.create_dataset("two", data=block).attrs["fs"] = FS
    assert [c["name"] for c in list_channels(p)] == ["two[0]", "two[1]"]
    np.testing.assert_array_equal(read_signal(p, column="two[1]").values, 2 * DATA)
    q = tmp_path / "m.mat"
    scipy.io.savemat(q, {"acc": block.T, "fs": FS})  # rows as channels, as MATLAB users often store them
    np.testing.assert_array_equal(read_signal(q, column="acc[1]").values, 2 * DATA)


def test_a_pickled_npz_is_refused_without_advice_to_unpickle(tmp_path):
    p = tmp_path / "objects.npz"
    np.savez(p, accel=np.array([{"a": 1}, None], dtype=object))
    with pytest.raises(InputFileError, match="holds pickled Python objects, which are never loaded") as info:
        read_signal(p, fs=1000.0)
    assert "allow_pickle" not in str(info.value)
