"""Compiled (numba) fixed-step RK4 integrator of Eq. 9 with contact switching inside the step.

State s = (y_c, v_c, y_1, v_1, y_2, v_2): catenary point, pantograph head, pantograph
frame (displacements up positive [m], velocities [m/s]). Parameters in ``P`` (indices
below). ``kind``: 0 permanent contact, 1 Lagrange/Kuhn-Tucker, 2 penalty.
``mode`` (Lagrange only): 1 in contact (y_1 = y_c, mu from Eq. 9), 0 free (mu = 0).

The catenary point is dynamic when m_c > 0, first-order when m_c = 0 and c_c > 0, and
algebraic (y_c = F_c / k_c) when both vanish, as in the paper.

Kuhn-Tucker switching inside a step: the step is first taken in the current mode; if
the switching function (mu in contact, the gap y_c - y_1 when free) is negative at its
end, the crossing is located by the Illinois (modified regula falsi) method on the RK4
step length from the step's start, the step is advanced to it, the mode is switched
(with a plastic impact on recovery when m_c > 0) and the rest of the step is integrated
in the new mode. At most ``MAX_SWITCHES`` switches per step prevent Zeno chattering.
"""
from __future__ import annotations

import numpy as np
from numba import njit

MC, CC, FC, M1, C1, K1, F1, M2, C2, K2, F2, KP, CP, FA, FF = range(15)
N_PARAMS = 15
MAX_SWITCHES = 4
# statistics slots returned by the kernel
S_MAX, S_MIN, S_SUM, S_SUMSQ, S_COUNT, S_FREE, S_LOSSES, S_SWITCHES = range(8)
N_STATS = 8


@njit(cache=True)
def stiffness_at(x, xs, ks, period):
    """Periodic piecewise-linear k(x) [N/m]."""
    n = xs.size
    if n == 1:
        return ks[0]
    xm = x % period
    i = np.searchsorted(xs, xm, side="right") - 1
    if i < 0:
        x0, k0, x1, k1 = xs[n - 1] - period, ks[n - 1], xs[0], ks[0]
    elif i == n - 1:
        x0, k0, x1, k1 = xs[i], ks[i], xs[0] + period, ks[0]
    else:
        x0, k0, x1, k1 = xs[i], ks[i], xs[i + 1], ks[i + 1]
    return k0 + (k1 - k0) * (xm - x0) / (x1 - x0)


@njit(cache=True)
def catenary_kind(P):
    if P[MC] > 0.0:
        return 0
    if P[CC] > 0.0:
        return 1
    return 2


@njit(cache=True)
def deriv(t, s, mode, P, kind, xs, ks, period, V, d):
    """Write ds/dt into ``d``; return the contact force mu [N] (up on the catenary)."""
    k = stiffness_at(V * t, xs, ks, period)
    cat = catenary_kind(P)
    yc, vc, y1, v1, y2, v2 = s[0], s[1], s[2], s[3], s[4], s[5]
    fs = P[C1] * (v1 - v2) + P[K1] * (y1 - y2)  # head suspension force, down on the head
    f2 = P[F2] + P[FA] * np.sin(2.0 * np.pi * P[FF] * t) if P[FA] != 0.0 else P[F2]
    a2 = (f2 + fs - P[C2] * v2 - P[K2] * y2) / P[M2]
    mu = 0.0
    if kind == 2:
        kp, cp = P[KP], P[CP]
        if cat == 2:
            y0 = P[FC] / k
            if y1 > y0:
                mu = kp * k * (y1 - y0) / (k + kp)
            d[0] = 0.0
            d[1] = 0.0
        elif cat == 0:
            delta = y1 - yc
            if delta > 0.0:
                mu = max(kp * delta + cp * (v1 - vc), 0.0)
            d[0] = vc
            d[1] = (P[FC] + mu - P[CC] * vc - k * yc) / P[MC]
        else:
            delta = y1 - yc
            vcat = (P[FC] - k * yc) / P[CC]
            if delta > 0.0:
                vtry = (P[FC] - k * yc + kp * delta + cp * v1) / (P[CC] + cp)
                mtry = kp * delta + cp * (v1 - vtry)
                if mtry > 0.0:
                    mu, vcat = mtry, vtry
            d[0] = vcat
            d[1] = 0.0
        a1 = (P[F1] - fs - mu) / P[M1]
    elif mode == 1:
        a1 = (P[F1] + P[FC] - fs - P[CC] * v1 - k * y1) / (P[M1] + P[MC])
        mu = P[F1] - fs - P[M1] * a1
        d[0] = v1
        d[1] = a1
    else:
        a1 = (P[F1] - fs) / P[M1]
        if cat == 0:
            d[0] = vc
            d[1] = (P[FC] - P[CC] * vc - k * yc) / P[MC]
        elif cat == 1:
            d[0] = (P[FC] - k * yc) / P[CC]
            d[1] = 0.0
        else:
            d[0] = 0.0
            d[1] = 0.0
    d[2] = v1
    d[3] = a1
    d[4] = v2
    d[5] = a2
    return mu


@njit(cache=True)
def project(t, s, mode, P, kind, xs, ks, period, V):
    """Restore the algebraic parts of the state (constraint, massless catenary)."""
    cat = catenary_kind(P)
    if kind != 2 and mode == 1:
        s[0] = s[2]
        s[1] = s[3]
        return
    if cat == 0:
        return
    k = stiffness_at(V * t, xs, ks, period)
    if kind == 2 and cat == 2:
        y0 = P[FC] / k
        s[0] = (P[KP] * s[2] + P[FC]) / (k + P[KP]) if s[2] > y0 else y0
        s[1] = 0.0
    elif cat == 2:
        s[0] = P[FC] / k
        s[1] = 0.0


@njit(cache=True)
def rk4(t, s, h, mode, P, kind, xs, ks, period, V, d0, out, tmp, k2, k3, k4):
    """One classical RK4 step of size h from (t, s), first stage ``d0`` given."""
    for i in range(6):
        tmp[i] = s[i] + 0.5 * h * d0[i]
    deriv(t + 0.5 * h, tmp, mode, P, kind, xs, ks, period, V, k2)
    for i in range(6):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    deriv(t + 0.5 * h, tmp, mode, P, kind, xs, ks, period, V, k3)
    for i in range(6):
        tmp[i] = s[i] + h * k3[i]
    deriv(t + h, tmp, mode, P, kind, xs, ks, period, V, k4)
    for i in range(6):
        out[i] = s[i] + h / 6.0 * (d0[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def impact(s, P):
    """Plastic impact of head and catenary point on recovery (m_c > 0): both take the
    common velocity that conserves their momentum; kinetic energy is lost."""
    if P[MC] > 0.0:
        v = (P[M1] * s[3] + P[MC] * s[1]) / (P[M1] + P[MC])
        s[1] = v
        s[3] = v


@njit(cache=True)
def gap(t, s, P, xs, ks, period, V):
    """y_c - y_1 [m] when free (>= 0 means no penetration)."""
    if catenary_kind(P) == 2:
        return P[FC] / stiffness_at(V * t, xs, ks, period) - s[2]
    return s[0] - s[2]


@njit(cache=True)
def switching_value(t, s, mode, P, kind, xs, ks, period, V, d):
    """mu in contact (loss when < 0), the gap when free (recovery when < 0)."""
    if mode == 1:
        return deriv(t, s, mode, P, kind, xs, ks, period, V, d)
    return gap(t, s, P, xs, ks, period, V)


@njit(cache=True)
def simulate_kernel(P, kind, xs, ks, period, V, dt, n_steps, i_window, s0, mode0, record):
    """Integrate n_steps of dt from t = 0. Statistics over samples n >= i_window.

    Returns (stats, mu_series, state_series, contact_series); the series have one row
    per sample when ``record`` else length 1.
    """
    n_rec = n_steps + 1 if record else 1
    mu_out = np.zeros(n_rec)
    st_out = np.zeros((n_rec, 6))
    ct_out = np.zeros(n_rec, dtype=np.int8)
    stats = np.zeros(N_STATS)
    stats[S_MAX] = -np.inf
    stats[S_MIN] = np.inf
    s = s0.copy()
    snew = np.empty(6)
    strial = np.empty(6)
    d0 = np.empty(6)
    dnew = np.empty(6)
    dtmp = np.empty(6)
    tmp = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    mode = mode0 if kind == 1 else 1
    t = 0.0
    project(t, s, mode, P, kind, xs, ks, period, V)
    mu = deriv(t, s, mode, P, kind, xs, ks, period, V, d0)
    in_contact = _in_contact(kind, mode, mu)
    for n in range(n_steps + 1):
        if n > 0:
            t_end = n * dt
            switches = 0
            have_end = False  # deriv at the step end already in dnew (contact mode check)
            while True:
                h = t_end - t
                rk4(t, s, h, mode, P, kind, xs, ks, period, V, d0, snew, tmp, k2, k3, k4)
                have_end = False
                if kind == 1 and switches < MAX_SWITCHES:
                    f1 = switching_value(t_end, snew, mode, P, kind, xs, ks, period, V, dnew)
                    have_end = mode == 1
                    if f1 < 0.0:
                        f0 = switching_value(t, s, mode, P, kind, xs, ks, period, V, dtmp)
                        theta = _locate(t, s, h, mode, P, kind, xs, ks, period, V, d0, f0, f1,
                                        strial, tmp, k2, k3, k4, dtmp)
                        rk4(t, s, theta * h, mode, P, kind, xs, ks, period, V, d0, strial, tmp, k2, k3, k4)
                        t = t + theta * h
                        for i in range(6):
                            s[i] = strial[i]
                        if mode == 1:
                            mode = 0
                            if n >= i_window:
                                stats[S_LOSSES] += 1.0
                                stats[S_MIN] = min(stats[S_MIN], 0.0)
                        else:
                            mode = 1
                            impact(s, P)
                        project(t, s, mode, P, kind, xs, ks, period, V)
                        deriv(t, s, mode, P, kind, xs, ks, period, V, d0)
                        switches += 1
                        stats[S_SWITCHES] += 1.0
                        have_end = False
                        continue
                for i in range(6):
                    s[i] = snew[i]
                t = t_end
                break
            if have_end:  # contact: y_c, v_c integrate bit-identically to y_1, v_1
                mu = f1
                for i in range(6):
                    d0[i] = dnew[i]
            else:
                project(t, s, mode, P, kind, xs, ks, period, V)
                mu = deriv(t, s, mode, P, kind, xs, ks, period, V, d0)
            was = in_contact
            in_contact = _in_contact(kind, mode, mu)
            if kind != 1 and was and not in_contact and n >= i_window:
                stats[S_LOSSES] += 1.0
        if record:
            mu_out[n] = mu
            for i in range(6):
                st_out[n, i] = s[i]
            ct_out[n] = 1 if in_contact else 0
        if n >= i_window:
            stats[S_MAX] = max(stats[S_MAX], mu)
            stats[S_MIN] = min(stats[S_MIN], mu)
            stats[S_SUM] += mu
            stats[S_SUMSQ] += mu * mu
            stats[S_COUNT] += 1.0
            if not in_contact:
                stats[S_FREE] += 1.0
    return stats, mu_out, st_out, ct_out


@njit(cache=True)
def _in_contact(kind, mode, mu):
    if kind == 1:
        return mode == 1
    if kind == 2:
        return mu > 0.0
    return mu >= 0.0


@njit(cache=True)
def _locate(t, s, h, mode, P, kind, xs, ks, period, V, d0, f0, f1, strial, tmp, k2, k3, k4, dtmp):
    """Step fraction theta in [0, 1] where the switching function crosses zero (Illinois)."""
    if f0 <= 0.0:
        return 0.0
    a, fa, b, fb = 0.0, f0, 1.0, f1
    side = 0
    for _ in range(60):
        c = (a * fb - b * fa) / (fb - fa)
        rk4(t, s, c * h, mode, P, kind, xs, ks, period, V, d0, strial, tmp, k2, k3, k4)
        fc = switching_value(t + c * h, strial, mode, P, kind, xs, ks, period, V, dtmp)
        if fc < 0.0:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
        if b - a < 1e-13 or fc == 0.0:
            break
    return b if abs(fb) < abs(fa) else a
