"""Catenary stiffness seen by the pantograph, k_c(x), periodic over one span."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class StiffnessProfile:
    """Piecewise-linear periodic k(x): values ``k`` [N/m] at positions ``x`` [m] in [0, period)."""

    x: np.ndarray
    k: np.ndarray
    period: float  #: [m], the span length
    label: str = "table"

    def __post_init__(self):
        if self.x.ndim != 1 or self.x.shape != self.k.shape or self.x.size < 1:
            raise ParameterError("stiffness", self.label, "positions and values must be 1-D arrays of equal length")
        if np.any(np.diff(self.x) <= 0) or self.x[0] < 0 or self.x[-1] >= self.period:
            raise ParameterError("stiffness", self.label, "positions must be increasing within [0, span)")
        if not np.all(np.isfinite(self.k)) or np.any(self.k <= 0):
            raise ParameterError("stiffness", self.label, "stiffness must be positive and finite [N/m]")

    @classmethod
    def constant(cls, k: float, period: float = 1.0) -> "StiffnessProfile":
        if not (np.isfinite(k) and k > 0):
            raise ParameterError("stiffness.k0", k, "must be a positive stiffness [N/m]")
        return cls(np.array([0.0]), np.array([float(k)]), float(period), "constant")

    @classmethod
    def from_samples(cls, x, k, period: float, label: str = "table") -> "StiffnessProfile":
        """From samples over [0, period]; a sample at x = period is the periodic copy of x = 0."""
        x, k = np.asarray(x, float), np.asarray(k, float)
        keep = x < period - 1e-12 * period
        return cls(x[keep].copy(), k[keep].copy(), float(period), label)

    @classmethod
    def from_function(cls, fn, period: float, n: int = 4001, label: str = "smooth") -> "StiffnessProfile":
        x = np.linspace(0.0, period, n)
        return cls.from_samples(x, fn(x), period, label)

    def __call__(self, x):
        x = np.mod(np.asarray(x, float), self.period)
        if self.x.size == 1:
            return np.full_like(x, self.k[0])
        return np.interp(x, self.x, self.k, period=self.period)

    def geometry(self) -> np.ndarray:
        """(period, x0, dx) for the kernel; dx = 0 when the positions are not uniform."""
        n = self.x.size
        dx = self.period / n
        uniform = n > 1 and np.allclose(np.diff(self.x), dx, rtol=1e-9, atol=0) and self.x[0] < dx
        return np.array([self.period, self.x[0], dx if uniform else 0.0])

    @property
    def k_max(self) -> float:
        return float(self.k.max())

    @property
    def k_min(self) -> float:
        return float(self.k.min())
