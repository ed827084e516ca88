"""Exact catenary (cosh) segments between two nodes (paper Eqs. 5-7), vectorised.

A segment runs from the left node (xa, ya) to the right node (xb, yb) and weighs
``w`` [N/m] per unit arc length; ``H`` [N] is the horizontal tension. With the
characteristic length C = H/w, delta = (xb - xa)/(2C) and

    alpha = asinh((yb - ya) / (2 C sinh(delta)))            (Eq. 7)

the slope is sinh(alpha - delta) at the left end and sinh(alpha + delta) at the
right end. The forces the segment exerts on its end nodes are

    Va = +H sinh(alpha - delta)      (vertical, on the left node, up positive)
    Vb = -H sinh(alpha + delta)      (vertical, on the right node)

and the tension magnitude at the left end is H cosh(alpha - delta) (Eqs. 5, 6).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SegmentForces:
    """End forces of catenary segments and their analytic derivatives."""

    Va: np.ndarray  #: vertical force on the left node [N]
    Vb: np.ndarray  #: vertical force on the right node [N]
    dVa_dya: np.ndarray  #: [N/m]
    dVa_dyb: np.ndarray  #: [N/m]
    dVb_dya: np.ndarray  #: [N/m]
    dVb_dyb: np.ndarray  #: [N/m]
    dVa_dH: np.ndarray  #: [-]
    dVb_dH: np.ndarray  #: [-]
    Ta: np.ndarray  #: tension magnitude at the left end [N]
    dTa_dya: np.ndarray  #: [N/m]
    dTa_dyb: np.ndarray  #: [N/m]
    dTa_dH: np.ndarray  #: [-]


def segment_forces(xa, ya, xb, yb, w, H) -> SegmentForces:
    """End forces of catenary segments; all inputs broadcast [m, m, m, m, N/m, N]."""
    d = xb - xa
    delta = d * w / (2.0 * H)
    sh_delta = np.sinh(delta)
    C = H / w
    z = (yb - ya) / (2.0 * C * sh_delta)
    alpha = np.arcsinh(z)
    cosh_alpha = np.sqrt(1.0 + z * z)
    left, right = alpha - delta, alpha + delta
    sl, cl, sr, cr = np.sinh(left), np.cosh(left), np.sinh(right), np.cosh(right)

    dalpha_dyb = 1.0 / (2.0 * C * sh_delta * cosh_alpha)
    # d(delta coth delta - 1) stays finite as delta -> 0; delta is never 0 here (d > 0).
    dz_dH = (z / H) * (delta / np.tanh(delta) - 1.0)
    dalpha_dH = dz_dH / cosh_alpha
    ddelta_dH = -delta / H

    dVa_dyb = H * cl * dalpha_dyb
    dVb_dyb = -H * cr * dalpha_dyb
    dTa_dyb = H * sl * dalpha_dyb
    return SegmentForces(
        Va=H * sl,
        Vb=-H * sr,
        dVa_dya=-dVa_dyb,
        dVa_dyb=dVa_dyb,
        dVb_dya=-dVb_dyb,
        dVb_dyb=dVb_dyb,
        dVa_dH=sl + H * cl * (dalpha_dH - ddelta_dH),
        dVb_dH=-sr - H * cr * (dalpha_dH + ddelta_dH),
        Ta=H * cl,
        dTa_dya=-dTa_dyb,
        dTa_dyb=dTa_dyb,
        dTa_dH=cl + H * sl * (dalpha_dH - ddelta_dH),
    )


def segment_height(x, xa, ya, xb, yb, w, H):
    """Height [m] at abscissa ``x`` [m] of the catenary segment through (xa, ya), (xb, yb)."""
    C = H / w
    delta = (xb - xa) / (2.0 * C)
    alpha = np.arcsinh((yb - ya) / (2.0 * C * np.sinh(delta)))
    left = alpha - delta
    a = (x - xa) / C + left
    # cosh(a) - cosh(left) written without cancellation
    return ya + 2.0 * C * np.sinh(0.5 * (a + left)) * np.sinh(0.5 * (a - left))
