"""Smooth catenary stiffness, paper Eq. 10 (Wu & Brennan's cosine):

    k(x) = k0 [1 + alpha cos(2 pi x / L)],   k0 = (kmax + kmin)/2,
    alpha = (kmax - kmin)/(kmax + kmin).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class SmoothStiffness:
    k0: float  #: mean stiffness [N/m]
    alpha: float  #: stiffness variation coefficient [-], 0 <= alpha < 1
    span: float  #: span length [m]

    def __post_init__(self):
        if not (np.isfinite(self.k0) and self.k0 > 0):
            raise ParameterError("stiffness.k0", self.k0, "must be a positive stiffness [N/m]")
        if not (0 <= self.alpha < 1):
            raise ParameterError("stiffness.alpha", self.alpha, "must satisfy 0 <= alpha < 1")
        if not (np.isfinite(self.span) and self.span > 0):
            raise ParameterError("catenary.span", self.span, "must be a positive number")

    @classmethod
    def from_extremes(cls, k_max: float, k_min: float, span: float) -> "SmoothStiffness":
        """From the maximum and minimum stiffness [N/m]."""
        if not (np.isfinite(k_min) and k_min > 0):
            raise ParameterError("stiffness.k_min", k_min, "must be a positive stiffness [N/m]")
        if not (np.isfinite(k_max) and k_max >= k_min):
            raise ParameterError("stiffness.k_max", k_max, f"must be >= stiffness.k_min={k_min} N/m")
        return cls((k_max + k_min) / 2, (k_max - k_min) / (k_max + k_min), span)

    @classmethod
    def from_table(cls, table) -> "SmoothStiffness":
        """Fitted to the extremes of a nonsmooth :class:`StiffnessTable`, as the paper does."""
        return cls.from_extremes(table.k_max, table.k_min, table.span)

    @property
    def k_max(self) -> float:
        return self.k0 * (1 + self.alpha)

    @property
    def k_min(self) -> float:
        return self.k0 * (1 - self.alpha)

    @property
    def k_mean(self) -> float:
        """Mean over a span [N/m] (= k0)."""
        return self.k0

    def __call__(self, x):
        """k(x) [N/m] at abscissae x [m] (x = 0 at a pole)."""
        return self.k0 * (1 + self.alpha * np.cos(2 * np.pi * np.asarray(x, float) / self.span))
