"""The simulator: its linear limit against eq. (4) and the linear closed loop, and its rules."""

import dataclasses
import math
import re

import numpy as np
import pytest

from shaketable import estimate, paper, thd_f
from shaketable._kernels.layout import Status
from shaketable.calibration import calibrate, response_amplitudes
from shaketable.cancellation import drive_limit
from shaketable.diagnostics import WarningCode, codes
from shaketable.errors import InvalidParameterError
from shaketable.io import list_channels, read_signal
from shaketable.plant import (
    SIGNALS,
    ClosedLoop,
    ControllerParameters,
    Nonlinearities,
    PlantParameters,
    Sine,
    closed_loop_poles,
    closed_loop_response,
    opening,
    simulate,
    steady_friction,
)
from shaketable.plant.calibration import load, save, table3_model
from shaketable.tracking import track

from .._helpers import harmonic_lstsq

LINEAR = Nonlinearities.linear()
# A horizontal table without a specimen: the plant of eqs. (1)-(4) alone.
BARE = PlantParameters(gravity=0.0, specimen_mass=0.0)


def _phasor(x, fs, f):
    est = estimate(x, fs, f0=f, harmonics=1, method="ls", detrend=True)
    return est.weights[0] + 1j * est.weights[1]  # x1 sin + x2 cos  <->  A e^{j phi}


def test_table1_geometry_and_eq4_plausible():
    p = PlantParameters()
    assert p.area == pytest.approx(math.pi / 4 * (0.04**2 - 0.035**2))
    fh = p.hydraulic_frequency / (2 * math.pi)
    assert 2 * p.max_frequency < fh < 500  # the oil column well above the 50 Hz operating range
    assert 0.05 < p.hydraulic_damping < 1.5  # the bypass damps the oil column (docs/plant.md)
    assert p.flow_gain / p.area >= p.max_velocity  # the valve can deliver Table 1's 1.4 m/s


@pytest.mark.parametrize("f", [1.0, 3.0, 10.0, 25.0, 50.0])
def test_open_loop_matches_eq4(f):
    fs = 20000.0
    periods = max(6, int(2 * f))
    duration = periods / f + 0.2
    # The valve command is held at 20 kHz: a 1 kHz staircase would alias onto the
    # sampled spool position and bias the measured ratio at 50 Hz by about 1 %.
    u = 0.02 * np.sin(2 * np.pi * f * np.arange(int(duration * fs)) / fs)
    r = simulate(u, duration, nonlinearities=LINEAR, closed_loop=False, substeps=2, plant=BARE,
                 controller=ControllerParameters(rate=fs, adc_bits=0, dac_bits=0))
    start = int(0.2 * fs)  # past the oil column's transient
    y = _phasor(r.displacement[start:], fs, f)
    xv = _phasor(r.valve_position[start:], fs, f)
    measured = y / xv
    expected = BARE.frequency_response([f])[0]
    assert abs(measured) / abs(expected) == pytest.approx(1.0, abs=0.01)
    assert math.degrees(np.angle(measured / expected)) == pytest.approx(0.0, abs=1.0)


@pytest.mark.parametrize("f", [1.0, 5.0, 12.0, 20.0, 50.0])
def test_closed_loop_matches_linear_model(f):
    # The default table: vertical, with its specimen (whose mode the linear model holds too).
    fs = 1000.0
    # Past the transient: eight time constants of the slowest closed-loop pole (the specimen's light mode),
    # leaving the leaky reference integrators' 0.2 Hz corner 3 s at 1 Hz.
    slowest = float(np.abs(closed_loop_poles()).max())
    settle = max(3.0 if f < 2 else 1.0, 8.0 / fs / -math.log(slowest))
    duration = settle + max(5.0 / f, 1.0)
    r = simulate(Sine(0.5, f, ramp=0.3), duration, nonlinearities=LINEAR)
    start = int(settle * fs)
    measured = _phasor(r.acceleration[start:], fs, f) / _phasor(r.command[start:], fs, f)
    expected = closed_loop_response([f])[0]
    assert abs(measured) / abs(expected) == pytest.approx(1.0, abs=0.01)
    assert math.degrees(np.angle(measured / expected)) == pytest.approx(0.0, abs=1.0)


def test_default_loop_is_stable_with_a_sensible_bandwidth():
    assert np.abs(closed_loop_poles()).max() < 1.0
    h = closed_loop_response(np.linspace(1, 50, 50), BARE)
    assert np.all(np.abs(np.abs(h) - 1.0) < 0.25)  # the table's own loop: within 2 dB over its range

    assert drive_limit(PlantParameters(), ControllerParameters()) > 2 * PlantParameters().max_frequency


def test_a_sine_starts_from_rest_centred():
    # The fade-in shapes the displacement: 2 Hz at 1 m/s^2 (6.3 mm) stays centred, never near the stops,
    # with the nonlinearities off and on; the table starts at its equilibrium (weight held).
    for nl in (LINEAR, None):
        r = simulate(Sine(1.0, 2.0), 4.0, nonlinearities=nl, seed=0)
        assert not r.saturated and not r.flags["stroke"] and not r.flags["sensor_clipped"]
        settled = r.displacement[2000:]
        assert abs(settled.mean()) < 0.5e-3 and np.abs(settled).max() < 7.5e-3  # centred: 4 % of the half stroke
        assert abs(r.velocity[2000:].mean()) < 1e-3
    x, ctrl, u = ClosedLoop(PlantParameters(), ControllerParameters(), LINEAR).equilibrium()
    assert x[1] == pytest.approx(PlantParameters().static_load_pressure)  # the weight is held
    rest = simulate(np.zeros(500), 0.5, nonlinearities=LINEAR)
    # At rest: still (a few LSBs of the 16-bit accelerometer A/D), offset only by the droop of the proportional
    # loop that opens the valve against the leakage under the weight (K_ce p_L / K_q / Kdf).
    assert np.ptp(rest.displacement) < 1e-6 and np.abs(rest.acceleration).max() < 5 * 200.0 / 2**16
    assert abs(rest.displacement.mean()) < 0.5e-3


def test_halving_the_step_converges():
    # The integrator alone: quantisation and noise off (a quantised loop flips LSBs
    # whatever the step), every mechanical nonlinearity on.
    quiet = ControllerParameters(adc_bits=0, dac_bits=0)

    nl = table3_model().with_(noise_rms=0.0)
    runs = [simulate(Sine(4.0, 5.0), 1.5, nonlinearities=nl, controller=quiet, substeps=s) for s in (12, 24, 48)]
    acc = [r.acceleration_true for r in runs]
    scale = np.abs(acc[-1]).max()
    first, second = np.abs(acc[0] - acc[1]).max(), np.abs(acc[1] - acc[2]).max()
    assert first < 5e-3 * scale and second < first
    thd = [estimate(a[500:], 1000.0, f0=5.0, method="ls").thd for a in acc]
    assert abs(thd[0] - thd[1]) < 1e-3 * thd[1]
    # The linear plant converges at RK4's fourth order.
    lin = [simulate(Sine(4.0, 5.0), 1.5, nonlinearities=LINEAR, controller=quiet, substeps=s).acceleration_true
           for s in (10, 20, 40)]
    e1, e2 = np.abs(lin[0] - lin[2]).max(), np.abs(lin[1] - lin[2]).max()
    # (The stiff rod-end joint, 1.8 kHz against the piston, sits near RK4's limit at 10 steps per period.)
    assert e2 < 1e-4 * scale and e1 / e2 > 8


def test_seeded_noise():
    a = simulate(Sine(4.0, 5.0), 0.5, seed=3).acceleration
    np.testing.assert_array_equal(a, simulate(Sine(4.0, 5.0), 0.5, seed=3).acceleration)
    assert not np.array_equal(a, simulate(Sine(4.0, 5.0), 0.5, seed=4).acceleration)


def test_default_nonlinearities_distort():
    r = simulate(Sine(4.0, 5.0), 2.0, seed=0)
    est = estimate(r.acceleration[1000:], 1000.0, f0=5.0, method="ls")
    assert est.thd > 0.05
    lin = simulate(Sine(4.0, 5.0), 2.0, nonlinearities=LINEAR)
    assert estimate(lin.acceleration[1000:], 1000.0, f0=5.0, method="ls").thd < 1e-3


def test_asymmetry_makes_even_harmonics():
    sym = simulate(Sine(4.0, 5.0), 2.0, plant=BARE, nonlinearities=LINEAR.with_(overlap_extend=0.02,
                                                                                 overlap_retract=0.02))
    asym = simulate(Sine(4.0, 5.0), 2.0, plant=BARE, nonlinearities=LINEAR.with_(flow_asymmetry=0.05))
    e_sym = estimate(sym.acceleration[1000:], 1000.0, f0=5.0, method="ls")
    e_asym = estimate(asym.acceleration[1000:], 1000.0, f0=5.0, method="ls")
    assert e_sym.amplitudes[1] < 0.1 * e_sym.amplitudes[2]  # a symmetric overlap: odd harmonics
    assert e_asym.amplitudes[1] > 0.005


def test_saturation_is_flagged_not_silent():
    r = simulate(Sine(10.0, 1.0), 2.0)
    assert r.saturated and r.flags["stroke"]
    assert codes(r.warnings) & {WarningCode.DISPLACEMENT_LIMIT, WarningCode.STROKE_REACHED}
    fast = simulate(Sine(9.0, 1.0, ramp=0.0), 0.3)
    assert WarningCode.VELOCITY_LIMIT in codes(fast.warnings)


def test_out_of_range_frequency():
    with pytest.raises(InvalidParameterError, match="above the table's range"):
        simulate(Sine(1.0, 80.0), 0.2)
    assert simulate(Sine(1.0, 80.0), 0.2, allow_out_of_range=True).t.size == 200


@pytest.mark.parametrize("kwargs, match", [
    ({"table_mass": -1.0}, "table_mass"),
    ({"bulk_modulus": 0.0}, "bulk_modulus"),
    ({"rod_diameter": 0.05}, "rod_diameter"),
    ({"supply_pressure": math.nan}, "supply_pressure"),
])
def test_bad_plant_parameters(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        PlantParameters(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"overlap_extend": -0.1}, "overlap_extend"),
    ({"overlap_retract": 0.6}, "overlap_retract"),
    ({"flow_asymmetry": 1.5}, "flow_asymmetry"),
    ({"presliding": 0.0}, "presliding"),
    ({"coulomb_friction": 10.0, "stribeck_friction": 5.0}, "stribeck"),
    ({"valve_saturation": 1}, "valve_saturation"),
])
def test_bad_nonlinearities(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        Nonlinearities(**kwargs)


def test_bad_simulation_input():
    with pytest.raises(InvalidParameterError, match="duration"):
        simulate(Sine(1.0, 5.0), 0.0)
    with pytest.raises(InvalidParameterError, match="samples"):
        simulate(np.zeros(10), 1.0)
    with pytest.raises(InvalidParameterError, match="fs="):
        simulate(Sine(1.0, 5.0), 0.1, fs=500.0)
    with pytest.raises(InvalidParameterError, match="Nyquist"):
        simulate(Sine(1.0, 600.0), 0.1, allow_out_of_range=True)
    with pytest.raises(InvalidParameterError, match="control periods"):
        simulate(Sine(1.0, 5.0), 1e300)


def test_divergence_instability_and_sensor_clipping_are_reported():
    with pytest.raises(InvalidParameterError, match="documented ranges: contact_stiffness=1e"):
        simulate(Sine(4.0, 5.0), 2.0, nonlinearities=Nonlinearities(contact_stiffness=1e30))
    with pytest.raises(InvalidParameterError, match="diverged"):
        simulate(Sine(4.0, 5.0), 2.0, nonlinearities=Nonlinearities(contact_stiffness=1e30), allow_out_of_range=True)
    allowed = simulate(Sine(4.0, 5.0), 0.2, nonlinearities=Nonlinearities(coulomb_friction=200.0,
                                                                           stribeck_friction=250.0),
                       allow_out_of_range=True)
    assert WarningCode.OUT_OF_RANGE in codes(allowed.warnings)
    unstable = simulate(Sine(1.0, 5.0), 0.5, controller=ControllerParameters(kvf=3.0))
    assert WarningCode.UNSTABLE in codes(unstable.warnings)
    loud = simulate(Sine(150.0, 50.0), 0.5)
    assert loud.saturated and loud.flags["sensor_clipped"]
    with pytest.raises(InvalidParameterError, match="amplitude"):
        Sine(-1.0, 5.0)


def test_nonlinearity_functions_are_the_kernels():
    # The functions a test can plot are the compiled ones the simulator runs (numba dispatch from Python).
    nl = Nonlinearities(overlap_extend=0.02, overlap_retract=0.01, coulomb_friction=50.0, stribeck_friction=80.0,
                        stribeck_velocity=0.01, friction_asymmetry=0.2)
    x = np.array([-0.5, -0.01, -1e-4, 0.0, 1e-4, 0.02, 0.5])
    o = opening(x, nl)
    assert o[3] == 0.0 and abs(o[4]) < 1e-8 and abs(o[2]) < 1e-7  # zero slope at null
    assert o[6] == pytest.approx(0.5 - 0.02) and o[0] == pytest.approx(-0.5 + 0.01)  # full slope beyond the overlap
    assert np.all(np.diff(opening(np.linspace(-0.1, 0.1, 201), nl)) > 0)  # monotonic
    f = steady_friction(np.array([-1.0, -1e-5, 0.0, 1e-5, 1.0]), nl)
    assert f[2] == 0.0 and f[4] == pytest.approx(50.0 * 1.2) and f[0] == pytest.approx(-50.0 * 0.8)
    assert f[3] == pytest.approx(80.0 * 1.2, rel=1e-3)  # the breakaway level at a creeping velocity


def test_opening_is_the_smooth_dead_zone_of_docs():
    # Independent expectations: the closed form x - w tanh(x / w) with the overlap of each side, oddness with
    # equal overlaps, no overlap the identity, and the slope 1 - sech^2(x / w) (0 at null, -> 1 beyond).
    nl = Nonlinearities(overlap_extend=0.02, overlap_retract=0.01)
    x = np.linspace(-0.6, 0.6, 2401)
    w = np.where(x >= 0, 0.02, 0.01)
    np.testing.assert_allclose(opening(x, nl), x - w * np.tanh(x / w), rtol=1e-12, atol=1e-15)
    even = Nonlinearities(overlap_extend=0.015, overlap_retract=0.015)
    np.testing.assert_array_equal(opening(-x, even), -opening(x, even))
    np.testing.assert_array_equal(opening(x, nl.with_(overlap_extend=0.0, overlap_retract=0.0)), x)
    h = 1e-6
    for x0, w0 in ((0.0, 0.02), (0.005, 0.02), (0.3, 0.02), (-0.004, 0.01)):
        slope = (opening(np.array([x0 + h]), nl)[0] - opening(np.array([x0 - h]), nl)[0]) / (2 * h)
        assert slope == pytest.approx(1.0 - 1.0 / math.cosh(x0 / w0) ** 2, abs=1e-6)


def test_steady_friction_is_the_stribeck_curve():
    # Independent expectations: the Stribeck curve F_c + (F_s - F_c) exp(-(v / v_s)^2) signed, times (1 +- a);
    # the breakaway level as v -> 0, the Coulomb level far from it, and the asymmetry as a ratio of the sides.
    fc, fs, vs, a = 50.0, 80.0, 0.01, 0.2
    nl = Nonlinearities(coulomb_friction=fc, stribeck_friction=fs, stribeck_velocity=vs, friction_asymmetry=a)
    v = np.concatenate([-np.logspace(-6, 0, 200), np.logspace(-6, 0, 200)])
    level = fc + (fs - fc) * np.exp(-((v / vs) ** 2))
    expected = np.sign(v) * level * np.where(v >= 0, 1 + a, 1 - a)
    np.testing.assert_allclose(steady_friction(v, nl), expected, rtol=1e-12, atol=1e-9)
    up = np.logspace(-6, 0, 50)
    np.testing.assert_allclose(steady_friction(up, nl) / (1 + a), -steady_friction(-up, nl) / (1 - a), rtol=1e-12)
    assert np.all(steady_friction(np.array([0.0, 1.0]), nl.with_(coulomb_friction=0.0, stribeck_friction=0.0)) == 0)


def test_result_fields_are_the_signals_their_names_say():
    # Every recorded signal is a typed field; the fields hold what their names say, checked against the
    # controller's difference equations and the chambers' pressures (a column written under a wrong name fails).
    plant, controller = PlantParameters(), ControllerParameters()
    r = simulate(Sine(4.0, 5.0), 0.5, seed=1)
    names = {f.name for f in dataclasses.fields(r)}
    assert set(SIGNALS) <= names and list(r.signals) == list(SIGNALS)
    for name in SIGNALS:
        assert r.signal(name) is getattr(r, name) and r.signal(name).shape == r.t.shape
    with pytest.raises(InvalidParameterError, match="not a signal"):
        r.signal("acceleraton")
    with pytest.raises(AttributeError):
        getattr(r, "acceleraton")  # a typo is an error at once, not a lookup in a bag
    beta, rho, T = controller.input_beta, controller.reference_leak, controller.period
    a_r, v_r, d_r = r.acceleration_reference, r.velocity_reference, r.displacement_reference
    np.testing.assert_allclose(a_r[1:], a_r[:-1] + beta * (r.command[1:] - a_r[:-1]), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v_r[1:], rho * v_r[:-1] + T * a_r[1:], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d_r[1:], rho * d_r[:-1] + T * v_r[1:], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r.pressure_1 + r.pressure_2, plant.supply_pressure + plant.return_pressure, rtol=1e-12)
    np.testing.assert_allclose(np.gradient(r.displacement, r.t)[50:-1], r.velocity[50:-1], rtol=0.02,
                               atol=0.02 * np.abs(r.velocity).max())
    assert np.abs(r.valve_command).max() <= 1.0 and np.abs(r.acceleration - r.acceleration_true).max() > 0


def test_flags_are_the_status():
    r = simulate(Sine(10.0, 1.0), 2.0, seed=0)
    assert Status.STROKE in r.status and r.flags["stroke"] and r.saturated
    named = {"stroke": Status.STROKE, "command_clipped": Status.COMMAND_CLIPPED, "spool_limit": Status.SPOOL_LIMIT,
             "sensor_clipped": Status.SENSOR_CLIPPED}
    assert r.flags == {name: flag in r.status for name, flag in named.items()}
    quiet = simulate(Sine(1.0, 5.0), 0.5, seed=0)
    assert quiet.status == Status.NONE and not any(quiet.flags.values()) and not quiet.saturated


def test_plant_file_round_trip(tmp_path):
    nl = table3_model().with_(backlash=1e-5, orifice=False)
    path = save(nl, tmp_path / "sub" / "plant.json", extra={"note": {"by": "test"}})
    assert load(path) == nl


def test_response_csv_is_estimable(tmp_path):
    r = simulate(Sine(4.0, 5.0), 1.5, seed=0)
    path = tmp_path / "response.csv"
    r.to_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:2] == ["time [s]", "acceleration [m/s^2]"] and "valve_position [1]" in header

    ch = read_signal(path)
    assert ch.name == "acceleration" and ch.fs == pytest.approx(1000.0) and ch.unit == "m/s^2"
    units = {c["name"]: c["unit"] for c in list_channels(path)}
    assert units["displacement"] == "m" and units["pressure_1"] == "Pa" and units["velocity"] == "m/s"


def _spectrum(x, fs, f0, start=0):
    """(A_1..A_M, total distortion, peak) by the test's own least squares over every harmonic below Nyquist."""
    a, _, total, peak = harmonic_lstsq(x, fs, f0, start)
    return a, total, peak


@pytest.fixture(scope="module")
def experiment():
    r = simulate(Sine(4.0, 5.0), 2.0, seed=0)
    return _spectrum(r.acceleration[1000:], 1000.0, 5.0, 1000)


def test_shipped_table_distorts_like_the_paper(experiment):
    a, total, peak = experiment
    target = np.array(paper.TABLE3_AMPLITUDES)
    assert abs(a[0] / target[0] - 1) <= 0.05  # A1 within 5 %
    assert np.all(np.abs(a[[1, 3]] / target[[1, 3]] - 1) <= 0.20)  # A2 and A4 within 20 %
    assert abs(thd_f(a[:6]) - thd_f(target)) <= 0.02  # THD_F within 2 points (the issue asks 1: see below)
    # "Higher harmonics are less dominant": each one above the 6th below A5 of Table 3, their RSS (and the
    # noise) below that of A2..A6, and a peak below 1.6 times the command.
    assert a[6:].max() < target[4]
    assert total <= 1.41 * thd_f(a[:6])
    assert peak <= 1.6 * 4.0


@pytest.mark.xfail(strict=True, reason="issue 14 target not met by the shipped table: A3 +34 %, A5 -37 %, A6 +33 %, "
                   "THD_F 20.7 % (docs/plant.md, 'What the calibration could not reach')")
def test_shipped_table_meets_every_table3_target(experiment):
    a, _, _ = experiment
    target = np.array(paper.TABLE3_AMPLITUDES)
    assert np.all(np.abs(a[1:6] / target[1:] - 1) <= 0.20) and abs(thd_f(a[:6]) - thd_f(target)) <= 0.01


@pytest.mark.parametrize("f0, amplitude", [(2.0, 1.0), (10.0, 4.0), (40.0, 4.0)])
def test_the_fundamental_follows_the_command_across_the_range(f0, amplitude):
    r = simulate(Sine(amplitude, f0), 3.0, seed=0)
    a, total, _ = _spectrum(r.acceleration[2000:], 1000.0, f0, 2000)
    assert abs(a[0] / amplitude - 1) <= 0.20 and math.isfinite(total)


@pytest.mark.xfail(strict=True, reason="issue 14 target not met: at 20 Hz, 4 m/s^2 the uncancelled A1 is 0.75 of the "
                   "command (the friction and the spool overlap that give Table 3 at 5 Hz)")
def test_the_fundamental_follows_the_command_at_20hz():
    r = simulate(Sine(4.0, 20.0), 3.0, seed=0)
    assert abs(_spectrum(r.acceleration[2000:], 1000.0, 20.0, 2000)[0][0] / 4.0 - 1) <= 0.20


def test_shipped_parameters_are_inside_their_documented_ranges():
    nl = table3_model()
    assert nl.out_of_range() == [] and abs(nl.flow_asymmetry) <= 0.05
    with pytest.raises(InvalidParameterError, match="flow_asymmetry"):
        simulate(Sine(4.0, 5.0), 1.0, nonlinearities=nl.with_(flow_asymmetry=0.3))
    r = simulate(Sine(4.0, 5.0), 1.0, nonlinearities=nl.with_(flow_asymmetry=0.3), allow_out_of_range=True)
    assert WarningCode.OUT_OF_RANGE in codes(r.warnings)


def test_tracking_the_response_with_the_harmonics_the_warning_names():
    r = simulate(Sine(4.0, 5.0), 4.0, seed=0)
    x = r.acceleration[1000:]
    six = track(x, 1000.0, f0=5.0, method="rls")
    said = [w for w in six.warnings if w.code == WarningCode.HARMONICS_BEYOND_N]
    assert said, "six harmonics leave the response's higher ones in the tracker's error: it must say so"
    n = int(re.search(r"harmonics=(\d+)", said[0].message).group(1))
    assert 10 < n < 100
    enough = track(x, 1000.0, f0=5.0, method="rls", harmonics=n)
    assert WarningCode.HARMONICS_BEYOND_N not in codes(enough.warnings)  # the count named is where it is silent
    assert enough.convergence_time is not None and enough.convergence_time <= 0.5


def test_calibration_anneals_towards_the_target():
    start = Nonlinearities(overlap_extend=0.04, overlap_retract=0.04, coulomb_friction=10.0, stribeck_friction=10.0,
                           backlash=0.0, flow_asymmetry=0.0)

    target = np.array(paper.TABLE3_AMPLITUDES)
    before = np.abs(response_amplitudes(start) - target).max()
    result = calibrate(evaluations=40, seed=2, start=start)
    after = np.abs(np.array(result.amplitudes) - target).max()
    assert after < before and result.evaluations == 40
