"""One-sided spring-damper contact (penalty method, as Collina & Bruni 2002):
mu = max(0, k_p * delta + c_p * d(delta)/dt) while the penetration delta = y_1 - y_c > 0.

With a massless, undamped catenary (the paper's m_c = c_c = 0) the catenary point is
algebraic and only the spring acts (k_p in series with k_c); a contact damping c_p > 0
needs a catenary mass m_c > 0.
"""
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError

CODE = 2


@dataclass(frozen=True)
class Penalty:
    stiffness: float = 50000.0  #: k_p [N/m]
    damping: float = 0.0  #: c_p [N s/m]
    code: int = CODE
    unilateral: bool = True

    def validate(self):
        if not (np.isfinite(self.stiffness) and self.stiffness > 0):
            raise ParameterError("contact.stiffness", self.stiffness, "must be a positive stiffness [N/m]")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ParameterError("contact.damping", self.damping, "must be >= 0 [N s/m]")
        return self
