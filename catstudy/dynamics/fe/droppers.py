"""Slack droppers in a banded stiffness (or effective) matrix: a tension-only dropper in
compression carries nothing, so its spring leaves the matrix (its static tension is
released by a force on the right-hand side, where the caller applies it)."""
from __future__ import annotations

import numpy as np


def without_droppers(ab, slack, dropper_dofs, dropper_stiffness):
    """Copy of the upper banded matrix ``ab`` with the springs of the droppers in ``slack``
    (bool) taken out."""
    ab = ab.copy()
    u = ab.shape[0] - 1
    for s in np.flatnonzero(slack):
        a, b = dropper_dofs[s]
        k = dropper_stiffness[s]
        ab[u, a] -= k
        ab[u, b] -= k
        ab[u + a - b, b] += k
    return ab
