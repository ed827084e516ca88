"""Compile (or load) the numba kernels the suite runs, once, before the test processes start.

On a fresh clone every process that first meets a kernel compiles it: with two test
workers and the CLI commands they start, the FE kernels alone were compiled three to four
times over (about 120 s of the suite's CPU). ``conftest.pytest_configure`` runs this in two
processes side by side before the workers start; afterwards every process loads the
kernels from numba's disk cache. What it runs is short and asserts nothing: the tests that
run the same kernels check their numbers.

    python tests/warm_kernels.py fe-cms | rest
"""
import sys
import tempfile


def one_dof() -> None:
    """The specialised RK4 kernel of each built-in contact model on a massless catenary
    with a tabulated k(x), what most 1-dof tests and commands run (the rarer kinds are
    compiled by the one test that runs them)."""
    from catstudy.dynamics.contact import MODELS, contact_model
    from catstudy.dynamics.pantograph import PantographParams
    from catstudy.dynamics.profile import StiffnessProfile
    from catstudy.dynamics.simulate import SimulationSettings, System, simulate

    pan = PantographParams(6.5, 120, 39000, 8.5, 30, 0, 54)
    for name in sorted(set(MODELS) - {"noncontact"}):
        simulate(System(pan, StiffnessProfile.constant(3000.0, 50.0), contact_model(name)),
                 SimulationSettings(400.0, spans=1, transient_spans=0, dt=1e-4))


def fe(methods) -> None:
    """One short run per FE method, with the basis built in memory and read back from a
    store's cache (memory-mapped, read-only arrays: another specialisation)."""
    from catstudy.catenary.fe import build_fe_catenary, fe_catenary_from_dict
    from catstudy.dynamics.fe import FESettings, chain_pantograph_from_dict, simulate_fe
    from catstudy.framework.cache import DirectoryCache
    from fe_data import PANTOGRAPH, benchmark_dict

    cat = build_fe_catenary(fe_catenary_from_dict(benchmark_dict(n_spans=3)), 0.5)
    pan = chain_pantograph_from_dict(PANTOGRAPH)
    with tempfile.TemporaryDirectory() as tmp:
        for method in methods:
            caches = (None,) if method == "direct" else (None, DirectoryCache(tmp), DirectoryCache(tmp))
            for cache in caches:  # a store's cache twice: built, then read back
                for contact in ("penalty", "lagrange"):
                    s = FESettings(speed_kmh=300.0, window_spans=(1, 2), method=method, modal_cutoff_hz=60.0)
                    simulate_fe(cat, pan, {"name": contact}, s, cache=cache)


if __name__ == "__main__":
    import time

    t0 = time.perf_counter()
    if sys.argv[1] == "fe-cms":
        fe(["cms"])
    else:
        fe(["modal", "direct"])
        one_dof()
    print(f"{sys.argv[1]}: {time.perf_counter() - t0:.1f} s")
