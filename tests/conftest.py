import os
import shutil
import tempfile

import numpy as np
import pytest


_SESSION_CACHE = pytest.StashKey[tuple]()

# the test workers share the cores: a sweep's parallel.n_jobs=-1 (the default) takes its share
# (catstudy.framework.execute.SHARING_PROCESSES_ENV), also in the commands the tests run
os.environ.setdefault("CATSTUDY_SHARING_PROCESSES", os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))


def pytest_configure(config):
    """One machine cache of small shared data (stiffness tables) for the session, not the
    user's: set before the test workers start, so that they, the CLI server and every
    command they run share it (catstudy.framework.cache.machine_cache_folder)."""
    if hasattr(config, "workerinput"):
        return
    folder = tempfile.mkdtemp(prefix="catstudy-test-cache-")
    config.stash[_SESSION_CACHE] = (folder, os.environ.get("CATSTUDY_CACHE_DIR"))
    os.environ["CATSTUDY_CACHE_DIR"] = folder


def pytest_unconfigure(config):
    if _SESSION_CACHE in config.stash:  # only what pytest_configure made, and the user's value back
        folder, before = config.stash[_SESSION_CACHE]
        shutil.rmtree(folder, ignore_errors=True)
        if before is None:
            os.environ.pop("CATSTUDY_CACHE_DIR", None)
        else:
            os.environ["CATSTUDY_CACHE_DIR"] = before


@pytest.fixture(autouse=True, scope="session")
def _one_basis_per_catenary():
    """The FE tests run many short simulations on a few catenaries: the integrators get one
    in-memory cache of their bases for the session (keyed by the catenary's content, so every
    result is the one a fresh basis gives; tests of the cache itself call the basis functions
    directly and are not affected)."""
    from catstudy.dynamics.fe import cms, modal
    from catstudy.framework.cache import MemoryCache

    shared, patch = MemoryCache(memo_size=256), pytest.MonkeyPatch()
    for module, name in ((modal, "modal_basis"), (cms, "cms_basis")):
        real = getattr(module, name)
        patch.setattr(module, name, lambda fecat, cutoff_hz, cache=None, _real=real: _real(
            fecat, cutoff_hz, shared if cache is None else cache))
    yield
    patch.undo()


def pytest_collection_modifyitems(config, items):
    """The slow tests first (stable otherwise), so that with several workers the long ones
    do not start last and form the tail of the run."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)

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


from catstudy.catenary.smooth import SmoothStiffness  # noqa: E402
from catstudy.catenary.statics import stiffness_table  # noqa: E402
from catstudy.dynamics.contact import contact_model  # noqa: E402
from catstudy.dynamics.pantograph import PantographParams  # noqa: E402
from catstudy.dynamics.profile import StiffnessProfile  # noqa: E402
from catstudy.dynamics.simulate import System  # noqa: E402

MANABE = dict(m1=6.5, c1=120.0, k1=39000.0, m2=8.5, c2=30.0, k2=0.0, F2=54.0)


def pantograph(**change):
    return PantographParams(**{**MANABE, **change})


@pytest.fixture(scope="session")
def profiles():
    """Smooth (Eq. 10) and nonsmooth stiffness profiles of the default catenary."""
    tab = stiffness_table(make_catenary(), load=100.0, points=501)
    smooth = SmoothStiffness.from_table(tab)
    return {"SS": StiffnessProfile.from_function(smooth, tab.span),
            "NS": StiffnessProfile.from_samples(tab.x, tab.k, tab.span), "smooth": smooth, "table": tab}


def paper_system(profiles, model, **pan):
    stiff, contact = {"SSNC": ("SS", "noncontact"), "SSWC": ("SS", "lagrange"),
                      "NSNC": ("NS", "noncontact"), "NSWC": ("NS", "lagrange")}[model]
    return System(pantograph(**pan), profiles[stiff], contact_model(contact))


from pathlib import Path  # noqa: E402

from catstudy.paths import conf_dir, searchpath_override  # noqa: E402

CONF_DIR = str(conf_dir())

REPO = Path(__file__).resolve().parents[1]


def compose(overrides=(), return_hydra_config=False):
    """The resolved config dict of conf/catstudy.yaml with overrides (Hydra compose API)."""
    from hydra import compose as hcompose, initialize_config_dir
    from omegaconf import OmegaConf

    from catstudy.framework.schema import register

    register()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = hcompose("catstudy", overrides=[searchpath_override(), *overrides],
                       return_hydra_config=return_hydra_config)
    if return_hydra_config:
        return cfg
    return OmegaConf.to_container(cfg, resolve=True)


def run_cli(args, cwd, timeout=600, check=True):
    """Run ``catstudy ARGS`` in its own process (a fork of the CLI server,
    :mod:`cli_server`); returns CompletedProcess."""
    import cli_server

    r = cli_server.run(args, cwd, timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"catstudy {' '.join(args)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    return r
