"""Fixed-step integrator of the table: valve, cylinder, load, joint and controller (numba, cached).

The plant is integrated with classical RK4 at ``substeps`` steps per control period
(default 12, i.e. 83 us at a 1 kHz control rate, well below the fastest time constants:
the spool at 120 Hz, the oil column near 120 Hz, the joint contact near 600 Hz); the
controller runs once per control period and holds its output (zero-order hold).

Plant array ``p``: A, m_table, m_piston, beta_e, V_t, K_q, w_valve, K_c, C_tp, B, p_s, p_r,
half stroke. Nonlinearity array ``nl``: dead zone, Coulomb, Stribeck, Stribeck velocity,
friction smoothing, backlash, contact stiffness, contact damping, valve saturation,
asymmetry, orifice law. State: x_v, p_L, y_piston, v_piston, y_table, v_table.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .trackers import _dot, _potter, _row

# End stops beyond the stroke: a stiff spring, and the result is flagged.
_STOP_STIFFNESS = 5e7
_STOP_DAMPING = 5e3


@njit(cache=True, inline="always")
def _dead_zone(u, width):
    if width <= 0.0:
        return u
    mag = abs(u) - width
    if mag <= 0.0:
        return 0.0
    return math.copysign(mag / (1.0 - width), u)


@njit(cache=True, inline="always")
def derivatives(x, u, p, nl, dx):
    """dx = f(x, u); returns the table acceleration and whether an end stop is touched."""
    area, m_t, m_p, beta, vt, kq, wv, kc, ctp, damping, ps, pr, half = (
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12])
    xv, pl, yp, vp, yt, vtab = x[0], x[1], x[2], x[3], x[4], x[5]
    # Servo valve: dead zone on the command, first-order spool, optional spool stroke limit.
    target = _dead_zone(u, nl[0])
    dxv = wv * (target - xv)
    if nl[8] > 0.0:
        if (xv >= 1.0 and dxv > 0.0) or (xv <= -1.0 and dxv < 0.0):
            dxv = 0.0
        xv = min(max(xv, -1.0), 1.0)
    # Flow: orifice law (or its linearisation, eq. 1), with extension/retraction asymmetry.
    gain = kq if xv >= 0.0 else kq * (1.0 - nl[9])
    if nl[10] > 0.0:
        drop = ps - pr
        head = drop - pl if xv >= 0.0 else drop + pl
        q = gain * xv * math.sqrt(max(head, 0.0) / drop)
    else:
        q = gain * xv
    q -= kc * pl
    # Continuity with compressibility and leakage, eq. (2).
    dpl = 4.0 * beta / vt * (q - area * vp - ctp * pl)
    # Friction (Coulomb + Stribeck, smoothed sign) in the table's guides and the seals,
    # acting on the table's velocity.
    friction = 0.0
    if nl[2] > 0.0:
        ratio = vtab / nl[3]
        level = nl[1] + ((nl[2] - nl[1]) * math.exp(-ratio * ratio) if abs(ratio) < 6.0 else 0.0)
        smooth = vtab / nl[4]
        # tanh is +-1 to double precision beyond |x| = 19
        friction = level * (math.tanh(smooth) if abs(smooth) < 19.0 else math.copysign(1.0, smooth))
    stop = 0.0
    touched = False
    if yp > half:
        stop = _STOP_STIFFNESS * (yp - half) + _STOP_DAMPING * vp
        touched = True
    elif yp < -half:
        stop = _STOP_STIFFNESS * (yp + half) + _STOP_DAMPING * vp
        touched = True
    force = area * pl - damping * vp - stop  # eq. (3), the load force F_L being zero
    dx[0] = dxv
    dx[1] = dpl
    if nl[5] > 0.0:
        # Backlash in the rod-to-table joint: a contact spring outside the play.
        gap = yp - yt
        pen = 0.0
        if gap > nl[5]:
            pen = gap - nl[5]
        elif gap < -nl[5]:
            pen = gap + nl[5]
        # The contact's damping grows smoothly with penetration (over a tenth of the
        # play), so the force stays continuous when the joint closes.
        depth = abs(pen) / (0.1 * nl[5])
        contact = nl[6] * pen + nl[7] * (vp - vtab) * (math.tanh(depth) if depth < 19.0 else 1.0)
        dx[2] = vp
        dx[3] = (force - contact) / m_p
        dx[4] = vtab
        dx[5] = (contact - friction) / m_t
    else:
        acc = (force - friction) / (m_p + m_t)
        dx[2] = vp
        dx[3] = acc
        dx[4] = vp
        dx[5] = acc
    return dx[5], touched


@njit(cache=True, inline="always")
def _rk4(x, u, p, nl, h, k1, k2, k3, k4, tmp):
    derivatives(x, u, p, nl, k1)
    for i in range(6):
        tmp[i] = x[i] + 0.5 * h * k1[i]
    derivatives(tmp, u, p, nl, k2)
    for i in range(6):
        tmp[i] = x[i] + 0.5 * h * k2[i]
    derivatives(tmp, u, p, nl, k3)
    for i in range(6):
        tmp[i] = x[i] + h * k3[i]
    derivatives(tmp, u, p, nl, k4)
    for i in range(6):
        x[i] += h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
    if nl[8] > 0.0:
        x[0] = min(max(x[0], -1.0), 1.0)


@njit(cache=True, inline="always")
def _quantise(value, full_scale, bits):
    if bits <= 0:
        return value
    lsb = 2.0 * full_scale / (2.0**bits)
    v = round(value / lsb) * lsb
    return min(max(v, -full_scale), full_scale)


@njit(cache=True, inline="always")
def _control(c, command, a_meas, d_meas, ctrl):
    """One step of the three-variable controller; ``ctrl`` holds (a_r, v_r, d_r, w). Returns the raw command."""
    T = c[0]
    # Reference generator: first-order input filter, then two leaky integrators.
    ctrl[0] += c[7] * (command - ctrl[0])
    ctrl[1] = c[8] * ctrl[1] + T * ctrl[0]
    ctrl[2] = c[8] * ctrl[2] + T * ctrl[1]
    # Velocity from displacement (low frequencies) and acceleration (high frequencies),
    # complementary first-order filters: v_f = (w_c s d + a) / (s + w_c).
    v_f = ctrl[3] + c[9] * d_meas
    raw = (c[1] * ctrl[2] + c[2] * ctrl[1] + c[3] * ctrl[0]) - (c[4] * d_meas + c[5] * v_f + c[6] * a_meas)
    ctrl[3] += T * (a_meas - c[9] * v_f)
    return raw


@njit(cache=True, inline="always")
def _record_row(out, k, command, ctrl, x, a_meas, acc, u, p):
    out[k, 0] = command
    out[k, 1] = ctrl[2]
    out[k, 2] = ctrl[1]
    out[k, 3] = ctrl[0]
    out[k, 4] = x[4]
    out[k, 5] = x[5]
    out[k, 6] = a_meas
    out[k, 7] = acc
    out[k, 8] = x[0]
    out[k, 9] = 0.5 * (p[10] + p[11] + x[1])
    out[k, 10] = 0.5 * (p[10] + p[11] - x[1])
    out[k, 11] = u


@njit(cache=True, inline="always")
def _harmonic_row(k, ratio, nt, row):
    """Regressor of eq. (9) with the offset last (the trackers' row)."""
    _row(k, ratio, nt, 1, row)


@njit(cache=True, inline="always")
def _sense(x, u, p, nl, c, noise, dx, flags):
    """Sensors at a control instant: (true acceleration, measured acceleration, measured displacement).

    ``flags[3]`` is set when a sensor reads beyond its A/D range (clipped), ``flags[4]``
    when the state is no longer finite (the integration diverged).
    """
    acc, touched = derivatives(x, u, p, nl, dx)
    if touched:
        flags[0] = 1.0
    if abs(acc + noise) > c[11] or abs(x[4]) > c[10]:
        flags[3] = 1.0
    if not (math.isfinite(acc) and math.isfinite(x[1]) and math.isfinite(x[3])):
        flags[4] = 1.0
    bits = int(c[12])
    return acc, _quantise(acc + noise, c[11], bits), _quantise(x[4], c[10], bits)


@njit(cache=True, inline="always")
def _actuate(raw, c, flags):
    """The D/A: clip to +-1 (flagged) and quantise."""
    if abs(raw) > 1.0:
        flags[1] = 1.0
    return _quantise(min(max(raw, -1.0), 1.0), 1.0, int(c[13]))


@njit(cache=True, inline="always")
def _advance(x, u, p, nl, c, substeps, work, flags):
    """Integrate one control period with the command held (zero-order hold)."""
    if nl[8] > 0.0 and abs(x[0]) >= 1.0:
        flags[2] = 1.0
    h = c[0] / substeps
    for _ in range(substeps):
        _rk4(x, u, p, nl, h, work[0], work[1], work[2], work[3], work[4])


@njit(cache=True)
def run(command, p, nl, c, noise, substeps, closed_loop, out, flags):
    """Simulate ``command.size`` control periods.

    ``c``: T, Kdr, Kvr, Kar, Kdf, Kvf, Kaf, input-filter beta, reference leak rho,
    velocity-synthesis corner w_c [rad/s], displacement A/D range, acceleration A/D range,
    A/D bits, D/A bits. With ``closed_loop`` false, ``command`` is the valve command itself.
    ``out`` columns: command, d_r, v_r, a_r, displacement, velocity, acceleration
    (measured), acceleration (true), spool position, p_1, p_2, valve command.
    ``flags``: stroke end touched, valve command clipped, spool at its limit.
    """
    x = np.zeros(6)
    work = np.zeros((5, 6))
    dx = np.zeros(6)
    ctrl = np.zeros(4)
    u = 0.0
    for k in range(command.shape[0]):
        acc, a_meas, d_meas = _sense(x, u, p, nl, c, noise[k], dx, flags)
        if flags[4] > 0.0:
            flags[5] = k
            break
        raw = _control(c, command[k], a_meas, d_meas, ctrl) if closed_loop else command[k]
        u = _actuate(raw, c, flags)
        _record_row(out, k, command[k], ctrl, x, a_meas, acc, u, p)
        _advance(x, u, p, nl, c, substeps, work, flags)


@njit(cache=True)
def run_cancel(n_periods, p, nl, c, noise, substeps, ratio, nh, nt, target, gain_re, gain_im, active, lam, mu,
               adapt_from, ramp, out, drive_hist, response_hist, flags):
    """The closed loop with the harmonic canceller in it, at the control rate.

    The acceleration command is synthesised from drive phasors D_n (n = 1..N):
    c(k) = sum_n Re D_n sin(n w k) + Im D_n cos(n w k). An RLS tracker (Potter form,
    forgetting ``lam``) estimates the response phasors R_n of the measured acceleration;
    from sample ``adapt_from`` on, every active harmonic adapts
    D_n <- D_n + mu / N_p (T_n - R_n) / H_n, with T_1 the command's phasor, T_n = 0
    otherwise, 1 / H_n given as (gain_re, gain_im) and N_p the samples per fundamental
    period (so mu is the gain per period). The tracker follows ``nt`` >= N harmonics, so
    the response's higher harmonics (backlash impacts) do not leak into the N that are
    cancelled. Histories of D_n and R_n are written as (n_periods, 2N) real arrays (sine
    and cosine parts, as eq. 9). The command is faded in over ``ramp`` samples (raised
    cosine), as ``Sine`` does.
    """
    x = np.zeros(6)
    work = np.zeros((5, 6))
    dx = np.zeros(6)
    ctrl = np.zeros(4)
    u = 0.0
    m = 2 * nt + 1
    w = np.zeros(m)  # tracker weights, offset last
    S = np.eye(m) * 1e3
    row = np.zeros(m)
    phi = np.zeros(m)
    sphi = np.zeros(m)
    drive = np.zeros(2 * nh)
    drive[0] = target[0]
    drive[1] = target[1]
    gain = mu * ratio  # mu per period = mu / N_p per sample
    for k in range(n_periods):
        acc, a_meas, d_meas = _sense(x, u, p, nl, c, noise[k], dx, flags)
        if flags[4] > 0.0 or not math.isfinite(w[0]):
            flags[4] = 1.0
            flags[5] = k
            break
        _harmonic_row(k, ratio, nt, row)
        command = 0.0
        for j in range(2 * nh):
            command += drive[j] * row[j]
        if k < ramp:
            command *= 0.5 - 0.5 * math.cos(math.pi * k / ramp)
        # RLS on the measured acceleration (Potter square root, shared with the trackers).
        e = a_meas - _dot(row, w)
        alpha, _ = _potter(S, row, lam, phi, sphi)
        for q in range(m):
            w[q] += sphi[q] * (e / alpha)
        if k >= adapt_from:
            for n in range(nh):
                if active[n] > 0.0:
                    er = target[2 * n] - w[2 * n]
                    ei = target[2 * n + 1] - w[2 * n + 1]
                    drive[2 * n] += gain * (er * gain_re[n] - ei * gain_im[n])
                    drive[2 * n + 1] += gain * (er * gain_im[n] + ei * gain_re[n])
        for j in range(2 * nh):
            drive_hist[k, j] = drive[j]
            response_hist[k, j] = w[j]
        u = _actuate(_control(c, command, a_meas, d_meas, ctrl), c, flags)
        _record_row(out, k, command, ctrl, x, a_meas, acc, u, p)
        _advance(x, u, p, nl, c, substeps, work, flags)
