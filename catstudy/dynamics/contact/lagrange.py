"""Unilateral contact with the force as a Lagrange multiplier (paper Section 2.2).

Kuhn-Tucker conditions: mu >= 0, gap = y_c - y_1 >= 0, mu * gap = 0. In contact the
constraint y_1 = y_c holds and mu follows from Eq. 9; contact is lost when mu would turn
negative and recovered when the gap closes. Both switching instants are located inside
the RK4 step. On recovery with a catenary mass m_c > 0 the head and the catenary point
collide plastically (common velocity conserving momentum, energy lost); with m_c = 0 the
massless catenary simply takes the head velocity and no impulse arises.
"""
from dataclasses import dataclass

CODE = 1


@dataclass(frozen=True)
class Lagrange:
    code: int = CODE
    stiffness: float = 0.0  #: unused [N/m]
    damping: float = 0.0  #: unused [N s/m]
    unilateral: bool = True

    def validate(self):
        return self
