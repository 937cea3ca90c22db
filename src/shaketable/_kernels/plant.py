"""The table's closed loop, compiled (numba, cached): valve, cylinder, load, joint, specimen, controller.

One loop (:func:`closed_loop`) serves every caller: each control period it senses, asks an
in-loop *hook* for the acceleration command (samples given in advance, or the harmonic
canceller working on the measured acceleration), runs the three-variable controller,
holds the valve command (zero-order hold) and integrates the plant with classical RK4 at
``substeps`` steps per period. Parameters come in as the named records of
:mod:`.layout`, the hook's state as one of its named tuples; each period's record goes out as a
SAMPLE row, what happened as a STATUS record. Python calls the loop through :func:`run`, one wrapper
with keyword arguments.

State (layout indices): spool x_v, load pressure p_L, piston y_p and v_p, table y_t and v_t,
the Dahl friction state z, specimen y_s and v_s, and the two sections of the recorded
acceleration channel's anti-alias filter (a 4-pole Butterworth on the table's acceleration,
integrated with the rest, so what is sampled is band-limited as a DAQ's channel is).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .layout import N_STATES, SAMPLE, STATUS, CancellerState, SamplesCommand
from .primitives import dot, harmonic_row

# End stops beyond the stroke: a stiff spring, and the run is flagged.
_STOP_STIFFNESS = 5e7
_STOP_DAMPING = 5e3
# Damping ratios of the two sections of a 4-pole Butterworth low-pass.
_ZETA_1 = math.cos(math.pi / 8.0)
_ZETA_2 = math.cos(3.0 * math.pi / 8.0)


@njit(cache=True, inline="always", error_model="numpy")
def opening(xv, nl):
    """Metering opening of a spool with overlap w: x - w tanh(x / w), w per side.

    A smooth dead zone: zero slope at null, the full slope beyond the overlap.
    """
    w = nl.overlap_extend if xv >= 0.0 else nl.overlap_retract
    if w <= 0.0:
        return xv
    r = xv / w
    if abs(r) >= 19.0:  # tanh is +-1 to double precision
        return xv - math.copysign(w, xv)
    return xv - w * math.tanh(r)


@njit(cache=True, inline="always", error_model="numpy")
def friction_level(v, nl):
    """The Dahl model's steady friction at velocity v: Coulomb + Stribeck, times (1 +- asymmetry)."""
    ratio = v / nl.stribeck_velocity
    level = nl.coulomb + ((nl.breakaway - nl.coulomb) * math.exp(-ratio * ratio) if abs(ratio) < 6.0 else 0.0)
    return level * ((1.0 + nl.friction_asymmetry) if v >= 0.0 else (1.0 - nl.friction_asymmetry))


@njit(cache=True, inline="always", error_model="numpy")
def derivatives(x, u, p, nl, dx):
    """The plant's right-hand side dx = f(x, u); returns (the table's acceleration, whether an end stop is touched)."""
    xv, pl, yp, vp, yt, vt, z, ys, vs = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]
    # Servo valve: first-order spool, limited to its stroke.
    dxv = p.valve_omega * (u - xv)
    if nl.valve_saturation > 0.0:
        if (xv >= 1.0 and dxv > 0.0) or (xv <= -1.0 and dxv < 0.0):
            dxv = 0.0
        xv = min(max(xv, -1.0), 1.0)
    # Flow through the metering edges (orifice law, or eq. 1), with the overlap and the edges' asymmetry.
    o = opening(xv, nl)
    gain = p.flow_gain * ((1.0 + 0.5 * nl.flow_asymmetry) if o >= 0.0 else (1.0 - 0.5 * nl.flow_asymmetry))
    if nl.orifice > 0.0:
        drop = p.supply_pressure - p.return_pressure
        head = drop - pl if o >= 0.0 else drop + pl
        q = gain * o * math.sqrt(max(head, 0.0) / drop)
    else:
        q = gain * o
    q -= p.flow_pressure * pl
    # Continuity with compressibility and leakage, eq. (2).
    dpl = 4.0 * p.bulk_modulus / p.total_volume * (q - p.area * vp - p.leakage * pl)
    # Friction of the seals on the piston: the Dahl model (a presliding spring that saturates at the
    # Coulomb/Stribeck level), so velocity reversals are smooth as in real seals.
    friction = 0.0
    dz = 0.0
    if nl.coulomb > 0.0:
        level = friction_level(vp, nl)
        sigma = nl.coulomb / nl.presliding
        dz = vp - abs(vp) * sigma * z / level
        friction = sigma * z
    stop = 0.0
    touched = False
    if yp > p.half_stroke:
        stop = _STOP_STIFFNESS * (yp - p.half_stroke) + _STOP_DAMPING * vp
        touched = True
    elif yp < -p.half_stroke:
        stop = _STOP_STIFFNESS * (yp + p.half_stroke) + _STOP_DAMPING * vp
        touched = True
    # Rod-to-table joint: a contact spring outside the play (+-backlash); its damping grows smoothly with
    # penetration (over a tenth of the play), so the force stays continuous when the joint closes.
    gap = yp - yt
    pen = gap
    if nl.backlash > 0.0:
        if gap > nl.backlash:
            pen = gap - nl.backlash
        elif gap < -nl.backlash:
            pen = gap + nl.backlash
        else:
            pen = 0.0
        depth = abs(pen) / (0.1 * nl.backlash)
        closing = 0.0 if pen == 0.0 else (math.tanh(depth) if depth < 19.0 else 1.0)  # tanh(0) = 0 in the play
    else:
        closing = 1.0
    contact = nl.contact_stiffness * pen + nl.contact_damping * (vp - vt) * closing
    # The specimen on its mount, and gravity along a vertical table's axis.
    mount = 0.0
    if p.specimen_mass > 0.0:
        mount = p.specimen_stiffness * (yt - ys) + p.specimen_damping * (vt - vs)
        dx[7] = vs
        dx[8] = mount / p.specimen_mass - p.gravity
    else:
        dx[7] = 0.0
        dx[8] = 0.0
    acc = (contact - mount) / p.table_mass - p.gravity
    dx[0] = dxv
    dx[1] = dpl
    dx[2] = vp
    dx[3] = (p.area * pl - p.viscous_damping * vp - stop - friction - contact) / p.piston_mass - p.gravity
    dx[4] = vt
    dx[5] = acc
    dx[6] = dz
    # The recorded channel's anti-alias filter: two second-order sections (Butterworth: zeta = cos(pi/8),
    # cos(3 pi/8)), y'' + 2 zeta w y' + w^2 y = w^2 input.
    w = p.filter_omega
    if w > 0.0:
        dx[9] = x[10]
        dx[10] = w * (w * (acc - x[9]) - 2.0 * _ZETA_1 * x[10])
        dx[11] = x[12]
        dx[12] = w * (w * (x[9] - x[11]) - 2.0 * _ZETA_2 * x[12])
    else:
        dx[9] = dx[10] = dx[11] = dx[12] = 0.0
    return acc, touched


@njit(cache=True, inline="always", error_model="numpy")
def _rk4(x, u, p, nl, h, k1, k2, k3, k4, tmp):
    derivatives(x, u, p, nl, k1)
    for i in range(N_STATES):
        tmp[i] = x[i] + 0.5 * h * k1[i]
    derivatives(tmp, u, p, nl, k2)
    for i in range(N_STATES):
        tmp[i] = x[i] + 0.5 * h * k2[i]
    derivatives(tmp, u, p, nl, k3)
    for i in range(N_STATES):
        tmp[i] = x[i] + h * k3[i]
    derivatives(tmp, u, p, nl, k4)
    for i in range(N_STATES):
        x[i] += h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
    if nl.valve_saturation > 0.0:
        x[0] = min(max(x[0], -1.0), 1.0)
    if nl.coulomb > 0.0:  # the Dahl state never beyond its saturation (a step may overshoot it)
        bound = max(nl.breakaway, nl.coulomb) * (1.0 + abs(nl.friction_asymmetry)) * nl.presliding / nl.coulomb
        x[6] = min(max(x[6], -bound), bound)


@njit(cache=True, inline="always", error_model="numpy")
def _quantise(value, full_scale, bits):
    if bits <= 0:
        return value
    lsb = 2.0 * full_scale / (2.0**bits)
    v = round(value / lsb) * lsb
    return min(max(v, -full_scale), full_scale)


@njit(cache=True, inline="always", error_model="numpy")
def _control(c, command, a_meas, d_meas, ctrl):
    """One step of the three-variable controller; ``ctrl`` holds (a_r, v_r, d_r, w). Returns the raw command."""
    T = c.period
    # Reference generator: first-order input filter, then two leaky integrators.
    ctrl[0] += c.input_beta * (command - ctrl[0])
    ctrl[1] = c.reference_leak * ctrl[1] + T * ctrl[0]
    ctrl[2] = c.reference_leak * ctrl[2] + T * ctrl[1]
    # Velocity from displacement (low frequencies) and acceleration (high frequencies),
    # complementary first-order filters: v_f = (w_c s d + a) / (s + w_c).
    v_f = ctrl[3] + c.velocity_crossover * d_meas
    raw = (c.kdr * ctrl[2] + c.kvr * ctrl[1] + c.kar * ctrl[0]) - (c.kdf * d_meas + c.kvf * v_f + c.kaf * a_meas)
    ctrl[3] += T * (a_meas - c.velocity_crossover * v_f)
    return raw


@njit(cache=True, error_model="numpy")
def samples_hook(k, a_meas, state):
    """The command given in advance: ``state`` is a :class:`~.layout.SamplesCommand`."""
    return state.samples[k]


@njit(cache=True, error_model="numpy")
def cancel_hook(k, a_meas, state):
    """The harmonic canceller in the loop (``cancellation.cancel``).

    ``state`` is a :class:`~.layout.CancellerState` (``cfg`` below is its CANCELLER record). The
    command is synthesised from drive phasors D_n, c(k) = sum_n Re D_n sin(n w k) + Im D_n cos(n w k).
    A normalised LMS harmonic analyser (the adaptive Fourier analyser: every harmonic below Nyquist
    and the offset, step ``cfg.step`` over the row's squared norm; with step 1 and a whole number of
    samples per period it is the sliding DFT of one period) follows the measured acceleration at
    O(N) per sample, and from ``cfg.adapt_from`` on each active harmonic adapts
    D_n <- D_n + gain (T_n - R_n) / H_n with 1 / H_n = (gain_re, gain_im).
    During the fade-in (``cfg.ramp`` samples) the command is the second derivative of the faded
    displacement, so the table starts centred and without a velocity offset.
    """
    c = state.config[0]
    w, row, drive, target = state.weights, state.row, state.drive, state.target
    gain_re, gain_im, active = state.gain_re, state.gain_im, state.active
    drive_hist, response_hist = state.drive_history, state.response_history
    nh, nt = c.driven, c.tracked
    harmonic_row(k, c.ratio, nt, 1, row)
    command = 0.0
    if k < c.ramp:
        omega = 2.0 * math.pi * c.ratio * c.rate  # rad/s of the fundamental
        r = math.pi / (c.ramp / c.rate)
        t = k / c.rate
        e = 0.5 - 0.5 * math.cos(r * t)
        de = 0.5 * r * math.sin(r * t)
        dde = 0.5 * r * r * math.cos(r * t)
        for n in range(nh):
            wn = (n + 1) * omega
            y = drive[2 * n] * row[2 * n] + drive[2 * n + 1] * row[2 * n + 1]
            dy = wn * (drive[2 * n] * row[2 * n + 1] - drive[2 * n + 1] * row[2 * n])
            command += e * y - (dde * y + 2.0 * de * dy) / (wn * wn)
    else:
        for j in range(2 * nh):
            command += drive[j] * row[j]
    # Normalised LMS on the measured acceleration; the row's squared norm is nt + 1 (sin^2 + cos^2 of each
    # harmonic, and the offset's 1).
    e_k = a_meas - dot(row, w)
    g = c.step * e_k / (nt + 1.0)
    for q in range(w.shape[0]):
        w[q] += g * row[q]
    if k >= c.adapt_from:
        for n in range(nh):
            if active[n] > 0.0:
                er = target[2 * n] - w[2 * n]
                ei = target[2 * n + 1] - w[2 * n + 1]
                drive[2 * n] += c.gain * (er * gain_re[n] - ei * gain_im[n])
                drive[2 * n + 1] += c.gain * (er * gain_im[n] + ei * gain_re[n])
    if not math.isfinite(w[0]):
        return math.nan
    if drive_hist.shape[0] > 0 and k % c.every == 0:  # the history, every ``cfg.every`` samples
        row_k = k // c.every
        for j in range(2 * nh):
            drive_hist[row_k, j] = drive[j]
            response_hist[row_k, j] = w[j]
    return command


@njit(cache=True, error_model="numpy", nogil=True)  # without the GIL: cancel() runs its reference run beside it
def closed_loop(n_periods, p, nl, c, noise, substeps, open_loop, x, ctrl, u0, hook, hook_state, out, status):
    """Run ``n_periods`` control periods from the state ``x``, in place (called by :func:`run`).

    The controller state is ``ctrl``, the held command ``u0``. ``hook(k, a_rec, hook_state)`` gives the
    acceleration command of period k (with ``open_loop``, the valve command itself) from the recorded
    acceleration.
    ``out`` (n,) of SAMPLE records: one per period. Returns the valve command held at the end.
    """
    pr, nr, cr, st = p[0], nl[0], c[0], status[0]
    work = np.zeros((5, N_STATES))
    dx = np.zeros(N_STATES)
    u = u0
    h = cr.period / substeps
    for k in range(n_periods):
        # Sensors at the control instant: 16-bit A/D of the accelerometer (with its noise) and displacement;
        # the controller's own acceleration feedback, and the recorded channel through its anti-alias filter.
        acc, touched = derivatives(x, u, pr, nr, dx)
        if touched:
            st.stroke = 1
        recorded = (x[11] if pr.filter_omega > 0.0 else acc) + noise[k]
        if (abs(acc + noise[k]) > cr.acceleration_range or abs(recorded) > cr.acceleration_range
                or abs(x[4]) > cr.displacement_range):
            st.sensor_clipped = 1
        a_meas = _quantise(acc + noise[k], cr.acceleration_range, cr.adc_bits)
        a_rec = _quantise(recorded, cr.acceleration_range, cr.adc_bits)
        d_meas = _quantise(x[4], cr.displacement_range, cr.adc_bits)
        command = hook(k, a_rec, hook_state)
        if not (math.isfinite(acc) and math.isfinite(x[1]) and math.isfinite(x[3]) and math.isfinite(command)):
            st.diverged = 1
            st.diverged_at = k
            break
        raw = command if open_loop else _control(cr, command, a_meas, d_meas, ctrl)
        if abs(raw) > 1.0:  # the D/A: clipped and quantised
            st.command_clipped = 1
        u = _quantise(min(max(raw, -1.0), 1.0), 1.0, cr.dac_bits)
        row = out[k]
        row.command = command
        row.displacement_reference = ctrl[2]
        row.velocity_reference = ctrl[1]
        row.acceleration_reference = ctrl[0]
        row.displacement = x[4]
        row.velocity = x[5]
        row.acceleration = a_rec
        row.acceleration_true = acc
        row.valve_position = x[0]
        row.pressure_1 = 0.5 * (pr.supply_pressure + pr.return_pressure + x[1])
        row.pressure_2 = 0.5 * (pr.supply_pressure + pr.return_pressure - x[1])
        row.valve_command = u
        if nr.valve_saturation > 0.0 and abs(x[0]) >= 1.0:
            st.spool_limit = 1
        for _ in range(substeps):
            _rk4(x, u, pr, nr, h, work[0], work[1], work[2], work[3], work[4])
    return u


@njit(cache=True, error_model="numpy")
def rhs(x, u, p, nl, dx):
    """The plant's right-hand side alone (for an independent integrator to check this one against)."""
    derivatives(x, u, p[0], nl[0], dx)


class LoopOutput(NamedTuple):
    """What :func:`run` gives back.

    Attributes
    ----------
    samples : numpy.ndarray
        (n,) SAMPLE records (``layout.SAMPLE``), one per control period.
    status : numpy.ndarray
        The one-element STATUS record (decode it with ``layout.Status.decode``).
    valve_command : float
        The valve command held at the end (a next run may start from it).
    """

    samples: NDArray[Any]
    status: NDArray[Any]
    valve_command: float


def run(*, periods: int, plant: NDArray[Any], nonlinear: NDArray[Any], control: NDArray[Any],
        noise: NDArray[np.float64], substeps: int, open_loop: bool, state: NDArray[np.float64],
        controller_state: NDArray[np.float64], valve_command: float,
        command: SamplesCommand | CancellerState) -> LoopOutput:
    """Run the compiled closed loop: the one way in from Python, every argument by name.

    Parameters
    ----------
    periods : int
        Control periods to run.
    plant, nonlinear, control : numpy.ndarray
        The PLANT, NONLINEAR and CONTROL records of ``layout``.
    noise : numpy.ndarray
        (periods,) accelerometer noise [m/s^2].
    substeps : int
        RK4 steps per control period.
    open_loop : bool
        The command is the valve command itself (no controller).
    state, controller_state : numpy.ndarray
        The plant's (``layout.N_STATES``) and the controller's (``layout.N_CONTROL``) state, advanced in place.
    valve_command : float
        The valve command held at the start.
    command : SamplesCommand or CancellerState
        Where each period's command comes from: samples given in advance, or the in-loop canceller
        (its state updated in place).

    Returns
    -------
    LoopOutput
        The record of every period, the status and the valve command held at the end.
    """
    hook = samples_hook if isinstance(command, SamplesCommand) else cancel_hook
    out = np.zeros(periods, dtype=SAMPLE)
    status = np.zeros(1, dtype=STATUS)
    held = closed_loop(periods, plant, nonlinear, control, noise, substeps, bool(open_loop), state, controller_state,
                       float(valve_command), hook, command, out, status)
    return LoopOutput(samples=out, status=status, valve_command=float(held))
