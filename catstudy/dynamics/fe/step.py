"""Small compiled pieces every FE integrator's step uses: the Hermite shape at a head, a
small dense solve, the pantograph chain's free response, vector copies.

Written as explicit loops: an array expression or ``np.linalg`` call inside a kernel costs
seconds of compile time each (numba specialises its broadcasting and error paths), and
every fresh cache pays it.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def hermite(xi, l):
    """Cubic Hermite shape functions (w0, theta0, w1, theta1) at ``xi`` in [0, 1] of an
    element of length ``l`` [m]."""
    N = np.empty(4)
    N[0] = 1 - 3 * xi**2 + 2 * xi**3
    N[1] = l * (xi - 2 * xi**2 + xi**3)
    N[2] = 3 * xi**2 - 2 * xi**3
    N[3] = l * (xi**3 - xi**2)
    return N


@njit(cache=True)
def solve_small(A, b):
    """Gaussian elimination with partial pivoting of a small dense system (A, b overwritten)."""
    n = b.size
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if p != k:
            for c in range(n):
                A[k, c], A[p, c] = A[p, c], A[k, c]
            b[k], b[p] = b[p], b[k]
        for i in range(k + 1, n):
            r = A[i, k] / A[k, k]
            for c in range(k, n):
                A[i, c] -= r * A[k, c]
            b[i] -= r * b[k]
    x = np.empty(n)
    for k in range(n - 1, -1, -1):
        s = b[k]
        for c in range(k + 1, n):
            s -= A[k, c] * x[c]
        x[k] = s / A[k, k]
    return x


@njit(cache=True)
def pantograph_free(Mp, Cp, Binv, F0, q, qd, qdd, a0, a1, a2, qfree):
    """A pantograph chain's displacement at the new time without contact force [m]:
    qfree = B^-1 r, r = M (a0 q + a2 q' + q'') + C (a1 q + q') + F0 e_0 (Newmark average
    acceleration, B = a0 M + a1 C + K)."""
    n = q.size
    for i in range(n):
        qfree[i] = 0.0
    for c in range(n):
        r = F0 if c == 0 else 0.0
        for k in range(n):
            r += Mp[c, k] * (a0 * q[k] + a2 * qd[k] + qdd[k]) + Cp[c, k] * (a1 * q[k] + qd[k])
        for i in range(n):
            qfree[i] += Binv[i, c] * r


@njit(cache=True)
def pantograph_update(qfree, Binv, f, a0, a2, dt, q, qd, qdd):
    """The chain's new state under contact force ``f`` [N] on the head (Newmark update in place)."""
    for c in range(q.size):
        qn = qfree[c] - Binv[c, 0] * f
        qa = a0 * (qn - q[c]) - a2 * qd[c] - qdd[c]
        qd[c] += 0.5 * dt * (qdd[c] + qa)
        q[c], qdd[c] = qn, qa


@njit(cache=True)
def copy(src, dst):
    """dst[:] = src."""
    for i in range(src.size):
        dst[i] = src[i]


@njit(cache=True)
def unit_vector(z, i):
    """z = e_i."""
    for k in range(z.size):
        z[k] = 0.0
    z[i] = 1.0


@njit(cache=True)
def next_slack_set(tension_only, tension, slack, new_slack) -> bool:
    """new_slack = the droppers a tension-only line would find slack (``tension`` [N] < 0);
    True when that is ``slack`` already."""
    same = True
    for s in range(tension.size):
        new_slack[s] = tension_only and tension[s] < 0
        same = same and new_slack[s] == slack[s]
    return same
