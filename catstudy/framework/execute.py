"""Running cases: one case -> one row (statistics, parameters, provenance); chunked
parallel execution with joblib (loky, dask), results handed back as they come.

Workers keep no module-level state (loky reuses them between jobs).
"""
from __future__ import annotations

import itertools
import os
import signal
import sys
import threading
import time
from contextlib import contextmanager
from datetime import datetime, timezone

import numpy as np

from ..errors import ParameterError
from ..models import RunContext, family_of, grid_memo, register_family
from .grid import identity_json, param_columns
from .provenance import code_provenance

BACKENDS = ("auto", "threads", "loky", "dask", "sequential")
SMALL_SWEEP_STEPS = 2e5  #: below this many integration steps a sweep runs in this thread (no pool to start)
#: how many processes of one run share this machine's cores at once (the jobs of a Hydra multirun
#: on the joblib launcher, set by the CLI for them; test workers): parallel.n_jobs=-1 takes its share
SHARING_PROCESSES_ENV = "CATSTUDY_SHARING_PROCESSES"
PROGRESS_LINE_S = 10.0  #: a sweep whose stderr is not a terminal says how far it is this often
THREAD_TASKS_IN_FLIGHT = 4  #: cases queued per thread (more: the rows of every finished case held at once)
WORKER_KINDS = {"threads": "threads", "loky": "loky processes", "dask": "dask workers"}


class Terminated(KeyboardInterrupt):
    """SIGTERM (what SLURM and most schedulers send), raised in the main thread."""


def raise_terminated(signum, frame):
    raise Terminated(signal.Signals(signum).name)


class WorkerVersionError(RuntimeError):
    """A worker runs other physics code than the process that submitted the sweep."""


class SweepInterrupted(Exception):
    """Raised after an interrupt (Ctrl-C, SIGTERM) once what was done is saved."""

    def __init__(self, saved: int):
        self.saved = saved
        super().__init__(f"interrupted: {saved} cases saved, rerun to resume")


def row_of(case: dict, stats: dict, steps: int, wall: float, started, provenance: dict,
           memo: dict | None = None) -> dict:
    family = family_of(case)
    row = {"case_id": case["case_id"], "experiment": case["experiment"], "model": case["model"],
           **family.label_columns(case), "speed_kmh": float(case["speed_kmh"]), **stats}
    row.update(param_columns(case, memo))
    row.update({"solver": case["solver"]["name"], "steps": int(steps),
                **provenance,
                "config_json": case.get("identity_json") or identity_json(case),
                "started_at_utc": started.isoformat(), "finished_at_utc": datetime.now(timezone.utc).isoformat(),
                "wall_time_s": wall})
    if "trial" in case:
        row["trial"] = int(case["trial"])
    if "study_name" in case:  # a study's trial: which study asked for it
        row["study_name"] = str(case["study_name"])
    return row


def run_case_rows(case: dict, shared, context: RunContext, record: bool = False, memo: dict | None = None):
    """Simulate one validated case with its family; returns (rows, run): one row per
    pantograph, the leading one first, stamped with this process's provenance; a case
    submitted by a process on other physics code (``case["provenance"]``) is refused."""
    prov = code_provenance()  # this process's own: a worker on other code never stamps the submitter's
    expected = (case.get("provenance") or {}).get("physics_version")
    if expected is not None and expected != prov["physics_version"]:
        raise WorkerVersionError(f"a worker runs physics version {prov['physics_version']}, the sweep was submitted "
                                 f"with {expected}: install the same catstudy on every worker")
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    try:
        run = family_of(case).run(case, shared, context, record)
    except SystemError as e:
        interrupt = interrupt_behind(e)
        if interrupt is None:
            raise
        raise interrupt from None
    wall = time.perf_counter() - t0
    return [row_of(case, s, run.steps, wall, started, prov, memo) for s in run.stats], run


def interrupt_behind(error: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C (or SIGTERM) that ``error`` stands for: a compiled kernel that calls back
    into Python while an interrupt is pending returns a SystemError ("returned a result with
    an exception set") caused by it; None for any other error."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return error
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return None


class Runner:
    """Runs validated cases in this process (the studies' trials): each family's shared
    data is prepared once per key, on first need."""

    def __init__(self, context: RunContext | None = None):
        self.context = context or RunContext(progress=False)
        self.shared: dict = {}

    def prepare(self, cases: list[dict], memos: dict | None = None) -> dict:
        """The shared data of ``cases`` (computed where missing) and the checks that need it;
        ``memos``: {family name: its memo of the pass that validated these cases} (:func:`~.sweep.prepare`)."""
        by_family: dict = {}
        for c in cases:
            key = (family_of(c).name, c["shared_key"])
            if key not in self.shared:
                by_family.setdefault(family_of(c), []).append(c)
        for family, todo in by_family.items():
            for k, v in family.prepare_shared(todo, self.context).items():
                self.shared[(family.name, k)] = v
        checked: dict = {}  # one memo per family for this pass over the cases, then kept for their runs
        for c in cases:
            family = family_of(c)
            memo = checked.get(family.name)
            if memo is None:
                memo = checked[family.name] = grid_memo(self.context, family, new=(memos or {}).get(family.name, {}))
            family.check_in_grid(c, self.shared_of(c), memo)
        return self.shared

    def shared_of(self, case: dict):
        return self.shared.get((family_of(case).name, case["shared_key"]))

    def warm_up(self, cases: list[dict]) -> None:
        """Each family's warm-up for its cases (after the checks; may write the cache)."""
        for family in families_of(cases):
            family.warm_up([c for c in cases if family_of(c) is family], self.context)

    def run(self, case: dict, record: bool = False):
        """(rows, run) of one case (its shared data prepared and warmed up if needed)."""
        if (family_of(case).name, case["shared_key"]) not in self.shared:
            self.prepare([case])
            self.warm_up([case])
        return run_case_rows(case, self.shared_of(case), self.context, record)


def families_of(cases: list[dict]) -> list:
    out = []
    for c in cases:
        f = family_of(c)
        if f not in out:
            out.append(f)
    return out


def _die_with_parent() -> None:
    """A worker ends when the process that started it dies (even by SIGKILL), Linux only."""
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() == 1:
        os._exit(1)


def run_chunk(cases: list[dict], shared: dict, context: RunContext, record_timeseries: bool = False,
              in_worker: bool = False, families: dict | None = None, memo: dict | None = None) -> list:
    """Worker entry point: (row, timeseries-or-None) per case. ``shared``: {(family name,
    shared key): data}; ``families``: the families by name, shipped with the chunk so that a
    worker runs what the submitting process registered; ``memo``: the columns of each config
    section the cases share (:func:`~.grid.param_columns`; one per chunk unless given)."""
    if in_worker:
        _die_with_parent()
    if families:
        for f in families.values():
            register_family(f)
    out, memo = [], ({} if memo is None else memo)
    for case in cases:
        family = family_of(case)
        rows, run = run_case_rows(case, shared.get((family.name, case["shared_key"])), context,
                                  record=record_timeseries, memo=memo)
        if case.get("figure_dir"):
            family.draw(run, case, case["figure_dir"])
        ts = run.timeseries() if record_timeseries else None
        out.extend((row, ts if i == 0 else None) for i, row in enumerate(rows))
    return out


def chunks(cases: list[dict], costs, target_steps: float, n_jobs: int) -> list[list[dict]]:
    """Split cases into tasks of about ``target_steps`` integration steps (and at least
    8 tasks per worker when there is enough work), longest first for load balance."""
    costs = np.asarray(costs, float)
    total = costs.sum()
    target = min(target_steps, total / max(8 * n_jobs, 1)) if n_jobs > 1 else target_steps
    order = np.argsort(-costs, kind="stable")
    out, cur, acc = [], [], 0.0
    for i in order:
        cur.append(cases[i])
        acc += costs[i]
        if acc >= target:
            out.append(cur)
            cur, acc = [], 0.0
    if cur:
        out.append(cur)
    return out


def check_parallel(parallel: dict) -> None:
    backend = parallel.get("backend", "auto")
    if backend not in BACKENDS:
        raise ParameterError("parallel.backend", backend, f"must be one of {', '.join(BACKENDS)}")
    if backend == "dask" and not parallel.get("scheduler"):
        raise ParameterError("parallel.scheduler", parallel.get("scheduler"),
                             "the dask backend needs a scheduler address")
    n = parallel.get("n_jobs", -1)
    if not isinstance(n, int) or isinstance(n, bool) or n == 0 or n < -1:
        raise ParameterError("parallel.n_jobs", n, "must be a positive integer or -1 (all cores)")


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


_sharing_lock = threading.Lock()
_sharing_threads = [1]  #: threads of this process that may each run a sweep at once (sharing_cores)


@contextmanager
def sharing_cores(threads: int):
    """Sweeps started inside run in one of ``threads`` threads that run at once (Optuna's
    trials with optimize.n_jobs): with parallel.n_jobs=-1 each takes its share of the cores."""
    threads = max(1, int(threads))
    with _sharing_lock:
        _sharing_threads[0] *= threads
    try:
        yield
    finally:
        with _sharing_lock:
            _sharing_threads[0] //= threads


def sharing_processes() -> int:
    """Processes sharing the cores (:data:`SHARING_PROCESSES_ENV`, 1 when unset)."""
    value = os.environ.get(SHARING_PROCESSES_ENV, "1")
    if not value.isdigit() or int(value) < 1:
        raise ParameterError(SHARING_PROCESSES_ENV, value, "must be a positive integer (processes sharing the cores)")
    return int(value)


def worker_count(n_jobs: int, available: int | None = None, processes: int | None = None,
                 threads: int | None = None) -> int:
    """The workers of a sweep: ``n_jobs`` as given, or for -1 this process's share of the
    ``available`` cores (its affinity) among the ``processes`` (multirun jobs) and
    ``threads`` (Optuna trials) that run sweeps at once, at least 1."""
    if n_jobs != -1:
        return int(n_jobs)
    available = cores() if available is None else available
    processes = sharing_processes() if processes is None else processes
    threads = _sharing_threads[0] if threads is None else threads
    return max(1, available // (processes * threads))


def choose_backend(chunked: list[list[dict]], costs_total: float, parallel: dict) -> tuple[str, int]:
    """(backend, workers): ``auto`` runs a small sweep (or one chunk, or n_jobs=1) in this
    thread, a sweep whose every family releases the GIL in threads (no process to start),
    any other in loky processes."""
    check_parallel(parallel)
    n = worker_count(int(parallel.get("n_jobs", -1)))
    backend = parallel.get("backend", "auto")
    if backend in ("threads", "loky") and (n == 1 or len(chunked) <= 1):
        return "sequential", 1
    if backend != "auto":
        return backend, n
    if n == 1 or len(chunked) <= 1 or costs_total < SMALL_SWEEP_STEPS:
        return "sequential", 1
    nogil = all(family_of(c).releases_gil for ch in chunked for c in ch)
    return ("threads" if nogil else "loky"), n


def stop_workers() -> None:
    """Stop the loky workers of this process (after an interrupt: none is left behind)."""
    _stop_loky_workers()


def _stop_loky_workers() -> None:
    try:
        from joblib.externals.loky import get_reusable_executor

        get_reusable_executor().shutdown(wait=False, kill_workers=True)
    except Exception:  # noqa: BLE001 - best effort on the way out
        pass


def _sequential(chunked, shared, context, record, on_result, bar):
    memo: dict = {}  # one for every chunk: their cases live until this returns
    for ch in chunked:
        res = run_chunk(ch, shared, context, record, memo=memo)
        on_result(res)
        bar(res)


def run_in_threads(chunked, shared, context, record, on_result, bar, n):
    """Cases in a thread pool: the kernels release the GIL, and nothing is pickled or
    started. Each finished case is queued by its thread (the main thread waits on one queue,
    not on every pending future) and the section columns are built once for all threads.
    On an interrupt, pending cases are cancelled and running ones finish."""
    import queue
    from concurrent.futures import ThreadPoolExecutor

    done: queue.SimpleQueue = queue.SimpleQueue()
    memo: dict = {}  # the chunks' cases (and so their sections' ids) live until this returns
    pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="catstudy")
    todo = (case for ch in chunked for case in ch)
    pending = 0

    def submit(count):  # one case per task: nothing to amortise in a thread, and the last tasks end together
        nonlocal pending
        for case in itertools.islice(todo, count):
            pool.submit(run_chunk, [case], shared, context, record, memo=memo).add_done_callback(done.put)
            pending += 1

    try:  # a few tasks per thread in flight: a finished case's rows are held only until handed on
        submit(THREAD_TASKS_IN_FLIGHT * n)
        while pending:
            res = _next_done(done).result()
            pending -= 1
            submit(1)
            on_result(res)
            bar(res)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _next_done(done):
    """The next finished future of ``done``, waited for in short steps: the main thread
    stays interruptible."""
    import queue

    while True:
        try:
            return done.get(timeout=0.2)
        except queue.Empty:
            pass


def _joblib(chunked, shared, context, record, on_result, bar, backend, n, parallel, families):
    from joblib import Parallel, delayed, parallel_config

    client = None
    if backend == "dask":
        from dask.distributed import Client

        client = Client(parallel["scheduler"])
    try:
        cfg = dict(backend=backend, n_jobs=n)
        if backend == "loky":
            cfg["inner_max_num_threads"] = 1
        with parallel_config(**cfg):
            gen = Parallel(return_as="generator_unordered")(
                delayed(run_chunk)(ch, shared, context, record, True, families) for ch in chunked)
            for res in gen:
                on_result(res)
                bar(res)
    except BaseException:
        if backend == "loky":
            _stop_loky_workers()
        raise
    finally:
        if client is not None:
            client.close()


class ProgressLines:
    """A sweep's progress where stderr is not a terminal (a log, a batch job): a line every
    :data:`PROGRESS_LINE_S` seconds with the rate and the time left, in place of a bar."""

    def __init__(self, total: int, shown: bool, every_s: float | None = None, clock=time.monotonic):
        self.total, self.shown, self.done, self.clock = total, shown, 0, clock
        self.every_s = PROGRESS_LINE_S if every_s is None else every_s
        self.started = self.last = clock()

    def update(self, n: int) -> None:
        self.done += n
        now = self.clock()
        if self.shown and now - self.last >= self.every_s and self.done < self.total:
            self.last = now
            rate = self.done / max(now - self.started, 1e-9)
            print(f"sweep: {self.done} of {self.total} cases, {rate:.1f} cases/s, "
                  f"{(self.total - self.done) / rate:.0f} s left", file=sys.stderr, flush=True)

    def close(self) -> None:
        pass


def execute(chunked: list[list[dict]], shared: dict, context: RunContext, parallel: dict, on_result,
            record_timeseries=False, cost_total: float = float("inf")) -> str:
    """Run the chunks (their families warmed up: :meth:`Runner.warm_up`);
    ``on_result(list_of_(row, ts))`` is called in this process as each chunk finishes (so
    results are stored as they come). Returns the backend used."""
    from tqdm import tqdm

    backend, n = choose_backend(chunked, cost_total, parallel)
    cases = [c for ch in chunked for c in ch]
    families = {f.name: f for f in families_of(cases)}
    total = len(cases)
    if backend != "sequential":
        print(f"sweep: {total} cases on {n} {WORKER_KINDS[backend]}", file=sys.stderr, flush=True)
    shown = bool(parallel.get("progress", True)) and total > 0
    bar = (tqdm(total=total, unit="case", smoothing=0.1, dynamic_ncols=True) if shown and sys.stderr.isatty()
           else ProgressLines(total, shown))

    def advance(res):  # a chunk's (row, ts) list: count cases, not rows
        bar.update(sum(1 for row, _ in res if row.get("pantograph_index", 0) == 0))

    try:
        if backend == "sequential":
            _sequential(chunked, shared, context, record_timeseries, on_result, advance)
        elif backend == "threads":
            run_in_threads(chunked, shared, context, record_timeseries, on_result, advance, n)
        else:
            _joblib(chunked, shared, context, record_timeseries, on_result, advance, backend, n, parallel, families)
    finally:
        bar.close()
    return backend


#: what a sweep needs once its cases are done: the store's Parquet writer and reader
AFTER_RUN_MODULES = ("pandas", "pyarrow.parquet", "pyarrow.pandas_compat", "pandas.core.arrays.arrow.extension_types")


def import_in_background(modules=AFTER_RUN_MODULES) -> threading.Thread | None:
    """Import ``modules`` in a daemon thread, so that the half second pandas and pyarrow take
    to load runs while the kernels run (they release the GIL) instead of after them. Nothing
    is started when all are loaded; an import that fails here is left for the code that needs
    it to raise."""
    import importlib
    import sys

    missing = [m for m in modules if m not in sys.modules]
    if not missing:
        return None

    def load():
        for m in missing:
            try:
                importlib.import_module(m)
            except Exception:  # noqa: BLE001 - the code that needs it reports it
                pass

    thread = threading.Thread(target=load, name="catstudy-preload", daemon=True)
    thread.start()
    return thread
