"""Benchmark: the paper sweep (324 cases) through the framework on this machine.

Prints parallel efficiency on 2 cores (goal >= 80 %) with the default backend (auto: the
1-dof kernel releases the GIL, so threads) and with loky processes (a new pool, then a warm
one), and the store-and-provenance overhead per case (goal < 5 % of compute).

    python benchmarks/grid.py
"""
import os
import tempfile
import time
from pathlib import Path

from _common import compose, Record


def timed_sweep(store, *overrides):
    from catstudy.framework.sweep import run_sweep

    cfg = compose(["experiment=paper_sweep", "parallel.progress=false", f"store.path={store}", *overrides])
    t0 = time.perf_counter()
    df = run_sweep(cfg)
    return time.perf_counter() - t0, df


def main():
    rec = Record("grid", "The paper sweep through the framework: parallel efficiency and overhead")
    from catstudy.framework.execute import Runner
    from catstudy.framework.sweep import prepare

    cases = prepare(compose(["experiment=paper_sweep"]))
    runner = Runner()
    runner.warm_up(cases)
    t0 = time.perf_counter()
    runner.prepare(cases)
    t_prof = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        os.environ["CATSTUDY_CACHE_DIR"] = str(tmp / "machine")  # this run's own machine cache
        timed_sweep(tmp / "s0", "models=[NSWC]", "speeds_kmh=[200]")  # its first store: the table is computed
        t1, df1 = timed_sweep(tmp / "s1", "parallel.n_jobs=1")
        compute = df1["wall_time_s"].sum()
        t2, df2 = timed_sweep(tmp / "s2", "parallel.n_jobs=2")  # auto: threads
        t2_cold, _ = timed_sweep(tmp / "s3", "parallel.n_jobs=2", "parallel.backend=loky")  # starts the pool
        t2_warm, _ = timed_sweep(tmp / "s4", "parallel.n_jobs=2", "parallel.backend=loky")  # loky reuses its workers
        t_resume, _ = timed_sweep(tmp / "s1", "parallel.n_jobs=1")
    n = len(df1)
    same = (df1[["case_id", "f_max_N", "f_p2p_N"]].values == df2[["case_id", "f_max_N", "f_p2p_N"]].values).all()
    rec.say(f"paper sweep: {n} cases, {df1['steps'].sum() / 1e6:.1f} M steps")
    rec.say(f"1 core : {t1:6.2f} s wall; compute (sum of per-case wall) {compute:.2f} s")
    rec.say(f"2 cores, auto (threads)      : {t2:6.2f} s wall -> parallel efficiency {t1 / (2 * t2) * 100:.1f} % "
            "(goal >= 80 %)")
    rec.say(f"2 cores, loky, new pool     : {t2_cold:6.2f} s wall -> efficiency {t1 / (2 * t2_cold) * 100:.1f} %")
    rec.say(f"2 cores, loky, warm pool    : {t2_warm:6.2f} s wall -> efficiency {t1 / (2 * t2_warm) * 100:.1f} %")
    overhead = t1 - compute
    rec.say(f"stiffness profiles (nonsmooth table, computed once per machine, then read from its cache): {t_prof:.2f} s")
    rec.say(f"store + provenance + scheduling overhead (1 core; every sweep a new store, the table read from the "
            f"machine cache): {overhead:.2f} s = {overhead / n * 1e3:.2f} ms per case "
            f"= {overhead / compute * 100:.1f} % of compute (goal < 5 %)")
    rec.say(f"rerun against a complete store (resume, nothing to compute): {t_resume:.2f} s")
    rec.say(f"values identical across n_jobs=1 and n_jobs=2: {bool(same)}")

    rec.save()


if __name__ == "__main__":
    main()
