"""Contact of several pantograph heads with the contact wire, solved implicitly in a step.

With the step's linear response, the penetration of head j (head above the wire > 0) is
p_j(f) = d_j - sum_k A_jk f_k, A = G + diag(h): G_jk = contact-wire displacement at head j
per unit force at head k, h_j = head displacement per unit contact force (downward).
Penalty: f_j = k_c p_j where p_j > 0, else 0. Lagrange (Kuhn-Tucker): f_j >= 0,
p_j <= 0, f_j p_j = 0 (c = 1/k_c = 0). Active-set iteration from the previous set.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .step import solve_small

#: a contact force below -FORCE_TOL [N] in contact, or a free head's penetration beyond what
#: a force of FORCE_TOL would close, makes a step inconsistent: 1 mN is 1e-5 of the static
#: uplift, below anything the statistics resolve, and far above the rounding of the solves
FORCE_TOL = 1e-3

#: why a rigid head (Kuhn-Tucker contact, compliance 0) gives no raw statistics, in any method
RIGID_HEAD_RAW_WITHHELD = ("contact=lagrange (a rigid head): the raw peaks, sigma and contact loss do not converge with "
                           "the time step and jump with a 3e-9 change of the speed, in every fe.method; read the 0-20 Hz "
                           "statistics (or use contact=penalty)")


def raw_withheld(compliance: float) -> str:
    """Why a run with contact ``compliance`` [m/N] withholds its raw statistics ("" when it gives them)."""
    return RIGID_HEAD_RAW_WITHHELD if compliance == 0 else ""


def default_contact_iterations(n_heads: int) -> int:
    """Active-set iterations allowed per solve: each head can leave and rejoin once."""
    return 2 * n_heads + 4


@njit(cache=True)
def solve_contact(A, d, compliance, active, max_iterations):
    """(contact forces [N], settled) with the active set updated in place; ``compliance`` =
    1/k_c [m/N] (0 for Lagrange). ``settled`` is False when the active set still changed in
    the last of ``max_iterations`` iterations: the forces are then those of the set before
    that change."""
    n = d.size
    f = np.zeros(n)
    for _ in range(max_iterations):
        idx = np.flatnonzero(active)
        m = idx.size
        for j in range(n):
            f[j] = 0.0
        if m:
            S, r = np.empty((m, m)), np.empty(m)
            for a in range(m):
                for b in range(m):
                    S[a, b] = A[idx[a], idx[b]]
                S[a, a] += compliance
                r[a] = d[idx[a]]
            x = solve_small(S, r)
            for a in range(m):
                f[idx[a]] = x[a]
        changed = False
        for j in range(n):
            p = d[j]
            for k in range(n):
                p -= A[j, k] * f[k]
            if active[j] and f[j] < 0:
                active[j] = False
                changed = True
            elif not active[j] and p > 1e-14:
                active[j] = True
                changed = True
        if not changed:
            return f, True
    return f, False


def contact_inconsistent(f, p, A, compliance) -> bool:
    """True when forces ``f`` [N] with penetrations ``p`` [m] break the contact law beyond
    :data:`FORCE_TOL`: a negative force in contact, or a free head penetrating the wire."""
    free = f <= 0.0
    reach = FORCE_TOL * (np.diag(A) + compliance)
    return bool(np.any(f < -FORCE_TOL) or np.any(free & (p > reach)))
