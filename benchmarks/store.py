"""Benchmark: a store of a million rows (issue 30, item 5).

Builds, in a temporary folder, one experiment of 10^6 rows with the schema of real rows:
a small real sweep (2 models x 4 speeds) gives the rows; they are replicated with new case
ids, perturbed results and speeds, a config_json that differs per row and later
timestamps, and written through Store.write_frame as a sweep writes them: --parts part
files of --rows-per-part rows (default 1000 x 1000, half per model partition). A small
real experiment sits beside it. Then times, each measured once in this run:

  * ``catstudy store list`` (a fresh process, start-up included) on the 1000 parts and
    after compaction (goal <= 2 s), and Store.summary() in this process;
  * ``catstudy store compact`` (a fresh process) and its peak RSS;
  * a load of 3 columns of the experiment (goal <= 3 s), before and after compaction;
  * a full load (every column) after compaction;
  * ``catstudy store verify`` (a fresh process) and its peak RSS, with the size of the
    largest file it reads, after compaction;
  * that a resume after compaction finds every case: Store.case_ids of the experiment.

    python benchmarks/store.py [--parts 1000] [--rows-per-part 1000] [--keep FOLDER]
(about 3 min on 2 busy cores)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from _common import REPO, Record

EXPERIMENT = "million"
PERTURBED = ["f_max_N", "f_min_N", "f_p2p_N", "f_mean_N", "f_std_N", "f_stat_max_N", "f_stat_min_N",
             "steady_rel_diff", "wall_time_s"]


def real_rows(tmp: Path) -> pd.DataFrame:
    """The rows of a small real sweep (2 models x 4 speeds, short runs) in ``tmp/real``."""
    from catstudy.framework.store import Store

    cmd = [sys.executable, "-m", "catstudy.cli", "sweep", "models=[SSNC,NSWC]", "speeds_kmh=[150,200,250,300]",
           "simulation.spans=4", "simulation.transient_spans=2", "parallel.progress=false",
           f"store.path={tmp / 'real'}", f"hydra.run.dir={tmp / 'run'}", "experiment_name=real"]
    subprocess.run(cmd, check=True, capture_output=True, cwd=tmp, env=_env())
    return Store(tmp / "real").load()


def _env():
    return dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def synthetic_part(real: pd.DataFrame, index: int, rows: int, rng) -> pd.DataFrame:
    """``rows`` rows like ``real``'s (one model), perturbed, with new case ids."""
    df = real.iloc[np.arange(rows) % len(real)].reset_index(drop=True)
    df["experiment"] = EXPERIMENT
    df["case_id"] = [f"{index:06x}{j:010x}" for j in range(rows)]
    df["speed_kmh"] = rng.uniform(50.0, 450.0, rows).round(3)
    for col in PERTURBED:
        df[col] = df[col] * rng.uniform(0.9, 1.1, rows)
    df["config_json"] = [c.replace('"speed_kmh": ', f'"speed_kmh": {v}, "was": ', 1)
                         for c, v in zip(df["config_json"], df["speed_kmh"])]
    stamp = pd.Timestamp("2026-12-22T00:00:00Z") + pd.Timedelta(seconds=index)
    df["finished_at_utc"] = stamp.isoformat()
    return df


def build(store, real: pd.DataFrame, parts: int, rows: int) -> float:
    rng = np.random.default_rng(30)
    models = sorted(real["model"].unique())
    t0 = time.perf_counter()
    for i in range(parts):
        model = models[i % len(models)]
        store.write_frame(synthetic_part(real[real["model"] == model], i, rows, rng))
    return time.perf_counter() - t0


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


PEAK = "peak-rss-kB"
CLI = f"""import atexit, runpy, sys
def peak():  # VmHWM: this process's own peak (ru_maxrss would include what the parent held at the fork)
    line = next(l for l in open("/proc/self/status") if l.startswith("VmHWM:"))
    print("{PEAK}", line.split()[1], file=sys.stderr)
atexit.register(peak)
sys.argv = ["catstudy", *sys.argv[1:]]
runpy.run_module("catstudy.cli", run_name="__main__")
"""


def cli(args, cwd) -> tuple[float, int, str]:
    """Wall time, peak RSS (bytes, VmHWM; Linux) and stdout of ``catstudy ARGS`` in a fresh process."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", CLI, *args], cwd=cwd, env=_env(), capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"catstudy {' '.join(args)}: exit {r.returncode}\n{r.stderr}")
    peak = next(int(line.split()[1]) for line in r.stderr.splitlines() if line.startswith(PEAK))
    return dt, peak * 1024, r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", type=int, default=1000)
    ap.add_argument("--rows-per-part", type=int, default=1000)
    ap.add_argument("--keep", type=Path, help="build the store in this (new) folder and keep it")
    a = ap.parse_args()
    import pyarrow.parquet as pq

    from catstudy.framework.store import Store

    rec = Record("store", "A store of a million rows: compaction, list, column loads, verify")
    cols = ["speed_kmh", "f_max_N", "f_std_N"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp) if a.keep is None else a.keep
        tmp.mkdir(parents=True, exist_ok=True)
        real = real_rows(tmp)
        path = tmp / "real"  # the real experiment stays beside the big one
        store = Store(path)
        n_rows = a.parts * a.rows_per_part
        t_build = build(store, real, a.parts, a.rows_per_part)
        on_disk = sum(f.stat().st_size for f in store.part_files()) / 1e6
        rec.say(f"store: experiment {EXPERIMENT!r} of {n_rows:,} rows x {len(real.columns)} columns "
                f"({sorted(real['model'].unique())}, one partition each) + experiment 'real' ({len(real)} rows)")
        rec.say(f"written as a sweep writes: {a.parts} part files of {a.rows_per_part} rows, {t_build:.1f} s, "
                f"{on_disk:.0f} MB on disk")

        t_list0, _, _ = cli(["store", "list", str(path)], tmp)
        t_cols0, df0 = timed(lambda: store.load(experiment=EXPERIMENT, columns=cols))
        rec.say(f"before compaction: catstudy store list {t_list0:.2f} s; load of {len(cols)} columns "
                f"{t_cols0:.2f} s ({len(df0):,} rows)")

        t_compact, rss_compact, out = cli(["store", "compact", str(path)], tmp)
        files = store.part_files(experiment=EXPERIMENT)
        rec.say(f"catstudy store compact: {len(files)} files of "
                f"{', '.join(f'{pq.read_metadata(f).num_rows:,}' for f in files)} rows in {t_compact:.1f} s, "
                f"peak RSS {rss_compact / 1e6:.0f} MB")
        rec.say("  " + out.strip().replace("\n", "\n  "))

        t_verify, rss, out = cli(["store", "verify", str(path)], tmp)
        largest = max(f.stat().st_size for f in files) / 1e6
        rec.say(f"catstudy store verify: {t_verify:.2f} s, peak RSS {rss / 1e6:.0f} MB (largest file {largest:.0f} MB "
                f"on disk, {n_rows // len(files):,} rows); {out.strip()}")
        t_list, _, out = cli(["store", "list", str(path)], tmp)
        rec.say(f"catstudy store list: {t_list:.2f} s (goal <= 2 s; a fresh process, start-up included)")
        rec.say("  " + out.strip().replace("\n", "\n  "))
        t_summary, table = timed(store.summary)
        rows_ok = int(table.set_index("experiment").loc[EXPERIMENT, "rows"]) == n_rows
        rec.say(f"Store.summary() in this process: {t_summary:.2f} s; rows counted right: {rows_ok}")
        t_cols, df1 = timed(lambda: store.load(experiment=EXPERIMENT, columns=cols))
        same = df1.sort_values(cols).reset_index(drop=True).equals(df0.sort_values(cols).reset_index(drop=True))
        rec.say(f"load of {len(cols)} columns {cols}: {t_cols:.2f} s (goal <= 3 s), {len(df1):,} rows, "
                f"equal to the load before compaction: {same}")
        t_full, full = timed(lambda: store.load(experiment=EXPERIMENT))
        rec.say(f"full load (every column): {t_full:.1f} s, {full.shape[0]:,} rows x {full.shape[1]} columns, "
                f"{full.memory_usage(deep=True).sum() / 1e9:.1f} GB in pandas")
        del full
        t_ids, ids = timed(lambda: store.case_ids(EXPERIMENT))
        rec.say(f"resume after compaction: Store.case_ids {t_ids:.2f} s, {len(ids):,} cases found "
                f"(all: {len(ids) == n_rows})")
        for key, v in [("rows", n_rows), ("parts", a.parts), ("build_s", t_build), ("list_before_s", t_list0),
                       ("load_3_columns_before_s", t_cols0), ("compact_s", t_compact),
                       ("compact_peak_rss_MB", rss_compact / 1e6), ("files_after", len(files)),
                       ("verify_s", t_verify), ("verify_peak_rss_MB", rss / 1e6), ("list_s", t_list),
                       ("summary_s", t_summary), ("load_3_columns_s", t_cols), ("full_load_s", t_full)]:
            rec.value(key, v)
    rec.save()
    print(json.dumps(rec.values, default=float))


if __name__ == "__main__":
    main()
