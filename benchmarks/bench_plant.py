"""Simulator speed: real time, and against scipy.integrate.solve_ivp (LSODA) on the same model.

The full nonlinear model (calibrated Table 3 plant, closed loop at 1 kHz) is simulated
for 3 s by our compiled RK4; the anchor integrates the same right-hand side (our
compiled `derivatives`, so the comparison is of integrators, not of Python) with
LSODA over every control period, the controller running between the calls, at the
tolerance that reaches the same accuracy. Prints the real-time factor (target >= 100x)
and the speed-up over LSODA (target >= 3x), with the accuracy of both against a
reference run at a quarter of our step; and the canceller's real-time factor (target >= 50x).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from _report import Reporter
from shaketable.plant import ControllerParameters, PlantParameters, Sine, simulate
from shaketable.plant.calibration import table3_model

DURATION = 3.0


def lsoda_run(command, plant, nl, controller, rtol):
    """The same closed loop with LSODA between control instants (quantisation and noise off), from the
    same equilibrium, on the kernel's own right-hand side."""
    from shaketable._kernels import plant as kernel
    from shaketable.plant import ClosedLoop

    loop = ClosedLoop(plant, controller, nl)
    p, nla, c = loop.records
    cr = c[0]
    x, ctrl, u = loop.equilibrium()
    a_r, v_r, d_r, w = ctrl
    T = cr["period"]
    dx = np.zeros(x.size)
    acc_out = np.empty(command.size)

    def rhs(t, state, u):
        out = np.zeros(state.size)
        kernel.rhs(state, u, p, nla, out)
        return out

    for k in range(command.size):
        kernel.rhs(x, u, p, nla, dx)
        acc = dx[5]
        acc_out[k] = acc
        a_r += cr["input_beta"] * (command[k] - a_r)
        v_r = cr["reference_leak"] * v_r + T * a_r
        d_r = cr["reference_leak"] * d_r + T * v_r
        v_f = w + cr["velocity_crossover"] * x[4]
        raw = (cr["kdr"] * d_r + cr["kvr"] * v_r + cr["kar"] * a_r) - (cr["kdf"] * x[4] + cr["kvf"] * v_f
                                                                       + cr["kaf"] * acc)
        w += T * (acc - cr["velocity_crossover"] * v_f)
        u = min(max(raw, -1.0), 1.0)
        sol = solve_ivp(rhs, (0.0, T), x, method="LSODA", args=(u,), rtol=rtol, atol=rtol * 1e-3)
        x = sol.y[:, -1].copy()
        if nl.valve_saturation:
            x[0] = min(max(x[0], -1.0), 1.0)
    return acc_out


def main() -> int:
    plant, nl = PlantParameters(), table3_model().with_(noise_rms=0.0)
    controller = ControllerParameters(adc_bits=0, dac_bits=0)
    cmd = Sine(4.0, 5.0)
    simulate(cmd, 0.1, nonlinearities=nl, controller=controller)  # compile
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        ours = simulate(cmd, DURATION, nonlinearities=nl, controller=controller)
        times.append(time.perf_counter() - t0)
    t_ours = float(np.median(times))
    reference = simulate(cmd, DURATION, nonlinearities=nl, controller=controller, substeps=160).acceleration_true
    scale = np.abs(reference).max()
    err_ours = np.abs(ours.acceleration_true - reference).max() / scale
    command = cmd(np.arange(int(DURATION * controller.rate)) / controller.rate)
    report = Reporter("plant")
    print(f"benchmark: calibrated nonlinear model, closed loop at 1 kHz, {DURATION:g} s simulated")
    print(f"ours (RK4, 12 steps per period):  {t_ours * 1e3:.1f} ms = {DURATION / t_ours:.0f}x real time  "
          "(target >= 100x), "
          f"error {err_ours:.1e} of the peak")
    report.add("simulator real-time factor", ours=t_ours * 1e3, anchor=DURATION * 1e3,
               anchor_name=f"real time ({DURATION:g} s simulated)", unit="ms", ratio=DURATION / t_ours,
               target=">= 100x", holds=DURATION / t_ours >= 100, note=f"RK4, error {err_ours:.1e} of the peak")
    for rtol in (1e-4, 1e-6):
        t0 = time.perf_counter()
        anchor = lsoda_run(command, plant, nl, controller, rtol)
        t_anchor = time.perf_counter() - t0
        err = np.abs(anchor - reference).max() / scale
        print(f"solve_ivp LSODA rtol {rtol:.0e}:      {t_anchor * 1e3:.0f} ms, error {err:.1e} of the peak; "
              f"ours is {t_anchor / t_ours:.0f}x faster  (target >= 3x)")
        checked = rtol == 1e-6  # the checked one: at least as accurate as ours; rtol 1e-4 is shown beside it
        report.add(f"simulator speed-up over LSODA rtol {rtol:.0e}", ours=t_ours * 1e3, anchor=t_anchor * 1e3,
                   anchor_name=f"scipy solve_ivp/LSODA rtol {rtol:.0e}", unit="ms", ratio=t_anchor / t_ours,
                   target=">= 3x" if checked else "", holds=t_anchor / t_ours >= 3 if checked else None,
                   note=f"error: ours {err_ours:.1e}, LSODA {err:.1e} of the peak")
    # The canceller: a 60 s run at 5 Hz (every harmonic up to the loop's bandwidth driven, every one below
    # Nyquist followed), all of cancel() counted: its uncancelled reference run and the measures too.
    from shaketable.cancellation import cancel

    cancel(cmd, 3.0, seed=0)  # compile
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        result = cancel(cmd, 60.0, seed=0)
        runs.append(time.perf_counter() - t0)
    t_cancel = float(np.median(runs))
    print(f"canceller, 60 s simulated at 5 Hz: {t_cancel * 1e3:.0f} ms = {60.0 / t_cancel:.0f}x real time "
          f"(target >= 50x); total distortion {100 * result.total_distortion_before:.1f} % -> "
          f"{100 * result.total_distortion_after:.2f} %")
    report.add("canceller real-time factor", ours=t_cancel * 1e3, anchor=60e3, anchor_name="real time (60 s simulated)",
               unit="ms", ratio=60.0 / t_cancel, target=">= 50x", holds=60.0 / t_cancel >= 50,
               note=f"{result.driven_count} harmonics driven, its uncancelled reference run included")
    return report.finish()


if __name__ == "__main__":
    raise SystemExit(main())
