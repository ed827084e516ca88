"""Optuna studies (Optuna >= 4, used directly): pantograph design search, and the
calibration of the catenary data the paper does not publish.

A trial is a speed sweep. Trials run in threads (the compiled kernel releases the GIL);
every trial's cases go to the Parquet store with its trial number; a rerun with the
same storage resumes the study and adds ``optimize.n_trials`` trials.
"""
from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import yaml

from ..errors import ParameterError
from . import analysis, build, grid, plots
from .store import Store, atomic_write_text
from .sweep import prepare, profiles_for

OBJECTIVES = ("worst_cv", "f_max", "f_p2p", "worst_stat_max")
CONSTRAINTS = ("no_loss", "f_min_positive")
PANTOGRAPH_KEYS = ("m1", "c1", "k1", "m2", "c2", "k2", "F2", "F1")
# Optuna >= 5 records constraints on the trial; Optuna 4 takes a sampler constraints_func
NATIVE_CONSTRAINTS = hasattr(optuna.trial.Trial, "set_constraint")


def storage_url(cfg: dict, out: Path) -> str:
    url = cfg["optimize"].get("storage")
    if url:
        return url
    path = Path(cfg["store"]["path"]) / "optuna.db"
    path.parent.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{path.resolve()}"


def open_storage(url: str):
    """An Optuna storage from a URL: any RDB URL (``sqlite:///…``, ``postgresql://…``) or
    ``journal:///path/to/file.log`` for Optuna's journal file storage."""
    if url.startswith("journal://"):
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        path = Path(url[len("journal://"):])
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    return url


def _check_bounds(bounds: dict, allowed) -> None:
    for name, b in bounds.items():
        if name not in allowed:
            raise ParameterError(f"optimize.bounds.{name}", b, f"not a tunable parameter; choose from {list(allowed)}")
        if not (np.isfinite(b["low"]) and np.isfinite(b["high"]) and b["low"] <= b["high"]):
            raise ParameterError(f"optimize.bounds.{name}", b, "needs finite low <= high")
        if b.get("log") and b["low"] <= 0:
            raise ParameterError(f"optimize.bounds.{name}.low", b["low"], "must be > 0 on a log scale")


def _suggest(trial, bounds: dict) -> dict:
    out = {}
    for name, b in bounds.items():
        out[name] = float(b["low"]) if b["low"] == b["high"] else trial.suggest_float(
            name, float(b["low"]), float(b["high"]), log=bool(b.get("log", False)))
    return out


def objective_values(df: pd.DataFrame, objectives) -> list[float]:
    """Objective values of a trial's sweep (all minimised)."""
    vals = []
    for name in objectives:
        if name == "worst_cv":
            vals.append(float((df["f_std_N"] / df["f_mean_N"]).max()))
        elif name == "f_max":
            vals.append(float(df["f_max_N"].max()))
        elif name == "f_p2p":
            vals.append(float(df["f_p2p_N"].max()))
        elif name == "worst_stat_max":
            vals.append(float(df["f_stat_max_N"].max()))
    return vals


def constraint_values(df: pd.DataFrame, constraints) -> list[float]:
    """Optuna constraints, feasible when <= 0."""
    vals = []
    for name in constraints:
        if name == "no_loss":
            vals.append(float(df["loss_fraction"].max()))
        elif name == "f_min_positive":
            vals.append(float(-df["f_min_N"].min()))
    return vals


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


class PantographObjective:
    """One trial: a sweep of ``optimize.model`` over ``speeds_kmh`` with the sampled design."""

    def __init__(self, cfg: dict, store: Store | None):
        self.cfg, self.store = cfg, store
        opt = cfg["optimize"]
        self.objectives, self.constraints = list(opt["objectives"]), list(opt["constraints"])
        for o in self.objectives:
            if o not in OBJECTIVES:
                raise ParameterError("optimize.objectives", o, f"choose from {OBJECTIVES}")
        for c in self.constraints:
            if c not in CONSTRAINTS:
                raise ParameterError("optimize.constraints", c, f"choose from {CONSTRAINTS}")
        _check_bounds(opt["bounds"], PANTOGRAPH_KEYS)
        self.base = dict(cfg, models=[opt["model"]], grid={})
        cases = prepare(self.base)  # validates the baseline config before any work
        self.profiles, _ = profiles_for(cases)
        self.pruning = bool(opt.get("pruning", True)) and len(self.objectives) == 1
        self.lock = threading.Lock()

    def cases_for(self, params: dict, trial_number: int | None = None) -> list[dict]:
        cfg = dict(self.base, pantograph={**self.base["pantograph"], **params})
        cases = prepare(cfg)
        for c in cases:
            if trial_number is not None:
                c["trial"] = trial_number
            c["git_commit"] = ""
        return cases

    def run(self, params: dict, trial=None, store: bool = True) -> pd.DataFrame:
        rows = []
        running_worst = -math.inf
        for step, case in enumerate(self.cases_for(params, trial.number if trial else None)):
            row, _ = grid.run_case(case, grid.profile_of(case, self.profiles))
            if not all(np.isfinite(row[c]) for c in ("f_max_N", "f_min_N", "f_mean_N")):
                raise FloatingPointError(f"non-finite contact force at {case['speed_kmh']} km/h")
            rows.append(row)
            if self.pruning and trial is not None:
                running_worst = max(running_worst, objective_values(pd.DataFrame([row]), self.objectives)[0])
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
        params = _suggest(trial, self.cfg["optimize"]["bounds"])
        try:
            df = self.run(params, trial)
        except optuna.TrialPruned:
            raise
        except Exception as e:  # recorded as a failed trial with its reason; the study goes on
            trial.set_user_attr("fail_reason", f"{type(e).__name__}: {e}")
            raise
        cons = constraint_values(df, self.constraints)
        trial.set_user_attr("constraints", cons)
        if NATIVE_CONSTRAINTS:
            for name, value in zip(self.constraints, cons):
                trial.set_constraint(name, value)
        vals = objective_values(df, self.objectives)
        return vals[0] if len(vals) == 1 else tuple(vals)


def make_study(cfg: dict, out: Path, n_objectives: int, constraints: bool):
    """Create or resume the study. The sampler's seed is ``optimize.seed`` plus the number
    of trials already stored, so a resumed study is reproducible but does not replay the
    trials it already has."""
    opt = cfg["optimize"]

    def cons(t):
        return t.user_attrs.get("constraints", [1.0])

    pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=2) if (
        opt.get("pruning", True) and n_objectives == 1) else optuna.pruners.NopPruner()
    study = optuna.create_study(study_name=opt["study_name"], storage=open_storage(storage_url(cfg, out)), pruner=pruner,
                                directions=["minimize"] * n_objectives, load_if_exists=True)
    seed = int(opt["seed"]) + len(study.trials)
    cfunc = cons if constraints and not NATIVE_CONSTRAINTS else None
    if n_objectives > 1:
        study.sampler = optuna.samplers.NSGAIISampler(seed=seed, constraints_func=cfunc)
    else:
        study.sampler = optuna.samplers.TPESampler(seed=seed, constraints_func=cfunc, n_startup_trials=10)
    return study


def run_study(cfg: dict, out: Path):
    if cfg["optimize"].get("target", "pantograph") == "catenary":
        return run_calibration(cfg, out)
    opt = cfg["optimize"]
    if int(opt["n_trials"]) < 0:
        raise ParameterError("optimize.n_trials", opt["n_trials"], "must be >= 0")
    store = Store(cfg["store"]["path"]) if cfg["store"].get("write", True) else None
    objective = PantographObjective(cfg, store)
    grid.warm_up()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = make_study(cfg, out, len(objective.objectives), bool(objective.constraints))
    study.optimize(objective, n_trials=int(opt["n_trials"]), n_jobs=int(opt.get("n_jobs", 1)), catch=(Exception,),
                   show_progress_bar=bool(cfg["parallel"].get("progress", True)))
    return write_outputs(cfg, out, study, objective)


def write_outputs(cfg, out: Path, study, objective) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    opt = cfg["optimize"]
    best = best_trial(study)
    states = pd.Series([t.state.name for t in study.trials]).value_counts().to_dict()
    summary = {"study": opt["study_name"], "storage": storage_url(cfg, out), "trials": len(study.trials),
               "states": states, "objectives": objective.objectives, "constraints": objective.constraints}
    _plots(study, out, objective)
    if best is None:
        summary["best"] = None
        atomic_write_text(json.dumps(summary, indent=2), out / "summary.json")
        atomic_write_text(f"# Study {opt['study_name']}\n\nNo feasible completed trial yet ({states}).\n", out / "summary.md")
        print(f"no feasible trial yet: {states}")
        return summary
    design = {**{k: cfg["pantograph"][k] for k in PANTOGRAPH_KEYS}, **best.params}
    fixed = {k: float(b["low"]) for k, b in opt["bounds"].items() if b["low"] == b["high"]}
    design.update(fixed)
    name = f"{opt['study_name']}_best"
    yaml_path = out / "conf" / "pantograph" / f"{name}.yaml"
    doc = {"name": name, **{k: float(v) for k, v in design.items()},
           "F2_amplitude": 0.0, "F2_frequency": 0.0,
           "provenance": {"all": f"catstudy optimize: study {opt['study_name']}, trial {best.number}, "
                                 f"objectives {objective.objectives} = {list(best.values)}, storage {summary['storage']}"}}
    atomic_write_text("# Best pantograph design of an Optuna study. Copy into conf/pantograph/ to use it as\n"
                      f"# pantograph={name}, or pass hydra.searchpath=[file://{(out / 'conf').resolve()}].\n"
                      + yaml.safe_dump(doc, sort_keys=False), yaml_path)
    base_df = objective.run({}, store=False)
    best_df = objective.run({k: design[k] for k in PANTOGRAPH_KEYS}, store=False)
    both = pd.concat([base_df.assign(model=f"baseline {cfg['pantograph']['name']}"),
                      best_df.assign(model=f"best (trial {best.number})")])
    plots.force_vs_speed(both, list(both["model"].unique()), out / "best_vs_baseline",
                         f"{opt['model']}: best design against the baseline pantograph")
    summary["best"] = {"trial": best.number, "values": list(best.values), "params": best.params,
                       "yaml": str(yaml_path), "baseline_values": objective_values(base_df, objective.objectives)}
    atomic_write_text(json.dumps(summary, indent=2, default=float), out / "summary.json")
    md = [f"# Study `{opt['study_name']}`", "",
          f"{len(study.trials)} trials ({', '.join(f'{k}: {v}' for k, v in states.items())}); storage `{summary['storage']}`.",
          f"Model {opt['model']} over {len(base_df)} speeds; objectives {objective.objectives} (minimised), "
          f"constraints {objective.constraints}.", "",
          "| | " + " | ".join(objective.objectives) + " |", "|---|" + "---|" * len(objective.objectives),
          "| baseline | " + " | ".join(f"{v:.4g}" for v in summary["best"]["baseline_values"]) + " |",
          f"| best (trial {best.number}) | " + " | ".join(f"{v:.4g}" for v in best.values) + " |", "",
          "Best design: " + ", ".join(f"{k} = {v:.4g}" for k, v in design.items()), "",
          f"Use it: `cp {yaml_path} conf/pantograph/` then `pantograph={name}`.", "",
          "![history](history.png)", "", "![best vs baseline](best_vs_baseline.png)", ""]
    atomic_write_text("\n".join(md), out / "summary.md")
    print(f"best trial {best.number}: {objective.objectives} = {[round(v, 5) for v in best.values]} "
          f"(baseline {[round(v, 5) for v in summary['best']['baseline_values']]}); wrote {yaml_path}")
    return summary


def _plots(study, out: Path, objective) -> None:
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    import warnings

    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    jobs = []
    if len(objective.objectives) == 1:
        jobs.append(("history", lambda: ovm.plot_optimization_history(study)))
    else:
        jobs.append(("history", lambda: ovm.plot_optimization_history(study, target=lambda t: t.values[0],
                                                                      target_name=objective.objectives[0])))
        jobs.append(("pareto", lambda: ovm.plot_pareto_front(study, target_names=objective.objectives)))
    if len(done) >= 3:
        kw = {} if len(objective.objectives) == 1 else {"target": lambda t: t.values[0],
                                                         "target_name": objective.objectives[0]}
        jobs.append(("importances", lambda: ovm.plot_param_importances(study, **kw)))
    for name, fn in jobs:
        try:
            ax = fn()
            fig = ax.figure if hasattr(ax, "figure") else ax[0].figure
            fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
            plt.close(fig)
        except (ValueError, RuntimeError, ZeroDivisionError) as e:  # e.g. too few trials for importances
            atomic_write_text(f"{name} not drawn: {e}\n", out / f"{name}.txt")


# ---------------------------------------------------------------------------- calibration
CATENARY_TUNABLE = {"messenger_tension": ("messenger", "tension"), "contact_wire_tension": ("contact_wire", "tension"),
                    "support_stiffness": ("contact_wire", "support_stiffness"), "first_dropper": None}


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


CALIBRATED_PROVENANCE = {"messenger_tension": ["messenger.tension"], "contact_wire_tension": ["contact_wire.tension"],
                         "support_stiffness": ["contact_wire.support", "contact_wire.support_stiffness"],
                         "first_dropper": ["droppers"]}


class CalibrationObjective:
    def __init__(self, cfg: dict, store: Store | None):
        self.cfg, self.store = cfg, store
        _check_bounds(cfg["optimize"]["bounds"], CATENARY_TUNABLE)
        self.lock = threading.Lock()
        prepare(dict(cfg, models=list(build.PAPER_MODELS)))  # validate before any work

    def evaluate(self, params: dict, trial_number: int | None = None, store: bool = True):
        from ..catenary.smooth import SmoothStiffness
        from .commands import stiffness_summary

        cat = calibrated_catenary(self.cfg["catenary"], params)
        cfg = dict(self.cfg, catenary=cat, models=list(build.PAPER_MODELS), grid={})
        cases = prepare(cfg)
        profiles, tables = profiles_for(cases)
        table = next(iter(tables.values()))
        summary = stiffness_summary(table, SmoothStiffness.from_table(table))
        rows = []
        for case in cases:
            if trial_number is not None:
                case["trial"] = trial_number
            case["git_commit"] = ""
            rows.append(grid.run_case(case, grid.profile_of(case, profiles))[0])
        if store and self.store is not None:
            with self.lock:
                self.store.write_cases(rows)
        df = pd.DataFrame(rows)
        claims = analysis.claims(df, summary, cfg["pantograph"], float(cat["span"]))
        return analysis.calibration_loss(claims), claims, cat

    def __call__(self, trial):
        params = _suggest(trial, self.cfg["optimize"]["bounds"])
        try:
            loss, claims, _ = self.evaluate(params, trial.number)
        except Exception as e:
            trial.set_user_attr("fail_reason", f"{type(e).__name__}: {e}")
            raise
        trial.set_user_attr("deviations", {r["key"]: (None if not np.isfinite(r["deviation"]) else r["deviation"])
                                           for _, r in claims.iterrows()})
        return loss


def run_calibration(cfg: dict, out: Path):
    opt = cfg["optimize"]
    store = Store(cfg["store"]["path"]) if cfg["store"].get("write", True) else None
    objective = CalibrationObjective(cfg, store)
    grid.warm_up()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = make_study(cfg, out, 1, False)
    study.optimize(objective, n_trials=int(opt["n_trials"]), n_jobs=int(opt.get("n_jobs", 1)), catch=(Exception,),
                   show_progress_bar=bool(cfg["parallel"].get("progress", True)))
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if not done:
        print("no completed calibration trial")
        return None
    best = min(done, key=lambda t: t.value)
    fixed = {k: float(b["low"]) for k, b in opt["bounds"].items() if b["low"] == b["high"]}
    params = {**fixed, **best.params}
    loss, claims, cat = objective.evaluate(params, store=False)
    base_loss, base_claims, _ = objective.evaluate({}, store=False)
    out.mkdir(parents=True, exist_ok=True)
    cat["name"] = "manabe_calibrated"
    prov = dict(cat.get("provenance") or {})
    for key, v in params.items():
        b = opt["bounds"][key]
        note = (f"calibrated: {key} = {v:.6g} (range {b['low']:g}-{b['high']:g}), study {opt['study_name']} "
                f"trial {best.number}")
        for target in CALIBRATED_PROVENANCE[key]:
            prov[target] = note
    prov["calibration_loss"] = (f"{loss:.4f} on the calibration grid ({cfg['simulation']['spans']} spans, "
                                f"{len(cfg['speeds_kmh'])} speeds); reconstruction: {base_loss:.4f}")
    for _, r in claims.iterrows():
        dev = "not found" if not np.isfinite(r["deviation"]) else f"{r['deviation'] * 100:+.1f} %"
        prov[f"deviation.{r['key']}"] = f"{r['catstudy']:.4g} vs paper {r['paper']:g} {r['unit']} ({dev})"
    cat["provenance"] = prov
    text = ("# Catenary calibrated by `catstudy optimize experiment=calibrate_catenary` against the paper's\n"
            "# stated results (catstudy.framework.analysis.PAPER_CLAIMS). Loss = sum of squared relative\n"
            "# deviations (unreadable claims count 1). Values not listed under provenance as calibrated\n"
            "# are those of manabe_simple.\n" + yaml.safe_dump(cat, sort_keys=False))
    atomic_write_text(text, out / "manabe_calibrated.yaml")
    if opt.get("write_conf"):
        atomic_write_text(text, Path(__file__).resolve().parents[2] / "conf" / "catenary" / "manabe_calibrated.yaml")
    table = claims.assign(reconstruction=base_claims["catstudy"])
    table.to_csv(out / "calibration_claims.csv", index=False)
    print(f"calibration: best trial {best.number} loss {loss:.4f} (reconstruction {base_loss:.4f}); params {params}")
    print(table[["key", "paper", "reconstruction", "catstudy", "deviation"]].to_string(index=False))
    return {"loss": loss, "params": params, "trial": best.number}
