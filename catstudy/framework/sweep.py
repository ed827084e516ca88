"""A sweep, each step once: config -> cases (validated by their model family, with ids) ->
what the store lacks -> the data the cases share (stiffness tables, modal bases), prepared
once -> every case checked -> run (in parallel) -> store -> table."""
from __future__ import annotations

import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ParameterError
from ..models import RunContext, family_of
from . import grid
from .execute import Runner, SweepInterrupted, chunks, execute, import_in_background, worker_count
from .inputs import pin_inputs
from .provenance import code_provenance
from .store import Store, atomic_write_parquet

if TYPE_CHECKING:
    import pandas as pd


FAMILY_MEMO = "family memo"  #: the key (with the family's name) of a family's part of the memo of identify


def prepare(cfg: dict, memos: dict | None = None) -> list[dict]:
    """Expanded, validated cases with their ids; raises ParameterError before any work.
    ``memos``: given a dict, gets each family's memo of the validation ({family name: memo},
    for :func:`run_cases` of these cases)."""
    seen, out, memo = set(), [], {}
    for c in grid.expand(cfg):
        c["experiment"] = cfg.get("experiment_name", "default")
        identify(c, memo)
        if c["case_id"] not in seen:
            seen.add(c["case_id"])
            out.append(c)
    if memos is not None:
        memos.update({k[1]: v for k, v in memo.items() if isinstance(k, tuple) and k[0] == FAMILY_MEMO})
    return out


def identify(case: dict, memo: dict | None = None) -> None:
    """Validate one case (ParameterError before any work) and give it its id and the key
    of the data it shares with other cases; the files it reads enter its config absolute
with their digests first (:func:`~.inputs.pin_inputs`). ``memo``: kept by the caller for one pass over
    the cases of one expansion of a grid, while they live (:func:`grid.identity_json`; each
    family keeps its own part, :meth:`~catstudy.models.ModelFamily.validate_in_grid`)."""
    memo = {} if memo is None else memo
    pin_inputs(case, memo)  # the files it reads: absolute, with their digests, before anything reads them
    family = family_of(case)
    mine = memo.setdefault((FAMILY_MEMO, family.name), {})
    family.validate_in_grid(case, mine)
    case["case_id"] = grid.case_id(case, memo)
    case["shared_key"] = family.shared_key_in_grid(case, mine)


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
    """Collects finished rows and writes them at least every ``flush_s`` seconds; keeps
    what it wrote (``frames``, the case ids in ``written``) for the result table."""

    def __init__(self, store: Store | None, want_ts: bool, flush_s: float):
        self.store, self.want_ts, self.flush_s = store, want_ts, flush_s
        self.pending, self.memory, self.frames, self.written = [], [], [], set()
        self.last = time.monotonic()

    def __call__(self, results):
        rows = [r for r, _ in results]
        if self.store is None:
            self.memory.extend(rows)
            self.written.update(r["case_id"] for r in rows)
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
            import pandas as pd

            df = pd.DataFrame(self.pending)
            self.store.write_frame(df)
            self.frames.append(df)
            self.written.update(df["case_id"])
            self.pending.clear()
        self.last = time.monotonic()

    @property
    def saved(self) -> int:
        """Cases kept so far (an FE case has a row per pantograph)."""
        return len(self.written)

    def rows(self, case_ids: list[str]) -> pd.DataFrame | None:
        """The rows of ``case_ids`` as the store would give them back, if this writer wrote
        every one of them (None: read the store)."""
        import pandas as pd

        from .store import one_row_each

        wanted = set(case_ids)
        if self.store is None:
            df = pd.DataFrame(self.memory)
        elif self.frames and self.written.issuperset(wanted):
            df = pd.concat(self.frames, ignore_index=True) if len(self.frames) > 1 else self.frames[0]
            if len(df) > len(self.written):  # several rows of one case (pantographs), or one case twice
                df = one_row_each(df)
        else:
            return None
        return df if self.written == wanted or not len(df) else df[df["case_id"].isin(wanted)]


def run_sweep(cfg: dict, out_dir: Path | None = None) -> pd.DataFrame:
    """Run (or resume) a sweep; returns one row per case of this sweep."""
    memos: dict = {}
    check_output(cfg)
    return run_cases(prepare(cfg, memos), cfg, out_dir, memos)


def run_cases(cases: list[dict], cfg: dict, out_dir: Path | None = None, memos: dict | None = None) -> pd.DataFrame:
    """Run (or resume) validated cases (:func:`prepare`, :func:`identify`) with the store,
    parallel and assessment settings of ``cfg``; one row per case (per pantograph).
    ``memos``: the families' memos of their validation (:func:`prepare`)."""
    check_output(cfg)
    store_cfg = cfg.get("store", {})
    want_ts = bool(store_cfg.get("timeseries", False))
    store = Store.of(store_cfg)
    if store is not None:
        store.check_writable()
    if out_dir is not None:
        Store.check_folder(Path(out_dir), "hydra.run.dir")
    todo = _todo(cases, store, want_ts)
    prov = code_provenance()
    for c in todo:
        c["provenance"] = prov
    if out_dir is not None:
        for c in drawn(todo, figure_count(store_cfg.get("figures", FIGURES_DEFAULT))):
            c["figure_dir"] = str(Path(out_dir) / "figures")
    par = cfg.get("parallel", {})
    runner = Runner(context_for(store, bool(par.get("progress", True))))
    runner.prepare(todo, memos)  # shared data once, then every check that needs it: nothing written yet
    warn(cases)
    runner.warm_up(todo)  # every check passed: kernels, modal bases, caches
    writer = _Writer(store, want_ts, float(store_cfg.get("flush_seconds", 5.0)))
    costs = [grid_steps(c) for c in todo]
    chunked = chunks(todo, costs, float(par.get("chunk_steps", 5e5)), worker_count(int(par.get("n_jobs", -1)))) if todo else []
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
    if store is not None and todo:
        try:
            _compact_if_many(store, todo[0]["experiment"])
        except KeyboardInterrupt:  # every row is already saved; the compaction resumes with the next sweep
            raise SweepInterrupted(writer.saved) from None
    return _result_table(cases, store, writer, out_dir, cfg)


FIGURES_DEFAULT = 2  #: store.figures: a sweep draws the figures of this many of its cases unless told otherwise


def figure_count(value) -> int | None:
    """The number of cases ``store.figures`` asks a sweep to draw (None: every case);
    ParameterError for anything but all/none, true/false or a count >= 0."""
    if value is True or value == "all":
        return None
    if value is False or value is None or value == "none":
        return 0
    if isinstance(value, int) and value >= 0:
        return value
    raise ParameterError("store.figures", value, "must be all, none or the number of cases to draw (e.g. 2: the "
                                                 "first and the last)")


def drawn(cases: list[dict], count: int | None) -> list[dict]:
    """The cases of a family that draws per case (FE) whose figures a sweep draws: all, or
    ``count`` of them spread evenly over the sweep's order (first and last included)."""
    drawable = [c for c in cases if family_of(c).sweep_figures]
    if count is None or count >= len(drawable):
        return drawable
    if count == 0:
        return []
    import numpy as np

    return [drawable[i] for i in np.unique(np.linspace(0, len(drawable) - 1, count).round().astype(int))]


def check_output(cfg: dict) -> None:
    """What a sweep writes and prints (store.figures, sweep.print), before any work."""
    figure_count(cfg.get("store", {}).get("figures", FIGURES_DEFAULT))
    shown = (cfg.get("sweep") or {}).get("print", "summary")
    if shown not in ("summary", "all"):
        raise ParameterError("sweep.print", shown, "must be summary or all")


def _compact_if_many(store: Store, experiment: str) -> None:
    from .compaction import compact_if_many

    for c in compact_if_many(store, experiment):
        print(f"store: {c.files_in} part files of {c.folder.relative_to(store.path)} compacted into {c.files_out}",
              file=sys.stderr)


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
    df = writer.rows(ids)  # a sweep that ran every case itself need not read them back
    writer.frames.clear()  # the parts are in df now: one copy of the rows, not two
    if df is None:
        df = store.load(experiment=cases[0]["experiment"]) if cases else pd.DataFrame()
        df = df[df["case_id"].isin(ids)] if len(df) else df
    if len(df):
        df = with_assessment(df, cfg)
        order = ["model", "speed_kmh", "config_json"] + (["pantograph_index"] if "pantograph_index" in df else [])
        df = df.sort_values(order, ignore_index=True)
    if out_dir is not None:
        atomic_write_parquet(df, Path(out_dir) / "sweep.parquet")
    return df
