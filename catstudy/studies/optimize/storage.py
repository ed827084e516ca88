"""Optuna plumbing: storages, the study and its identity, sampled parameters, trial tables.

Recommended storage for several workers on one study: Optuna's journal file
(``optimize.storage=journal:///shared/path/study.log``, a file all workers see, guarded by
Optuna's file lock) or an RDB server (``postgresql://...``). The default SQLite file in
``store.path`` serves one process at a time; Optuna advises against SQLite for
concurrent workers.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import optuna
import pandas as pd

from ...errors import ConvergenceError, ParameterError
from ...framework.execute import sharing_cores
from ...hashing import digest

#: what a trial raises for a design that cannot be computed: a value refused (ParameterError),
#: an iteration of the statics or the static contact that does not settle (ConvergenceError), a
#: non-finite response (FloatingPointError, raised on purpose): the trial fails with its reason
#: and the study goes on. Anything else is a bug: it stops the study with its traceback.
INFEASIBLE = (ParameterError, ConvergenceError, FloatingPointError)
JOURNAL = "journal://"
DEFINITION_ATTR = "definition"  # {part: digest} of what defines the study
DEFINITION_HASH_ATTR = "definition_hash"


def storage_url(cfg: dict, out: Path | None = None) -> str:
    """``optimize.storage`` or the default SQLite file ``<store.path>/optuna.db`` (a
    relative store path gives a relative URL, resolved against the working directory)."""
    url = cfg["optimize"].get("storage")
    if url:
        return url
    path = Path(cfg["store"]["path"]) / "optuna.db"
    path.parent.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{path}"


def is_shared(cfg: dict) -> bool:
    """True when the storage is given explicitly: other workers may use the same study."""
    return bool(cfg["optimize"].get("storage"))


def open_storage(url: str):
    """An Optuna storage from a URL: ``journal:///path/to/file.log`` (journal file, the
    recommended shared storage) or any RDB URL (``sqlite:///…``, ``postgresql://…``)."""
    if url.startswith(JOURNAL):
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        path = Path(url[len(JOURNAL):])
        if not str(path):
            raise ParameterError("optimize.storage", url, "a journal URL names a file: journal:///path/to/study.log")
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    return url


def check_counts(opt: dict) -> None:
    for key, least in (("n_trials", 0), ("n_jobs", 1)):
        v = opt.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v or v < least:
            raise ParameterError(f"optimize.{key}", v, f"must be an integer >= {least}")


def check_bounds(bounds: dict, allowed) -> dict:
    """Validated bounds as ``{name: {low, high, log}}`` (floats); raises ParameterError."""
    if not bounds:
        raise ParameterError("optimize.bounds", bounds, f"give at least one parameter range from {list(allowed)}")
    out = {}
    for name, b in bounds.items():
        if name not in allowed:
            raise ParameterError(f"optimize.bounds.{name}", b, f"not a tunable parameter; choose from {list(allowed)}")
        low, high = float(b["low"]), float(b["high"])
        if not (np.isfinite(low) and np.isfinite(high) and low <= high):
            raise ParameterError(f"optimize.bounds.{name}", b, "needs finite low <= high")
        if b.get("log") and low <= 0:
            raise ParameterError(f"optimize.bounds.{name}.low", low, "must be > 0 on a log scale")
        out[name] = {"low": low, "high": high, "log": bool(b.get("log", False))}
    return out


def fixed_values(bounds: dict) -> dict:
    """Parameters with low == high: fixed, not searched."""
    return {k: b["low"] for k, b in bounds.items() if b["low"] == b["high"]}


def suggest(trial, bounds: dict) -> dict:
    out = {}
    for name, b in bounds.items():
        out[name] = b["low"] if b["low"] == b["high"] else trial.suggest_float(name, b["low"], b["high"], log=b["log"])
    return out


def code_provenance() -> dict:
    """catstudy.framework.provenance.code_provenance() (git commit, dirty flag, versions),
    or {} where that module is absent."""
    try:
        from ...framework.provenance import code_provenance as prov
    except ImportError:
        return {}
    try:
        return dict(prov())
    except Exception:  # provenance is best effort; the study identity then omits it
        return {}


def physics_version() -> str | None:
    """The physics/solver version, when known."""
    return code_provenance().get("physics_version")


def definition_digests(definition: dict) -> dict:
    """``{part: digest}`` of a study definition (with the physics version when known)."""
    parts = dict(definition)
    pv = physics_version()
    if pv is not None:
        parts["physics_version"] = pv
    return {k: digest(v) for k, v in sorted(parts.items())}


def _changed(stored: dict, now: dict) -> list[str]:
    return sorted(k for k in set(stored) | set(now) if stored.get(k) != now.get(k))


def open_study(cfg: dict, definition: dict, n_objectives: int, constraints: bool):
    """Create the study, or resume it when its stored definition equals ``definition``;
    a changed definition stops here with a ParameterError, before any trial runs.

    The sampler's seed is ``optimize.seed`` plus the number of trials already stored (a
    resumed study does not replay its trials); with a given (shared) storage it also
    holds the process id, so that concurrent workers do not draw the same designs.
    """
    opt = cfg["optimize"]
    name = opt["study_name"]
    digests = definition_digests(definition)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=2) if (
        opt.get("pruning", True) and n_objectives == 1) else optuna.pruners.NopPruner()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = open_storage(storage_url(cfg))
    study = optuna.create_study(study_name=name, storage=storage, pruner=pruner,
                                directions=["minimize"] * n_objectives, load_if_exists=True)
    stored = study.user_attrs.get(DEFINITION_ATTR)
    if stored is None and study.trials:
        raise ParameterError("optimize.study_name", name, "exists without a definition record (made by an older "
                                                         "catstudy); use a new optimize.study_name")
    if stored is not None and not study.trials and len(study.directions) == n_objectives:
        stored = None  # no trial yet (e.g. a run stopped by a bad bound): nothing to keep consistent with
    if stored is not None and (stored != digests or len(study.directions) != n_objectives):
        changed = _changed(stored, digests) or ["objectives"]
        raise ParameterError("optimize.study_name", name, f"exists with another definition (changed: "
                                                         f"{', '.join(changed)}); use a new optimize.study_name")
    if stored is None:
        study.set_user_attr(DEFINITION_ATTR, digests)
        study.set_user_attr(DEFINITION_HASH_ATTR, digest(digests))
        study.set_user_attr("definition_json", json.dumps(definition, sort_keys=True, default=float))
    seed = int(opt["seed"]) + len(study.trials) + (1000003 * os.getpid() if is_shared(cfg) else 0)
    seed %= 2 ** 32

    def cons(t):
        return t.user_attrs.get("constraints", [1.0])

    cfunc = cons if constraints and not hasattr(optuna.trial.Trial, "set_constraint") else None
    if n_objectives > 1:
        study.sampler = optuna.samplers.NSGAIISampler(seed=seed, constraints_func=cfunc)
    else:
        study.sampler = optuna.samplers.TPESampler(seed=seed, constraints_func=cfunc, n_startup_trials=10)
    return study


def optimize(study, objective, cfg: dict) -> None:
    """Run ``optimize.n_trials`` trials (threads: ``optimize.n_jobs``); a trial whose design
    cannot be computed (:data:`INFEASIBLE`) is recorded as failed with its reason and the
    study goes on, any other error stops it with its traceback; a run in which every trial
    failed stops with exit status 1 and the first reason."""
    opt = cfg["optimize"]
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    before = {t.number for t in study.get_trials(deepcopy=False) if t.state.is_finished()}
    n = int(opt["n_trials"])
    threads = int(opt.get("n_jobs", 1))
    with sharing_cores(threads):  # a trial's sweep takes its share of the cores
        study.optimize(objective, n_trials=n, n_jobs=threads, catch=INFEASIBLE,
                       show_progress_bar=bool(cfg["parallel"].get("progress", True)))
    mine = [t for t in study.get_trials(deepcopy=False) if t.state.is_finished() and t.number not in before]
    if n > 0 and mine and all(t.state == optuna.trial.TrialState.FAIL for t in mine):
        reason = mine[0].user_attrs.get("fail_reason", "unknown")
        raise SystemExit(f"catstudy optimize: all {len(mine)} trials of this run failed; first: {reason}")


def trials_table(study, objective_names, constraint_names=()) -> pd.DataFrame:
    """One row per trial: number, state, objective values (complete trials only), parameters,
    constraint values, flattened dict user attributes (e.g. ``deviation.<claim>``), the
    number of speeds a pruned trial ran, duration [s]."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        r = {"trial": t.number, "state": t.state.name}
        complete = t.state == optuna.trial.TrialState.COMPLETE  # a pruned trial's value is a partial one
        vals = list(t.values) if complete and t.values is not None else [math.nan] * len(objective_names)
        r.update({f"objective.{n}": v for n, v in zip(objective_names, vals)})
        r.update({f"param.{k}": v for k, v in sorted(t.params.items())})
        for key, v in sorted(t.user_attrs.items()):
            if key == "constraints":
                r.update({f"constraint.{n}": c for n, c in zip(constraint_names, v)})
            elif isinstance(v, dict):
                r.update({f"{key}.{k}": (math.nan if x is None else x) for k, x in v.items()})
            else:
                r[key] = v
        if t.state == optuna.trial.TrialState.PRUNED:
            r["pruned_after_steps"] = len(t.intermediate_values)
        r["duration_s"] = t.duration.total_seconds() if t.duration is not None else math.nan
        rows.append(r)
    return pd.DataFrame(rows)


PANTOGRAPH_KEYS = ("m1", "c1", "k1", "m2", "c2", "k2", "F2", "F1")


def is_feasible(trial) -> bool:
    return all(c <= 0 for c in trial.user_attrs.get("constraints", []))


def best_trial(study):
    """The best complete, feasible trial (lowest first objective)."""
    done = [t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)) if is_feasible(t)]
    if not done:
        return None
    pool = study.best_trials if len(study.directions) > 1 else done
    pool = [t for t in pool if is_feasible(t)] or done
    return min(pool, key=lambda t: t.values[0])
