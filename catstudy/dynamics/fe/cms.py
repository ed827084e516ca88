"""Integration in the Craig-Bampton coordinates of the catenary
(:mod:`catstudy.catenary.fe.cms`): interface dofs u_B and the substructures' modal
coordinates eta, Newmark average acceleration on M_r, C_r = alpha M_r + beta K_r, K_r.

The effective matrix S = (1 + a1 beta) K_r + (a0 + a1 alpha) M_r has the arrow structure
of M_r: a diagonal D on the modal coordinates and, after eliminating them, a banded
Schur complement Sigma = S_BB - c_M^2 M_Beta D^-1 M_etaB on the interface, factorised
once per run. A solve then costs O(modes): eta = D^-1 (r_eta - c_M M_etaB u_B),
Sigma u_B = r_B - c_M M_Beta D^-1 r_eta.

Interaction forces (solved implicitly in each step on a small dense system):
- the contact force of each head, a load on the contact wire at the head (Hermite
  shape), plus the residual flexibility of the head's substructure, so that its statics
  are exact; penalty or Kuhn-Tucker contact;
- the slack droppers: a slack dropper carries no force of any kind, neither its static
  tension T0 and spring k_d nor its Rayleigh dashpot beta k_d: the force
  g = T0 + k_d delta + beta k_d delta' that cancels them (delta its elongation from the
  static state at the new time, delta' the Newmark rate) acts on its two interface dofs.
  A tension-only dropper is slack when that force, the one it would carry taut, is
  compressive (as in :mod:`.direct`).
A step whose slack-set or contact-set iterations run out is accepted with the last
solution and counted as unresolved; a step that ends with a negative force on a head in
contact, a penetration of a free head, or a dropper whose state contradicts the force it
would carry (beyond FORCE_TOL) is counted as inconsistent.

The truncated modes' residual flexibility is static and massless: exact for the statics
(the static start is a fixed point of the step), a spring at the head in a step. With a
rigid head (Kuhn-Tucker contact) that spring shifts the raw peaks and the contact loss,
which a rigid head cannot give in any method (:data:`.contact.RIGID_HEAD_RAW_WITHHELD`).
"""
from __future__ import annotations

import numpy as np
from numba import njit
from scipy.linalg import cholesky_banded

from ...catenary.fe.cms import cms_basis
from ...catenary.fe.model import CONTACT, dof
from ...errors import ParameterError
from .contact import FORCE_TOL
from .initial import static_start
from .step import copy, hermite, next_slack_set, pantograph_free, pantograph_update, solve_small, unit_vector

PENETRATION_TOL = 1e-14  #: [m] a free head above the wire by more than this is in contact


def band_columns(ab, factor: bool = False) -> np.ndarray:
    """Upper banded storage (u+1, n) of scipy (ab[u + i - j, j] = A[i, j]) as the kernel's
    columns C (n, u+1): C[i, k] = A[i - k, i]; for a Cholesky factor (``factor``) C[i, 0]
    holds 1 / U[i, i]."""
    C = np.ascontiguousarray(ab[::-1].T)
    if factor:
        C[:, 0] = 1.0 / C[:, 0]
    return C


@njit(cache=True)
def _band_solve(C, b):
    """Solve (U^T U) x = b with the upper Cholesky factor U in columns C (see
    :func:`band_columns`), column by column (independent updates, one multiply per row on
    the critical path)."""
    n, u = C.shape[0], C.shape[1] - 1
    x = b.copy()
    for j in range(n):  # U^T y = b; U[j, j + k] = C[j + k, k]
        yj = x[j] * C[j, 0]
        x[j] = yj
        for k in range(1, min(u, n - 1 - j) + 1):
            x[j + k] -= C[j + k, k] * yj
    for i in range(n - 1, -1, -1):  # U x = y; U[i - k, i] = C[i, k]
        xi = x[i] * C[i, 0]
        x[i] = xi
        for k in range(1, min(u, i) + 1):
            x[i - k] -= C[i, k] * xi
    return x


@njit(cache=True)
def _band_matvec2(A, x, B, z, scale, y):
    """y = A x + scale B z for symmetric A, B in columns (see :func:`band_columns`)."""
    n, u = A.shape[0], A.shape[1] - 1
    for i in range(n):
        y[i] = A[i, 0] * x[i] + scale * B[i, 0] * z[i]
    for i in range(n):
        for k in range(1, min(u, i) + 1):
            a, c = A[i, k], scale * B[i, k]
            y[i] += a * x[i - k] + c * z[i - k]
            y[i - k] += a * x[i] + c * z[i]


@njit(cache=True)
def _head_shape(e, N, cw_code, cw_seg, cw_row, irow, ival, iB, vB):
    """Split the 4 contact-wire dofs of element ``e`` (weights N) into internal ones
    (rows ``irow``, weights ``ival`` of substructure ``seg``) and interface ones
    (``iB``, ``vB``). Returns (seg, n_internal, n_interface)."""
    seg, ni, nb = -1, 0, 0
    for a in range(4):
        node, r = e + a // 2, a % 2
        code = cw_code[node, r]
        if code == 1:
            seg = cw_seg[node, r]
            irow[ni] = cw_row[node, r]
            ival[ni] = N[a]
            ni += 1
        elif code == 2:
            iB[nb] = cw_row[node, r]
            vB[nb] = N[a]
            nb += 1
    return seg, ni, nb


@njit(cache=True)
def _unit_load(seg, ni, nb, irow, ival, iB, vB, seg_type, seg_offset, seg_bnd, type_phi, type_psi, type_meb,
               Dinv, cM, b_eta, idx, pval, zval):
    """Reduced load vector of a unit upward force at a head: the modal part ``b_eta`` (on
    substructure ``seg``), the interface part ``pval`` at interface dofs ``idx``, and there
    also ``zval``, the right-hand side of the interface Schur system (the interface part
    less c_M M_Beta D^-1 b_eta). Returns the number of interface entries."""
    n = 0
    for a in range(nb):
        idx[n] = iB[a]
        pval[n] = vB[a]
        zval[n] = vB[a]
        n += 1
    if seg >= 0:
        t = seg_type[seg]
        off = seg_offset[seg]
        for m in range(seg_offset[seg + 1] - off):
            s = 0.0
            for a in range(ni):
                s += ival[a] * type_phi[t, irow[a], m]
            b_eta[m] = s
        for sl in range(seg_bnd.shape[1]):
            ib = seg_bnd[seg, sl]
            if ib < 0:
                continue
            p = 0.0
            for a in range(ni):
                p += ival[a] * type_psi[t, irow[a], sl]
            q = 0.0
            for m in range(seg_offset[seg + 1] - off):
                q += type_meb[t, m, sl] * b_eta[m] * Dinv[off + m]
            idx[n] = ib
            pval[n] = p
            zval[n] = p - cM * q
            n += 1
    return n


@njit(cache=True)
def _interface_history(xB, vB, aB, a0, a1, a2, alpha, ytB, y2B):
    """y2 = a1 x + v and y1 + alpha y2 = a0 x + a2 v + a + alpha y2 on the interface."""
    for i in range(xB.size):
        y2B[i] = a1 * xB[i] + vB[i]
        ytB[i] = a0 * xB[i] + a2 * vB[i] + aB[i] + alpha * y2B[i]


@njit(cache=True)
def _modal_pass(update, seg_type, seg_offset, bnd, type_meb, type_mbe, lam, Dinv, eta, etad, etadd, h_eta, xBp, ytB,
                zf, cM, a0, a1, a2, alpha, beta, dt, loc_in, loc_x, loc_out):
    """One pass over the modal coordinates (see :func:`_modal_pass_any`); ``type_mbe`` is
    ``type_meb`` with its last two axes swapped (slot, mode), so that the loop over a
    substructure's modes reads every array with unit stride."""
    if bnd.shape[1] != 4:  # the single-wire substructures between attachments have 4; this is their unrolled loop
        _modal_pass_any(update, seg_type, seg_offset, bnd, type_meb, lam, Dinv, eta, etad, etadd, h_eta, xBp, ytB, zf,
                        cM, a0, a1, a2, alpha, beta, dt, loc_in, loc_x, loc_out)
        return
    for i in range(zf.size):
        zf[i] = 0.0
    for g in range(seg_type.size):
        off, end = seg_offset[g], seg_offset[g + 1]
        b = bnd[g]
        o = _modal_pass_4(update, type_mbe[seg_type[g]], lam[off:end], Dinv[off:end], eta[off:end], etad[off:end],
                          etadd[off:end], h_eta[off:end], cM * xBp[b[0]], cM * xBp[b[1]], cM * xBp[b[2]],
                          cM * xBp[b[3]], ytB[b[0]], ytB[b[1]], ytB[b[2]], ytB[b[3]], cM, a0, a1, a2, alpha, beta, dt)
        for sl in range(4):
            zf[b[sl]] += o[sl]


@njit(cache=True, fastmath={"reassoc"})
def _modal_pass_4(update, mbe, lam, Dinv, eta, etad, etadd, h_eta, x0, x1, x2, x3, y0, y1, y2_, y3,
                  cM, a0, a1, a2, alpha, beta, dt):
    """:func:`_modal_pass` on one substructure of 4 boundary slots (its modes' slices;
    ``x`` the slots' c_M u_B, ``y`` their history yt_B); returns its 4 entries of zf.
    Reassociated (fastmath reassoc only: no assumption on NaN or inf): the sums over the modes
    are vectorised."""
    hdt = 0.5 * dt
    o0 = o1 = o2 = o3 = 0.0
    for m in range(eta.size):
        c0, c1, c2, c3 = mbe[0, m], mbe[1, m], mbe[2, m], mbe[3, m]
        e, ed, edd = eta[m], etad[m], etadd[m]
        di = Dinv[m]
        if update:
            en = (h_eta[m] - c0 * x0 - c1 * x1 - c2 * x2 - c3 * x3) * di
            an = a0 * (en - e) - a2 * ed - edd
            ed += hdt * (edd + an)
            e, edd = en, an
            eta[m], etad[m], etadd[m] = e, ed, edd
        y2 = a1 * e + ed
        yt = a0 * e + a2 * ed + edd + alpha * y2
        he = yt + beta * lam[m] * y2 + c0 * y0 + c1 * y1 + c2 * y2_ + c3 * y3
        h_eta[m] = he
        w = yt - cM * di * he
        o0 += c0 * w
        o1 += c1 * w
        o2 += c2 * w
        o3 += c3 * w
    return o0, o1, o2, o3


@njit(cache=True)
def _modal_pass_any(update, seg_type, seg_offset, bnd, type_meb, lam, Dinv, eta, etad, etadd, h_eta, xBp, ytB, zf,
                    cM, a0, a1, a2, alpha, beta, dt, loc_in, loc_x, loc_out):
    """:func:`_modal_pass` for any number of boundary slots. One pass over the modal
    coordinates. With ``update``: the new eta from the loaded
    history h_eta and the new interface state xBp, eta = D^-1 (h_eta - c_M M_etaB u_B), and
    the Newmark update of its rate and acceleration. Then the next step's history
    h_eta = M_etaB yt_B + yt + beta Lambda y2 and its part of the interface Schur
    right-hand side, zf = -c_M M_Beta D^-1 h_eta + M_Beta yt (zeroed here first)."""
    nbs = bnd.shape[1]
    for i in range(zf.size):
        zf[i] = 0.0
    for g in range(seg_type.size):
        tg = seg_type[g]
        off = seg_offset[g]
        for sl in range(nbs):
            loc_x[sl] = cM * xBp[bnd[g, sl]]
            loc_in[sl] = ytB[bnd[g, sl]]
            loc_out[sl] = 0.0
        for m in range(seg_offset[g + 1] - off):
            i = off + m
            if update:
                xe = h_eta[i]
                for sl in range(nbs):
                    xe -= type_meb[tg, m, sl] * loc_x[sl]
                en = xe * Dinv[i]
                an = a0 * (en - eta[i]) - a2 * etad[i] - etadd[i]
                etad[i] += 0.5 * dt * (etadd[i] + an)
                eta[i], etadd[i] = en, an
            y2 = a1 * eta[i] + etad[i]
            yt = a0 * eta[i] + a2 * etad[i] + etadd[i] + alpha * y2
            he = yt + beta * lam[i] * y2
            for sl in range(nbs):
                he += type_meb[tg, m, sl] * loc_in[sl]
            h_eta[i] = he
            w = yt - cM * Dinv[i] * he
            for sl in range(nbs):
                loc_out[sl] += type_meb[tg, m, sl] * w
        for sl in range(nbs):
            zf[bnd[g, sl]] += loc_out[sl]


@njit(cache=True)
def _head_load(j, e, N, cw_code, cw_seg, cw_row, seg_type, seg_offset, seg_bnd, type_phi, type_psi, type_meb,
               Dinv, cM, hseg, hni, hnp, irow, ival, pidx, pval, zval, b_eta, dir_idx, dir_val):
    """Head ``j`` on element ``e`` (weights N): its substructure and reduced unit load."""
    seg, ni, nb = _head_shape(e, N, cw_code, cw_seg, cw_row, irow[j], ival[j], dir_idx, dir_val)
    hseg[j], hni[j] = seg, ni
    hnp[j] = _unit_load(seg, ni, nb, irow[j], ival[j], dir_idx, dir_val, seg_type, seg_offset, seg_bnd, type_phi,
                        type_psi, type_meb, Dinv, cM, b_eta[j], pidx[j], pval[j], zval[j])


@njit(cache=True)
def _head_response(j, e, N, cw_code, cw_seg, cw_row, seg_type, seg_offset, seg_bnd, type_phi, type_psi, type_meb,
                   Dinv, cM, Sig, hseg, hni, hnp, irow, ival, pidx, pval, zval, b_eta, Uj, dir_idx, dir_val, zvec):
    """:func:`_head_load`, and the interface response Uj[j] = Sigma^-1 z_j of a unit upward
    force at the head."""
    _head_load(j, e, N, cw_code, cw_seg, cw_row, seg_type, seg_offset, seg_bnd, type_phi, type_psi, type_meb,
               Dinv, cM, hseg, hni, hnp, irow, ival, pidx, pval, zval, b_eta, dir_idx, dir_val)
    for i in range(zvec.size):
        zvec[i] = 0.0
    for a in range(hnp[j]):
        zvec[pidx[j, a]] += zval[j, a]
    copy(_band_solve(Sig, zvec), Uj[j])


@njit(cache=True)
def _slot_of(col_idx, i):
    for b in range(col_idx.size):
        if col_idx[b] == i:
            return b
    return -1


@njit(cache=True)
def _head_interface_response(j, Sig, hnp, pidx, zval, col_idx, cols, zvec, Uj):
    """Uj[j] = Sigma^-1 z_j as the sum of the columns Sigma^-1 e_i of the few interface dofs
    i that z_j loads (those of the head's substructure and element): the columns are kept
    per head (``col_idx[j]`` their dofs, -1 none) and solved only for a dof the head has
    newly reached, so that a step costs a few vector sums instead of a banded solve."""
    n = hnp[j]
    for a in range(n):
        i = pidx[j, a]
        if _slot_of(col_idx[j], i) >= 0:
            continue
        for b in range(col_idx.shape[1]):  # a slot whose dof the head no longer loads
            held = col_idx[j, b]
            if held < 0 or _slot_of(pidx[j, :n], held) < 0:
                unit_vector(zvec, i)
                copy(_band_solve(Sig, zvec), cols[j, b])
                col_idx[j, b] = i
                break
    for i in range(Uj.shape[1]):
        Uj[j, i] = 0.0
    for a in range(n):
        c = cols[j, _slot_of(col_idx[j], pidx[j, a])]
        z = zval[j, a]
        for i in range(Uj.shape[1]):
            Uj[j, i] += z * c[i]


@njit(cache=True)
def _coupling(j, k, hseg, hni, hnp, irow, ival, pidx, zval, b_eta, Uj, seg_type, seg_offset, type_res, Dinv):
    """Contact-wire displacement at head j per unit force at head k in the step [m/N]:
    b_j^T S^-1 b_k (interface Schur part and, in one substructure, the modal part) plus
    the residual flexibility of the truncated modes when both lie in one substructure."""
    g = 0.0
    for a in range(hnp[k]):
        g += zval[k, a] * Uj[j, pidx[k, a]]
    if hseg[j] >= 0 and hseg[j] == hseg[k]:
        sg = hseg[j]
        tg = seg_type[sg]
        off = seg_offset[sg]
        for m in range(seg_offset[sg + 1] - off):
            g += b_eta[j, m] * b_eta[k, m] * Dinv[off + m]
        for a in range(hni[j]):
            for c in range(hni[k]):
                g += ival[j, a] * type_res[tg, irow[j, a], irow[k, c]] * ival[k, c]
    return g


@njit(cache=True)
def _flexibility(Sig, positions, x_nodes, cw_code, cw_seg, cw_row, seg_type, seg_offset, seg_bnd, type_phi, type_psi,
                 type_meb, type_res, Dinv, cM, dm, dc, G, Gd, Ud):
    """What the step solves with: G (P, P) head-head and Gd (P, nd) dropper elongation per
    unit head force [m/N], Ud (nd, nd) dropper elongation per unit slack-dropper force."""
    P = positions.size
    nB = Sig.shape[0]
    nbs = seg_bnd.shape[1]
    kmax = type_phi.shape[2]
    hseg, hni, hnp = np.zeros(P, np.int64), np.zeros(P, np.int64), np.zeros(P, np.int64)
    irow, ival = np.zeros((P, 4), np.int64), np.zeros((P, 4))
    pidx, pval, zval = np.zeros((P, nbs + 4), np.int64), np.zeros((P, nbs + 4)), np.zeros((P, nbs + 4))
    b_eta, Uj = np.zeros((P, kmax)), np.zeros((P, nB))
    dir_idx, dir_val, zvec = np.zeros(4, np.int64), np.zeros(4), np.zeros(nB)
    n_nodes = x_nodes.size
    for j in range(P):
        e = min(max(np.searchsorted(x_nodes, positions[j], side="right") - 1, 0), n_nodes - 2)
        l = x_nodes[e + 1] - x_nodes[e]
        N = hermite((positions[j] - x_nodes[e]) / l, l)
        _head_response(j, e, N, cw_code, cw_seg, cw_row, seg_type, seg_offset, seg_bnd, type_phi, type_psi, type_meb,
                       Dinv, cM, Sig, hseg, hni, hnp, irow, ival, pidx, pval, zval, b_eta, Uj, dir_idx, dir_val, zvec)
    for j in range(P):
        for k in range(P):
            G[j, k] = _coupling(j, k, hseg, hni, hnp, irow, ival, pidx, zval, b_eta, Uj, seg_type, seg_offset,
                                type_res, Dinv)
        for s in range(dm.size):
            Gd[j, s] = Uj[j, dm[s]] - Uj[j, dc[s]]
    for s in range(dm.size):
        unit_vector(zvec, dm[s])
        zvec[dc[s]] -= 1.0
        w = _band_solve(Sig, zvec)
        for t in range(dm.size):
            Ud[t, s] = w[dm[t]] - w[dc[t]]


@njit(cache=True)
def _padded_slots(seg_bnd, nB):
    """The substructures' interface slots, an absent one (-1) pointing at the padding index nB."""
    out = np.empty_like(seg_bnd)
    for g in range(seg_bnd.shape[0]):
        for sl in range(seg_bnd.shape[1]):
            out[g, sl] = seg_bnd[g, sl] if seg_bnd[g, sl] >= 0 else nB
    return out


@njit(cache=True)
def _slot_major(type_meb):
    """type_meb (types, modes, slots) as (types, slots, modes) (loops, not np.transpose: a
    fraction of the compile time)."""
    T, K, B = type_meb.shape
    out = np.empty((T, B, K))
    for t in range(T):
        for k in range(K):
            for b in range(B):
                out[t, b, k] = type_meb[t, k, b]
    return out


@njit(cache=True)
def _kernel(Sig, KBB, MBB, seg_type, seg_offset, seg_bnd, type_phi, type_psi, type_meb, type_res, lam,
            cw_code, cw_seg, cw_row, us_cw, x_nodes, dm, dc, monitor, st_code, st_seg, st_row, every,
            T0, kd, tension_only, window_d, alpha, beta, pos, V, dt, n_steps, F0, z0, compliance, Mp, Cp, Binv,
            wire_offset, xB_init, eta_init, q_init, slack_init, f_init, slack_cap, contact_cap, force_tol,
            f_out, q1_out, qlow_out, last, w_out, uplift_out, events_out, nslack_out, st_out, unresolved_out,
            inconsistent_out):
    nB = xB_init.size
    nm = eta_init.size
    nbs = seg_bnd.shape[1]
    P = pos.size
    nd = T0.size
    nq = Mp.shape[1]
    kmax = type_phi.shape[2]
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt
    cK, cM = 1.0 + a1 * beta, a0 + a1 * alpha
    Dinv = 1.0 / (cK * lam + cM)
    kdp = kd * cK  # spring + dashpot of a dropper at the new time, per unit elongation there
    xB, vB, aB = xB_init.copy(), np.zeros(nB), np.zeros(nB)
    eta, etad, etadd = eta_init.copy(), np.zeros(nm), np.zeros(nm)
    q, qd, qdd = q_init.copy(), np.zeros((P, nq)), np.zeros((P, nq))
    ytB, y2B, hB = np.zeros(nB + 1), np.zeros(nB), np.zeros(nB)
    zf, xBp = np.zeros(nB + 1), np.zeros(nB + 1)  # padded: index nB collects the absent boundary slots
    bnd = _padded_slots(seg_bnd, nB)
    type_mbe = _slot_major(type_meb)
    loc_in, loc_x, loc_out = np.zeros(nbs), np.zeros(nbs), np.zeros(nbs)
    h_eta = np.zeros(nm)
    n_nodes = x_nodes.size
    el = np.zeros(P, np.int64)
    for j in range(P):
        el[j] = min(max(np.searchsorted(x_nodes, pos[j], side="right") - 1, 0), n_nodes - 2)
    # per-head shapes of the step
    hseg = np.zeros(P, np.int64)
    hni = np.zeros(P, np.int64)
    hnp = np.zeros(P, np.int64)
    irow = np.zeros((P, 4), np.int64)
    ival = np.zeros((P, 4))
    dir_idx = np.zeros(4, np.int64)
    dir_val = np.zeros(4)
    pidx = np.zeros((P, nbs + 4), np.int64)
    pval = np.zeros((P, nbs + 4))
    zval = np.zeros((P, nbs + 4))
    b_eta = np.zeros((P, kmax))
    Uj = np.zeros((P, nB))
    col_idx = np.full((P, nbs + 4), -1, np.int64)  # the interface columns of Sigma^-1 each head holds
    cols = np.zeros((P, nbs + 4, nB))
    zvec = np.zeros(nB)
    Wd = np.zeros((nd, nB))  # Sigma^-1 e_s of each dropper, computed when first needed
    wd_done = np.zeros(nd, np.bool_)
    Gcc = np.zeros((P, P))
    Gcd = np.zeros((P, nd))
    y0 = np.zeros(P)
    ws = np.zeros(P)
    dp = np.zeros(P)
    hp = np.zeros(P)
    qfree = np.zeros((P, nq))
    d0 = np.zeros(nd)
    g0 = np.zeros(nd)
    f = f_init.copy()
    for i in range(nB):
        xBp[i] = xB[i]
    _interface_history(xB, vB, aB, a0, a1, a2, alpha, ytB, y2B)
    _modal_pass(False, seg_type, seg_offset, bnd, type_meb, type_mbe, lam, Dinv, eta, etad, etadd, h_eta, xBp, ytB, zf,
                cM, a0, a1, a2, alpha, beta, dt, loc_in, loc_x, loc_out)
    active = np.ones(P, np.bool_)
    slack = slack_init.copy()
    new_slack = slack_init.copy()
    prev_slack = slack.copy()
    for j in range(P):
        f_out[0, j] = f_init[j]
        q1_out[0, j] = q[j, 0]
        qlow_out[0, j] = q[j, last[j]]
    sol = np.zeros(P)
    S = np.zeros(0, np.int64)
    ns = 0
    tension = T0.copy()
    for step in range(1, n_steps + 1):
        t = step * dt
        # history of the step, h = M_r (y1 + alpha y2) + beta K_r y2: its modal part and
        # -c_M M_Beta D^-1 h_eta came with the last step's update (zf); the interface part
        _band_matvec2(MBB, ytB[:nB], KBB, y2B, beta, hB)
        for i in range(nB):
            zf[i] += hB[i]
        xBf = _band_solve(Sig, zf[:nB])
        # heads: unit-load responses and the free response at them
        for j in range(P):
            xp = pos[j] + V * t
            e = el[j]
            while e < n_nodes - 2 and x_nodes[e + 1] <= xp:
                e += 1
            el[j] = e
            l = x_nodes[e + 1] - x_nodes[e]
            N = hermite((xp - x_nodes[e]) / l, l)
            ws[j] = (N[0] * us_cw[2 * e] + N[1] * us_cw[2 * e + 1] + N[2] * us_cw[2 * e + 2] + N[3] * us_cw[2 * e + 3]
                     + wire_offset[step, j])
            _head_load(j, e, N, cw_code, cw_seg, cw_row, seg_type, seg_offset, seg_bnd, type_phi, type_psi,
                       type_meb, Dinv, cM, hseg, hni, hnp, irow, ival, pidx, pval, zval, b_eta, dir_idx, dir_val)
            _head_interface_response(j, Sig, hnp, pidx, zval, col_idx, cols, zvec, Uj)
            seg = hseg[j]
            y = 0.0
            for a in range(hnp[j]):
                y += pval[j, a] * xBf[pidx[j, a]]
            if seg >= 0:
                tg = seg_type[seg]
                off = seg_offset[seg]
                for m in range(seg_offset[seg + 1] - off):
                    xe = h_eta[off + m]
                    for sl in range(nbs):
                        ib = seg_bnd[seg, sl]
                        if ib >= 0:
                            xe -= cM * type_meb[tg, m, sl] * xBf[ib]
                    y += b_eta[j, m] * xe * Dinv[off + m]
            y0[j] = y
        for j in range(P):
            for k in range(P):
                Gcc[j, k] = _coupling(j, k, hseg, hni, hnp, irow, ival, pidx, zval, b_eta, Uj, seg_type, seg_offset,
                                      type_res, Dinv)
            for s in range(nd):
                Gcd[j, s] = Uj[j, dm[s]] - Uj[j, dc[s]]
        for s in range(nd):
            d0[s] = xBf[dm[s]] - xBf[dc[s]]
            g0[s] = T0[s] - beta * kd[s] * (a1 * (xB[dm[s]] - xB[dc[s]]) + vB[dm[s]] - vB[dc[s]])
        for j in range(P):  # pantograph free response and compliance
            pantograph_free(Mp[j], Cp[j], Binv[j], F0[j], q[j], qd[j], qdd[j], a0, a1, a2, qfree[j])
            hp[j] = Binv[j, 0, 0]
            dp[j] = z0[j] + qfree[j, 0] - ws[j]
        # slack set and contact set inside the step
        resolved = False
        for it in range(slack_cap):
            S = np.flatnonzero(slack)
            ns = S.size
            for tt in range(ns):
                s = S[tt]
                if not wd_done[s]:
                    for i in range(nB):
                        zvec[i] = 0.0
                    zvec[dm[s]] += 1.0
                    zvec[dc[s]] -= 1.0
                    copy(_band_solve(Sig, zvec), Wd[s])
                    wd_done[s] = True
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
                for tt in range(ns):
                    s = S[tt]
                    rr = P + tt
                    A[rr, rr] += 1.0
                    for k in range(P):
                        A[rr, k] -= kdp[s] * Gcd[k, s]
                    for uu in range(ns):
                        su = S[uu]
                        A[rr, P + uu] -= kdp[s] * (Wd[su, dm[s]] - Wd[su, dc[s]])
                    rhs[rr] = g0[s] + kdp[s] * d0[s]
                sol = solve_small(A, rhs)
                changed = False
                for j in range(P):
                    if active[j] and sol[j] < 0:
                        active[j] = False
                        changed = True
                    elif not active[j]:
                        y = y0[j]
                        for k in range(P):
                            y += Gcc[j, k] * sol[k]
                        for tt in range(ns):
                            y += Gcd[j, S[tt]] * sol[P + tt]
                        if dp[j] - y > PENETRATION_TOL:
                            active[j] = True
                            changed = True
                if not changed:
                    settled = True
                    break
            for s in range(nd):  # what each dropper would carry at the new time: T0, spring and dashpot
                dl = d0[s]
                for k in range(P):
                    dl += Gcd[k, s] * sol[k]
                for tt in range(ns):
                    su = S[tt]
                    dl += (Wd[su, dm[s]] - Wd[su, dc[s]]) * sol[P + tt]
                tension[s] = g0[s] + kdp[s] * dl
            if next_slack_set(tension_only, tension, slack, new_slack):
                resolved = settled
                break
            if it < slack_cap - 1:
                copy(new_slack, slack)
        # unresolved: the last solution is kept, with the slack set it was solved with
        unresolved_out[step] = not resolved
        for j in range(P):
            f[j] = sol[j] if active[j] else 0.0
        # the new state
        for i in range(nB):
            xn = xBf[i]
            for j in range(P):
                xn += f[j] * Uj[j, i]
            for tt in range(ns):
                xn += sol[P + tt] * Wd[S[tt], i]
            an = a0 * (xn - xB[i]) - a2 * vB[i] - aB[i]
            vB[i] += 0.5 * dt * (aB[i] + an)
            xB[i], aB[i] = xn, an
            xBp[i] = xn
        for j in range(P):
            sg = hseg[j]
            if sg >= 0:
                off = seg_offset[sg]
                for m in range(seg_offset[sg + 1] - off):
                    h_eta[off + m] += f[j] * b_eta[j, m]
        _interface_history(xB, vB, aB, a0, a1, a2, alpha, ytB, y2B)
        _modal_pass(True, seg_type, seg_offset, bnd, type_meb, type_mbe, lam, Dinv, eta, etad, etadd, h_eta, xBp, ytB, zf,
                    cM, a0, a1, a2, alpha, beta, dt, loc_in, loc_x, loc_out)
        for j in range(P):
            pantograph_update(qfree[j], Binv[j], f[j], a0, a2, dt, q[j], qd[j], qdd[j])
        # records and the consistency of the accepted step
        consistent = True
        for j in range(P):
            y = y0[j]
            for k in range(P):
                y += Gcc[j, k] * f[k]
            for tt in range(ns):
                y += Gcd[j, S[tt]] * sol[P + tt]
            if f[j] < -force_tol or (f[j] <= 0.0 and dp[j] - y > force_tol * (Gcc[j, j] + hp[j] + compliance)):
                consistent = False
            f_out[step, j] = f[j]
            q1_out[step, j] = q[j, 0]
            qlow_out[step, j] = q[j, last[j]]
            w_out[step, j] = ws[j] - wire_offset[step, j] + y  # the wire's displacement; its profile is added to the series
        if tension_only:
            for s in range(nd):
                if (slack[s] and tension[s] > force_tol) or (not slack[s] and tension[s] < -force_tol):
                    consistent = False
        inconsistent_out[step] = not consistent
        uplift_out[step] = xB[monitor] if monitor >= 0 else 0.0
        nslack_out[step] = ns
        events_out[step] = 0
        for s in range(nd):
            if slack[s] and window_d[s] and not prev_slack[s]:
                events_out[step] += 1
        prev_slack = slack.copy()
        if step % every == 0:
            _space_time(st_out[step // every], st_code, st_seg, st_row, xB, eta, seg_type, seg_offset, seg_bnd,
                        type_phi, type_psi, type_res, hseg, hni, irow, ival, f)
    return 0


@njit(cache=True)
def _space_time(row_out, st_code, st_seg, st_row, xB, eta, seg_type, seg_offset, seg_bnd, type_phi, type_psi,
                type_res, hseg, hni, irow, ival, f):
    """Contact-wire displacement at the space-time nodes: interface value, or constraint
    and fixed-interface modes plus the residual flexibility under the heads' forces."""
    nbs = seg_bnd.shape[1]
    for i in range(st_code.size):
        if st_code[i] == 2:
            row_out[i] = xB[st_row[i]]
        elif st_code[i] == 1:
            g = st_seg[i]
            t = seg_type[g]
            r = st_row[i]
            off = seg_offset[g]
            w = 0.0
            for sl in range(nbs):
                ib = seg_bnd[g, sl]
                if ib >= 0:
                    w += type_psi[t, r, sl] * xB[ib]
            for m in range(seg_offset[g + 1] - off):
                w += type_phi[t, r, m] * eta[off + m]
            for j in range(hseg.size):
                if hseg[j] == g:
                    for a in range(hni[j]):
                        w += type_res[t, r, irow[j, a]] * ival[j, a] * f[j]
            row_out[i] = w
        else:
            row_out[i] = 0.0


def schur_factor(basis, lam, dt: float, alpha: float, beta: float) -> np.ndarray:
    """Banded Cholesky factor of the interface Schur complement
    Sigma = c_K K_BB + c_M M_BB - c_M^2 sum_g M_Beta D^-1 M_etaB of the Newmark step dt [s],
    in the kernel's columns (:func:`band_columns`)."""
    a0, a1 = 4.0 / dt**2, 2.0 / dt
    cK, cM = 1.0 + a1 * beta, a0 + a1 * alpha
    sig = cK * basis.K_BB + cM * basis.M_BB
    u = sig.shape[0] - 1
    for g, t in enumerate(basis.seg_type):
        off, k = basis.seg_offset[g], basis.type_k[t]
        meb = basis.type_meb[t, :k]
        C = meb.T @ (meb / (cK * lam[off:off + k] + cM)[:, None])
        b = basis.seg_bnd[g]
        for a in range(b.size):
            for c in range(a, b.size):
                if b[a] >= 0 and b[c] >= 0:
                    i, j = min(b[a], b[c]), max(b[a], b[c])
                    sig[u + i - j, j] -= cM**2 * C[a, c]
    return band_columns(cholesky_banded(sig, lower=False), factor=True)


def contact_wire_codes(fecat, basis, nodes):
    """Where the contact-wire dofs (w, theta) of ``nodes`` live: code 0 fixed, 1 inside
    substructure ``seg`` at local ``row``, 2 on the interface at index ``row``; (len, 2) each."""
    g = fecat.index[np.stack([dof(nodes, CONTACT), dof(nodes, CONTACT, True)], -1)]
    free = g >= 0
    gi = np.maximum(g, 0)
    seg = np.where(free, basis.dof_seg[gi], -1)
    el = np.concatenate([seg[:-1], seg[1:]], axis=1) if nodes.size > 1 and np.all(np.diff(nodes) == 1) else seg[:0]
    if el.size and np.any((el >= 0) & (el != el.max(axis=1, keepdims=True))):
        raise ParameterError("fe.method", "cms", "a contact-wire element has internal dofs in two substructures; "
                                                 "use fe.method=direct")
    code = np.where(~free, 0, np.where(seg >= 0, 1, 2))
    return code.astype(np.int64), seg.astype(np.int64), np.where(free, basis.dof_row[gi], 0).astype(np.int64)


def interface_index(basis, free_index) -> np.ndarray:
    """Interface index of free dofs that must lie on the interface (droppers, supports)."""
    free_index = np.asarray(free_index)
    if np.any(basis.dof_seg[free_index] >= 0):
        raise ParameterError("fe.method", "cms", "a dropper or support dof lies inside a substructure, not on its "
                                                 "interface; use fe.method=direct")
    return basis.dof_row[free_index].astype(np.int64)


def initial_modal_coordinates(fecat, basis, lam, positions, forces) -> np.ndarray:
    """eta of the static state under the head forces (the only loads inside substructures):
    Lambda^-1 Phi^T f_internal; with the residual flexibility it completes u_i exactly."""
    eta = np.zeros(basis.n_modes)
    idx, N = fecat.contact_shape(np.asarray(positions, float))
    for j in range(idx.shape[0]):
        for a in range(4):
            i = idx[j, a]
            if i < 0 or basis.dof_seg[i] < 0:
                continue
            g = basis.dof_seg[i]
            t, off = basis.seg_type[g], basis.seg_offset[g]
            k = basis.type_k[t]
            eta[off:off + k] += forces[j] * N[j, a] * basis.type_phi[t, basis.dof_row[i], :k] / lam[off:off + k]
    return eta


def run_cms(fecat, setup, settings, out, cache=None):
    """Integrate in the Craig-Bampton coordinates (fixed-interface modes up to the basis'
    factor times ``settings.modal_cutoff_hz``); fills ``out``."""
    offset = getattr(setup, "wire_offset", None)
    offset = np.zeros((setup.n_steps + 1, setup.P)) if offset is None else np.asarray(offset, float)
    if offset.shape != (setup.n_steps + 1, setup.P):
        raise ValueError(f"internal error: setup.wire_offset has the shape {list(offset.shape)}, not "
                         f"{[setup.n_steps + 1, setup.P]} (steps + 1, pantographs) that Setup builds")
    basis = cms_basis(fecat, settings.modal_cutoff_hz, cache)
    p = fecat.params
    dt = settings.dt
    lam = basis.lam_per_mode()
    Sig = schur_factor(basis, lam, dt, p.damping.alpha, p.damping.beta)
    nodes = np.arange(fecat.x.size)
    cw_code, cw_seg, cw_row = contact_wire_codes(fecat, basis, nodes)
    st_code, st_seg, st_row = (c[:, 0].copy() for c in contact_wire_codes(fecat, basis, out.st_nodes))
    dd = fecat.dropper_dofs
    dm, dc = interface_index(basis, dd[:, 0]), interface_index(basis, dd[:, 1])
    monitor = int(interface_index(basis, [out.monitor])[0]) if out.monitor >= 0 else -1
    us_cw = fecat.u_static[np.stack([dof(nodes, CONTACT), dof(nodes, CONTACT, True)], -1).ravel()]
    start = static_start(fecat, setup)
    xB0 = start.u[basis.interface]
    eta0 = initial_modal_coordinates(fecat, basis, lam, setup.pos, start.f)
    nd = fecat.dropper_tension.size
    slack_cap = getattr(settings, "max_slack_iterations", None) or 3 * nd + 3
    contact_cap = getattr(settings, "max_contact_iterations", None) or 2 * setup.P + 4
    _kernel(Sig, band_columns(basis.K_BB), band_columns(basis.M_BB), basis.seg_type, basis.seg_offset, basis.seg_bnd,
            basis.type_phi,
            basis.type_psi, basis.type_meb, basis.type_res, lam, cw_code, cw_seg, cw_row, us_cw, fecat.x, dm, dc,
            monitor, st_code, st_seg, st_row, out.every, fecat.dropper_tension, fecat.dropper_stiffness,
            bool(setup.tension_only), out.window_droppers, float(p.damping.alpha), float(p.damping.beta), setup.pos,
            setup.V, dt, setup.n_steps, setup.F0, setup.z0, setup.compliance, setup.Mp, setup.Cp, setup.Binv, offset,
            xB0, eta0, start.q, start.slack, start.f, int(slack_cap), int(contact_cap), FORCE_TOL, out.f, out.q1,
            out.qlow, setup.last, out.w, out.uplift, out.slack_events, out.n_slack, out.space_time, out.unresolved,
            out.inconsistent)
    out.w[0] = setup.ws0 + start.w
    out.uplift[0] = start.u[out.monitor] if out.monitor >= 0 else 0.0
    out.n_slack[0] = np.count_nonzero(start.slack)
    out.contact[:] = out.f > 0
    out.space_time[0] = np.where(out.st_index >= 0, start.u[np.maximum(out.st_index, 0)], 0.0)
    out.modes = basis.n_reduced
    return out


def step_flexibility(fecat, basis, positions, dt: float):
    """The flexibilities the CMS step solves with, at heads on ``positions`` [m] and time
    step ``dt`` [s] (Rayleigh damping of ``fecat``): (G (P, P) contact-wire displacement at
    each head per unit upward force at each head [m/N], Gd (P, n_droppers) dropper
    elongation per unit head force, Ud (n_droppers, n_droppers) dropper elongation per
    unit pair of dropper forces). A very long dt gives the static flexibility."""
    p = fecat.params
    lam = basis.lam_per_mode()
    a0, a1 = 4.0 / dt**2, 2.0 / dt
    cK, cM = 1.0 + a1 * p.damping.beta, a0 + a1 * p.damping.alpha
    Sig = schur_factor(basis, lam, dt, p.damping.alpha, p.damping.beta)
    cw_code, cw_seg, cw_row = contact_wire_codes(fecat, basis, np.arange(fecat.x.size))
    dd = fecat.dropper_dofs
    dm, dc = interface_index(basis, dd[:, 0]), interface_index(basis, dd[:, 1])
    positions = np.atleast_1d(np.asarray(positions, float))
    P, nd = positions.size, dm.size
    G, Gd, Ud = np.zeros((P, P)), np.zeros((P, nd)), np.zeros((nd, nd))
    _flexibility(Sig, positions, fecat.x, cw_code, cw_seg, cw_row, basis.seg_type, basis.seg_offset, basis.seg_bnd,
                 basis.type_phi, basis.type_psi, basis.type_meb, basis.type_res, 1.0 / (cK * lam + cM), cM, dm, dc,
                 G, Gd, Ud)
    return G, Gd, Ud
