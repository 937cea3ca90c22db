"""CSV and text tables the way DAQ software writes them: units in the header or in a units row,
time in ms/us/ns/min, a preamble of metadata, lab encodings (UTF-8 with or without BOM, UTF-16
with BOM, Windows-1252), a non-English time column, the sampling rate in the preamble.

Every file is written as bytes with an explicit encoding; every expectation is computed by hand
from the numbers written.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InputFileError
from shaketable.io import list_channels, read_signal


def put(tmp_path, name, text, encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding))
    return p


# --------------------------------------------------------------- the unit in the header

@pytest.mark.parametrize("time_cell, times, fs, t0", [
    ("Time (s)", ["0.25", "0.26", "0.27"], 100.0, 0.25),
    ("Time [ms]", ["100", "101", "102"], 1000.0, 0.1),
    ("t/s", ["2", "2.5", "3"], 2.0, 2.0),
    ("Time [us]", ["2500", "3000", "3500"], 2000.0, 0.0025),
    ("Time (µs)", ["2500", "3000", "3500"], 2000.0, 0.0025),
    ("time [ns]", ["0", "250000", "500000"], 4000.0, 0.0),
    ("Time (min)", ["0.5", "1.0", "1.5"], 1 / 30, 30.0),
])
@pytest.mark.parametrize("accel_cell, name, unit", [("Accel (g)", "Accel", "g"), ("acc [m/s^2]", "acc", "m/s^2")])
def test_time_and_unit_in_the_header(tmp_path, time_cell, times, fs, t0, accel_cell, name, unit):
    rows = "".join(f"{t},{v}\n" for t, v in zip(times, ["0.5", "-1.25", "2"]))
    p = put(tmp_path, "daq.csv", f"{time_cell},{accel_cell}\n{rows}")
    ch = read_signal(p)
    assert ch.values.tolist() == [0.5, -1.25, 2.0]
    assert ch.fs == pytest.approx(fs, rel=1e-12) and ch.t0 == pytest.approx(t0, rel=1e-12, abs=1e-15)
    assert ch.name == name and ch.unit_str == unit
    assert list_channels(p) == [{"name": name, "fs": pytest.approx(fs, rel=1e-12), "samples": 3, "unit": unit}]


def test_whitespace_table_keeps_a_unit_with_its_name(tmp_path):
    p = put(tmp_path, "ws.dat", "Time (s)   Accel (g)\n0.0   1.5\n0.5   2.5\n1.0   3.5\n")
    ch = read_signal(p)
    assert (ch.name, ch.unit_str, ch.fs, ch.t0, ch.values.tolist()) == ("Accel", "g", 2.0, 0.0, [1.5, 2.5, 3.5])


def test_column_matches_the_whole_cell_or_the_bare_name(tmp_path):
    p = put(tmp_path, "a.csv", "Time [ms],Accel (g),Force [kN]\n0,1,10\n2,2,20\n4,3,30\n")
    for column in ("Force [kN]", "Force"):
        ch = read_signal(p, column=column)
        assert (ch.name, ch.unit_str, ch.fs, ch.values.tolist()) == ("Force", "kN", 500.0, [10.0, 20.0, 30.0])
    assert read_signal(p, column="Accel").values.tolist() == [1.0, 2.0, 3.0]


def test_a_bare_name_of_two_columns_is_ambiguous(tmp_path):
    p = put(tmp_path, "a.csv", "t,a [V],a [g]\n0,1,2\n1,2,3\n")
    with pytest.raises(InputFileError, match=r"'a' is ambiguous.*'a \[V\]', 'a \[g\]'"):
        read_signal(p, column="a")
    assert read_signal(p, column="a [g]").values.tolist() == [2.0, 3.0]


def test_time_column_in_an_unknown_unit_is_refused_naming_it(tmp_path):
    p = put(tmp_path, "a.csv", "Time [parsec],a\n0,1\n1,2\n")
    for call in (lambda: read_signal(p), lambda: read_signal(p, fs=10.0), lambda: list_channels(p)):
        with pytest.raises(InputFileError, match=r"a.csv: time column 'Time \[parsec\]' is in 'parsec'") as info:
            call()
        assert len(str(info.value).splitlines()) == 1


# --------------------------------------------------------------- a units row

@pytest.mark.parametrize("text, fs, unit", [
    ("time,accel\ns,m/s^2\n0,1\n0.1,2\n0.2,3\n", 10.0, "m/s^2"),
    ("time;accel\n[ms];(g)\n0;1\n10;2\n20;3\n", 100.0, "g"),
    ("Time\tAccel\n(s)\t[m/s²]\n0\t1\n0.25\t2\n0.5\t3\n", 4.0, "m/s²"),
])
def test_units_row_gives_the_units_and_is_not_data(tmp_path, text, fs, unit):
    p = put(tmp_path, "u.csv", text)
    ch = read_signal(p)
    assert ch.values.tolist() == [1.0, 2.0, 3.0] and ch.fs == pytest.approx(fs, rel=1e-12) and ch.t0 == 0.0
    assert ch.name.lower() == "accel"
    canonical = "m/s^2" if unit == "m/s²" else unit  # acceleration units are given in one spelling
    assert ch.unit_str == canonical and list_channels(p)[0]["unit"] == canonical


# --------------------------------------------------------------- a preamble

DAQ_EXPORT = """\
Measurement export
Date: 2024-03-01 10:12:05
Operator: Smith
Channels: 2

Time (s),Accel (g)
1.000,0.10
1.001,0.20
1.002,0.30
1.003,0.40
"""


def test_preamble_is_found_automatically(tmp_path):
    ch = read_signal(put(tmp_path, "p.csv", DAQ_EXPORT))
    assert ch.values.tolist() == [0.1, 0.2, 0.3, 0.4] and ch.name == "Accel" and ch.unit_str == "g"
    assert ch.fs == pytest.approx(1000.0, rel=1e-9) and ch.t0 == 1.0


def test_key_value_preamble_with_semicolons(tmp_path):
    text = "Operator;Smith\nProject;Table 2\nt;a\n0;5\n0,5;6\n1;7\n"
    ch = read_signal(put(tmp_path, "p.csv", text))
    assert (ch.name, ch.unit_str, ch.fs, ch.t0, ch.values.tolist()) == ("a", "", 2.0, 0.0, [5.0, 6.0, 7.0])


def test_a_bad_cell_below_a_preamble_names_its_line_in_the_file(tmp_path):
    p = put(tmp_path, "p.csv", "Date: today\nRig: 3\n\ntime,accel\n0,1\n0.1,2\n0.2,x\n0.3,4\n")
    with pytest.raises(InputFileError, match="column 'accel' is not numeric: line 7 holds 'x'"):
        read_signal(p)


def test_skip_rows_for_a_preamble_detection_cannot_find(tmp_path):
    # A calibration block of numbers above the table looks like data: only the user knows.
    text = "Channel,Gain\n1,2.5\n2,1.0\ntime,accel\n0,1\n0.01,2\n0.02,3\n"
    p = put(tmp_path, "cal.csv", text)
    with pytest.raises(InputFileError, match="cal.csv"):
        read_signal(p)
    ch = read_signal(p, skip_rows=3)
    assert (ch.name, ch.unit_str, ch.t0, ch.values.tolist()) == ("accel", "", 0.0, [1.0, 2.0, 3.0])
    assert ch.fs == pytest.approx(100.0, rel=1e-12)
    with pytest.raises(InputFileError, match="nothing left to read after skipping 9 lines"):
        read_signal(p, skip_rows=9)


def test_skip_rows_on_the_command_line(tmp_path, capsys):
    from shaketable.cli import main

    t = np.arange(500) / 500.0
    rows = "".join(f"{x:.4f},{np.sin(2 * np.pi * 5 * x):.9f}\n" for x in t)
    p = put(tmp_path, "cal.csv", "Channel,Gain\n1,2.5\n2,1.0\ntime,accel\n" + rows)
    assert main(["estimate", str(p), "--f0", "5", "--method", "ls", "--json", "--skip-rows", "3"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["fs"] == pytest.approx(500.0) and d["harmonics"][0]["amplitude"] == pytest.approx(1.0, abs=1e-6)


# --------------------------------------------------------------- the sampling rate in the preamble

@pytest.mark.parametrize("line, fs", [("Sample rate: 1000 Hz", 1000.0), ("fs=2000", 2000.0),
                                      ("Sampling Frequency;500", 500.0), ("# Scan rate: 2 kHz", 2000.0)])
def test_preamble_rate_gives_fs_without_a_time_column(tmp_path, line, fs):
    p = put(tmp_path, "r.txt", f"Rig 3\n{line}\naccel [g]\n1\n2\n3\n")
    ch = read_signal(p)
    assert (ch.name, ch.unit_str, ch.fs, ch.t0, ch.values.tolist()) == ("accel", "g", fs, 0.0, [1.0, 2.0, 3.0])
    assert ch.warnings == ()
    assert list_channels(p) == [{"name": "accel", "fs": fs, "samples": 3, "unit": "g"}]


def test_preamble_rate_that_disagrees_with_the_time_column_is_a_warning(tmp_path):
    p = put(tmp_path, "r.csv", "Sample rate: 2000 Hz\ntime,a\n0,1\n0.001,2\n0.002,3\n")
    ch = read_signal(p)
    assert ch.fs == pytest.approx(1000.0) and ch.values.tolist() == [1.0, 2.0, 3.0]  # the time column wins
    assert codes(ch.warnings) == {WarningCode.TIME_STEP_MISMATCH}
    assert "1000 Hz" in ch.warnings[0].message and "2000 Hz" in ch.warnings[0].message
    # 0.05 % off: the printed rate, no warning
    q = put(tmp_path, "q.csv", "Sample rate: 1000.5 Hz\ntime,a\n0,1\n0.001,2\n0.002,3\n")
    assert read_signal(q).warnings == ()


# --------------------------------------------------------------- encodings

def test_windows_1252_german_export(tmp_path):
    text = "Prüfstand: Hydraulik 2\nZeit [ms];Beschleunigung [m/s²]\n0;1,5\n2;2,5\n4;3,5\n"
    p = put(tmp_path, "de.csv", text, "cp1252")
    for time_column in ("Zeit", "Zeit [ms]"):  # named by the user; its unit in the header still counts
        ch = read_signal(p, time_column=time_column)
        assert ch.values.tolist() == [1.5, 2.5, 3.5] and ch.fs == pytest.approx(500.0, rel=1e-12) and ch.t0 == 0.0
        assert ch.name == "Beschleunigung" and ch.unit_str == "m/s^2"


def test_windows_1252_spanish_export(tmp_path):
    text = "Título: ensayo 3\nTiempo (s);Aceleración (g)\n0,0;1,0\n0,1;2,0\n0,2;3,0\n"
    ch = read_signal(put(tmp_path, "es.csv", text, "cp1252"), time_column="Tiempo")
    assert (ch.name, ch.unit_str, ch.t0, ch.values.tolist()) == ("Aceleración", "g", 0.0, [1.0, 2.0, 3.0])
    assert ch.fs == pytest.approx(10.0, rel=1e-12)


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le-bom", "utf-16-be-bom", "utf-8-sig", "utf-8"])
def test_unicode_encodings(tmp_path, encoding):
    text = "Zeit [µs]\tBeschleunigung [m/s²]\n0\t-1\n250\t0\n500\t1\n"
    p = tmp_path / "u.txt"
    if encoding.endswith("-bom"):
        order = encoding[7:9]
        p.write_bytes((b"\xff\xfe" if order == "le" else b"\xfe\xff") + text.encode(f"utf-16-{order}"))
    else:
        p.write_bytes(text.encode(encoding))
    ch = read_signal(p, time_column="Zeit")
    assert ch.values.tolist() == [-1.0, 0.0, 1.0] and ch.fs == pytest.approx(4000.0, rel=1e-12) and ch.t0 == 0.0
    assert ch.name == "Beschleunigung" and ch.unit_str == "m/s^2"


@pytest.mark.parametrize("data, match", [
    (b"time,accel\n0,1\n0.1,\x81\n", "byte 0x81 at byte 19"),  # undefined in Windows-1252
    ("t,a\n0,1\n0.1,2\n".encode("utf-16-le"), "NUL byte at byte 1"),  # UTF-16 without a byte-order mark
    (b"\xff\xfet\x00,\x00a", "byte-order mark"),  # UTF-16 cut in the middle of a character
    (b"time,accel\n0,1\n0.1,\xb52\n", "byte 0xB5"),  # a byte inside a number is no Windows-1252 text
])
def test_bytes_that_are_no_text_are_refused_naming_the_byte(tmp_path, data, match):
    p = tmp_path / "x.csv"
    p.write_bytes(data)
    for call in (lambda: read_signal(p), lambda: list_channels(p)):
        with pytest.raises(InputFileError, match="x.csv: not a text file") as info:
            call()
        assert match in str(info.value) and len(str(info.value).splitlines()) == 1


# --------------------------------------------------------------- the command line

def _ms_record(tmp_path):
    fs = 1000.0
    t = np.arange(1000) / fs
    a = 0.5 * np.sin(2 * np.pi * 5 * t) + 0.05 * np.sin(2 * np.pi * 10 * t + 0.3)
    rows = "".join(f"{1000 * x:.0f},{v:.9f}\n" for x, v in zip(t, a))
    return put(tmp_path, "ms.csv", "Sample rate: 1000 Hz\nTime [ms],Accel (g)\n" + rows)


def test_cli_estimate_on_a_time_column_in_ms(tmp_path, capsys):
    from shaketable.cli import main

    p = _ms_record(tmp_path)
    assert main(["estimate", str(p), "--f0", "5", "--method", "ls", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["f0"] == 5.0 and d["fs"] == pytest.approx(1000.0, rel=1e-12) and d["n_samples"] == 1000
    assert d["channel"] == "Accel" and d["unit"] == "g" and d["warnings"] == []
    assert d["harmonics"][0]["amplitude"] == pytest.approx(0.5, abs=1e-8)
    assert d["harmonics"][1]["amplitude"] == pytest.approx(0.05, abs=1e-8)


def test_cli_channels_lists_names_and_units(tmp_path, capsys):
    from shaketable.cli import main

    p = put(tmp_path, "c.csv", "Date: 2024-03-01\nTime [ms],Accel (g),Force [kN]\n0,1,10\n2,2,20\n4,3,30\n")
    assert main(["channels", str(p), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["channels"] == [{"name": "Accel", "fs": 500.0, "samples": 3, "unit": "g"},
                             {"name": "Force", "fs": 500.0, "samples": 3, "unit": "kN"}]


# --------------------------------------------------------------- columns that are not signals


def test_a_sample_counter_is_never_the_default_signal(tmp_path):
    t = np.arange(2000) / 1000.0
    rows = "\n".join(f"{k},{x:.4f},{4 * np.sin(2 * np.pi * 5 * x):.6f}" for k, x in enumerate(t))
    p = put(tmp_path, "idx.csv", "Sample,Time (s),Accel (g)\n" + rows + "\n")
    ch = read_signal(p)
    assert ch.name == "Accel" and ch.unit == "g" and ch.fs == pytest.approx(1000.0)
    assert [c["name"] for c in list_channels(p)] == ["Accel"]  # the counter is not listed ...
    assert read_signal(p, column="Sample").values[5] == 5.0  # ... but can be read by name
    q = put(tmp_path, "only.csv", "time,Sample\n" + "\n".join(f"{x:.4f},{k}" for k, x in enumerate(t)) + "\n")
    with pytest.raises(InputFileError, match="steps uniformly upwards .*name the signal with --channel"):
        read_signal(q)


def test_thousands_grouped_with_dots_and_a_decimal_comma(tmp_path):
    values = [118.208, 267.612, 1000.105, 1142.236, -2345.5]
    rows = "\n".join(f"{k / 1000:.3f};{v:,.3f}".replace(",", "_").replace(".", ",").replace("_", ".")
                     for k, v in enumerate(values))
    p = put(tmp_path, "eu.csv", "Time [s];acc [mm/s^2]\n" + rows + "\n")
    assert "1.000,105" in p.read_text()
    ch = read_signal(p)
    np.testing.assert_allclose(ch.values, values, rtol=0, atol=1e-12)
    late = "\n".join(f"{k / 1000:.3f};1.000,5".replace(".", ",", 1) for k in range(5, 300))
    bad = put(tmp_path, "bad.csv", "Time [s];acc\n" + rows + "\n" + late + "\n0,300;1.5\n")
    with pytest.raises(InputFileError, match="line 302 holds '1.5' in a table whose numbers group thousands"):
        read_signal(bad)
    mixed = put(tmp_path, "mixed.csv", "Time [s];acc\n" + rows + "\n0,005;1.5\n")
    with pytest.raises(InputFileError, match="line 2 holds '118,208' \\(a decimal comma, where other numbers"):
        read_signal(mixed)
