"""A reference channel: the fundamental's gain and phase against it; each harmonic's phase against the fundamental."""

import json

import numpy as np
import pytest

from shaketable import estimate
from shaketable.cli import main
from shaketable.errors import InvalidParameterError, InvalidSignalError

FS = 1000.0


def _pair(start=0):
    k = start + np.arange(2000)
    w = 2 * np.pi * 5.0 * k / FS
    drive = 1.5 * np.sin(w + 0.2)
    accel = 4.0 * np.sin(w + 0.5) + 0.4 * np.sin(2 * w + 1.1) + 0.3 * np.sin(3 * w - 0.4)
    return drive, accel


def test_gain_and_phase_against_the_reference():
    drive, accel = _pair()
    est = estimate(accel, FS, f0=5.0, method="ls", reference=drive)
    assert est.reference["gain"] == pytest.approx(4.0 / 1.5, rel=1e-12)
    assert est.reference["phase"] == pytest.approx(0.3, abs=1e-12)


def test_relative_phases_do_not_depend_on_where_the_record_starts():
    for start in (0, 37, 123):
        _, accel = _pair(start)
        est = estimate(accel, FS, f0=5.0, method="ls", harmonics=3)
        np.testing.assert_allclose(est.relative_phases, [0.0, 1.1 - 2 * 0.5, -0.4 - 3 * 0.5],
                                   atol=1e-10)


def test_bad_references():
    drive, accel = _pair()
    with pytest.raises(InvalidParameterError, match="samples"):
        estimate(accel, FS, f0=5.0, method="ls", reference=drive[:-1])
    with pytest.raises(InvalidSignalError, match="no fundamental"):
        estimate(accel, FS, f0=5.0, method="ls", reference=np.zeros(accel.size))


def test_cli_reference(tmp_path, capsys):
    drive, accel = _pair()
    path = tmp_path / "r.csv"
    np.savetxt(path, np.column_stack([np.arange(drive.size) / FS, drive, accel]), delimiter=",",
               header="time [s],drive [V],accel [m/s^2]", comments="", fmt="%.17g")
    assert main(["estimate", str(path), "--channel", "accel", "--reference", "drive", "--f0", "5", "--method", "ls",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["reference"]["channel"] == "drive" and d["reference"]["gain"] == pytest.approx(4 / 1.5)
    assert d["harmonics"][1]["relative_phase"] == pytest.approx(0.1, abs=1e-9)
    assert main(["estimate", str(path), "--channel", "accel", "--reference", "drive", "--f0", "5",
                 "--method", "ls"]) == 0
    assert "reference       'drive': gain 2.666666667 +- " in capsys.readouterr().out
    assert main(["estimate", str(path), "--channel", "accel", "--reference", "accel", "--f0", "5"]) == 2
    assert "itself" in capsys.readouterr().err
