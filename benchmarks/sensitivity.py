"""Benchmark: a sensitivity study's evaluations through the grid (run_sweep: validation,
stiffness profile, RK4 checks, provenance, Parquet store; sequential) against calling the
kernel (catstudy.dynamics.simulate.simulate) directly on the same System and settings,
in one run. Many small cases: NSWC with few spans, a Sobol sample of the six pantograph
parameters. Prints evaluations per second and the framework's overhead (goal <= 10 %).

    python benchmarks/sensitivity.py [N] [spans]      (defaults: N=32 -> 448 cases, 6 spans)
"""
import os
import sys
import tempfile
import time
from pathlib import Path

import yaml
from _common import REPO, Record


def compose(overrides):
    from hydra import compose as hcompose, initialize_config_dir
    from omegaconf import OmegaConf

    from catstudy.framework.schema import register
    from catstudy.paths import conf_dir, searchpath_override

    register()
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return OmegaConf.to_container(hcompose("catstudy", overrides=[searchpath_override(), *overrides]),
                                      resolve=True)


def study_config(store: Path, n: int, spans: int) -> dict:
    cfg = compose(["model=NSWC", "speeds_kmh=[250]", f"simulation.spans={spans}",
                   f"simulation.transient_spans={spans // 2}", "parallel.backend=sequential",
                   "parallel.progress=false", f"store.path={store}", "experiment_name=bench_sensitivity"])
    cfg["sensitivity"] = {**yaml.safe_load((REPO / "conf/sensitivity/pantograph.yaml").read_text()), "n": n}
    return cfg


def direct(cases, profile) -> float:
    """Seconds to simulate every case by calling the kernel (systems built beforehand)."""
    from catstudy.dynamics.simulate import simulate
    from catstudy.models import oned

    jobs = [(oned.system(c, profile), oned.settings(c)) for c in cases]
    t0 = time.perf_counter()
    for system, settings in jobs:
        simulate(system, settings)
    return time.perf_counter() - t0


def through_grid(scfg: dict, store: Path, experiment: str) -> tuple[float, float]:
    """(wall of run_sweep of every case into ``store`` under a new experiment name, sum of
    the per-case kernel walls it recorded)."""
    from catstudy.framework.sweep import run_sweep

    cfg = {**scfg, "experiment_name": experiment, "store": {**scfg["store"], "path": str(store)}}
    t0 = time.perf_counter()
    df = run_sweep(cfg)
    return time.perf_counter() - t0, float(df["wall_time_s"].sum())


def main():
    rec = Record("sensitivity", "Framework overhead per case (a sensitivity study)")
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    spans = int(sys.argv[2]) if len(sys.argv) > 2 else 6
    from catstudy.framework.execute import Runner
    from catstudy.framework.sweep import grid_steps, prepare
    from catstudy.models import oned
    from catstudy.studies.sensitivity import prepare_study

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        os.environ["CATSTUDY_CACHE_DIR"] = str(tmp / "machine")  # an empty machine cache: the first study computes
        problem, X, scfg, table = prepare_study(study_config(tmp / "unused", n, spans))
        cases = prepare(scfg)
        t0 = time.perf_counter()
        runner = Runner()
        runner.prepare(cases[:1])
        t_profile = time.perf_counter() - t0
        runner.warm_up(cases[:1])
        profile = oned.profile_from_arrays(runner.shared_of(cases[0]))
        direct(cases[:8], profile)  # compile/load this contact model's kernel specialisation
        t_first, _ = through_grid(scfg, tmp / "store", "bench_first")  # an empty store: the table is computed
        t_direct, t_grid, t_kernel = [], [], []
        for rep in range(5):  # interleaved: the machine is shared, keep the best of each
            t_direct.append(direct(cases, profile))
            wall, kern = through_grid(scfg, tmp / "store", f"bench_{rep}")  # a new study on the same line
            t_grid.append(wall)
            t_kernel.append(kern)
    m = len(cases)
    td, tg = min(t_direct), min(t_grid)
    steps = sum(grid_steps(c) for c in cases) / m
    rec.say(f"{m} cases (Sobol N={n}, {problem.method}, {len(problem.names)} parameters), NSWC at 250 km/h, "
          f"{spans} spans = {steps:.0f} steps per case")
    rec.say(f"direct kernel calls : {td:7.3f} s = {m / td:7.1f} evaluations/s")
    rec.say(f"through run_sweep   : {tg:7.3f} s = {m / tg:7.1f} evaluations/s (store on, sequential; a new "
          f"study on a line whose stiffness table is in the store's cache)")
    rec.say(f"framework overhead  : {(tg - td) / td * 100:6.1f} % of the direct time (goal <= 10 %); "
          f"{(tg - td) / m * 1e3:.2f} ms per case")
    rec.say(f"first study into an empty store: {t_first:7.3f} s ({(t_first - td) / td * 100:.1f} % over direct; "
          f"it computes the stiffness table, {t_profile:.2f} s once per line)")
    rec.say(f"kernel time recorded inside the sweep: {min(t_kernel):.3f} s (vs direct {td:.3f} s)")

    rec.save()


if __name__ == "__main__":
    main()
