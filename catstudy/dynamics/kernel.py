"""Compiled (numba) fixed-step RK4 integrator of Eq. 9 with contact switching inside the step.

State s = (y_c, v_c, y_1, v_1, y_2, v_2): catenary point, pantograph head, pantograph
frame (displacements up positive [m], velocities [m/s]), held as a 6-tuple so that the
inner loop lives in registers. Parameters ``P`` is a tuple (indices below). ``kind``:
0 permanent contact, 1 Lagrange/Kuhn-Tucker, 2 penalty. ``mode`` (Lagrange only):
1 in contact (y_1 = y_c, mu from Eq. 9), 0 free (mu = 0).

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
def stiffness_at(x, xs, ks, geo):
    """Periodic piecewise-linear k(x) [N/m]; ``geo`` = (period, x0, dx), dx > 0 for a
    uniform table x_i = x0 + i dx (O(1) lookup), else a binary search."""
    n = xs.size
    if n == 1:
        return ks[0]
    period = geo[0]
    xm = x % period
    if geo[2] > 0.0:
        i = int(np.floor((xm - geo[1]) / geo[2]))
        i = min(max(i, -1), n - 1)
    else:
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
def rhs(t, s, k, mode, P, kind):
    """(ds/dt as a 6-tuple, contact force mu [N]) at stiffness k = k_c(V t) [N/m]."""
    yc, vc, y1, v1, y2, v2 = s
    cat = catenary_kind(P)
    fs = P[C1] * (v1 - v2) + P[K1] * (y1 - y2)  # head suspension force, down on the head
    f2 = P[F2] + P[FA] * np.sin(2.0 * np.pi * P[FF] * t) if P[FA] != 0.0 else P[F2]
    a2 = (f2 + fs - P[C2] * v2 - P[K2] * y2) / P[M2]
    mu = 0.0
    dyc = 0.0
    dvc = 0.0
    if kind == 2:
        kp, cp = P[KP], P[CP]
        if cat == 2:
            y0 = P[FC] / k
            if y1 > y0:
                mu = kp * k * (y1 - y0) / (k + kp)
        elif cat == 0:
            delta = y1 - yc
            if delta > 0.0:
                mu = max(kp * delta + cp * (v1 - vc), 0.0)
            dyc = vc
            dvc = (P[FC] + mu - P[CC] * vc - k * yc) / P[MC]
        else:
            delta = y1 - yc
            dyc = (P[FC] - k * yc) / P[CC]
            if delta > 0.0:
                vtry = (P[FC] - k * yc + kp * delta + cp * v1) / (P[CC] + cp)
                mtry = kp * delta + cp * (v1 - vtry)
                if mtry > 0.0:
                    mu, dyc = mtry, vtry
        a1 = (P[F1] - fs - mu) / P[M1]
    elif mode == 1:
        a1 = (P[F1] + P[FC] - fs - P[CC] * v1 - k * y1) / (P[M1] + P[MC])
        mu = P[F1] - fs - P[M1] * a1
        dyc = v1
        dvc = a1
    else:
        a1 = (P[F1] - fs) / P[M1]
        if cat == 0:
            dyc = vc
            dvc = (P[FC] - P[CC] * vc - k * yc) / P[MC]
        elif cat == 1:
            dyc = (P[FC] - k * yc) / P[CC]
    return (dyc, dvc, v1, a1, v2, a2), mu


@njit(cache=True)
def _axpy(s, a, d):
    return (s[0] + a * d[0], s[1] + a * d[1], s[2] + a * d[2], s[3] + a * d[3], s[4] + a * d[4], s[5] + a * d[5])


@njit(cache=True)
def project(s, k, mode, P, kind):
    """The state with its algebraic parts restored (constraint, massless catenary)."""
    cat = catenary_kind(P)
    if kind != 2 and mode == 1:
        return (s[2], s[3], s[2], s[3], s[4], s[5])
    if cat == 0:
        return s
    if kind == 2 and cat == 2:
        y0 = P[FC] / k
        yc = (P[KP] * s[2] + P[FC]) / (k + P[KP]) if s[2] > y0 else y0
        return (yc, 0.0, s[2], s[3], s[4], s[5])
    if cat == 2:
        return (P[FC] / k, 0.0, s[2], s[3], s[4], s[5])
    return s


@njit(cache=True)
def rk4(t, s, h, d0, mode, P, kind, xs, ks, geo, V):
    """One classical RK4 step of size h from (t, s) with first stage d0."""
    km = stiffness_at(V * (t + 0.5 * h), xs, ks, geo)
    kb = stiffness_at(V * (t + h), xs, ks, geo)
    d2, _ = rhs(t + 0.5 * h, _axpy(s, 0.5 * h, d0), km, mode, P, kind)
    d3, _ = rhs(t + 0.5 * h, _axpy(s, 0.5 * h, d2), km, mode, P, kind)
    d4, _ = rhs(t + h, _axpy(s, h, d3), kb, mode, P, kind)
    w = h / 6.0
    return (s[0] + w * (d0[0] + 2.0 * (d2[0] + d3[0]) + d4[0]),
            s[1] + w * (d0[1] + 2.0 * (d2[1] + d3[1]) + d4[1]),
            s[2] + w * (d0[2] + 2.0 * (d2[2] + d3[2]) + d4[2]),
            s[3] + w * (d0[3] + 2.0 * (d2[3] + d3[3]) + d4[3]),
            s[4] + w * (d0[4] + 2.0 * (d2[4] + d3[4]) + d4[4]),
            s[5] + w * (d0[5] + 2.0 * (d2[5] + d3[5]) + d4[5]))


@njit(cache=True)
def impact(s, P):
    """Plastic impact of head and catenary point on recovery (m_c > 0): both take the
    common velocity that conserves their momentum; kinetic energy is lost."""
    if P[MC] > 0.0:
        v = (P[M1] * s[3] + P[MC] * s[1]) / (P[M1] + P[MC])
        return (s[0], v, s[2], v, s[4], s[5])
    return s


@njit(cache=True)
def gap(s, k, P):
    """y_c - y_1 [m] when free (>= 0 means no penetration)."""
    if catenary_kind(P) == 2:
        return P[FC] / k - s[2]
    return s[0] - s[2]


@njit(cache=True)
def switching_value(t, s, k, mode, P, kind):
    """mu in contact (loss when < 0), the gap when free (recovery when < 0)."""
    if mode == 1:
        return rhs(t, s, k, mode, P, kind)[1]
    return gap(s, k, P)


@njit(cache=True)
def in_contact(kind, mode, mu):
    if kind == 1:
        return mode == 1
    if kind == 2:
        return mu > 0.0
    return mu >= 0.0


@njit(cache=True)
def _locate(t, s, h, d0, mode, P, kind, xs, ks, geo, V, f0, f1):
    """Step fraction theta in [0, 1] where the switching function crosses zero (Illinois)."""
    if f0 <= 0.0:
        return 0.0
    a, fa, b, fb = 0.0, f0, 1.0, f1
    side = 0
    for _ in range(60):
        c = (a * fb - b * fa) / (fb - fa)
        sc = rk4(t, s, c * h, d0, mode, P, kind, xs, ks, geo, V)
        fc = switching_value(t + c * h, sc, stiffness_at(V * (t + c * h), xs, ks, geo), mode, P, kind)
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


@njit(cache=True, nogil=True)
def simulate_kernel(P, kind, xs, ks, geo, V, dt, n_steps, i_window, s0, mode0, record):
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
    mode = mode0 if kind == 1 else 1
    t = 0.0
    k = stiffness_at(0.0, xs, ks, geo)
    s = project(s0, k, mode, P, kind)
    d0, mu = rhs(t, s, k, mode, P, kind)
    d_end, f1 = d0, mu
    contact = in_contact(kind, mode, mu)
    for n in range(n_steps + 1):
        if n > 0:
            t_end = n * dt
            k_end = stiffness_at(V * t_end, xs, ks, geo)
            switches = 0
            have_end = False  # rhs at the step end already known (contact mode check)
            while True:
                h = t_end - t
                snew = rk4(t, s, h, d0, mode, P, kind, xs, ks, geo, V)
                have_end = False
                if kind == 1 and switches < MAX_SWITCHES:
                    if mode == 1:
                        d_end, f1 = rhs(t_end, snew, k_end, mode, P, kind)
                        have_end = True
                    else:
                        f1 = gap(snew, k_end, P)
                    if f1 < 0.0:
                        have_end = False
                        f0 = switching_value(t, s, stiffness_at(V * t, xs, ks, geo), mode, P, kind)
                        theta = _locate(t, s, h, d0, mode, P, kind, xs, ks, geo, V, f0, f1)
                        s = rk4(t, s, theta * h, d0, mode, P, kind, xs, ks, geo, V)
                        t = t + theta * h
                        if mode == 1:
                            mode = 0
                            if n >= i_window:
                                stats[S_LOSSES] += 1.0
                                stats[S_MIN] = min(stats[S_MIN], 0.0)
                        else:
                            mode = 1
                            s = impact(s, P)
                        k_t = stiffness_at(V * t, xs, ks, geo)
                        s = project(s, k_t, mode, P, kind)
                        d0, _ = rhs(t, s, k_t, mode, P, kind)
                        switches += 1
                        stats[S_SWITCHES] += 1.0
                        continue
                s = snew
                t = t_end
                break
            if have_end:  # in contact y_c, v_c integrate bit-identically to y_1, v_1
                d0, mu = d_end, f1
            else:
                s = project(s, k_end, mode, P, kind)
                d0, mu = rhs(t, s, k_end, mode, P, kind)
            was = contact
            contact = in_contact(kind, mode, mu)
            if kind != 1 and was and not contact and n >= i_window:
                stats[S_LOSSES] += 1.0
        if record:
            mu_out[n] = mu
            for i in range(6):
                st_out[n, i] = s[i]
            ct_out[n] = 1 if contact else 0
        if n >= i_window:
            stats[S_MAX] = max(stats[S_MAX], mu)
            stats[S_MIN] = min(stats[S_MIN], mu)
            stats[S_SUM] += mu
            stats[S_SUMSQ] += mu * mu
            stats[S_COUNT] += 1.0
            if not contact:
                stats[S_FREE] += 1.0
    return stats, mu_out, st_out, ct_out


# ---- array-facing wrappers for the reference integrator and the tests -------------
@njit(cache=True)
def deriv_array(t, y, mode, P, kind, xs, ks, geo, V):
    """(ds/dt as an array, mu) for a state array ``y``."""
    s = (y[0], y[1], y[2], y[3], y[4], y[5])
    d, mu = rhs(t, s, stiffness_at(V * t, xs, ks, geo), mode, P, kind)
    out = np.empty(6)
    for i in range(6):
        out[i] = d[i]
    return out, mu


@njit(cache=True)
def gap_array(t, y, P, xs, ks, geo, V):
    return gap((y[0], y[1], y[2], y[3], y[4], y[5]), stiffness_at(V * t, xs, ks, geo), P)


@njit(cache=True)
def project_array(t, y, mode, P, kind, xs, ks, geo, V):
    s = project((y[0], y[1], y[2], y[3], y[4], y[5]), stiffness_at(V * t, xs, ks, geo), mode, P, kind)
    out = np.empty(6)
    for i in range(6):
        out[i] = s[i]
    return out


@njit(cache=True)
def impact_array(y, P):
    s = impact((y[0], y[1], y[2], y[3], y[4], y[5]), P)
    out = np.empty(6)
    for i in range(6):
        out[i] = s[i]
    return out
