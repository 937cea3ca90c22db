"""Container readers on what instruments and MATLAB write: structs, time vectors and each fs spelling
in .mat files (v5 by scipy.io.savemat, v7.3-style groups by h5py), 2-D .npy arrays, short channel
names, and TDMS and WAV files cut short (written by npTDMS / scipy.io.wavfile, then cut).

Every expected value is computed by hand from what was written: the samples, 1 / the time step,
the first time, and the sample counts a cut file's header promises and its bytes hold.
"""

import json
import logging
import struct
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

from shaketable.cli import main
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InputFileError
from shaketable.io import list_channels, read_signal
from shaketable.io.npyfile import read_npy

FS = 1000.0
N = 2000
T = np.arange(N) / FS
ACC = 3.0 * np.sin(2 * np.pi * 5 * T) + 0.3 * np.sin(2 * np.pi * 15 * T)


def _savemat(path, variables):
    import scipy.io

    scipy.io.savemat(path, variables)
    return path


# --- MATLAB: structs, sampling and time bases ---------------------------------------------------


@pytest.mark.parametrize("spelling", ["fs", "Fs", "FS", "SampleRate", "sample_rate"])
def test_mat_struct_fields_are_channels_and_each_fs_spelling_gives_the_sampling(tmp_path, spelling):
    p = _savemat(tmp_path / "rec.mat", {"rec": {"accel": ACC, "force": 2 * ACC, spelling: 500.0}})
    assert [c["name"] for c in list_channels(p)] == ["rec.accel", "rec.force"]
    assert [c["fs"] for c in list_channels(p)] == [500.0, 500.0]
    ch = read_signal(p)
    assert (ch.name, ch.fs, ch.t0, ch.unit_str, ch.warnings) == ("rec.accel", 500.0, 0.0, "", ())
    np.testing.assert_array_equal(ch.values, ACC)
    q = _savemat(tmp_path / "top.mat", {"acc": ACC, spelling: 250.0})  # the same names at the top level
    assert read_signal(q).fs == 250.0


def test_mat_nested_structs_and_a_struct_array_of_one_element(tmp_path):
    one = np.zeros((1,), dtype=[("accel", object), ("fs", object)])  # a 1x1 struct array
    one[0]["accel"], one[0]["fs"] = 4 * ACC, 200.0
    p = _savemat(tmp_path / "n.mat", {"a": {"b": {"c": ACC}, "fs": 100.0}, "arr": one})
    assert [c["name"] for c in list_channels(p)] == ["a.b.c", "arr.accel"]
    c = read_signal(p, column="a.b.c")
    assert c.fs == 100.0  # a.fs applies to the fields of a, nested ones too
    np.testing.assert_array_equal(c.values, ACC)
    arr = read_signal(p, column="arr.accel")
    assert arr.fs == 200.0
    np.testing.assert_array_equal(arr.values, 4 * ACC)


def test_mat_time_vector_gives_fs_and_t0_and_is_no_channel(tmp_path):
    t = 12.5 + np.arange(N) / 400.0  # 400 Hz, starting at 12.5 s
    p = _savemat(tmp_path / "t.mat", {"t": t, "accel": ACC})
    assert [c["name"] for c in list_channels(p)] == ["accel"]  # the time base is not listed
    assert list_channels(p)[0]["fs"] == pytest.approx(400.0, rel=1e-9)
    ch = read_signal(p)  # the default is the signal, never the time base
    assert ch.name == "accel" and ch.fs == pytest.approx(400.0, rel=1e-9) and ch.t0 == 12.5 and ch.warnings == ()
    np.testing.assert_array_equal(ch.values, ACC)
    by_name = read_signal(p, column="t")  # a time base is still read when named
    assert by_name.name == "t" and by_name.t0 == 12.5
    np.testing.assert_array_equal(by_name.values, t)


def test_mat_uniform_increasing_vector_in_a_struct_is_its_time_base(tmp_path):
    stamps = 0.002 * np.arange(N) + 1.0  # named neither t nor time: found by its values (500 Hz)
    p = _savemat(tmp_path / "s.mat", {"rec": {"stamps": stamps, "accel": ACC}})
    assert [c["name"] for c in list_channels(p)] == ["rec.accel"]
    ch = read_signal(p)
    assert ch.name == "rec.accel" and ch.fs == pytest.approx(500.0, rel=1e-9) and ch.t0 == 1.0


def test_mat_time_column_names_the_time_variable(tmp_path):
    clock = 3.0 + np.arange(N) / 800.0  # two time bases: 't' is the default, time_column picks the other
    p = _savemat(tmp_path / "c.mat", {"t": T, "clock": clock, "accel": ACC})
    assert (read_signal(p).fs, read_signal(p).t0) == (pytest.approx(FS, rel=1e-9), 0.0)
    ch = read_signal(p, time_column="clock")
    assert ch.name == "accel" and ch.fs == pytest.approx(800.0, rel=1e-9) and ch.t0 == 3.0
    with pytest.raises(InputFileError, match=r"c\.mat: time_column 'nothing' names none of the vectors"):
        read_signal(p, time_column="nothing")


def test_mat_time_column_on_the_command_line(tmp_path, capsys):
    # 't' (500 Hz) would be the time base; --time-column when (1000 Hz, from 7 s) is the right one
    p = _savemat(tmp_path / "cli.mat", {"x": ACC, "t": np.arange(N) / 500.0, "when": 7.0 + T})
    assert main(["estimate", str(p), "--channel", "x", "--time-column", "when", "--f0", "5", "--method", "ls",
                 "--json"]) == 0
    est = json.loads(capsys.readouterr().out)
    assert est["fs"] == pytest.approx(FS, rel=1e-9)
    assert est["harmonics"][0]["amplitude"] == pytest.approx(3.0, rel=1e-9)
    assert est["thd"] == pytest.approx(0.1, rel=1e-9)


def test_mat_stored_fs_that_disagrees_with_the_time_vector_wins_with_a_warning(tmp_path):
    t = np.arange(N) / 1002.0  # 0.2 % off the stored 1000 Hz
    p = _savemat(tmp_path / "m.mat", {"rec": {"t": t, "accel": ACC, "fs": 1000.0}})
    ch = read_signal(p)
    assert ch.fs == 1000.0 and ch.t0 == 0.0
    assert codes(ch.warnings) == {WarningCode.TIME_STEP_MISMATCH}
    assert "'rec.t'" in ch.warnings[0].message and "'rec.fs'" in ch.warnings[0].message
    assert "1002" in ch.warnings[0].message and "1000 Hz is used" in ch.warnings[0].message
    close = _savemat(tmp_path / "ok.mat", {"rec": {"t": np.arange(N) / 1000.5, "accel": ACC, "fs": 1000.0}})
    assert read_signal(close).warnings == ()  # 0.05 %: within 0.1 %


def test_mat_v73_groups_give_the_same_names(tmp_path):
    import h5py

    p = tmp_path / "v73.mat"
    with h5py.File(p, "w") as f:  # what MATLAB -v7.3 writes: a struct is a group, vectors transposed
        rec = f.create_group("rec")
        rec.attrs["MATLAB_class"] = np.bytes_("struct")
        for name, value in (("accel", ACC), ("t", 2.0 + T), ("fs", np.array([[FS]]))):
            d = rec.create_dataset(name, data=np.atleast_2d(value).T if np.size(value) > 1 else value)
            d.attrs["MATLAB_class"] = np.bytes_("double")
        unit = rec.create_dataset("unit", data=np.frombuffer("m/s^2".encode("utf-16-le"), np.uint16)[:, None])
        unit.attrs["MATLAB_class"] = np.bytes_("char")  # text, stored as uint16: not a channel
        sub = rec.create_group("sub")
        sub.attrs["MATLAB_class"] = np.bytes_("struct")
        sub.create_dataset("disp", data=ACC[:, None] / 2).attrs["MATLAB_class"] = np.bytes_("double")
    assert [c["name"] for c in list_channels(p)] == ["rec.accel", "rec.sub.disp"]
    ch = read_signal(p, column="accel")
    assert (ch.name, ch.fs, ch.t0, ch.warnings) == ("rec.accel", FS, 2.0, ())
    np.testing.assert_array_equal(ch.values, ACC)
    assert read_signal(p, column="disp").fs == FS


def test_mat_struct_with_a_corrupt_field_is_skipped_without_a_crash(tmp_path):
    # A field's data element given type 1796 (scipy has no dtype for it and would crash): that struct is
    # left unread, the good one is read. Run in a child process so that a crash fails only this test.
    import scipy.io

    p = tmp_path / "bad.mat"
    scipy.io.savemat(p, {"good": {"accel": ACC, "fs": FS}, "bad": {"accel": ACC[:4]}})
    raw = bytearray(p.read_bytes())
    # The last struct's only field ends with its double data element: tag (type 9, 32 bytes) + 32 bytes.
    tag = struct.pack("<II", 9, 32)
    at = raw.rindex(tag)
    raw[at : at + 4] = struct.pack("<I", 1796)
    p.write_bytes(bytes(raw))
    child = textwrap.dedent(f"""
        from shaketable.io import list_channels, read_signal
        print([c["name"] for c in list_channels({str(p)!r})])
        ch = read_signal({str(p)!r})
        print(ch.name, ch.fs, ch.n_samples)
    """)
    run = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ["['good.accel']", f"good.accel {FS} {N}"]


def test_mat_char_variable_of_no_dimensions_is_skipped_without_a_crash(tmp_path):
    # Found fuzzing the struct walker: scipy's chars_to_strings crashes the interpreter on a char matrix
    # whose dimensions element holds no value (at the top level as in a struct field).
    import scipy.io

    p = tmp_path / "nodims.mat"
    scipy.io.savemat(p, {"unit": "m/s^2", "accel": ACC, "fs": FS})
    raw = p.read_bytes()
    at = raw.index(struct.pack("<IIii", 5, 8, 1, 5))  # 'unit': the dims element (int32, 8 bytes: 1 x 5)
    cut = raw[:at] + struct.pack("<II", 5, 0) + raw[at + 16 :]  # no dimensions; 8 bytes shorter
    size = struct.unpack("<I", raw[132:136])[0] - 8  # the first variable's byte count
    p.write_bytes(cut[:132] + struct.pack("<I", size) + cut[136:])
    child = f"from shaketable.io import read_signal; ch = read_signal({str(p)!r}); print(ch.name, ch.fs, ch.n_samples)"
    run = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.split() == ["accel", str(FS), str(N)]


def test_short_name_finds_the_unique_channel_and_lists_full_names_when_ambiguous(tmp_path):
    import h5py
    from nptdms import ChannelObject, TdmsWriter

    tdms = tmp_path / "a.tdms"
    with TdmsWriter(tdms) as w:
        w.write_segment([ChannelObject("table", "acc", ACC, properties={"wf_increment": 1 / FS}),
                         ChannelObject("table", "force", 2 * ACC, properties={"wf_increment": 1 / FS})])
    ch = read_signal(tdms, column="acc")
    assert ch.name == "table/acc" and ch.fs == pytest.approx(FS)
    np.testing.assert_array_equal(ch.values, ACC)
    h5 = tmp_path / "a.h5"
    with h5py.File(h5, "w") as f:
        for group in ("run1", "run2"):
            f.create_dataset(f"{group}/acc", data=ACC).attrs["fs"] = FS
        f.create_dataset("run2/force", data=2 * ACC).attrs["fs"] = FS
    assert read_signal(h5, column="force").name == "run2/force"
    with pytest.raises(InputFileError, match=r"a\.h5: channel 'acc' is ambiguous: .*'run1/acc', 'run2/acc'"):
        read_signal(h5, column="acc")
    mat = _savemat(tmp_path / "a.mat", {"rec": {"accel": ACC, "fs": FS}, "run": {"accel": ACC, "fs": FS}})
    with pytest.raises(InputFileError, match=r"'accel' is ambiguous: .*'rec\.accel', 'run\.accel'"):
        read_signal(mat, column="accel")


# --- NumPy ------------------------------------------------------------------------------------


def test_npy_2d_lists_every_column_and_reads_by_name(tmp_path):
    block = np.column_stack([ACC, 2 * ACC, 3 * ACC])
    p = tmp_path / "run.npy"
    np.save(p, block)
    assert list_channels(p) == [{"name": f"run[{j}]", "fs": None, "samples": N, "unit": ""} for j in range(3)]
    ch = read_npy(p, column="run[1]", fs=FS)
    assert ch.name == "run[1]" and ch.fs == FS
    np.testing.assert_array_equal(ch.values, 2 * ACC)
    np.testing.assert_array_equal(read_npy(p, column=2, fs=FS).values, 3 * ACC)
    rows = tmp_path / "rows.npy"
    np.save(rows, block.T)  # channels as rows: the longer axis is still time
    assert [c["samples"] for c in list_channels(rows)] == [N, N, N]
    np.testing.assert_array_equal(read_signal(rows, column="rows[2]", fs=FS).values, 3 * ACC)


def test_npy_2d_on_the_command_line_every_column_is_listed_and_analysed(tmp_path, capsys):
    import csv

    p = tmp_path / "two.npy"
    pure = 3.0 * np.sin(2 * np.pi * 5 * T)
    np.save(p, np.column_stack([pure, ACC]))
    assert main(["channels", str(p), "--json"]) == 0
    assert [c["name"] for c in json.loads(capsys.readouterr().out)["channels"]] == ["two[0]", "two[1]"]
    out = tmp_path / "out.csv"
    assert main(["batch", str(p), "--fs", "1000", "--f0", "5", "--method", "ls", "-o", str(out), "--workers", "1",
                 "--quiet"]) == 0
    rows = {r["channel"]: r for r in csv.DictReader(out.open())}
    assert sorted(rows) == ["two[0]", "two[1]"] and {r["status"] for r in rows.values()} == {"ok"}
    assert float(rows["two[0]"]["thd"]) == pytest.approx(0.0, abs=1e-12)
    assert float(rows["two[1]"]["thd"]) == pytest.approx(0.1, rel=1e-9)


# --- TDMS cut short ------------------------------------------------------------------------------


def _tdms(path, n_channels=1):
    from nptdms import ChannelObject, TdmsWriter

    with TdmsWriter(path) as w:
        w.write_segment([ChannelObject("g", name, (k + 1) * ACC, properties={"wf_increment": 1 / FS,
                                                                            "unit_string": "m/s^2"})
                         for k, name in enumerate(["acc", "force"][:n_channels])])
    raw = path.read_bytes()
    data_offset = 28 + struct.unpack("<Q", raw[20:28])[0]  # lead-in, then the metadata's length
    return raw, data_offset


def test_tdms_cut_in_its_data_is_read_with_a_truncated_warning_and_no_log_line(tmp_path, caplog, capfd):
    p = tmp_path / "cut.tdms"
    raw, data = _tdms(p)
    p.write_bytes(raw[: data + 1500 * 8 + 5])  # 1500 whole samples and 5 bytes of the next
    with caplog.at_level(logging.DEBUG):
        ch = read_signal(p)
        listing = list_channels(p)
    assert (ch.name, ch.fs, ch.unit_str, ch.n_samples) == ("g/acc", pytest.approx(FS), "m/s^2", 1500)
    np.testing.assert_array_equal(ch.values, ACC[:1500])
    assert codes(ch.warnings) == {WarningCode.TRUNCATED}
    assert "holds 1500 of the 2000 samples its header promised" in ch.warnings[0].message
    assert listing == [{"name": "g/acc", "fs": pytest.approx(FS), "samples": 1500, "unit": "m/s^2"}]
    assert [r for r in caplog.records if r.name.startswith("nptdms")] == []
    assert capfd.readouterr().err == ""


def test_tdms_fragment_of_26_samples_is_not_a_silent_good_channel(tmp_path):
    p = tmp_path / "fragment.tdms"
    raw, data = _tdms(p, n_channels=2)  # contiguous: 2000 of acc, then 2000 of force
    p.write_bytes(raw[: data + 26 * 8])
    ch = read_signal(p)
    assert ch.n_samples == 26
    np.testing.assert_array_equal(ch.values, ACC[:26])
    (w,) = ch.warnings
    assert w.code == WarningCode.TRUNCATED
    assert "holds 26 of the 2000 samples" in w.message and "'g/force' holds 0 of 2000" in w.message
    listing = list_channels(p)  # the emptied channel is listed (0 samples), and its read says why it fails
    assert [(c["name"], c["samples"]) for c in listing] == [("g/acc", 26), ("g/force", 0)]
    assert [w.code for w in listing.warnings] == [WarningCode.TRUNCATED]
    with pytest.raises(InputFileError, match="channel 'g/force' holds no samples \\(the TDMS file is cut short"):
        read_signal(p, column="force")


@pytest.mark.parametrize("keep", [10, 60], ids=["inside_the_lead_in", "inside_the_metadata"])
def test_tdms_cut_before_any_data_is_one_clear_error(tmp_path, keep):
    p = tmp_path / "head.tdms"
    raw, _ = _tdms(p)
    p.write_bytes(raw[:keep])
    for call in (lambda: read_signal(p), lambda: list_channels(p)):
        with pytest.raises(InputFileError) as info:
            call()
        text = str(info.value)
        assert text.startswith(f"{p}: the file is cut short") and len(text.splitlines()) == 1, text


def test_cli_on_a_cut_tdms_warns_in_text_and_json_and_prints_no_library_line(tmp_path, capsys):
    p = tmp_path / "cut.tdms"
    raw, data = _tdms(p)
    p.write_bytes(raw[: data + 1000 * 8 + 3])
    assert main(["channels", str(p), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["channels"] == [{"name": "g/acc", "fs": pytest.approx(FS), "samples": 1000, "unit": "m/s^2"}]
    assert "nptdms" not in err.lower()
    assert main(["estimate", str(p), "--channel", "acc", "--f0", "5", "--method", "ls", "--json"]) == 0
    out, err = capsys.readouterr()
    est = json.loads(out)
    assert est["channel"] == "g/acc" and est["n_samples"] == 1000
    assert est["harmonics"][0]["amplitude"] == pytest.approx(3.0, rel=1e-9)
    assert est["thd"] == pytest.approx(0.1, rel=1e-9)
    assert [w["code"] for w in est["warnings"]] == ["truncated"]
    assert "holds 1000 of the 2000 samples" in est["warnings"][0]["message"]
    assert err.splitlines() == [f"shaketable: warning: {est['warnings'][0]['message']} [truncated]"]


# --- WAV cut short -----------------------------------------------------------------------------


def _wav(path):
    from scipy.io import wavfile

    q = np.round(ACC / 4.0 * 32767).astype(np.int16)
    wavfile.write(path, int(FS), np.column_stack([q, -q]))
    return q


def test_wav_cut_in_its_data_chunk_is_read_with_a_truncated_warning(tmp_path):
    p = tmp_path / "cut.wav"
    q = _wav(p)
    raw = p.read_bytes()
    p.write_bytes(raw[: 44 + 1200 * 4 + 3])  # 44-byte header, 1200 frames of 2 x int16, 3 stray bytes
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a WavFileWarning that escapes fails the test
        ch = read_signal(p, scale=4.0, column=1)
        listing = list_channels(p)
    assert (ch.name, ch.fs, ch.n_samples) == ("cut[1]", FS, 1200)
    np.testing.assert_array_equal(ch.values, -q[:1200] / 32768 * 4.0)
    (w,) = ch.warnings
    assert w.code == WarningCode.TRUNCATED
    assert "promised 2000 samples per channel (8000 bytes) and the file holds 1200 (4803 bytes)" in w.message
    assert [c["samples"] for c in listing] == [1200, 1200]


def test_wav_library_warning_becomes_one_reader_warning(tmp_path):
    p = tmp_path / "odd.wav"
    q = _wav(p)
    raw = p.read_bytes()
    odd = raw[:36] + b"abcd" + struct.pack("<I", 4) + b"1234" + raw[36:]  # a chunk scipy does not know
    odd = odd[:4] + struct.pack("<I", len(odd) - 8) + odd[8:]
    p.write_bytes(odd)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ch = read_signal(p, scale=4.0)
    np.testing.assert_array_equal(ch.values, q / 32768 * 4.0)
    assert codes(ch.warnings) == {WarningCode.READER_WARNING}
    assert "Chunk (non-data) not understood" in ch.warnings[0].message


def test_wav_cut_before_its_first_whole_frame_is_one_clear_error(tmp_path):
    p = tmp_path / "head.wav"
    _wav(p)
    p.write_bytes(p.read_bytes()[: 44 + 3])  # the header and 3 bytes: not one frame of 2 x int16
    with pytest.raises(InputFileError) as info:
        read_signal(p, scale=1.0)
    text = str(info.value)
    assert text.startswith(f"{p}: the WAV file holds no samples") and len(text.splitlines()) == 1
    assert "promised 2000 samples per channel (8000 bytes) and the file holds 0 (3 bytes)" in text


def test_mat_a_time_column_of_a_matrix_is_its_time_base(tmp_path):
    t = np.arange(2000) / 1000.0 + 0.5
    a = 4 * np.sin(2 * np.pi * 5 * t)
    path = _savemat(tmp_path / "m.mat", {"data": np.column_stack([t, a, -a]), "SampleRate": 1000.0})
    assert [c["name"] for c in list_channels(path)] == ["data[1]", "data[2]"]
    ch = read_signal(path)  # once, data[0] (the time) was the default signal: A1 0.064, THD 70 %, no warning
    assert ch.name == "data[1]" and ch.fs == 1000.0 and ch.t0 == pytest.approx(0.5)
    np.testing.assert_array_equal(ch.values, a)


def test_mat_a_ramp_that_disagrees_with_the_stored_rate_is_a_signal(tmp_path):
    a = np.sin(2 * np.pi * 5 * np.arange(2000) / 1000.0)
    path = _savemat(tmp_path / "m.mat", {"acc": a, "fs": 1000.0, "ramp": np.linspace(0, 1, 2000)})
    assert [c["name"] for c in list_channels(path)] == ["acc", "ramp"]
    ch = read_signal(path)
    assert ch.name == "acc" and ch.warnings == ()  # no time_step_mismatch against a ramp that is no clock
