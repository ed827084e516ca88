"""The SALib-style chain for a sweep: config -> cases -> validate -> profiles -> run
(skipping what the store holds) -> store -> table."""
from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from . import build, grid
from .store import Store, atomic_write_parquet, load


def prepare(cfg: dict) -> list[dict]:
    """Expanded, validated cases with their ids; raises ParameterError before any work."""
    cases = grid.expand(cfg)
    seen, out = set(), []
    for c in cases:
        c["experiment"] = cfg.get("experiment_name", "default")
        build.validate_case(c)
        c["case_id"] = grid.case_id(c)
        c["profile_key"] = build.profile_key(c)
        if c["case_id"] not in seen:
            seen.add(c["case_id"])
            out.append(c)
    return out


def profiles_for(cases: list[dict]) -> tuple[dict, dict]:
    """Stiffness profiles as plain arrays keyed by profile_key, and the nonsmooth tables
    (each catenary table computed once, shared by its smooth fit)."""
    tables, profiles = {}, {}
    for c in cases:
        key = c["profile_key"]
        if key in profiles:
            continue
        table = None
        if build.needs_catenary(c["stiffness"]):
            st = {k: v for k, v in c["stiffness"].items() if k in ("load", "points", "span_index")}
            tkey = build.digest({"catenary": c["catenary"], "stiffness": st})
            if tkey not in tables:
                tables[tkey] = build.nonsmooth_table(c)
            table = tables[tkey]
        prof, _ = build.stiffness_profile(c, table)
        profiles[key] = (prof.x, prof.k, prof.period, prof.label)
    return profiles, tables


def run_sweep(cfg: dict, out_dir: Path | None = None) -> pd.DataFrame:
    """Run (or resume) a sweep; returns one row per case of this sweep."""
    cases = prepare(cfg)
    store_cfg = cfg.get("store", {})
    want_ts = bool(store_cfg.get("timeseries", False))
    store = Store(store_cfg.get("path", "results")) if store_cfg.get("write", True) else None
    memory: list[dict] = []
    if store is not None:
        done = store.case_ids(cases[0]["experiment"]) if cases else set()
        todo = [c for c in cases if c["case_id"] not in done or (want_ts and not store.has_timeseries(c["case_id"]))]
    else:
        todo = cases
    commit = grid.git_commit()
    for c in todo:
        c["git_commit"] = commit
    profiles, _ = profiles_for(todo)

    flush_s = float(store_cfg.get("flush_seconds", 5.0))
    pending: list[dict] = []
    last_flush = [time.monotonic()]

    def flush():
        store.write_cases(pending)
        pending.clear()
        last_flush[0] = time.monotonic()

    def on_result(results):
        rows = [r for r, _ in results]
        if store is None:
            memory.extend(rows)
            return
        if want_ts:
            for row, ts in results:
                store.write_timeseries(row["case_id"], row["experiment"], row["model"], ts)
        pending.extend(rows)
        if time.monotonic() - last_flush[0] >= flush_s:
            flush()

    par = cfg.get("parallel", {})
    chunked = grid.chunks(todo, float(par.get("chunk_steps", 2e6)), int(par.get("n_jobs", 1))) if todo else []
    try:
        grid.execute(chunked, profiles, par, on_result, record_timeseries=want_ts)
    finally:
        if store is not None and pending:
            flush()  # what finished is kept, even when the sweep is interrupted
    ids = [c["case_id"] for c in cases]
    df = load(store.path, experiment=cases[0]["experiment"]) if store is not None else pd.DataFrame(memory)
    df = df[df["case_id"].isin(ids)] if len(df) else df
    if len(df):
        df = df.sort_values(["model", "speed_kmh", "config_json"]).reset_index(drop=True)
    if out_dir is not None:
        atomic_write_parquet(df, Path(out_dir) / "sweep.parquet")
    return df
