"""Grids of cases: expansion (speeds x models x list-valued parameters), chunked
parallel execution with joblib (loky, dask) and the rows they produce."""
from __future__ import annotations

import itertools
import json
import os
import subprocess
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .. import __version__
from ..dynamics.profile import StiffnessProfile
from ..dynamics.simulate import simulate, step_counts
from ..errors import ParameterError
from . import build

CASE_KEYS = ("model", "speed_kmh", "catenary", "pantograph", "stiffness", "contact", "solver", "simulation")
UNITS = {
    "span": "m", "droppers": "m", "system_height": "m", "presag": "m", "gravity": "m_per_s2",
    "tension": "N", "linear_mass": "kg_per_m", "clamp_mass": "kg", "support_stiffness": "N_per_m",
    "m_c": "kg", "c_c": "N_s_per_m", "F_c": "N", "m1": "kg", "m2": "kg", "c1": "N_s_per_m", "c2": "N_s_per_m",
    "k1": "N_per_m", "k2": "N_per_m", "F1": "N", "F2": "N", "F2_amplitude": "N", "F2_frequency": "Hz",
    "load": "N", "k_max": "N_per_m", "k_min": "N_per_m", "k0": "N_per_m", "dt": "s",
    "contact.stiffness": "N_per_m", "contact.damping": "N_s_per_m", "points": "m",
}


def base_case(cfg: dict) -> dict:
    """The case config (physics + solver + simulation) of a resolved config dict."""
    case = {k: json.loads(json.dumps(cfg[k])) for k in CASE_KEYS if k in cfg}
    for part in ("catenary", "pantograph"):
        case[part].pop("provenance", None)
    case["model"] = cfg.get("model") or build.model_label(case)
    return case


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _set_path(case: dict, path: str, value) -> None:
    node = case
    parts = path.split(".")
    for p in parts[:-1]:
        if not isinstance(node, dict) or p not in node:
            raise ParameterError(f"grid.{path}", value, "is not a parameter of the case config")
        node = node[p]
    if parts[-1] not in node:
        raise ParameterError(f"grid.{path}", value, "is not a parameter of the case config")
    node[parts[-1]] = value


def expand(cfg: dict) -> list[dict]:
    """All cases of a sweep config: models x grid x speeds (grid zipped if ``grid_zip``)."""
    base = base_case(cfg)
    speeds = cfg.get("speeds_kmh") or []
    if not speeds:
        raise ParameterError("speeds_kmh", speeds, "needs at least one speed [km/h]")
    models = list(cfg.get("models") or [base["model"]])
    grid = _flatten(cfg.get("grid") or {})
    for k, v in grid.items():
        if not isinstance(v, (list, tuple)) or len(v) == 0:
            raise ParameterError(f"grid.{k}", v, "must be a non-empty list of values")
    keys = list(grid)
    if cfg.get("grid_zip"):
        lengths = {len(grid[k]) for k in keys}
        if len(lengths) > 1:
            raise ParameterError("grid_zip", True, f"zipped grid lists must have equal lengths, got {sorted(lengths)}")
        combos = list(zip(*[grid[k] for k in keys])) if keys else [()]
    else:
        combos = list(itertools.product(*[grid[k] for k in keys]))
    cases = []
    for label in models:
        mcase = build.apply_model(base, label) if cfg.get("models") else base
        for combo in combos:
            gcase = json.loads(json.dumps(mcase))
            for k, v in zip(keys, combo):
                _set_path(gcase, k, v)
            for v in speeds:
                case = json.loads(json.dumps(gcase))
                case["speed_kmh"] = float(v)
                case["grid"] = dict(zip(keys, combo))
                cases.append(case)
    return cases


def case_id(case: dict) -> str:
    return build.digest({k: case[k] for k in CASE_KEYS})


def case_steps(case: dict) -> int:
    return step_counts(build.settings(case), float(case["catenary"]["span"]))[0]


def param_columns(case: dict) -> dict:
    """Every parameter as a column, its unit in the name (lists as JSON)."""
    cols = {}
    for k, v in _flatten({k: case[k] for k in CASE_KEYS if k not in ("model", "speed_kmh")}).items():
        leaf = k.split(".")[-1]
        unit = UNITS.get(".".join(k.split(".")[-2:])) or UNITS.get(leaf)
        if k.startswith("contact.") and leaf in ("stiffness", "damping"):
            unit = UNITS["contact." + leaf]
        if k.startswith("stiffness.points") and not isinstance(v, list):
            unit = None
        name = f"{k}_{unit}" if unit else k
        cols[name] = json.dumps(v) if isinstance(v, (list, dict)) else v
    return cols


def run_case(case: dict, profile: StiffnessProfile, record: bool = False):
    """Simulate one case; returns (row, result)."""
    from ..dynamics.reference import simulate_reference

    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    sys_ = build.system(case, profile)
    st = build.settings(case, record=record)
    if case["solver"]["name"] == "reference":
        res = simulate_reference(sys_, st, rtol=case["solver"]["rtol"], atol=case["solver"]["atol"])
    else:
        res = simulate(sys_, st)
    wall = time.perf_counter() - t0
    row = {"case_id": case["case_id"], "experiment": case["experiment"], "model": case["model"],
           "speed_kmh": float(case["speed_kmh"]), **{k: res.stats[k] for k in res.stats}}
    row.update(param_columns(case))
    row.update({"solver": case["solver"]["name"], "dt_s": float(case["solver"]["dt"]), "steps": int(res.steps),
                "catstudy_version": __version__, "git_commit": case.get("git_commit", ""),
                "config_json": json.dumps({k: case[k] for k in CASE_KEYS}, sort_keys=True),
                "started_at_utc": started.isoformat(), "finished_at_utc": datetime.now(timezone.utc).isoformat(),
                "wall_time_s": wall})
    if "trial" in case:
        row["trial"] = int(case["trial"])
    return row, res


def profile_of(case: dict, profiles: dict) -> StiffnessProfile:
    """The case's stiffness profile from the plain arrays shipped to workers."""
    x, k, period, label = profiles[case["profile_key"]]
    return StiffnessProfile(np.asarray(x), np.asarray(k), period, label)


def run_chunk(cases: list[dict], profiles: dict, record_timeseries: bool = False) -> list:
    """Worker entry point: (row, timeseries-or-None) per case. No module-level state."""
    out = []
    for case in cases:
        row, res = run_case(case, profile_of(case, profiles), record=record_timeseries)
        out.append((row, res.timeseries() if record_timeseries else None))
    return out


def chunks(cases: list[dict], target_steps: float, n_jobs: int) -> list[list[dict]]:
    """Split cases into tasks of about ``target_steps`` integration steps (and at least
    8 tasks per worker when there is enough work), longest first for load balance."""
    costs = np.array([case_steps(c) for c in cases], float)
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


def git_commit() -> str:
    try:
        root = Path(__file__).resolve().parents[2]
        r = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        return r.stdout.strip() if r.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def warm_up() -> None:
    """Compile (or load from the numba cache) the kernel in this process."""
    from ..dynamics.contact import contact_model
    from ..dynamics.pantograph import PantographParams
    from ..dynamics.simulate import SimulationSettings, System

    s = System(PantographParams(6.5, 120, 39000, 8.5, 30, 0, 54), StiffnessProfile.constant(3000.0, 50.0),
               contact_model("lagrange"))
    simulate(s, SimulationSettings(400.0, spans=1, transient_spans=0, dt=1e-3))


def execute(chunked: list[list[dict]], profiles: dict, parallel: dict, on_result, record_timeseries=False,
            total_cases: int | None = None) -> None:
    """Run the chunks; ``on_result(list_of_(row, ts))`` is called in this process as
    each chunk finishes (so results are stored as they come)."""
    from joblib import Parallel, delayed, parallel_config
    from tqdm import tqdm

    n_jobs = int(parallel.get("n_jobs", 1))
    backend = parallel.get("backend", "loky")
    if backend not in ("loky", "dask", "sequential"):
        raise ParameterError("parallel.backend", backend, "must be loky, dask or sequential")
    warm_up()
    total = total_cases if total_cases is not None else sum(len(c) for c in chunked)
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

            address = parallel.get("scheduler")
            if not address:
                raise ParameterError("parallel.scheduler", address, "the dask backend needs a scheduler address")
            client = Client(address)
        try:
            cfg = dict(backend=backend, n_jobs=n_jobs)
            if backend == "loky":
                cfg["inner_max_num_threads"] = 1
            with parallel_config(**cfg):
                gen = Parallel(return_as="generator_unordered")(
                    delayed(run_chunk)(ch, profiles, record_timeseries) for ch in chunked)
                for res in gen:
                    on_result(res)
                    bar.update(len(res))
        finally:
            if client is not None:
                client.close()
    finally:
        bar.close()


def limit_blas_threads() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(var, "1")

