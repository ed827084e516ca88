"""A sweep, each step once: config -> cases (validated by their model family, with ids) ->
what the store lacks -> the data the cases share (stiffness tables, modal bases), prepared
once -> every case checked -> run (in parallel) -> store -> table."""
from __future__ import annotations

import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..models import RunContext, family_of
from . import grid
from .execute import Runner, SweepInterrupted, chunks, execute, import_in_background
from .provenance import code_provenance
from .store import Store, atomic_write_parquet

if TYPE_CHECKING:
    import pandas as pd


def prepare(cfg: dict) -> list[dict]:
    """Expanded, validated cases with their ids; raises ParameterError before any work."""
    seen, out, memo = set(), [], {}
    for c in grid.expand(cfg):
        c["experiment"] = cfg.get("experiment_name", "default")
        identify(c, memo)
        if c["case_id"] not in seen:
            seen.add(c["case_id"])
            out.append(c)
    return out


def identify(case: dict, memo: dict | None = None) -> None:
    """Validate one case (ParameterError before any work) and give it its id and the key
    of the data it shares with other cases (``memo``: see :func:`grid.identity_json`)."""
    family = family_of(case)
    family.validate(case)
    case["case_id"] = grid.case_id(case, memo)
    case["shared_key"] = family.shared_key(case)


def context_for(store: "Store | None", progress: bool = True) -> RunContext:
    """Where families keep what they prepare once (stiffness tables, FE modal bases): under
    the store, one folder per physics version (so nothing other code computed is reused),
    with this machine's cache of small entries behind it (:class:`~.cache.LayeredCache`: a
    new store on a line reuses its stiffness table); in this process without a store."""
    from .cache import DirectoryCache, LayeredCache, MemoryCache, machine_cache_folder
    from .provenance import physics_version

    if store is None:
        return RunContext(cache=MemoryCache(), progress=progress)
    machine = machine_cache_folder()
    return RunContext(cache=LayeredCache(DirectoryCache(store.path / "cache" / physics_version()),
                                         None if machine is None else DirectoryCache(machine / physics_version())),
                      progress=progress)


def warn(cases: list[dict]) -> None:
    for family in {family_of(c) for c in cases}:
        for line in family.warnings([c for c in cases if family_of(c) is family]):
            print(f"warning: {line}", file=sys.stderr)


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
    return run_cases(prepare(cfg), cfg, out_dir)


def run_cases(cases: list[dict], cfg: dict, out_dir: Path | None = None) -> pd.DataFrame:
    """Run (or resume) validated cases (:func:`prepare`, :func:`identify`) with the store,
    parallel and assessment settings of ``cfg``; one row per case (per pantograph)."""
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
        if out_dir is not None and family_of(c).sweep_figures and store_cfg.get("figures", True):
            c["figure_dir"] = str(Path(out_dir) / "figures")
    par = cfg.get("parallel", {})
    runner = Runner(context_for(store, bool(par.get("progress", True))))
    runner.prepare(todo)  # shared data once, then every check that needs it: nothing written yet
    warn(cases)
    runner.warm_up(todo)  # every check passed: kernels, modal bases, caches
    writer = _Writer(store, want_ts, float(store_cfg.get("flush_seconds", 5.0)))
    costs = [grid_steps(c) for c in todo]
    chunked = chunks(todo, costs, float(par.get("chunk_steps", 5e5)), int(par.get("n_jobs", 1))) if todo else []
    interrupted = False
    previous = signal.getsignal(signal.SIGINT)
    import_in_background()  # the store's writer, while the kernels run
    try:
        execute(chunked, runner.shared, runner.context, par, writer, record_timeseries=want_ts, cost_total=sum(costs))
        import pandas  # noqa: F401 - the writer's, loaded meanwhile: waited for here, where Ctrl-C still counts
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


def grid_steps(case: dict) -> float:
    """Integration steps of a case (its cost, for load balancing)."""
    return family_of(case).cost(case)


def with_assessment(df: pd.DataFrame, cfg: dict) -> pd.DataFrame:
    """Rows of assessed families get the EN 50367 / TSI verdicts (computed from the stored
    statistics with the configured criteria, so a change of criteria never leaves a stale
    verdict)."""
    import pandas as pd

    from ..models import families

    assessed = {f.name for f in families() if f.assessed}
    if df.empty or not cfg.get("assessment") or "model_family" not in df:
        return df
    mask = df["model_family"].isin(assessed)
    if not mask.any():
        return df
    from .verdicts import assessment_columns

    done = assessment_columns(df[mask], cfg["assessment"])
    return pd.concat([done, df[~mask]], ignore_index=True) if (~mask).any() else done


def _result_table(cases, store, writer, out_dir, cfg):
    import pandas as pd

    ids = [c["case_id"] for c in cases]
    if store is not None:
        df = store.load(experiment=cases[0]["experiment"]) if cases else pd.DataFrame()
    else:
        df = pd.DataFrame(writer.memory)
    df = df[df["case_id"].isin(ids)] if len(df) else df
    if len(df):
        df = with_assessment(df, cfg)
        order = ["model", "speed_kmh", "config_json"] + (["pantograph_index"] if "pantograph_index" in df else [])
        df = df.sort_values(order).reset_index(drop=True)
    if out_dir is not None:
        atomic_write_parquet(df, Path(out_dir) / "sweep.parquet")
    return df
