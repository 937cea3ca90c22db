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
    T = c[0]
    h = T / substeps
    x = np.zeros(6)
    k1 = np.zeros(6)
    k2 = np.zeros(6)
    k3 = np.zeros(6)
    k4 = np.zeros(6)
    tmp = np.zeros(6)
    dx = np.zeros(6)
    a_r = 0.0
    v_r = 0.0
    d_r = 0.0
    w = 0.0
    u = 0.0
    bits_ad = int(c[12])
    bits_da = int(c[13])
    for k in range(command.shape[0]):
        acc, touched = derivatives(x, u, p, nl, dx)
        if touched:
            flags[0] = 1.0
        a_meas = _quantise(acc + noise[k], c[11], bits_ad)
        d_meas = _quantise(x[4], c[10], bits_ad)
        if closed_loop:
            # Reference generator: first-order input filter, then two leaky integrators.
            a_r += c[7] * (command[k] - a_r)
            v_r = c[8] * v_r + T * a_r
            d_r = c[8] * d_r + T * v_r
            # Velocity from displacement (low frequencies) and acceleration (high
            # frequencies), complementary first-order filters: v_f = (w_c s d + a) / (s + w_c).
            v_f = w + c[9] * d_meas
            raw = (c[1] * d_r + c[2] * v_r + c[3] * a_r) - (c[4] * d_meas + c[5] * v_f + c[6] * a_meas)
            w += T * (a_meas - c[9] * v_f)
        else:
            raw = command[k]
        if abs(raw) > 1.0:
            flags[1] = 1.0
        u = _quantise(min(max(raw, -1.0), 1.0), 1.0, bits_da)
        ps, pr = p[10], p[11]
        out[k, 0] = command[k]
        out[k, 1] = d_r
        out[k, 2] = v_r
        out[k, 3] = a_r
        out[k, 4] = x[4]
        out[k, 5] = x[5]
        out[k, 6] = a_meas
        out[k, 7] = acc
        out[k, 8] = x[0]
        out[k, 9] = 0.5 * (ps + pr + x[1])
        out[k, 10] = 0.5 * (ps + pr - x[1])
        out[k, 11] = u
        if nl[8] > 0.0 and abs(x[0]) >= 1.0:
            flags[2] = 1.0
        for _ in range(substeps):
            _rk4(x, u, p, nl, h, k1, k2, k3, k4, tmp)
