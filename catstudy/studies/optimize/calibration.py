"""Calibration of the catenary data the paper does not publish, against a SUBSET of the
paper's stated results; the other claims are kept out of the fit and reported as a
prediction (held-out check).

Fitted by default: the stiffness ratios and the resonance-peak speeds. Held out: the
contact-loss onsets and the force levels. A trial runs only the models its fitted claims
read; the best trial and the reconstruction are then evaluated on every claim.
"""
from __future__ import annotations

import json
import os
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ...errors import ParameterError
from ... import claims as analysis
from ...framework.execute import Runner
from ...framework.store import Store
from ...framework.sweep import prepare
from ...models import oned
from . import storage
from .design import tag_rows, validate_corners

CATENARY_TUNABLE = {"messenger_tension": ("messenger", "tension"), "contact_wire_tension": ("contact_wire", "tension"),
                    "support_stiffness": ("contact_wire", "support_stiffness"), "first_dropper": None}
FITTED_CLAIMS = ("stiffness_ratio", "stiffness_local_ratio", "SSNC_peak_1", "SSNC_peak_2", "SSNC_peak_3",
                 "NSNC_peak_1", "NSNC_peak_2", "NSNC_peak_3", "SSWC_max_low", "SSWC_max_high")


def claim_split(fitted=None) -> tuple[list[str], list[str]]:
    """(fitted claim keys, held-out claim keys) of analysis.PAPER_CLAIMS."""
    keys = [c[0] for c in analysis.PAPER_CLAIMS]
    fitted = list(FITTED_CLAIMS if fitted is None else fitted)
    unknown = [k for k in fitted if k not in keys]
    if unknown or not fitted:
        raise ParameterError("optimize.fit_claims", fitted, f"choose a non-empty subset of {keys}")
    return [k for k in keys if k in fitted], [k for k in keys if k not in fitted]


def models_for(claim_keys) -> list[str]:
    """The paper models whose sweeps the claims read (a claim key starts with its model)."""
    return [m for m in analysis.PAPER_MODELS if any(k.startswith(m + "_") for k in claim_keys)]


def calibrated_catenary(base: dict, params: dict) -> dict:
    """The catenary with calibrated values: tensions, a steady-arm spring, and the dropper
    layout (first dropper ``first_dropper`` m from the pole, the rest evenly spaced)."""
    cat = json.loads(json.dumps(base))
    for key, v in params.items():
        if key == "first_dropper":
            n = len(cat["droppers"])
            cat["droppers"] = [float(x) for x in np.round(np.linspace(v, cat["span"] - v, n), 4)]
        else:
            a, b = CATENARY_TUNABLE[key]
            cat[a][b] = float(v)
    if "support_stiffness" in params:
        cat["contact_wire"]["support"] = "spring"
    return cat


def check_write_conf(value) -> Path | None:
    """``optimize.write_conf``: a file the user names (merged if it exists), or none."""
    if value in (None, False, ""):
        return None
    if value is True or not isinstance(value, (str, os.PathLike)):
        raise ParameterError("optimize.write_conf", value, "name the file to write, e.g. "
                                                           "optimize.write_conf=conf/catenary/manabe_calibrated.yaml")
    path = Path(value)
    if path.is_dir():
        raise ParameterError("optimize.write_conf", value, "is a folder; name a YAML file")
    if path.exists():
        try:
            doc = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as e:
            raise ParameterError("optimize.write_conf", value, f"exists and is not readable YAML ({e})") from None
        if doc is not None and not isinstance(doc, dict):
            raise ParameterError("optimize.write_conf", value, "exists and is not a YAML mapping")
    parent = next((p for p in [path.parent, *path.parent.parents] if p.exists()), Path("."))
    if not os.access(parent, os.W_OK):
        raise ParameterError("optimize.write_conf", value, f"cannot write under {parent}")
    return path


def _stiffness_summary(table):
    from ...catenary.smooth import SmoothStiffness

    return analysis.stiffness_summary(table, SmoothStiffness.from_table(table))


def _with_catenary_param(cfg, name, value):
    return dict(cfg, catenary=calibrated_catenary(cfg["catenary"], {name: value}))


class CalibrationObjective:
    """Validates in the constructor (no computation); a call is one trial whose value
    is the calibration loss over the fitted claims."""

    def __init__(self, cfg: dict, store: Store | None):
        opt = cfg["optimize"]
        storage.check_counts(opt)
        self.cfg, self.store, self.study_name = cfg, store, opt["study_name"]
        self.bounds = storage.check_bounds(opt["bounds"], CATENARY_TUNABLE)
        self.fitted, self.held_out = claim_split(opt.get("fit_claims"))
        self.fit_models = models_for(self.fitted)
        self.base = dict(cfg, models=list(analysis.PAPER_MODELS), grid={})
        self.cases = prepare(self.base)
        validate_corners(self.base, self.bounds, _with_catenary_param)
        self.lock = threading.Lock()

    def definition(self) -> dict:
        c = self.cases[0]
        return {"target": "catenary", **{k: c[k] for k in ("catenary", "pantograph", "solver", "simulation")},
                "stiffness": {k: v for k, v in c["stiffness"].items() if k != "name"},
                "speeds_kmh": sorted({float(x["speed_kmh"]) for x in self.cases}), "bounds": self.bounds,
                "fitted_claims": self.fitted, "models": self.fit_models}

    def evaluate(self, params: dict, models=None, trial_number: int | None = None, store: bool = True):
        """(claims table of analysis.claims, the catenary) for calibrated ``params``,
        running the given models (default: those of the fitted claims)."""
        cat = calibrated_catenary(self.cfg["catenary"], params)
        cfg = dict(self.cfg, catenary=cat, models=list(models or self.fit_models), grid={})
        cases = prepare(cfg)
        runner = Runner()
        runner.prepare(cases)
        summary = _stiffness_summary(next(iter(oned.stiffness_tables(runner.context).values())))
        rows = [runner.run(case)[0][0] for case in cases]
        tag_rows(rows, trial_number, self.study_name)
        if store and self.store is not None:
            with self.lock:
                self.store.write_cases(rows)
        table = analysis.claims(pd.DataFrame(rows), summary, cfg["pantograph"], float(cat["span"]))
        return table, cat

    def loss(self, table: pd.DataFrame, keys=None) -> float:
        """analysis.calibration_loss over the claims ``keys`` (default: the fitted ones)."""
        return analysis.calibration_loss(table[table["key"].isin(self.fitted if keys is None else keys)])

    def __call__(self, trial):
        params = storage.suggest(trial, self.bounds)
        try:
            table, _ = self.evaluate(params, trial_number=trial.number)
        except Exception as e:  # the reason recorded; storage.optimize goes on after an INFEASIBLE one only
            trial.set_user_attr("fail_reason", f"{type(e).__name__}: {e}")
            raise
        fit = table[table["key"].isin(self.fitted)]
        trial.set_user_attr("deviation", {r["key"]: (None if not np.isfinite(r["deviation"]) else float(r["deviation"]))
                                          for _, r in fit.iterrows()})
        return self.loss(table)


def run_calibration(cfg: dict, out: Path) -> dict:
    """Validate, run (or resume) the calibration study, evaluate its best trial and the
    reconstruction on every claim, write the record into ``out`` and, if
    ``optimize.write_conf`` names a file, the calibrated catenary there."""
    from .writers import calibration_outputs

    write_conf = check_write_conf(cfg["optimize"].get("write_conf"))
    store = Store.of(cfg["store"])
    objective = CalibrationObjective(cfg, store)
    study = storage.open_study(cfg, objective.definition(), 1, False)
    Runner().warm_up(objective.cases)
    storage.optimize(study, objective, cfg)
    import optuna

    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if not done:
        print("no completed calibration trial")
        return None
    best = min(done, key=lambda t: t.value)
    params = {**storage.fixed_values(objective.bounds), **best.params}
    calibrated, cat = objective.evaluate(params, models=analysis.PAPER_MODELS, store=False)
    reconstruction, _ = objective.evaluate({}, models=analysis.PAPER_MODELS, store=False)
    return calibration_outputs(cfg, Path(out), study, objective, best, params, cat, calibrated, reconstruction,
                               write_conf)
