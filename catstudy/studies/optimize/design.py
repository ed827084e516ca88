"""Pantograph design search: a trial is a sweep of ``optimize.model`` over ``speeds_kmh``
with the sampled pantograph parameters."""
from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np
import optuna
import pandas as pd

from ...errors import ParameterError
from ...framework.execute import Runner
from ...framework.store import Store
from ...framework.sweep import context_for, prepare
from ...models import family_of, model_choices, refuse_withheld
from . import criteria, storage
from .storage import PANTOGRAPH_KEYS

NATIVE_CONSTRAINTS = hasattr(optuna.trial.Trial, "set_constraint")  # Optuna >= 5; else a sampler constraints_func
DEFINITION_CASE_KEYS = ("model", "catenary", "pantograph", "stiffness", "contact", "solver", "simulation")


def validate_corners(cfg: dict, bounds: dict, with_value, runner: Runner | None = None) -> None:
    """Each searched parameter at its low and its high end (the others at their base
    values) must give valid cases, and, given a runner, runnable ones (their shared data
    prepared: e.g. within the RK4 stability limit); raises ParameterError naming ``optimize.bounds.<p>``."""
    for name, b in bounds.items():
        for end in ("low", "high"):
            try:
                cases = prepare(with_value(cfg, name, b[end]))
                if runner is not None:
                    runner.prepare(cases)
            except ParameterError as e:
                raise ParameterError(f"optimize.bounds.{name}.{end}", b[end], f"gives {e}") from None


def tag_rows(rows: list[dict], trial_number: int | None, study_name: str) -> None:
    for r in rows:
        r["study_name"] = study_name
        if trial_number is not None:
            r["trial"] = int(trial_number)


def _with_pantograph(cfg, name, value):
    return dict(cfg, pantograph={**cfg["pantograph"], name: value})


class PantographObjective:
    """Validates the whole study definition in the constructor (no simulation);
    :meth:`setup` prepares the shared data (the stiffness profile); a call is one trial."""

    def __init__(self, cfg: dict, store: Store | None):
        opt = cfg["optimize"]
        storage.check_counts(opt)
        self.cfg, self.store, self.study_name = cfg, store, opt["study_name"]
        self.objectives, self.constraints = criteria.check(cfg)
        self.bounds = storage.check_bounds(opt["bounds"], PANTOGRAPH_KEYS)
        if opt["model"] not in model_choices():
            raise ParameterError("optimize.model", opt["model"], f"choose from {sorted(model_choices())}")
        self.base = dict(cfg, models=[opt["model"]], grid={})
        self.cases = prepare(self.base)
        refuse_withheld(self.cases[0], criteria.needs(self.objectives, self.constraints))
        self.withheld = family_of(self.cases[0]).withheld(self.cases[0])[0]
        validate_corners(self.base, self.bounds, _with_pantograph)
        self.runner = None
        self.pruning = bool(opt.get("pruning", True)) and len(self.objectives) == 1
        self.lock = threading.Lock()

    def definition(self) -> dict:
        """What defines the study (its identity; see storage.open_study)."""
        c = self.cases[0]
        return {"target": "pantograph", **{k: c[k] for k in DEFINITION_CASE_KEYS},
                "speeds_kmh": [float(x["speed_kmh"]) for x in self.cases], "bounds": self.bounds,
                "objectives": self.objectives, "constraints": self.constraints}

    def setup(self) -> "PantographObjective":
        if self.runner is None:
            runner = Runner(context_for(Store.of(self.base["store"]), False))  # the store's tables
            runner.prepare(self.cases)
            validate_corners(self.base, self.bounds, _with_pantograph, runner)
            self.runner = runner
        return self

    def cases_for(self, params: dict) -> list[dict]:
        return prepare(dict(self.base, pantograph={**self.base["pantograph"], **params}))

    def run(self, params: dict, trial=None, store: bool = True) -> pd.DataFrame:
        """The sweep of one design (``params`` over the base pantograph) [one row per speed]."""
        self.setup()
        rows = []
        running_worst = -math.inf
        number = trial.number if trial is not None else None
        for step, case in enumerate(self.cases_for(params)):
            row = self.runner.run(case)[0][0]
            if not all(np.isfinite(row[c]) for c in ("f_max_N", "f_min_N", "f_mean_N") if c not in self.withheld):
                raise FloatingPointError(f"non-finite contact force at {case['speed_kmh']} km/h")
            tag_rows([row], number, self.study_name)
            rows.append(row)
            if self.pruning and trial is not None:
                running_worst = max(running_worst, criteria.objective_values(pd.DataFrame([row]), self.objectives)[0])
                trial.report(running_worst, step)
                if trial.should_prune():
                    self._store(rows)
                    raise optuna.TrialPruned(f"pruned after {step + 1} speeds")
        if store:
            self._store(rows)
        return pd.DataFrame(rows)

    def _store(self, rows):
        if self.store is not None and rows:
            with self.lock:
                self.store.write_cases(rows)

    def __call__(self, trial):
        params = storage.suggest(trial, self.bounds)
        try:
            df = self.run(params, trial)
            cons = criteria.constraint_values(df, self.constraints)
            vals = criteria.objective_values(df, self.objectives)
        except optuna.TrialPruned:
            raise
        except Exception as e:  # the reason recorded; storage.optimize goes on after an INFEASIBLE one only
            trial.set_user_attr("fail_reason", f"{type(e).__name__}: {e}")
            raise
        trial.set_user_attr("constraints", cons)
        if NATIVE_CONSTRAINTS:
            for name, value in zip(self.constraints, cons):
                trial.set_constraint(name, value)
        return vals[0] if len(vals) == 1 else tuple(vals)


def run_design(cfg: dict, out: Path) -> dict:
    """Validate, open (or resume) the study, run its trials, write the outputs."""
    from .writers import design_outputs

    store = Store.of(cfg["store"])
    objective = PantographObjective(cfg, store)
    study = storage.open_study(cfg, objective.definition(), len(objective.objectives), bool(objective.constraints))
    print(f"optimize: study {cfg['optimize']['study_name']}, {cfg['optimize']['n_trials']} trials of "
          f"{len(objective.cases)} speeds each; preparing the stiffness table and the kernels", flush=True)
    objective.setup()
    objective.runner.warm_up(objective.cases)
    storage.optimize(study, objective, cfg)
    return design_outputs(cfg, Path(out), study, objective)
