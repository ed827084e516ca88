"""Contact models between the pantograph head and the catenary, one module each.

Each model is a small frozen dataclass with a ``code`` understood by the integrator
kernel (:mod:`catstudy.dynamics.kernel`) and its parameters. ``MODELS`` maps the
config name (``contact=...``) to the class.
"""
from .lagrange import Lagrange
from .noncontact import NonContact
from .penalty import Penalty

MODELS = {"noncontact": NonContact, "lagrange": Lagrange, "penalty": Penalty}


def contact_model(name: str, **params):
    from ...errors import ParameterError

    if name not in MODELS:
        raise ParameterError("contact.name", name, f"unknown contact model; choose one of {sorted(MODELS)}")
    return MODELS[name](**params).validate()
