"""The LabVIEW .lvm reader against files written by hand from NI's specification of the format.

Every file here is typed out cell by cell (no writer of shaketable makes them): a file header,
segment headers whose values sit in the same column as their channel's data, the channel-name
row, data rows. Each test compares a read with what the file says, worked out by hand.
"""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InputFileError
from shaketable.io import list_channels, read_signal

END = "***End_of_Header***"
DATE, TIME = "2026/03/02", "09:30:00"


def text(rows, sep="\t") -> str:
    """Rows of cells as the file's lines (CR-LF, as LabVIEW ends them)."""
    return "".join(sep.join(str(c) for c in row) + "\r\n" for row in rows)


def file_header(x_columns="One", multi="No", sep="\t", decimal=".") -> list:
    return [["LabVIEW Measurement", ""], ["Writer_Version", "2"], ["Reader_Version", "2"],
            ["Separator", "Tab" if sep == "\t" else "Comma"], ["Decimal_Separator", decimal],
            ["Multi_Headings", multi], ["X_Columns", x_columns], ["Time_Pref", "Relative"], ["Operator", "lab"],
            ["Date", DATE], ["Time", TIME], [END, ""], [""]]


def write(tmp_path, name, rows, sep="\t"):
    path = tmp_path / name
    path.write_bytes(text(rows, sep).encode())
    return path


def read(path, **kw):
    return read_signal(path, **kw)


# ------------------------------------------------------------------ X_Columns One, X_Value first


def test_x_value_first_with_a_comment_column_and_units(tmp_path):
    # X_Columns One: column 0 holds x = X0 + k * Delta_X; a Comment column at the far right holds text.
    rows = file_header("One") + [
        ["Channels", 2, "", ""],
        ["Samples", 4, 4, ""],
        ["Date", DATE, DATE, ""],
        ["Time", TIME, TIME, ""],
        ["Y_Unit_Label", "g", "Volts", ""],
        ["X_Dimension", "Time", "Time", ""],
        ["X0", "2.5000000000000000E-1", "2.5000000000000000E-1", ""],
        ["Delta_X", "0.002000", "0.002000", ""],
        [END, "", "", ""],
        ["X_Value", "accel", "drive", "Comment"],
        ["0.250000", "0.5", "-1.0", "start"],
        ["0.252000", "1.5", "-2.0"],
        ["0.254000", "2.5", "-3.0", "valve 2 open"],
        ["0.256000", "3.5", "-4.0", ""],
    ]
    path = write(tmp_path, "one.lvm", rows)
    accel = read(path)
    assert accel.name == "accel" and accel.unit_str == "g" and accel.fs == pytest.approx(500.0)
    assert accel.t0 == pytest.approx(0.25) and accel.warnings == ()
    np.testing.assert_array_equal(accel.values, [0.5, 1.5, 2.5, 3.5])
    drive = read(path, column="drive")
    assert drive.unit_str == "Volts" and drive.t0 == pytest.approx(0.25)
    np.testing.assert_array_equal(drive.values, [-1.0, -2.0, -3.0, -4.0])
    assert [c["name"] for c in list_channels(path)] == ["accel", "drive"]  # Comment is no channel


# ------------------------------------------------------------------ X_Columns No, empty first cell


def test_empty_first_cell_when_x_columns_is_no(tmp_path):
    rows = file_header("No") + [
        ["Channels", 1, ""],
        ["Samples", 3, ""],
        ["Y_Unit_Label", "m/s^2", ""],
        ["X_Dimension", "Time", ""],
        ["X0", "0.0000000000000000E+0", ""],
        ["Delta_X", "0.000250", ""],
        [END, "", ""],
        ["", "table", "Comment"],
        ["", "0.125", ""],
        ["", "-0.250", ""],
        ["", "0.375", ""],
    ]
    ch = read(write(tmp_path, "no.lvm", rows))
    assert ch.name == "table" and ch.fs == pytest.approx(4000.0) and ch.unit_str == "m/s^2" and ch.warnings == ()
    np.testing.assert_array_equal(ch.values, [0.125, -0.25, 0.375])


# ------------------------------------------------------------------ own Samples and Delta_X per channel


def _padded(tmp_path, x_columns):
    # accel: 6 samples at 1 kHz; force: 3 at 500 Hz; spare: an unconnected channel (Samples 0).
    # A shorter channel leaves blank cells under it; with One, column 0 is accel's x (the longest).
    x = [f"{k * 0.001:.6f}" for k in range(6)] if x_columns == "One" else [""] * 6
    force = ["10", "20", "30", "", "", ""]
    rows = file_header(x_columns) + [
        ["Channels", 3, "", "", ""],
        ["Samples", 6, 3, 0, ""],
        ["Y_Unit_Label", "g", "N", "V", ""],
        ["X_Dimension", "Time", "Time", "Time", ""],
        ["X0", "0.0", "0.0", "0.0", ""],
        ["Delta_X", "0.001000", "0.002000", "1.000000", ""],
        [END, "", "", "", ""],
        ["X_Value", "accel", "force", "spare", "Comment"],
    ] + [[x[k], f"{k}.5", force[k], ""] for k in range(6)]
    return write(tmp_path, f"padded_{x_columns}.lvm", rows)


@pytest.mark.parametrize("x_columns", ["No", "One"])
def test_channels_of_their_own_samples_and_delta_x(tmp_path, x_columns):
    path = _padded(tmp_path, x_columns)
    listing = {c["name"]: (c["fs"], c["samples"], c["unit"]) for c in list_channels(path)}
    assert listing == {"accel": (1000.0, 6, "g"), "force": (500.0, 3, "N"), "spare": (1.0, 0, "V")}
    accel, force = read(path), read(path, column="force")
    np.testing.assert_array_equal(accel.values, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5])
    np.testing.assert_array_equal(force.values, [10.0, 20.0, 30.0])
    assert force.fs == pytest.approx(500.0) and force.warnings == () and accel.warnings == ()
    with pytest.raises(InputFileError, match="channel 'spare' holds no samples"):
        read(path, column="spare")


# ------------------------------------------------------------------ a channel named time


def _timed(tmp_path, step, first=2.0):
    rows = file_header("No") + [
        ["Channels", 2, "", ""],
        ["Samples", 5, 5, ""],
        ["Y_Unit_Label", "s", "g", ""],
        ["X_Dimension", "Time", "Time", ""],
        ["X0", "0.0", "0.0", ""],
        ["Delta_X", "0.001000", "0.001000", ""],
        [END, "", "", ""],
        ["X_Value", "time", "accel", "Comment"],
    ] + [["", f"{first + k * step:.4f}", f"{k * 0.1:.1f}", ""] for k in range(5)]
    return write(tmp_path, f"time_{step}.lvm", rows)


def test_a_time_channel_is_a_channel_unless_named_the_time_column(tmp_path):
    path = _timed(tmp_path, 0.001)
    accel = read(path)  # the default is the first channel that is not named time
    assert accel.name == "accel" and accel.fs == pytest.approx(1000.0) and accel.t0 == 0.0 and accel.warnings == ()
    time = read(path, column="time")
    assert time.unit_str == "s"
    np.testing.assert_allclose(time.values, [2.0, 2.001, 2.002, 2.003, 2.004])
    timed = read(path, column="accel", time_column="time")
    assert timed.fs == pytest.approx(1000.0) and timed.t0 == pytest.approx(2.0) and timed.warnings == ()
    np.testing.assert_allclose(timed.values, [0.0, 0.1, 0.2, 0.3, 0.4])
    with pytest.raises(InputFileError, match="is the time column, not a signal"):
        read(path, column="time", time_column="time")


def test_a_time_channel_whose_step_disagrees_with_delta_x(tmp_path):
    path = _timed(tmp_path, 0.002)  # the time channel steps 2 ms, Delta_X says 1 ms
    accel = read(path)
    assert accel.fs == pytest.approx(1000.0) and codes(accel.warnings) == {WarningCode.TIME_STEP_MISMATCH}
    assert "500 Hz" in accel.warnings[0].message and "1000 Hz" in accel.warnings[0].message
    timed = read(path, time_column="time")
    assert timed.name == "accel" and timed.fs == pytest.approx(500.0) and timed.t0 == pytest.approx(2.0)
    assert [w.code for w in timed.warnings] == [WarningCode.TIME_STEP_MISMATCH]
    with pytest.raises(InputFileError, match="disagrees with time column 'time'"):
        read(path, time_column="time", fs=1000.0)


# ------------------------------------------------------------------ X_Columns Multi


def _multi(tmp_path, x2_step=0.002):
    # An X column before every Y column; header cells over the X columns are empty.
    rows = file_header("Multi", multi="Yes") + [
        ["Channels", 2, "", "", "", ""],
        ["Samples", 4, "", 2, "", ""],
        ["Date", DATE, "", DATE, "", ""],
        ["Time", TIME, "", TIME, "", ""],
        ["Y_Unit_Label", "g", "", "mm", "", ""],
        ["X_Dimension", "Time", "", "Time", "", ""],
        ["X0", "0.0", "", "1.0", "", ""],
        ["Delta_X", "0.001000", "", "0.002000", "", ""],
        [END, "", "", "", "", ""],
        ["X_Value", "ax", "X_Value", "stroke", "Comment"],
        ["0.000", "1", "1.000", "7"],
        ["0.001", "2", f"{1 + x2_step:.3f}", "8"],
        ["0.002", "3", "", ""],
        ["0.003", "4", "", ""],
    ]
    return write(tmp_path, "multi.lvm", rows)


def test_multi_x_columns(tmp_path):
    path = _multi(tmp_path)
    ax, stroke = read(path, column="ax"), read(path, column="stroke")
    np.testing.assert_array_equal(ax.values, [1, 2, 3, 4])
    np.testing.assert_array_equal(stroke.values, [7, 8])
    assert (ax.fs, ax.unit_str, ax.t0) == (pytest.approx(1000.0), "g", 0.0)
    assert (stroke.fs, stroke.unit_str, stroke.t0) == (pytest.approx(500.0), "mm", pytest.approx(1.0))
    assert ax.warnings == () and stroke.warnings == ()
    assert [c["name"] for c in list_channels(path)] == ["ax", "stroke"]


def test_multi_x_column_that_disagrees_with_its_delta_x(tmp_path):
    path = _multi(tmp_path, x2_step=0.004)
    assert codes(read(path, column="stroke").warnings) == {WarningCode.TIME_STEP_MISMATCH}
    assert read(path, column="ax").warnings == ()
    by_x = read(path, column="stroke", time_column="X_Value")  # the channel's own X column
    assert by_x.fs == pytest.approx(250.0) and by_x.t0 == pytest.approx(1.0)


# ------------------------------------------------------------------ several segments


def _segment(start_time, delta="0.001000", unit="g", values=(1, 2, 3), extra=False):
    names = ["X_Value", "accel"] + (["load"] if extra else []) + ["Comment"]
    n = len(values)
    per = lambda v: [v] + ([v] if extra else [])  # noqa: E731
    return [
        ["Channels", 1 + extra] + [""] * (1 + extra),
        ["Samples"] + per(n) + [""],
        ["Date"] + per(DATE) + [""],
        ["Time"] + per(start_time) + [""],
        ["Y_Unit_Label"] + per(unit) + [""],
        ["X_Dimension"] + per("Time") + [""],
        ["X0"] + per("0.0") + [""],
        ["Delta_X"] + per(delta) + [""],
        [END] + [""] * (2 + extra),
        names,
    ] + [["", v] + ([10 * v] if extra else []) for v in values]


def test_segments_that_continue_one_another_are_one_channel(tmp_path):
    # Segment 2 starts 3 ms after segment 1 (three samples of 1 ms): one record, joined in order.
    rows = file_header("No", multi="Yes") + _segment("09:30:00") + [[""]] + _segment("09:30:00.003", values=(4, 5))
    path = write(tmp_path, "joined.lvm", rows)
    assert [(c["name"], c["samples"]) for c in list_channels(path)] == [("accel", 5)]
    ch = read(path)
    np.testing.assert_array_equal(ch.values, [1, 2, 3, 4, 5])
    assert ch.fs == pytest.approx(1000.0) and ch.unit_str == "g" and ch.warnings == ()


def test_segments_that_do_not_continue_are_separate_channels(tmp_path):
    # Segment 2 starts a minute later and adds a channel; segment 3 has another Delta_X.
    rows = (file_header("No", multi="Yes") + _segment("09:30:00") + [[""]]
            + _segment("09:31:00", values=(4, 5), extra=True) + [[""]]
            + _segment("09:32:00", delta="0.002000", values=(6, 7, 8, 9)))
    path = write(tmp_path, "separate.lvm", rows)
    listing = [(c["name"], c["fs"], c["samples"]) for c in list_channels(path)]
    assert listing == [("accel (segment 1)", 1000.0, 3), ("accel (segment 2)", 1000.0, 2),
                       ("accel (segment 3)", 500.0, 4), ("load", 1000.0, 2)]
    np.testing.assert_array_equal(read(path, column="accel (segment 2)").values, [4, 5])
    np.testing.assert_array_equal(read(path, column="load").values, [40, 50])
    np.testing.assert_array_equal(read(path, column=2).values, [6, 7, 8, 9])
    assert read(path).name == "accel (segment 1)"


def test_multi_headings_no_packets_without_a_header(tmp_path):
    # Only the first packet has a header; its Samples counts that packet. Later packets add samples.
    rows = file_header("No", multi="No") + _segment("09:30:00") + [[""], ["", 4], ["", 5], [""], ["", 6]]
    ch = read(write(tmp_path, "packets.lvm", rows))
    np.testing.assert_array_equal(ch.values, [1, 2, 3, 4, 5, 6])
    assert ch.unit_str == "g" and ch.warnings == ()
    rows[5][1] = "Yes"  # Multi_Headings Yes: every packet should have its header; read, with a warning
    ch = read(write(tmp_path, "packets_yes.lvm", rows))
    np.testing.assert_array_equal(ch.values, [1, 2, 3, 4, 5, 6])
    assert codes(ch.warnings) == {WarningCode.READER_WARNING}


def test_multi_headings_yes_with_a_gap_inside_a_channel_is_refused(tmp_path):
    rows = file_header("No", multi="Yes") + _segment("09:30:00", extra=True)[:-3] + [["", 1, 10], ["", "", 20],
                                                                                     ["", 3, 30]]
    path = write(tmp_path, "gap.lvm", rows)
    with pytest.raises(InputFileError, match="a blank cell inside channel 'accel'") as info:
        read(path)
    assert str(path) in str(info.value)


# ------------------------------------------------------------------ separators and decimal marks


@pytest.mark.parametrize("sep,decimal", [(",", "."), ("\t", ",")], ids=["comma separator", "decimal comma"])
def test_separator_and_decimal_separator(tmp_path, sep, decimal):
    def num(s):
        return s.replace(".", decimal)

    rows = file_header("One", sep=sep, decimal=decimal) + [
        ["Channels", 2, "", ""],
        ["Samples", 3, 3, ""],
        ["Y_Unit_Label", "g", "kN", ""],
        ["X_Dimension", "Time", "Time", ""],
        ["X0", num("0.5"), num("0.5"), ""],
        ["Delta_X", num("0.000500"), num("0.000500"), ""],
        [END, "", "", ""],
        ["X_Value", "a", "f", "Comment"],
    ] + [[num(f"{0.5 + k * 0.0005:.4f}"), num(f"{k}.25"), num(f"-{k}.75"), ""] for k in range(3)]
    path = write(tmp_path, "sep.lvm", rows, sep=sep)
    a, f = read(path), read(path, column="f")
    np.testing.assert_array_equal(a.values, [0.25, 1.25, 2.25])
    np.testing.assert_array_equal(f.values, [-0.75, -1.75, -2.75])
    assert a.fs == pytest.approx(2000.0) and a.t0 == pytest.approx(0.5) and (a.unit_str, f.unit_str) == ("g", "kN")
    assert a.warnings == () and f.warnings == ()


# ------------------------------------------------------------------ a file cut short


def _long(tmp_path, held, newline=True):
    rows = file_header("One", multi="Yes") + [
        ["Channels", 1, ""], ["Samples", 500, ""], ["Y_Unit_Label", "g", ""], ["X_Dimension", "Time", ""],
        ["X0", "0.0", ""], ["Delta_X", "0.001000", ""], [END, "", ""], ["X_Value", "accel", "Comment"],
    ] + [[f"{k * 0.001:.3f}", f"{k}.125"] for k in range(held)]
    body = text(rows)
    path = tmp_path / "cut.lvm"
    path.write_bytes((body if newline else body[:-4]).encode())  # without newline: the last cell cut too
    return path


def test_a_segment_shorter_than_its_samples_is_read_with_a_warning(tmp_path):
    ch = read(_long(tmp_path, 320))
    assert ch.n_samples == 320 and ch.values[-1] == 319.125
    assert [w.code for w in ch.warnings] == [WarningCode.TRUNCATED]
    assert "500" in ch.warnings[0].message and "320" in ch.warnings[0].message


def test_a_file_cut_inside_its_last_line_drops_that_line(tmp_path):
    ch = read(_long(tmp_path, 320, newline=False))  # the last line reads '0.319\t319.1'
    assert ch.n_samples == 319 and ch.values[-1] == 318.125
    assert [w.code for w in ch.warnings] == [WarningCode.TRUNCATED]
    assert "500" in ch.warnings[0].message and "319" in ch.warnings[0].message


# ------------------------------------------------------------------ the command line


def _sine(tmp_path):
    # X_Columns No with two channels of their own rates: a 5 Hz sine at 1 kHz, a slow pressure at 100 Hz.
    k = np.arange(1000)
    sine = 2.0 * np.sin(2 * np.pi * 5 * k / 1000) + 0.1 * np.sin(2 * np.pi * 15 * k / 1000)
    rows = file_header("No", multi="Yes") + [
        ["Channels", 2, "", ""], ["Samples", 1000, 100, ""], ["Y_Unit_Label", "g", "bar", ""],
        ["X_Dimension", "Time", "Time", ""], ["X0", "0.0", "0.0", ""], ["Delta_X", "0.001000", "0.010000", ""],
        [END, "", "", ""], ["", "table accel", "pressure", "Comment"],
    ] + [["", f"{v:.9f}", f"{200 + j % 7}" if j < 100 else ""] for j, v in enumerate(sine)]
    return write(tmp_path, "sine.lvm", rows)


def test_cli_lists_every_channel_with_its_own_rate_and_count(tmp_path, capsys):
    from shaketable.cli import main

    path = _sine(tmp_path)
    assert main(["channels", str(path), "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["channels"]
    assert listed == [{"name": "table accel", "fs": 1000.0, "samples": 1000, "unit": "g"},
                      {"name": "pressure", "fs": 100.0, "samples": 100, "unit": "bar"}]


def test_cli_estimates_a_channel(tmp_path, capsys):
    from shaketable.cli import main

    path = _sine(tmp_path)
    assert main(["estimate", str(path), "--channel", "table accel", "--f0", "5", "--method", "ls", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["fs"] == 1000.0 and out["n_samples"] == 1000 and out["unit"] == "g"
    amplitude = {h["order"]: h["amplitude"] for h in out["harmonics"]}
    assert amplitude[1] == pytest.approx(2.0, abs=1e-6) and amplitude[3] == pytest.approx(0.1, abs=1e-6)


# ------------------------------------------------------------------ lvm-read first, where it is right


def test_lvm_read_reads_plain_files_and_never_a_pickle(tmp_path, monkeypatch):
    import lvm_read

    calls = []
    real = lvm_read.read_str
    monkeypatch.setattr(lvm_read, "read_str", lambda s, *a, **k: calls.append(1) or real(s, *a, **k))
    path = _sine(tmp_path).with_name("plain.lvm")
    rows = file_header("One") + [
        ["Channels", 1, ""], ["Samples", 3, ""], ["Y_Unit_Label", "g", ""], ["X_Dimension", "Time", ""],
        ["X0", "0.0", ""], ["Delta_X", "0.010000", ""], [END, "", ""], ["X_Value", "accel", "Comment"],
        ["0.00", "1.5"], ["0.01", "2.5"], ["0.02", "3.5"]]
    path.write_bytes(text(rows).encode())
    marker = tmp_path / "unpickled"

    class Planted:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    (tmp_path / "plain.lvm.pkl").write_bytes(pickle.dumps(Planted()))  # a cache planted next to the file
    ch = read(path)
    np.testing.assert_array_equal(ch.values, [1.5, 2.5, 3.5])
    assert ch.unit_str == "g" and calls == [1] and not marker.exists()
    read(_multi(tmp_path), column="stroke")  # Multi X columns: lvm-read would misplace them
    read(_padded(tmp_path, "No"), column="force")  # blank-padded channels
    read(_timed(tmp_path, 0.001))  # a time channel
    assert calls == [1]


# ------------------------------------------------------------------ bad files: one clear error


def _bad(header_rows, data_rows, x_columns="One", multi="Yes"):
    return file_header(x_columns, multi) + header_rows + data_rows


_HEAD = [["Channels", 1, ""], ["Samples", 2, ""], ["Y_Unit_Label", "g", ""], ["Delta_X", "0.001", ""],
         [END, "", ""], ["X_Value", "accel", "Comment"]]

BAD = {
    "a cell that is no number": (_bad(_HEAD, [["0", "1.5"], ["0.001", "1.5e"]]),
                                 "line 21: channel 'accel' holds '1.5e', not a number"),
    "a sample count that is no count": (_bad([["Samples", "many", ""]] + _HEAD[2:], [["0", "1"], ["1", "2"]]),
                                        "Samples of 'accel' 'many' is not a count"),
    "a special block that never ends": (_bad([["***Start_Special***"]] + _HEAD, []), "never ends"),
    "a segment header without its name row": (_bad(_HEAD[:5], [[""]]),
                                              "truncated LVM file (a segment header without its channel-name row)"),
    "data before any channel-name row": (file_header() + [["0.5", "1"]], "data before any channel-name row"),
    "X_Columns No with a named first column": (_bad(_HEAD[:5] + [["time", "accel", "Comment"]], [["0", "1"]], "No"),
                                               "begins with 'time', not X_Value"),
    "a decimal mark that is a letter": ([["LabVIEW Measurement", ""], ["Decimal_Separator", "x"], [END, ""]],
                                        "is not a decimal mark"),
}


@pytest.mark.parametrize("rows,message", BAD.values(), ids=BAD.keys())
def test_a_malformed_file_is_one_input_file_error(tmp_path, rows, message):
    path = write(tmp_path, "bad.lvm", rows)
    for call in (lambda: read(path), lambda: list_channels(path)):
        with pytest.raises(InputFileError) as info:
            call()
        assert message in str(info.value) and str(path) in str(info.value)
        assert len(str(info.value).splitlines()) == 1


def test_a_time_column_that_cannot_give_the_sampling(tmp_path):
    rows = file_header("No") + _HEAD[:5] + [["X_Value", "time", "accel", "Comment"]] + [
        ["", "0.0", "1"], ["", "0.001", "2"], ["", "0.005", "3"]]
    path = write(tmp_path, "badtime.lvm", rows)
    with pytest.raises(InputFileError, match="not uniformly spaced"):
        read(path, time_column="time")
    with pytest.raises(InputFileError, match="holds no times"):
        read(path, time_column="X_Value")  # X_Columns No: the X column is blank


def test_trailing_separators_after_the_comment_label(tmp_path):
    rows = file_header("One") + [
        ["Channels", 1, "", ""], ["Samples", 2, "", ""], ["Y_Unit_Label", "g", "", ""], ["Delta_X", "0.5", "", ""],
        [END, "", "", ""], ["X_Value", "accel", "Comment", "", ""], ["0.0", "1", "", ""], ["0.5", "2", "note", ""]]
    path = write(tmp_path, "trailing.lvm", rows)
    assert [(c["name"], c["fs"], c["samples"], c["unit"]) for c in list_channels(path)] == [("accel", 2.0, 2, "g")]


def test_a_name_repeated_in_segments_is_ambiguous_not_missing(tmp_path):
    header = ("LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\nDecimal_Separator\t.\n"
              "Multi_Headings\tYes\nX_Columns\tOne\nTime_Pref\tRelative\n***End_of_Header***\t\n\n")
    segment = ("Channels\t1\t\nSamples\t4\t\nDate\t2024/01/01\t\nTime\t12:00:00.0\t\nY_Unit_Label\tm/s^2\t\n"
               "X_Dimension\tTime\t\nX0\t0.0\t\nDelta_X\t0.001\t\n"
               "***End_of_Header***\t\t\nX_Value\tacc\tComment\n0\t1\n0.001\t2\n0.002\t3\n0.003\t4\n\n")
    path = tmp_path / "two.lvm"
    path.write_text(header + segment + segment)  # both start at X0 = 0: not one record, two
    assert [c["name"] for c in list_channels(path)] == ["acc (segment 1)", "acc (segment 2)"]
    with pytest.raises(InputFileError, match="channel 'acc' is ambiguous: the file holds 'acc \\(segment 1\\)'"):
        read_signal(path, column="acc")
    assert read_signal(path, column="acc (segment 2)").values.tolist() == [1.0, 2.0, 3.0, 4.0]
