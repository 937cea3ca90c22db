"""Units from the file to every output: table headers, JSON, figures, the report, batch."""

import json

import numpy as np
import pytest

import shaketable
from shaketable.cli import main
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InputFileError
from shaketable.io import read_signal
from shaketable.units import STANDARD_GRAVITY, canonical, factor

FS = 1000.0
T = np.arange(2000) / FS
SINE = 2.0 * np.sin(2 * np.pi * 5 * T) + 0.3 * np.sin(2 * np.pi * 15 * T + 0.4)


def h5(path, unit):
    import h5py

    with h5py.File(path, "w") as f:
        d = f.create_dataset("table/acc", data=SINE)
        d.attrs["fs"] = FS
        if unit is not None:
            d.attrs["unit"] = unit
    return path


@pytest.mark.parametrize("spelling, name", [("m/s^2", "m/s^2"), ("m/s²", "m/s^2"), ("m/s2", "m/s^2"),
                                            ("m s^-2", "m/s^2"), ("G", "g"), ("gn", "g"), ("mm/s²", "mm/s^2"),
                                            ("V", "V"), ("", "")])
def test_spellings_of_a_unit(spelling, name):
    assert canonical(spelling) == name


def test_factors_are_inverse_and_g_is_standard_gravity():
    assert factor("g", "m/s^2") == STANDARD_GRAVITY
    assert factor("m/s^2", "g") * factor("g", "m/s^2") == pytest.approx(1.0, rel=1e-15)
    assert factor("mm/s^2", "m/s^2") == 1e-3


def test_the_file_unit_reaches_the_table_json_and_figures(tmp_path, capsys):
    path = h5(tmp_path / "a.h5", "m/s²")
    assert main(["estimate", str(path), "--f0", "5", "--method", "ls", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["unit"] == "m/s^2" and out["file"] == str(path) and out["channel"] == "table/acc"
    assert main(["estimate", str(path), "--f0", "5", "--method", "ls"]) == 0
    text = capsys.readouterr().out
    assert "amplitude +- u [m/s^2]" in text and "residual RMS" in text
    est = shaketable.estimate(read_signal(path), f0=5.0, method="ls")
    fig = est.plot(read_signal(path).values)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[0] == "acceleration [m/s^2]" and labels[2] == "peak amplitude [m/s^2]"


def test_a_voltage_channel_is_labelled_as_such(tmp_path):
    est = shaketable.estimate(read_signal(h5(tmp_path / "a.h5", "V")), f0=5.0, method="ls")
    assert est.unit == "V"
    assert [ax.get_ylabel() for ax in est.plot(SINE).axes][0] == "signal [V]"


def test_unit_g_against_a_declared_acceleration_unit_is_refused(tmp_path, capsys):
    path = h5(tmp_path / "a.h5", "m/s^2")
    with pytest.raises(InputFileError, match="declared in m/s\\^2 in the file; --unit g contradicts it"):
        read_signal(path, unit="g")
    assert main(["estimate", str(path), "--f0", "5", "--unit", "g"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "contradicts" in err


def test_unit_g_on_a_voltage_or_unitless_channel_converts_and_says_so(tmp_path):
    for unit, expected in (("V", {WarningCode.UNIT_ASSUMED, WarningCode.UNIT_CONVERTED}),
                           (None, {WarningCode.UNIT_CONVERTED})):
        ch = read_signal(h5(tmp_path / f"{unit}.h5", unit), unit="g")
        np.testing.assert_allclose(ch.values, SINE * STANDARD_GRAVITY, rtol=1e-15)
        assert ch.unit == "m/s^2" and codes(ch.warnings) == expected
        est = shaketable.estimate(ch, f0=5.0, method="ls")
        assert expected <= codes(est.warnings)  # the reader's warnings travel with the estimate
        assert est.amplitudes[0] == pytest.approx(2.0 * STANDARD_GRAVITY, rel=1e-12)


def test_unit_g_on_a_g_channel_is_taken_as_it_is(tmp_path):
    ch = read_signal(h5(tmp_path / "a.h5", "g"), unit="g", output_unit="g")
    np.testing.assert_array_equal(ch.values, SINE)
    assert ch.unit == "g" and ch.warnings == ()


def test_output_unit_converts_every_number(tmp_path, capsys):
    path = h5(tmp_path / "a.h5", "m/s^2")
    assert main(["estimate", str(path), "--f0", "5", "--method", "ls", "--output-unit", "g", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["unit"] == "g"
    assert out["harmonics"][0]["amplitude"] == pytest.approx(2.0 / STANDARD_GRAVITY, rel=1e-12)
    assert out["thd"] == pytest.approx(0.15, rel=1e-9)  # a ratio: the same in any unit
    assert out["warnings"] == []


def test_output_unit_needs_an_acceleration(tmp_path, capsys):
    path = h5(tmp_path / "a.h5", "V")
    assert main(["estimate", str(path), "--f0", "5", "--output-unit", "g"]) == 2
    assert "cannot be reported in g" in capsys.readouterr().err
    ch = read_signal(path, unit="g", output_unit="g")  # said what the volts are: then it converts
    np.testing.assert_array_equal(ch.values, SINE)


def test_scale_is_refused_beyond_wav(tmp_path, capsys):
    path = h5(tmp_path / "a.h5", "m/s^2")
    assert main(["estimate", str(path), "--f0", "5", "--scale", "8"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scale" in err and "WAV" in err


def test_report_and_batch_carry_the_unit(tmp_path):
    from shaketable.batch import batch
    from shaketable.report import build_report

    path = h5(tmp_path / "a.h5", "mm/s^2")
    page = build_report(read_signal(path), f0=5.0, harmonics=3)
    assert "Amplitude [mm/s^2]" in page
    result = batch([str(path)], tmp_path / "out.csv", f0=5.0, method="ls", workers=1)
    assert list(result.table["unit"]) == ["mm/s^2"]
    result = batch([str(path)], tmp_path / "g.csv", f0=5.0, method="ls", workers=1, output_unit="g")
    assert list(result.table["unit"]) == ["g"]
    assert result.table["A1"].iloc[0] == pytest.approx(2.0e-3 / STANDARD_GRAVITY, rel=1e-12)


def test_a_time_column_in_another_language_through_channels_and_batch(tmp_path, capsys):
    from shaketable.batch import batch

    path = tmp_path / "messung.csv"
    rows = "\n".join(f"{1000 * k / FS:.3f};{v:.12f}".replace(".", ",") for k, v in enumerate(SINE))
    path.write_bytes(("Zeit [ms];Beschleunigung [m/s²]\n" + rows + "\n").encode("cp1252"))
    assert main(["channels", str(path), "--time-column", "Zeit", "--json"]) == 0
    (listed,) = json.loads(capsys.readouterr().out)["channels"]
    assert listed["name"] == "Beschleunigung" and listed["unit"] == "m/s^2" and listed["fs"] == pytest.approx(FS)
    result = batch([str(path)], tmp_path / "out.csv", f0=5.0, method="ls", workers=1, time_column="Zeit")
    (row,) = result.table.to_dict("records")
    assert row["status"] == "ok" and row["channel"] == "Beschleunigung" and row["unit"] == "m/s^2"
    assert row["fs"] == pytest.approx(FS) and row["A1"] == pytest.approx(2.0, rel=1e-9)


def test_generate_writes_the_unit_that_estimate_reports(tmp_path, capsys):
    path = tmp_path / "g.csv"
    assert main(["generate", str(path), "--unit", "g"]) == 0
    assert path.read_text().splitlines()[0] == "time [s],accel [g]"
    capsys.readouterr()
    assert main(["estimate", str(path), "--f0", "5", "--method", "ls", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["unit"] == "g"
    assert main(["generate", str(tmp_path / "n.csv"), "--unit", ""]) == 0
    assert (tmp_path / "n.csv").read_text().splitlines()[0] == "time,accel"
    assert main(["generate", str(tmp_path / "x.csv"), "--unit", "m,s"]) == 2


def test_unit_g_never_turns_a_length_into_an_acceleration(tmp_path, capsys):
    path = h5(tmp_path / "d.h5", "mm")
    with pytest.raises(InputFileError, match="declared in 'mm' in the file, which is not an acceleration"):
        read_signal(path, unit="g")
    assert main(["estimate", str(path), "--f0", "5", "--unit", "g"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_an_agreeing_unit_changes_nothing(tmp_path):
    path = h5(tmp_path / "g.h5", "g")
    plain, agreeing = read_signal(path), read_signal(path, unit="g")
    assert agreeing.unit == plain.unit == "g" and agreeing.warnings == ()
    np.testing.assert_array_equal(agreeing.values, plain.values)
