"""Closed-loop harmonic cancellation on the simulated table, judged on the whole waveform.

The physics targets are measured here by an independent least-squares fit (numpy's lstsq
over every harmonic below Nyquist), not by the code under test.
"""

import math

import numpy as np
import pytest

from shaketable.cancellation import MU_MAX, cancel, drive_limit, identify
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidParameterError
from shaketable.plant import (
    ControllerParameters,
    Nonlinearities,
    PlantParameters,
    Sine,
    closed_loop_response,
    simulate,
)
from shaketable.plant.calibration import table3_model

from ._helpers import harmonic_lstsq

FS = 1000.0


def _last_second(r, signal):
    n = int(FS)
    return harmonic_lstsq(getattr(r, signal)[-n:], FS, r.f0, r.t.size - n)


@pytest.fixture(scope="module")
def at5():
    return cancel(Sine(4.0, 5.0), 6.0, seed=0)


def test_5hz_cleans_the_whole_waveform(at5):
    r = at5
    a, phase, total, peak = _last_second(r, "acceleration")
    a0, _, total0, peak0 = _last_second(r, "reference")
    assert total0 > 0.1  # the uncancelled table distorts (steady state, the same window)
    assert total <= 0.02  # every harmonic below Nyquist and the noise
    assert abs(peak / 4.0 - 1.0) <= 0.05
    assert abs(a[0] / 4.0 - 1.0) <= 0.01 and abs(math.degrees(phase)) <= 1.0
    assert r.settling_time is not None and r.settling_time <= 3.0
    # What the result reports is what the waveform says.
    assert r.total_distortion_after == pytest.approx(total, rel=1e-6)
    assert r.total_distortion_before == pytest.approx(total0, rel=1e-6)
    assert r.peak_after == pytest.approx(peak) and r.peak_before == pytest.approx(peak0)
    assert r.crest_factor_after == pytest.approx(peak / r.after.rms)
    np.testing.assert_allclose(r.after.amplitudes, a[: r.after.amplitudes.size], atol=1e-9)
    d = r.to_dict()
    assert set(d) >= {"total_distortion_before", "total_distortion_after", "thd_before", "thd_after", "peak_before",
                      "peak_after", "crest_factor_before", "crest_factor_after", "settling_time",
                      "fundamental_amplitude_error", "fundamental_phase_error", "harmonics_after", "limit", "driven"}
    assert d["total_distortion_after"] < d["total_distortion_before"]


def test_every_harmonic_the_loop_follows_is_driven(at5):
    limit = drive_limit(PlantParameters(), ControllerParameters())
    assert 100.0 < limit < 450.0  # the loop's -3 dB bandwidth, not the command's 0-50 Hz range
    assert at5.limit == limit and all(at5.driven) and at5.driven_count == int(limit // 5.0)
    assert WarningCode.HARMONIC_OUT_OF_BAND in codes(at5.warnings)  # what lies above it is said


@pytest.mark.parametrize("f0, amplitude", [(10.0, 4.0), (20.0, 4.0), (30.0, 4.0)])
def test_fixed_sines_across_the_range(f0, amplitude):
    r = cancel(Sine(amplitude, f0), 6.0, seed=0)
    a, phase, total, _ = _last_second(r, "acceleration")
    assert total <= 0.03 and abs(a[0] / amplitude - 1) <= 0.01


def test_a_cancellation_that_fails_says_so():
    # 13 Hz sits in the notch of the specimen's mode (docs/plant.md): the canceller does not converge there.
    r = cancel(Sine(4.0, 13.0), 6.0, seed=0)
    if _last_second(r, "acceleration")[2] > 0.03:
        assert codes(r.warnings) & {WarningCode.NOT_CANCELLED, WarningCode.RUNAWAY, WarningCode.SENSOR_CLIPPED}
        assert r.settling_time is None


@pytest.mark.xfail(strict=True, reason="issue 14 target not met: at 2 Hz harmonics above the in-loop tracker's 100 "
                   "(200-500 Hz) stay at ~5 % of A1")
def test_2hz_total_distortion_within_3_percent():
    r = cancel(Sine(1.0, 2.0), 8.0, seed=0)
    assert _last_second(r, "acceleration")[2] <= 0.03


@pytest.mark.parametrize("gain, phase_deg", [(1.2, 20.0), (0.8, -20.0), (0.8, 20.0)])
def test_converges_with_a_wrong_model_and_noise(gain, phase_deg):
    noisy = table3_model().with_(noise_rms=4.0 / math.sqrt(2) / 100)  # 40 dB against the fundamental
    r = cancel(Sine(4.0, 5.0), 6.0, seed=1, nonlinearities=noisy, model_gain=gain, model_phase=math.radians(phase_deg))
    assert _last_second(r, "acceleration")[2] <= 0.02  # the noise's own 1 % included


@pytest.mark.parametrize("f0", [5.5, 5.25])
def test_phase_error_is_on_the_commands_clock(f0):
    # The last window starts at 5 s: 27.5 or 26.25 periods in, where a phase taken from the window's first
    # sample would read 180 or 90 degrees.
    r = cancel(Sine(4.0, f0), 6.0, seed=0)
    a, phase, total, _ = _last_second(r, "acceleration")
    assert abs(math.degrees(r.fundamental_phase_error)) <= 1.0
    assert r.fundamental_phase_error == pytest.approx(phase, abs=1e-9)
    assert total <= 0.02


def test_before_is_the_steady_uncancelled_run():
    r = cancel(Sine(1.0, 2.0), 5.0, seed=0)
    # The reference is a plain simulation of the same command and seed; "before" is its last second.
    plain = simulate(Sine(1.0, 2.0), 5.0, seed=0)
    np.testing.assert_array_equal(r.reference, plain.acceleration)
    assert r.before.start == pytest.approx(4.0)
    assert r.total_distortion_before == pytest.approx(_last_second(r, "reference")[2], rel=1e-6)


def test_long_run_is_bounded():
    r = cancel(Sine(4.0, 10.0), 60.0, seed=0)
    late = r.distortion_windows[r.distortion_windows[:, 0] > 10.0, 1]
    assert np.isfinite(r.drive).all() and np.abs(r.drive).max() < 20
    assert late.max() <= 0.03  # stays cancelled for the whole minute


def test_linear_plant_needs_only_the_fundamental_correction():
    r = cancel(Sine(4.0, 5.0), 4.0, nonlinearities=Nonlinearities.linear(), seed=0)
    assert r.total_distortion_before < 3e-3 and r.total_distortion_after < 3e-3  # quantisation only
    assert abs(r.fundamental_amplitude_error) < 1e-3  # the loop's gain and the filter's lag are corrected
    assert abs(r.fundamental_phase_error) < 1e-3


def test_run_csv_has_command_drive_and_acceleration(at5, tmp_path):
    path = tmp_path / "run.csv"
    at5.to_csv(path)
    header = path.read_text().splitlines()[0]
    assert header == "time [s],command [m/s^2],drive [m/s^2],acceleration [m/s^2]"
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 3], at5.acceleration)
    np.testing.assert_array_equal(data[:, 0], at5.t)


@pytest.mark.parametrize("kwargs, match", [
    ({"mu": 0.0}, "mu"),
    ({"mu": MU_MAX * 1.5}, "stable range"),
    ({"forgetting": 1.5}, "forgetting"),
    ({"duration": 1.0}, "no time to adapt"),
    ({"forgetting": 0.5}, r"\[0.9, 1\]"),
    ({"settle": math.inf}, "settle"),
    ({"settle": -1.0}, "settle"),
    ({"target": -0.1}, "target"),
    ({"plant": "x"}, "PlantParameters"),
    ({"limit": 500.0}, "Nyquist"),
    ({"limit": -3.0}, "limit"),
])
def test_bad_canceller_options(kwargs, match):
    args = {"duration": 4.0}
    args.update(kwargs)
    duration = args.pop("duration")
    with pytest.raises(InvalidParameterError, match=match):
        cancel(Sine(4.0, 5.0), duration, **args)


def test_out_of_range_command_and_non_sine():
    with pytest.raises(InvalidParameterError, match="above the table's range"):
        cancel(Sine(1.0, 70.0), 4.0)
    with pytest.raises(InvalidParameterError, match="Sine"):
        cancel(lambda t: t, 4.0)


def test_out_of_range_plant_is_refused_unless_allowed():
    odd = Nonlinearities(flow_asymmetry=0.3)
    with pytest.raises(InvalidParameterError, match="flow_asymmetry"):
        cancel(Sine(4.0, 5.0), 3.0, nonlinearities=odd)
    r = cancel(Sine(4.0, 5.0), 3.0, nonlinearities=odd, allow_out_of_range=True, seed=0)
    assert WarningCode.OUT_OF_RANGE in codes(r.warnings)


def test_identified_model_is_an_option():
    h = identify(Sine(4.0, 5.0), nonlinearities=Nonlinearities.linear(), harmonics=3, seed=0)
    # On the linear plant the sweep measures the linear closed loop (recorded channel, filter included).
    np.testing.assert_allclose(h, closed_loop_response([5.0, 10.0, 15.0]), rtol=0.02)
    r = cancel(Sine(4.0, 5.0), 6.0, seed=0, model="sweep")
    assert _last_second(r, "acceleration")[2] <= 0.02
    with pytest.raises(InvalidParameterError, match="model"):
        cancel(Sine(4.0, 5.0), 4.0, model="guess")


def test_runaway_is_said():
    r = cancel(Sine(0.5, 50.0), 4.0, seed=0)
    assert codes(r.warnings) & {WarningCode.RUNAWAY, WarningCode.NOT_CANCELLED} or r.total_distortion_after < 0.03


def test_identify_rejects_a_zero_probe():
    with pytest.raises(InvalidParameterError, match="probe"):
        identify(Sine(4.0, 5.0), probe=0.0)


def test_harmonics_above_the_limit_are_left_alone_and_said():
    r = cancel(Sine(4.0, 45.0), 3.0, harmonics=12, seed=0)
    top = r.limit
    assert all(on == ((n + 1) * 45.0 <= top) for n, on in enumerate(r.driven))
    assert not all(r.driven) and WarningCode.HARMONIC_OUT_OF_BAND in codes(r.warnings)
    r = cancel(Sine(4.0, 5.0), 3.0, limit=30.0, seed=0)
    assert r.driven_count == 6 and r.limit == 30.0
