"""What a study writes into its run directory (and, for a calibration, the file the user
names): summaries, the trials table, the best design or calibrated catenary, figures.
YAML provenance names the study, trial and record, never a numeric result."""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import yaml

from ... import plotting as plots
from ...framework.store import atomic_write_text
from . import criteria, storage
from .storage import PANTOGRAPH_KEYS, best_trial

CALIBRATED_PROVENANCE = {"messenger_tension": ["messenger.tension"], "contact_wire_tension": ["contact_wire.tension"],
                         "support_stiffness": ["contact_wire.support", "contact_wire.support_stiffness"],
                         "first_dropper": ["droppers"]}
LEGACY_PROVENANCE = ("calibration_loss", "deviation.")  # numeric entries of older calibrations: dropped on merge


def record_path(out: Path) -> str:
    """``out`` relative to the working directory when inside it (what a committed
    record should cite), else as given."""
    try:
        return str(Path(out).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(out)


def _states(study) -> dict:
    return pd.Series([t.state.name for t in study.trials], dtype=object).value_counts().to_dict()


# ------------------------------------------------------------------------------ design
def design_outputs(cfg: dict, out: Path, study, objective) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    opt = cfg["optimize"]
    best = best_trial(study)
    states = _states(study)
    summary = {"study": opt["study_name"], "storage": storage.storage_url(cfg), "trials": len(study.trials),
               "states": states, "objectives": objective.objectives, "constraints": objective.constraints,
               "code": storage.code_provenance()}
    atomic_write_text(storage.trials_table(study, objective.objectives, objective.constraints).to_csv(index=False),
                      out / "history.csv")
    _plots(study, out, objective.objectives)
    if best is None:
        summary["best"] = None
        atomic_write_text(json.dumps(summary, indent=2), out / "summary.json")
        atomic_write_text(f"# Study {opt['study_name']}\n\nNo feasible completed trial yet ({states}).\n", out / "summary.md")
        print(f"no feasible trial yet: {states}")
        return summary
    design = {**{k: cfg["pantograph"][k] for k in PANTOGRAPH_KEYS}, **storage.fixed_values(objective.bounds),
              **best.params}
    name = f"{opt['study_name']}_best"
    yaml_path = out / "conf" / "pantograph" / f"{name}.yaml"
    doc = {"name": name, **{k: float(v) for k, v in design.items()}, "F2_amplitude": 0.0, "F2_frequency": 0.0,
           "provenance": {"all": f"catstudy optimize: study {opt['study_name']}, trial {best.number} (objectives "
                                 f"{', '.join(objective.objectives)}); record {record_path(out)}"}}
    print(f"optimize: evaluating the best trial {best.number} and the baseline pantograph, writing the record",
          flush=True)
    base_df = objective.run({}, store=False)
    best_df = objective.run({k: design[k] for k in PANTOGRAPH_KEYS}, store=False)
    base_vals = criteria.objective_values(base_df, objective.objectives)
    better = better_than(list(best.values), base_vals)
    verdict = ("better than the baseline" if better else
               f"NOT better than the baseline {cfg['pantograph']['name']}: keep the baseline, or search longer or wider")
    atomic_write_text("# Best pantograph design of an Optuna study. Copy it into conf/pantograph/ to use it as\n"
                      f"# pantograph={name} (or put {record_path(out / 'conf')} on Hydra's search path).\n"
                      f"# This design is {verdict} ({', '.join(objective.objectives)}: "
                      f"{[round(v, 5) for v in best.values]} against {[round(v, 5) for v in base_vals]}).\n"
                      + yaml.safe_dump(doc, sort_keys=False), yaml_path)
    both = pd.concat([base_df.assign(model=f"baseline {cfg['pantograph']['name']}"),
                      best_df.assign(model=f"best (trial {best.number})")])
    plots.force_vs_speed(both, list(both["model"].unique()), out / "best_vs_baseline",
                         f"{opt['model']}: best design against the baseline pantograph")
    summary["best"] = {"trial": best.number, "values": list(best.values), "params": best.params,
                       "yaml": record_path(yaml_path), "baseline_values": base_vals, "better_than_baseline": better}
    atomic_write_text(json.dumps(summary, indent=2, default=float), out / "summary.json")
    doc_lines = "\n".join(f"- `{n}`: {criteria.OBJECTIVES[n].doc}" for n in objective.objectives)
    md = [f"# Study `{opt['study_name']}`", "",
          f"{len(study.trials)} trials ({', '.join(f'{k}: {v}' for k, v in states.items())}); storage "
          f"`{summary['storage']}`.",
          f"Model {opt['model']} over {len(base_df)} speeds; objectives (minimised):", "", doc_lines, "",
          f"Constraints: {objective.constraints}.", "",
          "| | " + " | ".join(objective.objectives) + " |", "|---|" + "---|" * len(objective.objectives),
          "| baseline | " + " | ".join(f"{v:.4g}" for v in base_vals) + " |",
          f"| best (trial {best.number}) | " + " | ".join(f"{v:.4g}" for v in best.values) + " |", "",
          f"The best design is **{verdict}**.", "",
          "Best design: " + ", ".join(f"{k} = {v:.4g}" for k, v in design.items()), "",
          f"Use it: `cp {record_path(yaml_path)} conf/pantograph/` then `pantograph={name}`.", "",
          "Every trial: `history.csv`.", "",
          "![history](history.png)", "", "![best vs baseline](best_vs_baseline.png)", ""]
    atomic_write_text("\n".join(md), out / "summary.md")
    print(f"best trial {best.number}: {objective.objectives} = {[round(v, 5) for v in best.values]} "
          f"(baseline {[round(v, 5) for v in base_vals]}): {verdict}; wrote {yaml_path}")
    return summary


def better_than(values, baseline) -> bool:
    """Minimised objectives: ``values`` dominate ``baseline`` (none worse, one better)."""
    return all(v <= b for v, b in zip(values, baseline)) and any(v < b for v, b in zip(values, baseline))


def _plots(study, out: Path, objectives) -> None:
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    jobs = []
    kw = {} if len(objectives) == 1 else {"target": lambda t: t.values[0], "target_name": objectives[0]}
    jobs.append(("history", lambda: ovm.plot_optimization_history(study, **kw)))
    if len(objectives) > 1:
        jobs.append(("pareto", lambda: ovm.plot_pareto_front(study, target_names=objectives)))
    if len(done) >= 3:
        jobs.append(("importances", lambda: ovm.plot_param_importances(study, **kw)))
    for name, fn in jobs:
        try:
            with warnings.catch_warnings():  # here only: the plots are experimental, and every objective is minimised
                warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
                warnings.filterwarnings("ignore", message="PedAnovaImportanceEvaluator computes the importances",
                                        category=UserWarning)
                ax = fn()
            fig = ax.figure if hasattr(ax, "figure") else ax[0].figure
            fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
            plt.close(fig)
        except (ValueError, RuntimeError, ZeroDivisionError) as e:  # e.g. too few trials for importances
            atomic_write_text(f"{name} not drawn: {e}\n", out / f"{name}.txt")


# ------------------------------------------------------------------------- calibration
def claims_record(objective, calibrated: pd.DataFrame, reconstruction: pd.DataFrame) -> pd.DataFrame:
    """Every claim with its role (fitted | held_out), the paper value, and the
    reconstruction's and the calibrated catenary's values and relative deviations."""
    t = calibrated[["key", "claim", "unit", "paper"]].copy()
    t.insert(1, "role", np.where(t["key"].isin(objective.fitted), "fitted", "held_out"))
    t["reconstruction"] = reconstruction["catstudy"].to_numpy()
    t["deviation_reconstruction"] = reconstruction["deviation"].to_numpy()
    t["calibrated"] = calibrated["catstudy"].to_numpy()
    t["deviation_calibrated"] = calibrated["deviation"].to_numpy()
    return t


def calibrated_document(cfg, objective, best, params, cat, name, record) -> dict:
    """The calibrated catenary config; its provenance names study, trial, record and the
    fitted and held-out claim keys (no numeric results)."""
    opt = cfg["optimize"]
    doc = json.loads(json.dumps(cat))
    doc["name"] = name
    prov = dict(cat.get("provenance") or {})
    note = f"calibrated: study {opt['study_name']} trial {best.number}, see {record}"
    for key in params:
        for target in CALIBRATED_PROVENANCE[key]:
            prov[target] = note
    prov["calibration"] = (f"catstudy optimize, target catenary: study {opt['study_name']} trial {best.number}; "
                           f"record {record} (trials.csv, calibration_claims.csv)")
    prov["fitted_claims"] = ", ".join(objective.fitted)
    prov["held_out_claims"] = ", ".join(objective.held_out)
    doc["provenance"] = prov
    return doc


def _deep_merge(old: dict, new: dict) -> dict:
    """``new`` over ``old``, recursively for mappings; keys only ``old`` has are kept after ``new``'s."""
    out = {}
    for k, v in new.items():
        out[k] = _deep_merge(old[k], v) if isinstance(v, dict) and isinstance(old.get(k), dict) else v
    out.update({k: v for k, v in old.items() if k not in new})
    return out


def merge_catenary(existing: dict | None, new: dict) -> dict:
    """``new`` with the keys of ``existing`` it does not define kept (e.g. FE data another
    tool appended); provenance merged the same way, less numeric entries of older runs."""
    existing = existing or {}
    out = _deep_merge({k: v for k, v in existing.items() if k != "provenance"},
                      {k: v for k, v in new.items() if k != "provenance"})
    prov = dict(new.get("provenance") or {})
    for k, v in (existing.get("provenance") or {}).items():
        if k not in prov and not k.startswith(LEGACY_PROVENANCE):
            prov[k] = v
    out["provenance"] = prov
    return out


def _header(cfg, record) -> str:
    return ("# Catenary calibrated by `catstudy optimize experiment=calibrate_catenary`. The values whose\n"
            "# provenance says \"calibrated\" were fitted to the paper claims in provenance.fitted_claims\n"
            "# (catstudy.claims.PAPER_CLAIMS); provenance.held_out_claims took no part in the\n"
            f"# fit and are a prediction. Other values are those of {cfg['catenary']['name']}. Deviations:\n"
            f"# {record}/calibration_claims.csv and summary.md.\n")


def calibration_outputs(cfg, out: Path, study, objective, best, params, cat, calibrated, reconstruction,
                        write_conf: Path | None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    opt = cfg["optimize"]
    record = record_path(out)
    name = write_conf.stem if write_conf is not None else cfg["catenary"]["name"].replace("_simple", "") + "_calibrated"
    doc = calibrated_document(cfg, objective, best, params, cat, name, record)
    text = _header(cfg, record) + yaml.safe_dump(doc, sort_keys=False)
    atomic_write_text(text, out / f"{name}.yaml")
    table = claims_record(objective, calibrated, reconstruction)
    atomic_write_text(table.to_csv(index=False), out / "calibration_claims.csv")
    atomic_write_text(storage.trials_table(study, ["loss_fitted"]).to_csv(index=False), out / "trials.csv")
    losses = {f"{part}_{which}": objective.loss(t, keys)
              for which, t in (("calibrated", calibrated), ("reconstruction", reconstruction))
              for part, keys in (("fitted", objective.fitted), ("held_out", objective.held_out))}
    summary = {"study": opt["study_name"], "storage": storage.storage_url(cfg), "trials": len(study.trials),
               "states": _states(study), "best_trial": best.number, "params": params, "loss": losses,
               "fitted_claims": objective.fitted, "held_out_claims": objective.held_out, "code": storage.code_provenance()}
    atomic_write_text(json.dumps(summary, indent=2, default=float), out / "summary.json")
    atomic_write_text(_calibration_markdown(summary, table), out / "summary.md")
    if write_conf is not None:
        existing = yaml.safe_load(write_conf.read_text()) if write_conf.exists() else None
        atomic_write_text(_header(cfg, record) + yaml.safe_dump(merge_catenary(existing, doc), sort_keys=False),
                          write_conf)
    print(f"calibration: best trial {best.number} of {len(study.trials)}; loss on the fitted claims "
          f"{losses['fitted_calibrated']:.4f} (reconstruction {losses['fitted_reconstruction']:.4f}), on the held-out "
          f"claims {losses['held_out_calibrated']:.4f} (reconstruction {losses['held_out_reconstruction']:.4f}); "
          f"params {params}" + (f"; wrote {write_conf}" if write_conf is not None else ""))
    with pd.option_context("display.width", 160):
        print(table[["key", "role", "paper", "reconstruction", "calibrated", "deviation_calibrated"]]
              .to_string(index=False))
    return {"loss": losses["fitted_calibrated"], "losses": losses, "params": params, "trial": best.number,
            "table": table, "name": name}


def _pct(v) -> str:
    return "not found" if not np.isfinite(v) else f"{v * 100:+.1f} %"


def _calibration_markdown(summary, table) -> str:
    L = summary["loss"]
    lines = [f"# Calibration `{summary['study']}`", "",
             f"{summary['trials']} trials ({', '.join(f'{k}: {v}' for k, v in summary['states'].items())}); best "
             f"trial {summary['best_trial']}: " + ", ".join(f"{k} = {v:.6g}" for k, v in summary["params"].items()),
             "", "Loss = sum of squared relative deviations (a claim not found counts 1).", "",
             "| claims | reconstruction | calibrated |", "|---|---|---|",
             f"| fitted ({len(summary['fitted_claims'])}) | {L['fitted_reconstruction']:.4f} | "
             f"{L['fitted_calibrated']:.4f} |",
             f"| held out ({len(summary['held_out_claims'])}), a prediction | {L['held_out_reconstruction']:.4f} | "
             f"{L['held_out_calibrated']:.4f} |", "",
             "| claim | role | paper | reconstruction | calibrated |", "|---|---|---|---|---|"]
    for _, r in table.iterrows():
        unit = "" if r["unit"] == "-" else f" {r['unit']}"
        lines.append(f"| {r['key']} | {r['role']} | {r['paper']:g}{unit} | {r['reconstruction']:.4g} "
                     f"({_pct(r['deviation_reconstruction'])}) | {r['calibrated']:.4g} "
                     f"({_pct(r['deviation_calibrated'])}) |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------- catenary design
def catenary_design_outputs(cfg: dict, out: Path, study, design, runs: list) -> dict:
    """The record (``out``: history.csv, summary.json, summary.md, the best catenary's
    YAML) and, when report.kind is catenary_design, the report page with its figures in
    report.out_dir (else the figures go to ``out``). ``runs``: every run of the study
    (trials, wall time [s], load averages)."""
    import os

    from . import page as rep

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    prov = storage.code_provenance()
    run = {"runs": runs, **{k: prov.get(k) for k in ("git_commit", "git_dirty", "physics_version")}}
    df = rep.trials_frame(study, design)
    atomic_write_text(df.to_csv(index=False), out / "history.csv")
    s = rep.summary(df, design)
    record = record_path(out)
    if s["best"] is not None:
        s["best_yaml"] = record_path(_best_catenary_yaml(cfg, out, design, s["best"], record))
    page_dir = Path(cfg["report"]["out_dir"]) if (cfg.get("report") or {}).get("kind") == "catenary_design" else None
    fig_dir = page_dir or out
    fig_dir.mkdir(parents=True, exist_ok=True)
    figures = {}
    if s["complete"]:
        figures["pareto"] = rep.pareto_figure(df, design, fig_dir / "pareto.png")
        figures["parameters"] = rep.parameters_figure(df, design, fig_dir / "parameters.png")
    if s["feasible"]:
        figures["history"] = rep.history_figure(df, design, fig_dir / "history.png")
    if s["benchmark"] is not None and s["best"] is not None:
        figures["force"] = _force_figure(cfg, design, s, fig_dir / "force.png")
    atomic_write_text(rep.dumps({"study": cfg["optimize"]["study_name"], "storage": storage.storage_url(cfg),
                                 "definition": design.definition(), **s, "run": run}), out / "summary.json")
    here = os.path.relpath(fig_dir.resolve(), out.resolve())
    atomic_write_text(rep.page(cfg, design, s, run, figures, record, "" if here == "." else here + "/"),
                      out / "summary.md")
    if page_dir is not None:
        rep.write_page(page_dir, rep.page(cfg, design, s, run, figures, record))
    line = f"catenary design: {s['trials']} trials, {s['rejected']} rejected before simulation, {s['feasible']} feasible"
    if s.get("improvement"):
        line += (f"; best trial {s['best']['trial']}: trailing sigma/Fm {s['best']['trailing_cv']:.4f} against the "
                 f"benchmark's {s['benchmark']['trailing_cv']:.4f} ({s['improvement']['trailing_cv'] * 100:.1f} % lower)")
    print(line + f"; wrote {out / 'summary.md'}" + (f" and {page_dir / 'README.md'}" if page_dir else ""))
    return {**s, "run": run, "figures": {k: str(v) for k, v in figures.items()}}


def _best_catenary_yaml(cfg, out: Path, design, best: dict, record: str) -> Path:
    name = f"{cfg['optimize']['study_name']}_best"
    cat = design.catenary_for(best["params"])
    cat["name"] = name
    cat["provenance"] = {**(cfg["catenary"].get("provenance") or {}),
                         "design": f"catstudy optimize (target catenary_design): study {cfg['optimize']['study_name']}, "
                                   f"trial {best['trial']}; the searched values "
                                   f"({', '.join(design.bounds)}) are that trial's; record {record}"}
    path = out / "conf" / "catenary" / f"{name}.yaml"
    atomic_write_text(f"# Best catenary design of the study {cfg['optimize']['study_name']} (trial {best['trial']}); "
                      f"use it as catenary={name} with {record_path(out / 'conf')} on Hydra's search path.\n"
                      + yaml.safe_dump(cat, sort_keys=False), path)
    return path


def _force_figure(cfg, design, s, path):
    """The trailing pantograph's 0-20 Hz force over the window, benchmark and best design
    (two runs recorded again, read-only against the store's cache)."""
    from ...dynamics.fe.statistics import lowpass
    from ...framework.execute import Runner
    from ...framework.store import Store
    from ...framework.sweep import context_for
    from . import page as rep

    store = Store.of(cfg["store"])
    runner = Runner(context_for(store, False))
    records = {}
    for label, d in ((f"benchmark (trial {s['benchmark']['trial']})", s["benchmark"]),
                     (f"best (trial {s['best']['trial']})", s["best"])):
        case = design.case_for(d["params"])
        _, res = runner.run(case, record=True)
        ser = res.series
        dt = float(ser["t_s"][1] - ser["t_s"][0])
        j = len(design.base["simulation"]["pantograph_positions_m"]) - 1
        records[label] = (np.asarray(ser[f"x_m_{j}"]), lowpass(np.asarray(ser[f"f_N_{j}"]), dt, 20.0))
    span = float(design.base["catenary"]["span"])
    w = design.base["simulation"]["window_spans"]
    return rep.force_figure(records, (w[0] * span, w[1] * span), path)
