"""Permanent contact: head and catenary always move together; the force may go negative."""
from dataclasses import dataclass

CODE = 0


@dataclass(frozen=True)
class NonContact:
    code: int = CODE
    stiffness: float = 0.0  #: unused [N/m]
    damping: float = 0.0  #: unused [N s/m]
    unilateral: bool = False

    def validate(self):
        return self
