"""Catenary design search: a trial is one FE run of the sampled catenary at the design
speed with two pantographs at the design spacing (TSI 4.2.13); the trailing pantograph's
sigma/Fm of the 0-20 Hz force is minimised (with the leading one's: a Pareto front),
subject to the steady-arm uplift; a sampled catenary that is not physical or breaks the
line's design rules (V <= 0.7 c) is rejected before any simulation: its trial is pruned
with the one-line reason, and the record counts it.

Trials are asked in batches of ``optimize.n_jobs`` and each batch runs as one set of
cases through the framework (:func:`catstudy.framework.sweep.run_cases`: the store with
provenance and the trial number, ``parallel.n_jobs`` worker processes, the FE basis of
each sampled catenary built once into the run's cache); ask-and-tell with TPE's constant
liar keeps the trials of a batch apart.
"""
from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import optuna
import pandas as pd

from ...assessment import design_spacing_m
from ...errors import ParameterError
from ...framework.execute import SweepInterrupted
from ...framework.sweep import prepare, run_cases
from ...models import family_of, refuse_withheld
from . import storage

NATIVE_CONSTRAINTS = hasattr(optuna.trial.Trial, "set_constraint")  # Optuna >= 5; else a sampler constraints_func
LEAD, TRAIL = "leading", "trailing"


@dataclass(frozen=True)
class Tunable:
    key: str  #: the catenary config key it sets (``droppers``: the number of droppers per span)
    unit: str
    integer: bool = False


TUNABLE = {
    "messenger_tension": Tunable("messenger.tension", "N"),
    "contact_wire_tension": Tunable("contact_wire.tension", "N"),
    "presag": Tunable("contact_wire.presag", "m"),
    "steady_arm_stiffness": Tunable("contact_wire.support_stiffness", "N_per_m"),
    "messenger_support_stiffness": Tunable("messenger.support_stiffness", "N_per_m"),
    "dropper_axial_stiffness": Tunable("dropper.axial_stiffness", "N"),
    # droppers per span, evenly spaced between the base layout's first and last dropper
    "droppers": Tunable("droppers", "-", integer=True),
}


@dataclass(frozen=True)
class Criterion:
    name: str
    doc: str
    value: Callable[[dict], float]  #: of a trial's metrics (:func:`metrics`)
    reads: tuple = ()  #: the statistics columns of the rows it reads


OBJECTIVES = {c.name: c for c in (
    Criterion("trailing_cv", "sigma/Fm of the trailing pantograph's 0-20 Hz force [-]", lambda m: m["trailing_cv"],
              ("f_std_lp_N", "f_mean_lp_N")),
    Criterion("leading_cv", "sigma/Fm of the leading pantograph's 0-20 Hz force [-]", lambda m: m["leading_cv"],
              ("f_std_lp_N", "f_mean_lp_N")),
    Criterion("s0_mm", "steady-arm uplift S0, the larger of the two pantographs' [mm]", lambda m: m["s0_mm"],
              ("uplift_max_mm",)),
)}
# feasible when <= 0
CONSTRAINTS = {c.name: c for c in (
    Criterion("uplift", "S0 - the admissible uplift (assessment.steady_arm_uplift: space / factor) [mm]",
              lambda m: m["s0_mm"] - m["uplift_limit_mm"], ("uplift_max_mm",)),
    Criterion("trailing_no_loss", "contact-loss fraction of the trailing pantograph [-]",
              lambda m: m["trailing_loss_fraction"], ("loss_fraction",)),
)}


def catenary_with(base: dict, params: dict) -> dict:
    """The base catenary config with the design ``params`` (names of :data:`TUNABLE`)."""
    cat = json.loads(json.dumps(base))
    for name, value in params.items():
        key = TUNABLE[name].key
        if key == "droppers":
            first, last = float(cat["droppers"][0]), float(cat["droppers"][-1])
            cat["droppers"] = [float(x) for x in np.round(np.linspace(first, last, int(value)), 6)]
            continue
        section, leaf = key.split(".")
        cat[section][leaf] = float(value)
    return cat


def base_params(base: dict, bounds: dict) -> dict:
    """The base catenary's own values of the searched parameters."""
    out = {}
    for name in bounds:
        key = TUNABLE[name].key
        if key == "droppers":
            out[name] = len(base["droppers"])
        else:
            section, leaf = key.split(".")
            out[name] = float(base[section][leaf])
    return out


METRIC_COLUMNS = (("mean_lp_N", "f_mean_lp_N"), ("std_lp_N", "f_std_lp_N"), ("max_lp_N", "f_max_lp_N"),
                  ("min_lp_N", "f_min_lp_N"), ("loss_fraction", "loss_fraction"), ("uplift_mm", "uplift_max_mm"))


def metrics(rows: pd.DataFrame, uplift_limit_mm: float, withheld=frozenset()) -> dict:
    """What a trial's two rows (leading first) give the criteria; a column the model
    withholds (``withheld``: NaN by design, no criterion of the study reads it) is kept NaN,
    any other non-finite value raises FloatingPointError."""
    rows = rows.sort_values("pantograph_index")
    lead, trail = rows.iloc[0], rows.iloc[-1]
    out = {f"{role}_{k}": float(r[col]) for role, r in ((LEAD, lead), (TRAIL, trail)) for k, col in METRIC_COLUMNS}
    nan_ok = {f"{role}_{k}" for role in (LEAD, TRAIL) for k, col in METRIC_COLUMNS if col in withheld}
    out.update(leading_cv=out["leading_std_lp_N"] / out["leading_mean_lp_N"],
               trailing_cv=out["trailing_std_lp_N"] / out["trailing_mean_lp_N"],
               s0_mm=max(out["leading_uplift_mm"], out["trailing_uplift_mm"]), uplift_limit_mm=float(uplift_limit_mm),
               speed_ratio_V_c=float(trail["speed_ratio_V_c"]))
    bad = [k for k, v in out.items() if not math.isfinite(v) and k != "uplift_limit_mm" and k not in nan_ok]
    if bad:
        raise FloatingPointError(f"non-finite {', '.join(bad)}")
    return out


def _names(opt: dict, key: str, table: dict, least: int) -> list[str]:
    names = list(opt.get(key) or [])
    if len(names) < least:
        raise ParameterError(f"optimize.{key}", names, f"name at least {least} of {list(table)}")
    for n in names:
        if n not in table:
            raise ParameterError(f"optimize.{key}", n, f"unknown for optimize.target=catenary_design; choose from "
                                                      f"{list(table)}")
    if len(set(names)) != len(names):
        raise ParameterError(f"optimize.{key}", names, "names a criterion twice")
    return names


class CatenaryDesign:
    """Validates the whole study in the constructor (no simulation): the base case, the
    criteria, the bounds (each end a valid parameter value), the design spacing, the
    uplift limit. :meth:`optimize` runs trials in batches."""

    def __init__(self, cfg: dict):
        opt = cfg["optimize"]
        storage.check_counts(opt)
        self.cfg, self.study_name = cfg, opt["study_name"]
        self.objectives = _names(opt, "objectives", OBJECTIVES, 1)
        self.constraints = _names(opt, "constraints", CONSTRAINTS, 0)
        self.bounds = storage.check_bounds(opt["bounds"], TUNABLE)
        self.units = {k: TUNABLE[k].unit for k in self.bounds}
        for name, b in self.bounds.items():
            if TUNABLE[name].integer and (b["low"] != int(b["low"]) or b["high"] != int(b["high"]) or b["low"] < 2):
                raise ParameterError(f"optimize.bounds.{name}", b, "needs integer bounds >= 2 (droppers per span)")
        if cfg["simulation"].get("lowpass_hz") is None or float(cfg["simulation"]["lowpass_hz"]) != 20.0:
            raise ParameterError("simulation.lowpass_hz", cfg["simulation"].get("lowpass_hz"),
                                 "the catenary design reads the 0-20 Hz force (EN 50367): set simulation.lowpass_hz=20")
        speeds = list(cfg.get("speeds_kmh") or [])
        if len(speeds) != 1:
            raise ParameterError("speeds_kmh", speeds, "the catenary design runs at one design speed, e.g. [300]")
        self.speed_kmh = float(speeds[0])
        crit = cfg.get("assessment") or {}
        self.criteria = crit
        self.spacing_m = self._spacing(crit)
        if cfg["simulation"].get("pantograph_positions_m") is not None:
            raise ParameterError("simulation.pantograph_positions_m", cfg["simulation"]["pantograph_positions_m"],
                                 "is set by the catenary design: two pantographs at assessment.s0_run.spacing_m "
                                 "(null: the TSI design spacing of the design speed)")
        self.uplift_limit_mm = self._uplift_limit(crit)
        simulation = {**cfg["simulation"], "pantograph_positions_m": [self.spacing_m, 0.0]}
        self.base_cfg = dict(cfg, simulation=simulation, models=[], grid={})
        self.base = self.case_for(self.base_params())  # the base design must be valid: a config error else
        if family_of(self.base).name != "fe":
            raise ParameterError("model", self.base.get("model"), "the catenary design needs the FE catenary "
                                 "(model=FE): the 1-dof models have no waves, steady arms or uplift")
        if "steady_arm_stiffness" in self.bounds and self.base["catenary"]["contact_wire"].get("support") != "spring":
            raise ParameterError("catenary.contact_wire.support", self.base["catenary"]["contact_wire"].get("support"),
                                 "optimize.bounds.steady_arm_stiffness needs steady arms as springs "
                                 "(catenary.contact_wire.support=spring)")
        refuse_withheld(self.base, {**{f"optimize.objectives {n}": OBJECTIVES[n].reads for n in self.objectives},
                                    **{f"optimize.constraints {n}": CONSTRAINTS[n].reads for n in self.constraints}})
        if self.base.get("pantographs"):
            raise ParameterError("pantographs", len(self.base["pantographs"]), "the catenary design runs two of "
                                 "`pantograph`; leave `pantographs` empty")
        for name, b in self.bounds.items():
            for end in ("low", "high"):
                self._check_value(name, end, b[end])

    # -- definition ----------------------------------------------------------------
    def _spacing(self, crit: dict) -> float:
        s0 = crit.get("s0_run") or {}
        spacing = s0.get("spacing_m")
        if spacing is None:
            return design_spacing_m(self.speed_kmh)
        if isinstance(spacing, bool) or not isinstance(spacing, (int, float)) or not spacing > 0:
            raise ParameterError("assessment.s0_run.spacing_m", spacing, "must be a positive distance [m] (or null)")
        return float(spacing)

    def _uplift_limit(self, crit: dict) -> float:
        up = crit.get("steady_arm_uplift") or {}
        space, factor = up.get("space_mm"), up.get("factor", 2.0)
        if "uplift" not in self.constraints:
            return math.nan
        if space is None:
            raise ParameterError("assessment.steady_arm_uplift.space_mm", space,
                                 "the constraint uplift needs the line's steady-arm space [mm]")
        for key, v in (("space_mm", space), ("factor", factor)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise ParameterError(f"assessment.steady_arm_uplift.{key}", v, "must be a positive number")
        return float(space) / float(factor)

    def definition(self) -> dict:
        """What defines the study (its identity; see storage.open_study)."""
        c = self.base
        keys = ("model", "catenary", "pantograph", "stiffness", "contact", "solver", "simulation")
        return {"target": "catenary_design", **{k: c[k] for k in keys}, "fe": c.get("fe") or {},
                "speed_kmh": self.speed_kmh, "bounds": self.bounds, "objectives": self.objectives,
                "constraints": self.constraints, "uplift_limit_mm": self.uplift_limit_mm,
                "speed_ratio_max": self.criteria.get("speed_ratio_max")}

    def base_params(self) -> dict:
        return base_params(self.cfg["catenary"], self.bounds)

    def _check_value(self, name: str, end: str, value) -> None:
        """A bound must be a valid value of its parameter (its sign, its type); a physically
        impossible catenary at a corner of the box is a rejected sample, not an error."""
        from ...catenary.fe import fe_catenary_from_dict
        from ...models.fe import catenary_model_dict

        try:
            fe_catenary_from_dict(catenary_model_dict({**self.base, "catenary": catenary_with(
                self.cfg["catenary"], {name: value})}))
        except ParameterError as e:
            raise ParameterError(f"optimize.bounds.{name}.{end}", value, f"gives {e}") from None

    # -- trials --------------------------------------------------------------------
    def catenary_for(self, params: dict) -> dict:
        """The catenary config of the design ``params``."""
        return catenary_with(self.cfg["catenary"], params)

    def case_for(self, params: dict, trial: int | None = None) -> dict:
        """The validated case of a design (the FE statics checked; the line's design rules
        applied): ParameterError naming the key before any work."""
        cfg = dict(self.base_cfg, catenary=catenary_with(self.cfg["catenary"], params))
        cases = prepare(cfg)
        case = cases[0]
        family_of(case).design_check(case, self.criteria)
        if trial is not None:
            case["trial"], case["study_name"] = int(trial), self.study_name
        return case

    def suggest(self, trial) -> dict:
        out = {}
        for name, b in self.bounds.items():
            if b["low"] == b["high"]:
                out[name] = int(b["low"]) if TUNABLE[name].integer else b["low"]
            elif TUNABLE[name].integer:
                out[name] = trial.suggest_int(name, int(b["low"]), int(b["high"]))
            else:
                out[name] = trial.suggest_float(name, b["low"], b["high"], log=b["log"])
        return out

    def optimize(self, study, n_trials: int, batch: int, progress: bool = True) -> None:
        """Ask ``n_trials`` trials, ``batch`` at a time; each batch's valid designs run as
        one set of cases; a rejected design's trial is pruned with its reason."""
        done = 0
        while done < n_trials:
            trials = [study.ask() for _ in range(min(batch, n_trials - done))]
            done += len(trials)
            todo = []
            for t in trials:
                params = self.suggest(t)
                try:
                    todo.append((t, self.case_for(params, t.number)))
                except ParameterError as e:
                    t.set_user_attr("rejected", str(e))
                    study.tell(t, state=optuna.trial.TrialState.PRUNED)
            if todo:
                self._run_batch(study, todo)
            if progress:
                print(f"catenary design: {done} of {n_trials} trials asked ({_states_line(study)})", flush=True)

    def _run_batch(self, study, todo) -> None:
        """Run a batch's cases and tell each trial its values. A design that cannot be
        computed (storage.INFEASIBLE) fails its trial with the reason and the study goes on
        (in a batch of several, each case is then run alone: the stored ones are read back,
        so that only the refused design's trial fails); any other error fails the batch's
        trials and stops the study with its traceback."""
        try:
            df = run_cases([c for _, c in todo], self.cfg)
        except (KeyboardInterrupt, SweepInterrupted):
            _fail(study, todo, "interrupted")
            raise
        except storage.INFEASIBLE as e:
            if len(todo) > 1:
                for one in todo:
                    self._run_batch(study, [one])
            else:
                _fail(study, todo, f"{type(e).__name__}: {e}")
            return
        except Exception as e:
            _fail(study, todo, f"stopped the study: {type(e).__name__}: {e}")
            raise
        for t, case in todo:
            try:
                m = metrics(df[df["case_id"] == case["case_id"]], self.uplift_limit_mm,
                            family_of(case).withheld(case)[0])
            except storage.INFEASIBLE as e:
                _fail(study, [(t, case)], f"{type(e).__name__}: {e}")
                continue
            cons = [CONSTRAINTS[n].value(m) for n in self.constraints]
            t.set_user_attr("case_id", case["case_id"])
            t.set_user_attr("metrics", m)
            t.set_user_attr("constraints", cons)
            if NATIVE_CONSTRAINTS:
                for name, value in zip(self.constraints, cons):
                    t.set_constraint(name, value)
            study.tell(t, [OBJECTIVES[n].value(m) for n in self.objectives])


def _fail(study, todo, reason: str) -> None:
    for t, _ in todo:
        t.set_user_attr("fail_reason", reason)
        study.tell(t, state=optuna.trial.TrialState.FAIL)


def _states_line(study) -> str:
    counts = pd.Series([t.state.name for t in study.get_trials(deepcopy=False)], dtype=object).value_counts()
    return ", ".join(f"{k.lower()} {v}" for k, v in counts.items())


def sampler(cfg: dict, study, n_constraints: int):
    """Multivariate TPE with the constant liar (batched trials), seeded by optimize.seed
    plus the trials already stored (a resumed study does not replay its trials)."""
    seed = (int(cfg["optimize"]["seed"]) + len(study.trials)) % 2 ** 32

    def cons(t):
        return t.user_attrs.get("constraints", [0.0] * n_constraints)

    cfunc = cons if n_constraints and not NATIVE_CONSTRAINTS else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True, n_startup_trials=16,
                                          constraints_func=cfunc)


def run_catenary_design(cfg: dict, out: Path, n_trials: int | None = None) -> dict:
    """Validate, open (or resume) the study, run its trials (``n_trials``: default
    optimize.n_trials), write the record into ``out`` and the report page into
    report.out_dir when report.kind is catenary_design."""
    import time

    from .writers import catenary_design_outputs

    t0 = time.perf_counter()
    load0 = _load()
    design = CatenaryDesign(cfg)
    study = storage.open_study(cfg, design.definition(), len(design.objectives), bool(design.constraints))
    study.sampler = sampler(cfg, study, len(design.constraints))
    n = int(cfg["optimize"]["n_trials"] if n_trials is None else n_trials)
    if n == 0 and not study.trials:
        raise ParameterError("optimize.study_name", cfg["optimize"]["study_name"],
                             f"no stored trial in the study's storage (store.path={cfg['store']['path']}): run "
                             "`catstudy optimize experiment=catenary_design` with the same store.path first")
    if not study.trials and n > 0:
        # the base (benchmark) design, evaluated in the study itself under the same rules
        study.enqueue_trial(design.base_params(), user_attrs={"role": "benchmark"})
    progress = bool(cfg["parallel"].get("progress", True))
    print(f"optimize: catenary design {cfg['optimize']['study_name']}, {n} trials at {design.speed_kmh:g} km/h, "
          f"two pantographs {design.spacing_m:g} m apart", flush=True)
    before = {t.number for t in study.get_trials(deepcopy=False)}
    design.optimize(study, n, max(1, int(cfg["optimize"].get("n_jobs", 1))), progress)
    mine = [t for t in study.get_trials(deepcopy=False) if t.number not in before]
    if mine and all(t.state == optuna.trial.TrialState.FAIL for t in mine):
        raise SystemExit(f"catstudy optimize: all {len(mine)} trials of this run failed; first: "
                         f"{mine[0].user_attrs.get('fail_reason', 'unknown')}")
    if n > 0:  # every run of the study, with its time and the machine's load, for the record
        run = {"trials": n, "wall_s": round(time.perf_counter() - t0, 1), "load_start": load0, "load_end": _load(),
               "n_jobs": int(cfg["parallel"].get("n_jobs", 1)), "batch": int(cfg["optimize"].get("n_jobs", 1))}
        study.set_user_attr("runs", list(study.user_attrs.get("runs", [])) + [run])
    return catenary_design_outputs(cfg, Path(out), study, design, list(study.user_attrs.get("runs", [])))


def _load():
    try:
        import os

        return [round(v, 2) for v in os.getloadavg()]
    except (OSError, AttributeError):  # AttributeError: no load average on Windows
        return None


def build_catenary_design_report(cfg: dict, out: Path) -> dict:
    """``catstudy report experiment=catenary_design``: the record (into ``out``) and the
    page (report.out_dir) of the stored study, no new trial."""
    return run_catenary_design(cfg, Path(out), n_trials=0)
