"""Global sensitivity analysis (SALib) on the framework's grid and store.

problem (``sensitivity`` config: parameters as config keys with bounds or distributions,
method, N, seed, outputs) -> seeded sample (Sobol/Saltelli or Morris) -> evaluation through
:func:`catstudy.framework.sweep.run_sweep` (a zipped grid of the samples: store, resume,
provenance, parallel backends) -> indices per (model, speed, output) -> Parquet + figures.

Evaluations are keyed by case_id (the sampled values are in each case's config), the
analysis by the problem's hash (:attr:`Problem.key`), so a changed problem, N, seed or
method never meets stale evaluations.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ...framework.store import Store, atomic_write_parquet, atomic_write_text
from .analyse import indices
from .evaluate import case_table, evaluate, missing_count, sample, sweep_config
from .figures import output_figure
from .problem import RATIOS, Parameter, Problem, problem_of


def output_unit(name: str) -> str:
    if name in RATIOS or name in ("loss_fraction",):
        return "-"
    return "N" if name.endswith("_N") else ""


def prepare_study(cfg: dict):
    """(problem, sample matrix, sweep config, case table): every check, no simulation."""
    problem = problem_of(cfg)
    X = sample(problem)
    scfg = sweep_config(cfg, problem, X)
    design_rules = bool((cfg.get("sensitivity") or {}).get("design_rules", True))
    return problem, X, scfg, case_table(scfg, X.shape[0], design_rules)


def analyse_all(problem: Problem, X: np.ndarray, evals: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Index tables of every (model, speed, output), tagged with the problem's hash."""
    first, second = [], []
    for (model, speed), g in evals.groupby(["model", "speed_kmh"], sort=True):
        g = g.sort_values("run")
        for out in problem.outputs:
            f, s, note = indices(problem, X, g[out].to_numpy(float))
            tags = dict(problem_key=problem.key, method=problem.method, model=model, speed_kmh=speed, output=out,
                        output_unit=output_unit(out), output_mean=float(g[out].mean()),
                        output_std=float(g[out].std()), note=note)
            f = f.assign(**tags, unit=[p.unit for p in problem.parameters])
            first.append(f)
            second.append(s.assign(**tags))
    return pd.concat(first, ignore_index=True), pd.concat(second, ignore_index=True)


def _samples_frame(problem: Problem, X: np.ndarray) -> pd.DataFrame:
    cols = {f"{p.name}_{p.unit}" if p.unit else p.name: X[:, j] for j, p in enumerate(problem.parameters)}
    return pd.DataFrame({"run": np.arange(X.shape[0]), **cols}).assign(problem_key=problem.key)


def write_outputs(out: Path, problem: Problem, X, evals, first, second, info: dict) -> list[Path]:
    out = Path(out)
    written = [atomic_write_parquet(first, out / "sensitivity_indices.parquet"),
               atomic_write_parquet(_samples_frame(problem, X).merge(evals, on="run"),
                                    out / "sensitivity_evaluations.parquet")]
    if len(second):
        written.append(atomic_write_parquet(second, out / "sensitivity_second_order.parquet"))
    doc = {"problem_key": problem.key, **problem.definition(), "outputs": list(problem.outputs),
           "speeds_kmh": list(problem.speeds_kmh), "units": {p.name: p.unit for p in problem.parameters},
           "num_resamples": problem.num_resamples, "conf_level": problem.conf_level, **info}
    written.append(atomic_write_text(json.dumps(doc, indent=2), out / "sensitivity_problem.json"))
    for name, g in first.groupby("output", sort=False):
        written.append(output_figure(g, name, problem.method, problem.key, out / f"sensitivity_{name}.png"))
    for stale in [*out.glob("sensitivity_*.png"), out / "sensitivity_second_order.parquet"]:
        if stale.exists() and stale not in written:  # an earlier problem's result: never beside this one
            stale.unlink()
    return written


def _print(first: pd.DataFrame, method: str) -> None:
    cols = ["model", "speed_kmh", "output", "parameter"] + (
        ["S1", "S1_conf", "ST", "ST_conf"] if method == "sobol" else ["mu_star", "mu_star_conf", "sigma"])
    with pd.option_context("display.max_rows", 200, "display.width", 160):
        print(first[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))


def run_sensitivity(cfg: dict, out: Path | None = None) -> dict:
    """``catstudy sensitivity``: sample, evaluate (resuming from the store), analyse, write.
    Returns {problem, X, evaluations, indices, second_order, info}."""
    if out is not None:
        Store.check_folder(Path(out), "hydra.run.dir")
    start, load_start = time.perf_counter(), _load()
    problem, X, scfg, table = prepare_study(cfg)
    todo = missing_count(scfg, table)
    t0 = time.perf_counter()
    evals = evaluate(scfg, problem, table)
    info = {"runs_per_case": int(X.shape[0]), "evaluations": int(len(table)),
            "computed": todo, "evaluate_wall_s": time.perf_counter() - t0,
            "experiment": scfg.get("experiment_name", "default"),
            "physics_versions": sorted(set(evals.get("physics_version", pd.Series(dtype=str)).dropna())),
            "rejected_samples": 0,  # a rejected sample refuses the study before any simulation (screened_cases)
            "design_rules": bool((cfg.get("sensitivity") or {}).get("design_rules", True))}
    first, second = analyse_all(problem, X, evals)
    info.update(wall_s=time.perf_counter() - start, load_start=load_start, load_end=_load())
    info["runs"] = _runs(out, problem, info)
    if out is not None:
        write_outputs(out, problem, X, evals, first, second, info)
        if (cfg.get("sensitivity") or {}).get("page"):
            from .page import write_page

            write_page(Path(out), cfg, problem, first, info)
        _print(first, problem.method)
        print(f"problem {problem.key}: {info['evaluations']} evaluations ({todo} computed) "
              f"in {info['evaluate_wall_s']:.1f} s; wrote {Path(out) / 'sensitivity_indices.parquet'}",
              file=sys.stderr)
    return {"problem": problem, "X": X, "evaluations": evals, "indices": first, "second_order": second,
            "info": info}


def _runs(out, problem: Problem, info: dict) -> list:
    """Every run of this problem into ``out`` (the earlier ones from its
    sensitivity_problem.json), each with what it computed, its time [s] and the load."""
    earlier = []
    path = None if out is None else Path(out) / "sensitivity_problem.json"
    if path is not None and path.exists():
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError):
            doc = {}
        if doc.get("problem_key") == problem.key:
            earlier = list(doc.get("runs") or [])
    this = {k: info[k] for k in ("computed", "evaluate_wall_s", "wall_s", "load_start", "load_end")}
    return earlier + [{**this, "evaluate_wall_s": round(this["evaluate_wall_s"], 1), "wall_s": round(this["wall_s"], 1)}]


def _load():
    """The machine's 1/5/15-minute load averages (None where unknown)."""
    import os

    try:
        return [round(v, 2) for v in os.getloadavg()]
    except (OSError, AttributeError):  # AttributeError: no load average on Windows
        return None


__all__ = ["run_sensitivity", "prepare_study", "analyse_all", "problem_of", "Problem", "Parameter", "sample",
           "write_outputs"]
