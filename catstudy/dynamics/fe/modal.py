"""Fast integration in the modal basis of the catenary (all droppers taut) with the
static correction of the truncated modes (:mod:`catstudy.catenary.fe.modal`).

Each mode is a Newmark average-acceleration oscillator (Rayleigh damping is diagonal in
the modes); the contact forces and the slack droppers enter as forces: a slack dropper
gets the force g = T0 + k_d * elongation + beta k_d * (modal elongation rate) that cancels
its spring, its static tension and its share of the Rayleigh damping (beta Lambda holds
beta k_d phi_d phi_d^T of each dropper; the static correction carries no damping): a slack
dropper carries nothing. A dropper is slack when that force, the one it would carry, is
compressive (as in :mod:`.direct`).
Displacement at an interaction point: modal part plus residual flexibility times the
interaction forces. The contact active set and the slack set are resolved inside each
step on a small dense system (pantographs + slack droppers). Compiled with numba.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ...catenary.fe.beam import shape_functions
from ...catenary.fe.model import CONTACT, dof
from ...catenary.fe.modal import modal_basis
from .contact import FORCE_TOL, default_contact_iterations
from .droppers import default_slack_iterations
from .initial import static_start
from .step import copy, hermite, next_slack_set, pantograph_free, pantograph_update, solve_small


@njit(cache=True)
def _kernel(lam, cdamp, phi_cw, phi_d, phi_d32, R_blocks, ZRt, H_dd, ZmRt, Hm_dd, phi_mon, R_mon_cw, R_mon_d, us_cw,
            x_nodes, T0, kd, cd, tension_only, window_d, pos, V, dt, n_steps, F0, z0, wire_offset, compliance, Mp, Cp,
            Binv, every, eta_init, q_init, slack_init, f_init, w_init, slack_cap, contact_cap, force_tol,
            f_out, q1_out, qlow_out, last, w_out, uplift_out, events_out, nslack_out, eta_hist,
            unresolved_out, inconsistent_out):
    m = lam.size
    P = pos.size
    nd = T0.size
    nq = Mp.shape[1]
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt
    dvec = lam + a0 + a1 * cdamp
    eta, etad, etadd, eta0 = eta_init.copy(), np.zeros(m), np.zeros(m), np.zeros(m)  # static start
    q, qd, qdd = q_init.copy(), np.zeros((P, nq)), np.zeros((P, nq))
    n_nodes = x_nodes.size
    el = np.zeros(P, np.int64)
    Ns = np.zeros((P, 4))
    b = np.zeros((P, m))
    bd = np.zeros((P, m))
    for j in range(P):
        el[j] = min(max(np.searchsorted(x_nodes, pos[j], side="right") - 1, 0), n_nodes - 2)
    active = np.ones(P, np.bool_)
    slack = slack_init.copy()
    new_slack = slack_init.copy()
    prev_slack = slack.copy()
    phi_sol = np.zeros(P)
    S = np.zeros(0, np.int64)
    ns = 0
    f = f_init.copy()
    for j in range(P):
        f_out[0, j] = f_init[j]
        w_out[0, j] = w_init[j]
        q1_out[0, j] = q[j, 0]
        qlow_out[0, j] = q[j, last[j]]
    if eta_hist.shape[0] > 0:
        eta_hist[0] = eta
    Gcc = np.zeros((P, P))
    Gcd = np.zeros((P, nd))
    Gcm = np.zeros((P, nd))  # modal part of Gcd: what the dropper dashpots see
    hist = np.zeros(nd)
    d0 = np.zeros(nd)
    damped = np.any(cd != 0.0)
    ws = np.zeros(P)
    dp = np.zeros(P)
    hp = np.zeros(P)
    qfree = np.zeros((P, nq))
    for step in range(1, n_steps + 1):
        t = step * dt
        for j in range(P):
            xp = pos[j] + V * t
            e = el[j]
            while e < n_nodes - 2 and x_nodes[e + 1] <= xp:
                e += 1
            el[j] = e
            l = x_nodes[e + 1] - x_nodes[e]
            N = hermite((xp - x_nodes[e]) / l, l)
            Ns[j] = N
            r0, r1, r2, r3 = phi_cw[2 * e], phi_cw[2 * e + 1], phi_cw[2 * e + 2], phi_cw[2 * e + 3]
            for i in range(m):
                bi = N[0] * r0[i] + N[1] * r1[i] + N[2] * r2[i] + N[3] * r3[i]
                b[j, i] = bi
                bd[j, i] = bi / dvec[i]
            ws[j] = N[0] * us_cw[2 * e] + N[1] * us_cw[2 * e + 1] + N[2] * us_cw[2 * e + 2] + N[3] * us_cw[2 * e + 3]
            Gcd[j] = N[0] * ZRt[2 * e] + N[1] * ZRt[2 * e + 1] + N[2] * ZRt[2 * e + 2] + N[3] * ZRt[2 * e + 3]
            if damped:
                Gcm[j] = N[0] * ZmRt[2 * e] + N[1] * ZmRt[2 * e + 1] + N[2] * ZmRt[2 * e + 2] + N[3] * ZmRt[2 * e + 3]
        for j in range(P):
            for k in range(P):
                g = 0.0
                for i in range(m):
                    g += b[j, i] * bd[k, i]
                if el[j] == el[k]:
                    Rb = R_blocks[el[j]]
                    for a in range(4):
                        for c in range(4):
                            g += Ns[j, a] * Rb[a, c] * Ns[k, c]
                Gcc[j, k] = g
        y0 = np.zeros(P)
        for i in range(m):
            e0 = (a0 * eta[i] + a2 * etad[i] + etadd[i] + cdamp[i] * (a1 * eta[i] + etad[i])) / dvec[i]
            eta0[i] = e0
            for j in range(P):
                y0[j] += b[j, i] * e0
        if damped:  # with phi_d . (a1 eta + eta'), the dashpots' history term; one pass over phi_d
            E2 = np.empty((m, 2), np.float32)
            for i in range(m):
                E2[i, 0] = eta0[i]
                E2[i, 1] = a1 * eta[i] + etad[i]
            D2 = phi_d32 @ E2  # single precision: the bulk of the step's work
            for s in range(nd):
                d0[s] = D2[s, 0]
                hist[s] = D2[s, 1]
        else:
            d0 = (phi_d32 @ eta0.astype(np.float32)).astype(np.float64)
        for j in range(P):  # pantograph free response and compliance
            pantograph_free(Mp[j], Cp[j], Binv[j], F0[j], q[j], qd[j], qdd[j], a0, a1, a2, qfree[j])
            hp[j] = Binv[j, 0, 0]
            dp[j] = z0[j] + qfree[j, 0] - ws[j] - wire_offset[step, j]
        # slack set and contact set inside the step
        resolved = False
        settled = False
        tension = T0.copy()
        for it in range(slack_cap):
            S = np.flatnonzero(slack)
            ns = S.size
            n = P + ns
            settled = False
            for _c in range(contact_cap):
                A = np.zeros((n, n))
                rhs = np.zeros(n)
                for j in range(P):
                    if active[j]:
                        A[j, j] += compliance + hp[j]
                        for k in range(P):
                            A[j, k] += Gcc[j, k]
                        for tt in range(ns):
                            A[j, P + tt] += Gcd[j, S[tt]]
                        rhs[j] = dp[j] - y0[j]
                    else:
                        A[j, j] = 1.0
                for tt in range(ns):  # g_s = T0 + kd delta + cd (a1 delta_modal - hist)
                    s = S[tt]
                    r_ = P + tt
                    ca = a1 * cd[s]
                    A[r_, r_] += 1.0
                    for k in range(P):
                        A[r_, k] -= kd[s] * Gcd[k, s] + ca * Gcm[k, s]
                    for uu in range(ns):
                        A[r_, P + uu] -= kd[s] * H_dd[s, S[uu]] + ca * Hm_dd[s, S[uu]]
                    rhs[r_] = T0[s] + kd[s] * d0[s] + cd[s] * (a1 * d0[s] - hist[s])
                phi_sol = solve_small(A, rhs)
                changed = False
                for j in range(P):
                    fj = phi_sol[j]
                    if active[j] and fj < 0:
                        active[j] = False
                        changed = True
                    elif not active[j]:
                        y = y0[j]
                        for k in range(P):
                            y += Gcc[j, k] * phi_sol[k]
                        for tt in range(ns):
                            y += Gcd[j, S[tt]] * phi_sol[P + tt]
                        if dp[j] - y > 1e-14:
                            active[j] = True
                            changed = True
                if not changed:
                    settled = True
                    break
            for s in range(nd):  # the force each dropper would carry: spring, and dashpot on the modes
                delta = d0[s]
                for k in range(P):
                    delta += Gcd[k, s] * phi_sol[k]
                for tt in range(ns):
                    delta += H_dd[S[tt], s] * phi_sol[P + tt]  # H_dd is symmetric
                tension[s] = T0[s] + kd[s] * delta
                if damped:
                    dm = d0[s]
                    for k in range(P):
                        dm += Gcm[k, s] * phi_sol[k]
                    for tt in range(ns):
                        dm += Hm_dd[S[tt], s] * phi_sol[P + tt]
                    tension[s] += cd[s] * (a1 * dm - hist[s])
            if next_slack_set(tension_only, tension, slack, new_slack):
                resolved = True
                break
            if it < slack_cap - 1:
                copy(new_slack, slack)
        # unresolved: keep the last solution and the set it was solved with
        unresolved_out[step] = not (resolved and settled)
        bad = False
        if tension_only:
            for s in range(nd):
                ts = tension[s]
                if (slack[s] and ts > force_tol) or (not slack[s] and ts < -force_tol):
                    bad = True
        for j in range(P):
            f[j] = phi_sol[j]
        upl = 0.0
        for i in range(m):
            en = eta0[i]
            for j in range(P):
                en += bd[j, i] * f[j]
            for tt in range(ns):
                en += phi_d[S[tt], i] / dvec[i] * phi_sol[P + tt]
            an = a0 * (en - eta[i]) - a2 * etad[i] - etadd[i]
            etad[i] += 0.5 * dt * (etadd[i] + an)
            eta[i], etadd[i] = en, an
            upl += phi_mon[i] * en
        for j in range(P):
            pantograph_update(qfree[j], Binv[j], f[j], a0, a2, dt, q[j], qd[j], qdd[j])
        # records
        for j in range(P):
            y = y0[j]
            for k in range(P):
                y += Gcc[j, k] * f[k]
            for tt in range(ns):
                y += Gcd[j, S[tt]] * phi_sol[P + tt]
            if f[j] < -force_tol or (f[j] <= 0.0 and dp[j] - y > force_tol * (Gcc[j, j] + hp[j] + compliance)):
                bad = True
            f_out[step, j] = f[j]
            q1_out[step, j] = q[j, 0]
            qlow_out[step, j] = q[j, last[j]]
            w_out[step, j] = ws[j] + y
            e = el[j]
            for i in range(4):
                upl += f[j] * Ns[j, i] * R_mon_cw[2 * e + i]
        for tt in range(ns):
            upl += R_mon_d[S[tt]] * phi_sol[P + tt]
        uplift_out[step] = upl
        inconsistent_out[step] = bad
        nslack_out[step] = ns
        if eta_hist.shape[0] > 0 and step % every == 0:
            eta_hist[step // every] = eta
        events_out[step] = 0
        for s in range(nd):
            if slack[s] and window_d[s] and not prev_slack[s]:
                events_out[step] += 1
        prev_slack = slack.copy()
    return 0


def _dt_matrices(fecat, basis, dvec):
    """Contact-wire dofs x dropper elongations (transposed) and dropper x dropper
    flexibilities of one step [m/N], total (modes and residual) and of the modes alone;
    they depend on dt only, cached per catenary."""
    key = ("modal_dt", id(basis.lam), dvec.tobytes()[:64], float(dvec[0]), float(dvec[-1]))
    hit = fecat.cache.get(key)
    if hit is None:
        pd = basis.phi_d / dvec
        ZmRt = np.ascontiguousarray((pd @ basis.phi_cw.T).T)
        Hm_dd = pd @ basis.phi_d.T
        Hm_dd = 0.5 * (Hm_dd + Hm_dd.T)
        H_dd = Hm_dd + basis.R_dd
        hit = (np.ascontiguousarray(ZmRt + basis.R_d_cw.T), 0.5 * (H_dd + H_dd.T), ZmRt, Hm_dd)
        fecat.cache.clear()
        fecat.cache[key] = hit
    return hit


def _static_modal_coordinates(fecat, basis, positions, start):
    """Modal coordinates of the static start, Lambda^-1 Phi^T F with F the contact forces
    at the heads and the forces of the slack droppers. With the residual flexibility that
    the integrator adds this is the FE static state, except for the residual coupling of
    heads in different elements, which the integrator leaves out (about 3e-9 m/N for heads
    50 m apart)."""
    e, xi = fecat.element_at(positions)
    N = shape_functions(xi, fecat.x[e + 1] - fecat.x[e])
    rows = 2 * e[:, None] + np.arange(4)
    modal_force = np.einsum("j,ji,jim->m", start.f, N, basis.phi_cw[rows])
    modal_force += basis.phi_d.T @ start.dropper_force(fecat)
    return modal_force / basis.lam


def run_modal(fecat, setup, settings, out, cache=None):
    """Integrate in the modal basis (cut-off ``settings.modal_cutoff_hz``); fills ``out``."""
    basis = modal_basis(fecat, settings.modal_cutoff_hz, cache)
    p = fecat.params
    dt = settings.dt
    a0, a1 = 4.0 / dt**2, 2.0 / dt
    cdamp = p.damping.alpha + p.damping.beta * basis.lam
    dvec = basis.lam + a0 + a1 * cdamp
    ZRt, H_dd, ZmRt, Hm_dd = _dt_matrices(fecat, basis, dvec)
    k = int(np.flatnonzero(basis.monitor_nodes == fecat.support_nodes[int(round(0.5 * sum(settings.window_spans)))])[0]) \
        if out.monitor >= 0 else -1
    phi_mon = basis.phi_mon[k] if k >= 0 else np.zeros(basis.n_modes)
    R_mon_cw = basis.R_mon_cw[k] if k >= 0 else np.zeros(basis.phi_cw.shape[0])
    R_mon_d = basis.R_mon_d[k] if k >= 0 else np.zeros(basis.phi_d.shape[0])
    nodes = np.arange(fecat.x.size)
    us_cw = fecat.u_static[np.stack([dof(nodes, CONTACT), dof(nodes, CONTACT, True)], -1).ravel()]
    start = static_start(fecat, setup)
    eta_init = _static_modal_coordinates(fecat, basis, setup.pos, start)
    eta_hist = np.zeros((out.space_time.shape[0], basis.n_modes))
    kd = fecat.dropper_stiffness
    slack_cap = settings.max_slack_iterations or default_slack_iterations(kd.size)
    contact_cap = settings.max_contact_iterations or default_contact_iterations(setup.P)
    _kernel(basis.lam, cdamp, basis.phi_cw, basis.phi_d, basis.phi_d.astype(np.float32), basis.R_blocks, ZRt, H_dd,
            ZmRt, Hm_dd, phi_mon, R_mon_cw, R_mon_d, us_cw, fecat.x, fecat.dropper_tension, kd, p.damping.beta * kd,
            bool(setup.tension_only), out.window_droppers, setup.pos, setup.V, dt, setup.n_steps, setup.F0, setup.z0,
            setup.wire_offset, setup.compliance, setup.Mp, setup.Cp, setup.Binv, out.every, eta_init, start.q,
            start.slack, start.f, setup.ws0 + start.w, int(slack_cap), int(contact_cap), FORCE_TOL,
            out.f, out.q1, out.qlow, setup.last, out.w, out.uplift, out.slack_events, out.n_slack, eta_hist,
            out.unresolved, out.inconsistent)
    out.uplift[0] = start.u[out.monitor] if out.monitor >= 0 else 0.0
    out.n_slack[0] = np.count_nonzero(start.slack)
    out.contact[:] = out.f > 0
    phi_st = basis.phi_cw[2 * out.st_nodes]
    out.space_time[:] = eta_hist @ phi_st.T
    out.modes = basis.n_modes
    return out
