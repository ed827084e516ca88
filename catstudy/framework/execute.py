"""Running cases: one case -> one row (statistics, parameters, provenance); chunked
parallel execution with joblib (loky, dask), results handed back as they come.

Workers keep no module-level state (loky reuses them between jobs).
"""
from __future__ import annotations

import os
import signal
import time
from datetime import datetime, timezone

import numpy as np

from ..dynamics.profile import StiffnessProfile
from ..errors import ParameterError
from . import build, solvers
from .grid import identity, param_columns
from .provenance import code_provenance

BACKENDS = ("loky", "dask", "sequential")


class Terminated(KeyboardInterrupt):
    """SIGTERM (what SLURM and most schedulers send), raised in the main thread."""


def raise_terminated(signum, frame):
    raise Terminated(signal.Signals(signum).name)


class SweepInterrupted(Exception):
    """Raised after an interrupt (Ctrl-C, SIGTERM) once what was done is saved."""

    def __init__(self, saved: int):
        self.saved = saved
        super().__init__(f"interrupted: {saved} cases saved, rerun to resume")


def with_peak_to_peak(stats: dict) -> dict:
    """The statistics with ``f_p2p_N`` = max - min when the solver does not give it (FE)."""
    if "f_p2p_N" not in stats and "f_max_N" in stats and "f_min_N" in stats:
        return {**stats, "f_p2p_N": float(stats["f_max_N"] - stats["f_min_N"])}
    return stats


def row_of(case: dict, stats: dict, steps: int, wall: float, started, provenance: dict) -> dict:
    row = {"case_id": case["case_id"], "experiment": case["experiment"], "model": case["model"],
           "stiffness_model": case["stiffness"]["name"], "contact_model": build.contact_name(case),
           "contact_unilateral": build.contact_unilateral(case), "speed_kmh": float(case["speed_kmh"]),
           **with_peak_to_peak(stats)}
    row.update(build.wave_speed_columns(case))
    row.update(param_columns(case))
    row.update({"solver": case["solver"]["name"], "dt_s": float(case["solver"]["dt"]), "steps": int(steps),
                **provenance,
                "config_json": build.canonical_json(identity(case)),
                "started_at_utc": started.isoformat(), "finished_at_utc": datetime.now(timezone.utc).isoformat(),
                "wall_time_s": wall})
    if "trial" in case:
        row["trial"] = int(case["trial"])
    return row


def run_case_rows(case: dict, prepared, record: bool = False):
    """Simulate one case; returns (rows, result): one row per pantograph (the FE model may
    carry several), the leading one first. Provenance is the case's own (set by the
    submitting process) or, when absent, this process's."""
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    res = solvers.run_physics(case, prepared, record)
    wall = time.perf_counter() - t0
    prov = case.get("provenance") or code_provenance()
    every = getattr(res, "all_stats", [res.stats])
    return [row_of(case, s, res.steps, wall, started, prov) for s in every], res


def run_case(case: dict, prepared, record: bool = False):
    """Simulate one case; returns (row of the leading pantograph, result)."""
    rows, res = run_case_rows(case, prepared, record)
    return rows[0], res


def profile_of(case: dict, profiles: dict) -> StiffnessProfile | None:
    """The case's stiffness profile from the plain arrays shipped to workers."""
    entry = profiles.get(case.get("profile_key"))
    if entry is None:
        return None
    x, k, period, label = entry
    return StiffnessProfile(np.asarray(x), np.asarray(k), period, label)


def _prepared(case: dict, profiles: dict, models: dict):
    """What the solver needs besides the case: the stiffness profile (1-dof) or the assembled
    FE catenary, assembled once per chunk and shared by its cases (``models`` is local)."""
    if not build.is_fe(case):
        return profile_of(case, profiles)
    from . import build_fe

    key = build_fe.model_key(case)
    if key not in models:
        models[key] = build_fe.assemble(case)
    return models[key]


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


def run_chunk(cases: list[dict], profiles: dict, record_timeseries: bool = False, in_worker: bool = False) -> list:
    """Worker entry point: (row, timeseries-or-None) per case."""
    if in_worker:
        _die_with_parent()
    out, models = [], {}
    for case in cases:
        rows, res = run_case_rows(case, _prepared(case, profiles, models), record=record_timeseries)
        if case.get("figure_dir") and hasattr(res, "result"):
            from .figures import fe_case_figure

            fe_case_figure(res.result, case, case["figure_dir"])
        ts = res.timeseries() if record_timeseries else None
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


def warm_up() -> None:
    """Compile (or load from the numba cache) the kernel in this process."""
    from ..dynamics.contact import contact_model
    from ..dynamics.pantograph import PantographParams
    from ..dynamics.simulate import SimulationSettings, System, simulate

    s = System(PantographParams(6.5, 120, 39000, 8.5, 30, 0, 54), StiffnessProfile.constant(3000.0, 50.0),
               contact_model("lagrange"))
    simulate(s, SimulationSettings(400.0, spans=1, transient_spans=0, dt=1e-3))


def check_parallel(parallel: dict) -> None:
    backend = parallel.get("backend", "loky")
    if backend not in BACKENDS:
        raise ParameterError("parallel.backend", backend, f"must be one of {', '.join(BACKENDS)}")
    if backend == "dask" and not parallel.get("scheduler"):
        raise ParameterError("parallel.scheduler", parallel.get("scheduler"),
                             "the dask backend needs a scheduler address")
    n = parallel.get("n_jobs", 1)
    if not isinstance(n, int) or n == 0 or n < -1:
        raise ParameterError("parallel.n_jobs", n, "must be a positive integer or -1 (all cores)")


def _stop_loky_workers() -> None:
    try:
        from joblib.externals.loky import get_reusable_executor

        get_reusable_executor().shutdown(wait=False, kill_workers=True)
    except Exception:  # noqa: BLE001 - best effort on the way out
        pass


def execute(chunked: list[list[dict]], profiles: dict, parallel: dict, on_result, record_timeseries=False,
            needs_kernel: bool = True) -> None:
    """Run the chunks; ``on_result(list_of_(row, ts))`` is called in this process as
    each chunk finishes (so results are stored as they come)."""
    from joblib import Parallel, delayed, parallel_config
    from tqdm import tqdm

    check_parallel(parallel)
    n_jobs = int(parallel.get("n_jobs", 1))
    backend = parallel.get("backend", "loky")
    if needs_kernel:
        warm_up()
    total = sum(len(c) for c in chunked)
    bar = tqdm(total=total, unit="case", disable=not parallel.get("progress", True) or total == 0,
               smoothing=0.1, dynamic_ncols=True)
    try:
        if backend == "sequential" or (n_jobs == 1 and backend == "loky"):
            for ch in chunked:
                on_result(run_chunk(ch, profiles, record_timeseries))
                bar.update(len(ch))
            return
        client = None
        if backend == "dask":
            from dask.distributed import Client

            client = Client(parallel["scheduler"])
        try:
            cfg = dict(backend=backend, n_jobs=n_jobs)
            if backend == "loky":
                cfg["inner_max_num_threads"] = 1
            with parallel_config(**cfg):
                gen = Parallel(return_as="generator_unordered")(
                    delayed(run_chunk)(ch, profiles, record_timeseries, True) for ch in chunked)
                for res in gen:
                    on_result(res)
                    bar.update(sum(1 for row, _ in res if row.get("pantograph_index", 0) == 0))  # cases, not rows
        except BaseException:
            if backend == "loky":
                _stop_loky_workers()
            raise
        finally:
            if client is not None:
                client.close()
    finally:
        bar.close()


def limit_blas_threads() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(var, "1")
