"""Benchmark: a pantograph-design grid of 2000 NSWC cases (40 values of grid.pantograph.c1 x
50 speeds, defaults otherwise) through the whole CLI (start-up included) against a minimal
numba kernel (benchmarks/sweep.py's) and catstudy's own compiled kernel, called directly on
the same cases, each on the same cores (threads: both kernels release the GIL). The CLI's
rows must hold the statistics catstudy's simulate() gives the same cases, bit for bit.
Each timing is the best of ``--repeat`` runs (the machine is shared).

    python benchmarks/design_grid.py [--repeat 3] [--c1 40] [--speeds 50]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from _common import Record, compose
from sweep import catstudy_kernel_args, minimal_args, minimal_kernel


def grid_overrides(n_c1: int, n_speeds: int) -> list[str]:
    c1 = ",".join(f"{60 + 120 * i / max(n_c1 - 1, 1):.6g}" for i in range(n_c1))
    speeds = ",".join(f"{100 + 300 * i / max(n_speeds - 1, 1):.6g}" for i in range(n_speeds))
    return ["model=NSWC", f"grid.pantograph.c1=[{c1}]", f"speeds_kmh=[{speeds}]"]


def prepared_cases(overrides):
    """[(case, System, SimulationSettings)] of the grid, through the framework."""
    from catstudy.framework.execute import Runner
    from catstudy.framework.sweep import prepare
    from catstudy.models import oned

    cases = prepare(compose([("++" + o) if o.startswith("grid.") else o for o in overrides]))
    runner = Runner()
    runner.prepare(cases)
    return [(c, oned.system(c, oned.profile_from_arrays(runner.shared_of(c))), oned.settings(c)) for c in cases]


def threaded(fn, jobs, workers: int) -> float:
    """Seconds to run fn(job) for every job on ``workers`` threads."""
    with ThreadPoolExecutor(workers) as pool:
        t0 = time.perf_counter()
        list(pool.map(fn, jobs, chunksize=max(1, len(jobs) // (8 * workers))))
        return time.perf_counter() - t0


def kernel_jobs(cases):
    mine, ours = [], []
    for _, system, st in cases:
        run, args, n, iw = catstudy_kernel_args(system, st)
        ours.append((run, args))
        mine.append(minimal_args(system, st, n, iw))
    return mine, ours


def time_cli(overrides, tmp, i):
    cmd = [sys.executable, "-m", "catstudy.cli", "sweep", *overrides, "parallel.progress=false",
           f"store.path={tmp}/store{i}", f"hydra.run.dir={tmp}/run{i}"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0, r.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--c1", type=int, default=40)
    ap.add_argument("--speeds", type=int, default=50)
    args = ap.parse_args()
    rec = Record("design_grid", "A 2000-case pantograph-design grid: the whole CLI against a minimal kernel")
    from catstudy.dynamics.simulate import simulate
    from catstudy.framework.execute import cores
    from catstudy.framework.store import load

    overrides = grid_overrides(args.c1, args.speeds)
    cases = prepared_cases(overrides)
    workers = cores()
    mine, ours = kernel_jobs(cases)
    for m, (run, a) in zip(mine[:4], ours[:4]):  # compile / load both
        minimal_kernel(*m[:11], 10, 0, *m[13:])
        run(*a[:6], 10, 0, 0, 11, *a[10:])
    t_min, t_ours, t_cli, loads = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["CATSTUDY_CACHE_DIR"] = f"{tmp}/machine"  # this run's own machine cache
        _, said = time_cli(overrides, tmp, "warm")  # fills the caches (numba's, the stiffness table)
        for i in range(args.repeat):  # interleaved: the machine is shared, keep the best of each
            loads.append(os.getloadavg()[0])
            t_min.append(threaded(lambda m: minimal_kernel(*m), mine, workers))
            t_ours.append(threaded(lambda ra: ra[0](*ra[1]), ours, workers))
            wall, _ = time_cli(overrides, tmp, i)
            t_cli.append(wall)
        rows = load(f"{tmp}/store0").set_index("case_id")
    expected = {c["case_id"]: simulate(system, st).stats for c, system, st in cases}
    stats = sorted(next(iter(expected.values())))
    same = all(rows.loc[cid, k] == v or (np.isnan(v) and np.isnan(rows.loc[cid, k]))
               for cid, s in expected.items() for k, v in s.items())
    assert len(rows) == len(cases) and same, "the CLI's rows differ from simulate()'s statistics"
    steps = sum(m[11] for m in mine)
    tm = min(t_min)
    rec.say(f"{len(cases)} NSWC cases ({args.c1} c1 x {args.speeds} speeds, 100-400 km/h), {steps / 1e6:.1f} M RK4 "
            f"steps, on {workers} cores (every timing on all of them; best of {args.repeat}; load average at each "
            f"repeat {', '.join(f'{x:.1f}' for x in loads)})")
    rec.say(f"the CLI said: {[line for line in said.splitlines() if line.startswith('sweep:')]}")
    for name, t in (("minimal kernel, threads", tm), ("catstudy kernel, threads", min(t_ours)),
                    ("CLI catstudy sweep (start-up, store, table; goal <= 1.3x, 1.1x)", min(t_cli))):
        rec.say(f"  {name:66s} {t:7.2f} s  {t / tm:5.2f}x")
        rec.value(name.split(" (")[0], t)
    rec.say(f"  every run: minimal {', '.join(f'{t:.2f}' for t in t_min)} s; catstudy kernel "
            f"{', '.join(f'{t:.2f}' for t in t_ours)} s; CLI {', '.join(f'{t:.2f}' for t in t_cli)} s")
    paired = [c / m for c, m in zip(t_cli, t_min)]  # each repeat's own: the load changes between repeats
    rec.say(f"  CLI / minimal kernel within each repeat: {', '.join(f'{r:.2f}' for r in paired)}x (min "
            f"{min(paired):.2f}x); CLI / catstudy kernel: {', '.join(f'{c / o:.2f}' for c, o in zip(t_cli, t_ours))}x")
    rec.value("cli_over_minimal_paired_min", min(paired))
    rec.say(f"the CLI's rows hold simulate()'s statistics bit for bit ({len(stats)} columns x {len(rows)} rows): {same}")
    rec.value("cli_over_minimal", min(t_cli) / tm)
    rec.save()


if __name__ == "__main__":
    main()
