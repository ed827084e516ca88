import numpy as np
import pytest

from catstudy.catenary.parameters import CatenaryParams, ContactWireParams, WireParams


def make_catenary(span=50.0, n_spans=5, droppers=tuple(range(5, 50, 5)), t_mw=14700.0, t_cw=14700.0,
                  support="free", ks=0.0, presag=0.0, tension_only=False, clamp=0.1, dropper_mass=0.1):
    return CatenaryParams(
        span=span, n_spans=n_spans, droppers=tuple(float(d) for d in droppers),
        messenger=WireParams(t_mw, 0.77, clamp),
        contact_wire=ContactWireParams(t_cw, 0.98, clamp, support, ks, presag),
        dropper_linear_mass=dropper_mass, system_height=0.96, tension_only_droppers=tension_only,
    )


@pytest.fixture
def default_catenary():
    return make_catenary()
