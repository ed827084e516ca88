"""A sweep, each step once: config -> cases (validated, with ids) -> stiffness profiles ->
every case checked -> run what the store lacks -> store -> table."""
from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import pandas as pd

from ..errors import ParameterError
from . import build, grid, solvers
from .execute import SweepInterrupted, chunks, execute
from .provenance import code_provenance
from .store import Store, atomic_write_parquet

V_C_LIMIT = 0.7  # EN 50119: V <= 0.7 c


def prepare(cfg: dict) -> list[dict]:
    """Expanded, validated cases with their ids; raises ParameterError before any work."""
    seen, out = set(), []
    for c in grid.expand(cfg):
        c["experiment"] = cfg.get("experiment_name", "default")
        identify(c)
        if c["case_id"] not in seen:
            seen.add(c["case_id"])
            out.append(c)
    return out


def identify(case: dict) -> None:
    """Validate one case (ParameterError before any work) and give it its id and profile key."""
    solvers.validate_case(case)
    if not build.is_fe(case):
        _one_pantograph(case)
    case["case_id"] = grid.case_id(case)
    case["profile_key"] = None if build.is_fe(case) else build.profile_key(case)


def _one_pantograph(case: dict) -> None:
    """A 1-dof stiffness model has no waves: several pantographs on it would not interact,
    so a case that asks for them is refused rather than run as one."""
    positions = list((case.get("simulation") or {}).get("pantograph_positions_m") or [0.0])
    n_listed = len(case.get("pantographs") or [])
    for key, value, n in (("simulation.pantograph_positions_m", positions, len(positions)),
                          ("pantographs", n_listed, n_listed)):
        if n > 1:
            raise ParameterError(key, value, f"several pantographs need model=FE: the 1-dof model {case['model']} has no "
                                             "waves, so its pantographs would not interact (run each one alone)")


def profiles_for(cases: list[dict]) -> tuple[dict, dict]:
    """Stiffness profiles as plain arrays keyed by profile_key, and the nonsmooth tables
    (each catenary table computed once, shared by its smooth fit)."""
    tables, profiles = {}, {}
    for c in cases:
        key = c["profile_key"]
        if key is None or key in profiles:
            continue
        table = None
        if build.needs_catenary(c["stiffness"]):
            tkey = build.table_key(c)
            if tkey not in tables:
                tables[tkey] = build.nonsmooth_table(c)
            table = tables[tkey]
        prof, _ = build.stiffness_profile(c, table)
        profiles[key] = (prof.x, prof.k, prof.period, prof.label)
    return profiles, tables


def check_all(cases: list[dict], profiles: dict) -> None:
    """The checks that need the profiles, for every case before the first one runs."""
    from .execute import profile_of

    for c in cases:
        if not build.is_fe(c):
            build.check_runnable(c, profile_of(c, profiles))


def warn_wave_speed(cases: list[dict]) -> None:
    fast = [c for c in cases if not build.is_fe(c) and c["speed_kmh"] > V_C_LIMIT * build.wave_speed_kmh(c)]
    if fast:
        c = build.wave_speed_kmh(fast[0])
        print(f"warning: {len(fast)} case(s) of a 1-dof stiffness model run above 0.7 c (contact-wire wave speed "
              f"c = {c:.0f} km/h, 0.7 c = {0.7 * c:.0f} km/h): a massless spring has no waves and cannot "
              "represent that regime", file=sys.stderr)


def _todo(cases, store, want_ts):
    if store is None:
        return list(cases)
    done = store.case_ids(cases[0]["experiment"]) if cases else set()
    return [c for c in cases if c["case_id"] not in done or (want_ts and not store.has_timeseries(c["case_id"]))]


class _Writer:
    """Collects finished rows and writes them at least every ``flush_s`` seconds."""

    def __init__(self, store: Store | None, want_ts: bool, flush_s: float):
        self.store, self.want_ts, self.flush_s = store, want_ts, flush_s
        self.pending, self.memory, self.saved = [], [], 0
        self.last = time.monotonic()

    def __call__(self, results):
        rows = [r for r, _ in results]
        if self.store is None:
            self.memory.extend(rows)
            self.saved += len(rows)
            return
        if self.want_ts:
            for row, ts in results:
                if ts is not None:  # one series per case (an FE case's rows share it)
                    self.store.write_timeseries(row["case_id"], row["experiment"], row["model"], ts)
        self.pending.extend(rows)
        if time.monotonic() - self.last >= self.flush_s:
            self.flush()

    def flush(self):
        if self.store is not None and self.pending:
            self.store.write_cases(self.pending)
            self.saved += len(self.pending)
            self.pending.clear()
        self.last = time.monotonic()


def run_sweep(cfg: dict, out_dir: Path | None = None) -> pd.DataFrame:
    """Run (or resume) a sweep; returns one row per case of this sweep."""
    cases = prepare(cfg)
    store_cfg = cfg.get("store", {})
    want_ts = bool(store_cfg.get("timeseries", False))
    store = Store(store_cfg.get("path", "results")) if store_cfg.get("write", True) else None
    if store is not None:
        store.check_writable()
    if out_dir is not None:
        Store.check_folder(Path(out_dir), "hydra.run.dir")
    todo = _todo(cases, store, want_ts)
    prov = code_provenance()
    for c in todo:
        c["provenance"] = prov
        if out_dir is not None and build.is_fe(c) and store_cfg.get("figures", True):
            c["figure_dir"] = str(Path(out_dir) / "figures")
    profiles, _ = profiles_for(todo)
    check_all(todo, profiles)
    warn_wave_speed(cases)
    if any(build.is_fe(c) for c in todo):
        from . import build_fe

        if store is not None:  # without a store the modal bases stay in memory
            build_fe.use_cache(store.path)
        build_fe.prepare_bases(todo)
    writer = _Writer(store, want_ts, float(store_cfg.get("flush_seconds", 5.0)))
    par = cfg.get("parallel", {})
    costs = [grid_steps(c) for c in todo]
    chunked = chunks(todo, costs, float(par.get("chunk_steps", 5e5)), int(par.get("n_jobs", 1))) if todo else []
    interrupted = False
    previous = signal.getsignal(signal.SIGINT)
    try:
        execute(chunked, profiles, par, writer, record_timeseries=want_ts)
    except KeyboardInterrupt:  # Ctrl-C, or SIGTERM as execute.Terminated
        interrupted = True
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not break the flush
        try:
            writer.flush()  # what finished is kept, even when the sweep is interrupted
        finally:
            signal.signal(signal.SIGINT, previous)
    if interrupted:
        raise SweepInterrupted(writer.saved)
    return _result_table(cases, store, writer, out_dir, cfg)


def grid_steps(case: dict) -> int:
    """Integration steps of a case (its cost, for load balancing)."""
    if build.is_fe(case):
        c = case["catenary"]
        travel = c["span"] * c["n_spans"] - float((case["simulation"].get("pantograph_positions_m") or [0.0])[0])
        return int(travel / (case["speed_kmh"] / 3.6) / float(case["solver"]["dt"]))
    from ..dynamics.simulate import step_counts

    return step_counts(build.settings(case), float(case["catenary"]["span"]))[0]


def _with_assessment(df: pd.DataFrame, cfg: dict) -> pd.DataFrame:
    """FE rows get the EN 50367 / TSI assessment (computed from the stored statistics with
    the configured criteria, so a change of criteria never leaves a stale verdict)."""
    if df.empty or not cfg.get("assessment") or "stiffness_model" not in df or not (df["stiffness_model"] == "fe").any():
        return df
    from .assess import assessment_columns

    fe = df["stiffness_model"] == "fe"
    assessed = assessment_columns(df[fe], cfg["assessment"])
    return pd.concat([assessed, df[~fe]], ignore_index=True) if (~fe).any() else assessed


def _result_table(cases, store, writer, out_dir, cfg):
    ids = [c["case_id"] for c in cases]
    if store is not None:
        df = store.load(experiment=cases[0]["experiment"]) if cases else pd.DataFrame()
    else:
        df = pd.DataFrame(writer.memory)
    df = df[df["case_id"].isin(ids)] if len(df) else df
    if len(df):
        df = _with_assessment(df, cfg)
        order = ["model", "speed_kmh", "config_json"] + (["pantograph_index"] if "pantograph_index" in df else [])
        df = df.sort_values(order).reset_index(drop=True)
    if out_dir is not None:
        atomic_write_parquet(df, Path(out_dir) / "sweep.parquet")
    return df
