"""Lumped N-mass pantograph chain (head first) for the FE catenary.

Mass i is joined to mass i+1 by spring k_i and damper c_i; the last spring/damper joins
the lowest mass to the car body. The static uplift F0 acts on the lowest mass. Reference
state (q = 0): the head at the height of the undeflected wire, pressing with F0 (force F0
through the chain, the car-body spring unloaded); the coordinates q are displacements from
it, so that M q'' + C q' + K q = e_head (F0 - f_contact). A run starts from the static
contact on the deflected wire (:func:`catstudy.dynamics.fe.initial.static_start`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError


@dataclass(frozen=True)
class ChainPantograph:
    masses: tuple  #: [kg], head first
    stiffnesses: tuple  #: [N/m], k_i between mass i and i+1, the last to the car body
    dampings: tuple  #: [N s/m], same layout
    F0: float  #: static uplift on the lowest mass [N]
    name: str = "pantograph"

    def validate(self) -> "ChainPantograph":
        m = np.asarray(self.masses, float)
        if m.ndim != 1 or m.size < 1 or np.any(~np.isfinite(m)) or np.any(m <= 0):
            raise ParameterError("pantograph.masses", list(self.masses), "needs one or more positive masses [kg]")
        for key in ("stiffnesses", "dampings"):
            v = np.asarray(getattr(self, key), float)
            if v.shape != m.shape or np.any(~np.isfinite(v)) or np.any(v < 0):
                raise ParameterError(f"pantograph.{key}", list(getattr(self, key)),
                                     f"needs {m.size} non-negative values (one per mass, the last to the car body)")
        if not (np.isfinite(self.F0) and self.F0 > 0):
            raise ParameterError("pantograph.F0", self.F0, "must be a positive static uplift [N]")
        return self

    @property
    def n(self) -> int:
        return len(self.masses)

    def matrices(self):
        """(M, C, K) of the chain, dense n x n (n = number of masses, a few)."""
        return np.diag(np.asarray(self.masses, float)), _chain(self.dampings), _chain(self.stiffnesses)

    def static_response(self):
        """The chain's static behaviour seen from the head, from K q = e_head (F0 - f):
        ``(h, shape)``. When a rigid-body motion of the chain moves the head (no car-body
        spring), h = inf: the static contact force is F0 whatever the head height, and
        ``shape`` is q per unit head displacement [-]. Otherwise h is the head's static
        compliance [m/N] and ``shape`` is q per unit (F0 - f) [m/N]."""
        K = self.matrices()[2]
        lam, V = np.linalg.eigh(K)
        null = V[:, lam <= 1e-12 * max(float(lam.max()), 1e-300)]
        head = np.zeros(self.n)
        head[0] = 1.0
        along = null @ (null.T @ head)
        if along[0] > 1e-9:
            return np.inf, along / along[0]
        shape = np.linalg.lstsq(K, head, rcond=None)[0]
        return float(shape[0]), shape


def _chain(k):
    k = np.asarray(k, float)
    n = k.size
    A = np.zeros((n, n))
    for i in range(n):
        A[i, i] += k[i]
        if i + 1 < n:
            A[i + 1, i + 1] += k[i]
            A[i, i + 1] -= k[i]
            A[i + 1, i] -= k[i]
    return A


def chain_pantograph_from_dict(d: dict) -> ChainPantograph:
    """:class:`ChainPantograph` from a ``pantograph:`` dict: the chain layout (masses,
    stiffnesses, dampings, F0) or the 2-dof layout (m1 c1 k1 m2 c2 k2 F2; F1 and the
    harmonic test-rig force must be 0)."""
    if "masses" in d:
        for key in ("stiffnesses", "dampings", "F0"):
            if key not in d:
                raise ParameterError(f"pantograph.{key}", None, "is required for a chain pantograph")
        try:
            p = ChainPantograph(tuple(float(v) for v in d["masses"]), tuple(float(v) for v in d["stiffnesses"]),
                                tuple(float(v) for v in d["dampings"]), float(d["F0"]), str(d.get("name", "pantograph")))
        except (TypeError, ValueError):
            raise ParameterError("pantograph.masses", d.get("masses"), "masses, stiffnesses, dampings must be lists of numbers") from None
        return p.validate()
    for key in ("m1", "c1", "k1", "m2", "c2", "k2", "F2"):
        if key not in d:
            raise ParameterError(f"pantograph.{key}", None, "is required (2-dof layout) or give masses/stiffnesses/dampings/F0")
    for key in ("F1", "F2_amplitude"):
        if float(d.get(key, 0.0) or 0.0) != 0.0:
            raise ParameterError(f"pantograph.{key}", d[key], "is not supported by the FE model (must be 0)")
    p = ChainPantograph((float(d["m1"]), float(d["m2"])), (float(d["k1"]), float(d["k2"])),
                        (float(d["c1"]), float(d["c2"])), float(d["F2"]), str(d.get("name", "pantograph")))
    return p.validate()
