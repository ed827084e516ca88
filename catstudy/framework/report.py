"""The paper report: Figs. 4-10 and a paper-against-catstudy table, built from the store.

Runs (or, with ``report.recompute=false``, only reads) for each catenary set:
``<experiment_name>_sweep[_<set>]`` (4 models x the paper speeds) and
``<experiment_name>_timeseries[_<set>]`` (4 models x 210, 320 km/h with time series).
With ``report.source`` set to any stored experiment, draws force-against-speed for the
models found there instead.
"""
from __future__ import annotations

import platform
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from .. import __version__
from ..catenary.smooth import SmoothStiffness
from ..errors import ParameterError
from . import analysis, build, grid, plots
from .commands import stiffness_summary
from .store import atomic_write_text, load, load_timeseries
from .sweep import prepare, run_sweep

PAIRS = [("SSWC", 5, 6), ("NSNC", 7, 8), ("NSWC", 9, 10)]
CONF = Path(__file__).resolve().parents[2] / "conf"


def catenary_sets(cfg: dict) -> list[tuple[str, dict]]:
    """(label, catenary config): the composed one, and the calibrated set when it exists
    and differs."""
    sets = [("reconstruction" if cfg["catenary"]["name"] == "manabe_simple" else cfg["catenary"]["name"],
             cfg["catenary"])]
    calibrated = CONF / "catenary" / "manabe_calibrated.yaml"
    if cfg["report"].get("include_calibrated", True) and calibrated.exists() and cfg["catenary"]["name"] != "manabe_calibrated":
        sets.append(("calibrated", OmegaConf.to_container(OmegaConf.load(calibrated), resolve=True)))
    return sets


def _experiment_frames(cfg, label, catenary, recompute):
    base = dict(cfg, catenary=catenary, models=list(build.PAPER_MODELS))
    suffix = "" if label == "reconstruction" else f"_{label}"
    exp_sweep, exp_ts = f"{cfg['experiment_name']}_sweep{suffix}", f"{cfg['experiment_name']}_timeseries{suffix}"
    sweep_cfg = dict(base, experiment_name=exp_sweep, store=dict(cfg["store"], timeseries=False))
    ts_cfg = dict(base, experiment_name=exp_ts, speeds_kmh=list(cfg["report"]["timeseries_speeds_kmh"]),
                  store=dict(cfg["store"], timeseries=True))
    if recompute:
        return run_sweep(sweep_cfg), run_sweep(ts_cfg), exp_sweep
    store = cfg["store"]["path"]
    out = []
    for c in (sweep_cfg, ts_cfg):
        ids = {x["case_id"] for x in prepare(c)}
        df = load(store, experiment=c["experiment_name"])
        have = set(df["case_id"]) if len(df) else set()
        missing = ids - have
        if missing:
            raise ParameterError("report.recompute", False,
                                 f"the store at {store} lacks {len(missing)} of {len(ids)} cases of experiment "
                                 f"'{c['experiment_name']}'; run `catstudy report` with report.recompute=true "
                                 f"(or the sweep) first")
        out.append(df[df["case_id"].isin(ids)])
    return out[0], out[1], exp_sweep


def _stiffness(cfg, catenary):
    case = grid.base_case(dict(cfg, catenary=catenary))
    case["stiffness"]["name"] = "nonsmooth"
    table = build.nonsmooth_table(case)
    smooth = SmoothStiffness.from_table(table)
    return table, smooth, stiffness_summary(table, smooth)


def _timeseries_series(cfg, df_ts, pair_model, span):
    series = {}
    for _, row in df_ts[df_ts["model"].isin(["SSNC", pair_model])].iterrows():
        ts = load_timeseries(cfg["store"]["path"], row["case_id"])
        v = row["speed_kmh"] / 3.6
        t0 = cfg["simulation"]["transient_spans"] * span / v
        sel = (ts["t_s"] >= t0) & (ts["t_s"] <= t0 + 2 * span / v)  # two spans of the steady window
        series[(row["model"], row["speed_kmh"])] = (ts["t_s"][sel] - t0, ts["f_N"][sel])
    return series


def _fmt(v, unit):
    if not np.isfinite(v):
        return "not found"
    return f"{v:.3f}" if unit == "-" else f"{v:.0f}"


def build_report(cfg: dict, run_dir: Path) -> Path:
    t_start = time.perf_counter()
    out = Path(cfg["report"]["out_dir"])
    if cfg["report"].get("source"):
        return source_report(cfg, out)
    recompute = bool(cfg["report"]["recompute"])
    sections, tables, hashes = [], {}, {}
    for label, catenary in catenary_sets(cfg):
        sub = out / label
        table, smooth, summary = _stiffness(cfg, catenary)
        plots.stiffness_figure(table.x, table.k, smooth(table.x), sub / "fig4_stiffness",
                               title=f"Fig. 4 ({label}): stiffness along the centre span", droppers=catenary["droppers"])
        df, df_ts, exp = _experiment_frames(cfg, label, catenary, recompute)
        hashes[label] = build.digest(sorted(df["case_id"]) + sorted(df_ts["case_id"]))
        for model, fig_speed, fig_ts in PAIRS:
            plots.force_vs_speed(df, ["SSNC", model], sub / f"fig{fig_speed}_{model}_vs_SSNC",
                                 f"Fig. {fig_speed} ({label}): {model} against SSNC")
            plots.timeseries_pair(_timeseries_series(cfg, df_ts, model, float(catenary["span"])),
                                  sub / f"fig{fig_ts}_{model}_vs_SSNC_timeseries",
                                  f"Fig. {fig_ts} ({label}): contact force, {model} and SSNC")
        tab = analysis.claims(df, summary, cfg["pantograph"], float(catenary["span"]))
        tables[label] = tab
        sections.append((label, catenary, summary, exp))
        tab.to_csv(sub / "claims.csv", index=False)
    elapsed = time.perf_counter() - t_start
    text = _markdown(cfg, sections, tables, hashes, elapsed)
    atomic_write_text(text, out / "README.md")
    print(f"wrote {out / 'README.md'} in {elapsed:.1f} s")
    return out / "README.md"


def _markdown(cfg, sections, tables, hashes, elapsed) -> str:
    import hydra
    import numba
    import optuna
    import scipy

    labels = [s[0] for s in sections]
    lines = ["# Reproduction of López-García, Carnicero & Maroño (2007)", "",
             "*Influence of stiffness and contact modelling on catenary–pantograph system dynamics*, "
             "J. Sound Vib. 299 (2007) 806–821. Generated by `catstudy report`; every number below was "
             "computed by this run or read from its store.", "",
             "## Paper against catstudy", "",
             "Deviation = (catstudy − paper) / paper. Peaks are local maxima of the maximum contact force in "
             "speed windows that follow from theory (±25 % around V = 3.6 f0 L / n, f0 the lower eigenfrequency "
             "of the pantograph on the mean stiffness) and, for SSWC, ±20 % around the paper's value. Contact loss "
             "is the lowest swept speed where it occurs (noncontact models: where peak-to-peak exceeds maximum).", ""]
    head = "| claim | paper | " + " | ".join(f"{lb} | dev." for lb in labels) + " |"
    lines += [head, "|" + "---|" * (2 + 2 * len(labels))]
    for i, (key, text, paper, unit) in enumerate(analysis.PAPER_CLAIMS):
        cells = []
        for lb in labels:
            r = tables[lb].iloc[i]
            dev = f"{r['deviation'] * 100:+.0f} %" if np.isfinite(r["deviation"]) else "—"
            cells += [_fmt(r["catstudy"], unit), dev]
        lines.append(f"| {text} [{unit}] | {_fmt(paper, unit)} | " + " | ".join(cells) + " |")
    for lb in labels:
        loss = analysis.calibration_loss(tables[lb])
        lines.append(f"\nCalibration loss (sum of squared relative deviations, unreadable claims count 1) of "
                     f"**{lb}**: {loss:.3f}.")
    lines += ["", "### What does not match, and why", "", _mismatch_text(tables), ""]
    for label, catenary, summary, exp in sections:
        lines += [f"## Catenary set: {label} (`{catenary['name']}`)", "",
                  f"Span {catenary['span']:g} m, {catenary['n_spans']} spans, droppers at "
                  f"{', '.join(f'{d:g}' for d in catenary['droppers'])} m; messenger {catenary['messenger']['tension']:.0f} N, "
                  f"contact wire {catenary['contact_wire']['tension']:.0f} N, contact-wire support "
                  f"`{catenary['contact_wire']['support']}`"
                  + (f" ({catenary['contact_wire']['support_stiffness']:.0f} N/m)"
                     if catenary['contact_wire']['support'] == 'spring' else "") + ".", "",
                  f"Stiffness (centre span, μ = {summary['load_N']:g} N): k_max = {summary['k_max_N_per_m']:.0f} N/m, "
                  f"k_min = {summary['k_min_N_per_m']:.0f} N/m, mean nonsmooth = {summary['k_mean_N_per_m']:.0f} N/m, "
                  f"mean smooth = {summary['k_mean_smooth_N_per_m']:.0f} N/m.", "",
                  "Provenance:", ""]
        for k, v in (catenary.get("provenance") or {}).items():
            lines.append(f"- `{k}`: {v}")
        lines += ["", f"Store experiment: `{exp}`; config hash of its cases: `{hashes[label]}`.", ""]
        for name, cap in [("fig4_stiffness", "Fig. 4: nonsmooth and smooth stiffness")] + [
                (f"fig{a}_{m}_vs_SSNC", f"Fig. {a}: {m} against SSNC, maximum and peak-to-peak force")
                for m, a, _ in PAIRS] + [(f"fig{b}_{m}_vs_SSNC_timeseries", f"Fig. {b}: {m} and SSNC time series")
                                         for m, _, b in PAIRS]:
            lines += [f"**{cap}**", "", f"![{cap}]({label}/{name}.png)", ""]
    lines += ["## Run", "",
              f"- built {datetime.now(timezone.utc).isoformat(timespec='seconds')} in {elapsed:.1f} s "
              f"(report.recompute={cfg['report']['recompute']}, parallel.n_jobs={cfg['parallel']['n_jobs']})",
              f"- catstudy {__version__}, git `{grid.git_commit() or 'n/a'}`; Python {platform.python_version()}, "
              f"numpy {np.__version__}, scipy {scipy.__version__}, numba {numba.__version__}, hydra {hydra.__version__}, "
              f"optuna {optuna.__version__}, pandas {pd.__version__}",
              f"- solver {cfg['solver']['name']}, dt = {cfg['solver']['dt']:g} s, {cfg['simulation']['spans']} spans "
              f"with {cfg['simulation']['transient_spans']} discarded; pantograph `{cfg['pantograph']['name']}`", "",
              "## Citation", "",
              "O. López-García, A. Carnicero, J.L. Maroño, Influence of stiffness and contact modelling on "
              "catenary–pantograph system dynamics, Journal of Sound and Vibration 299 (2007) 806–821.", ""]
    return "\n".join(lines)


def _mismatch_text(tables) -> str:
    out = []
    for lb, tab in tables.items():
        bad = tab[~np.isfinite(tab["deviation"]) | (tab["deviation"].abs() > 0.10)]
        if bad.empty:
            out.append(f"- **{lb}**: every claim within 10 %.")
            continue
        items = "; ".join(f"{r['claim']} ({'not found' if not np.isfinite(r['catstudy']) else _fmt(r['catstudy'], r['unit'])} "
                          f"vs {_fmt(r['paper'], r['unit'])} {r['unit']})" for _, r in bad.iterrows())
        out.append(f"- **{lb}**: more than 10 % off or not found: {items}.")
    cal = tables.get("calibrated")
    if cal is not None:
        r = cal.set_index("key").loc["stiffness_ratio"]
        dyn = cal[~cal["key"].str.startswith("stiffness")]["deviation"].abs()
        if abs(r["deviation"]) > 0.10 and np.isfinite(dyn).all() and dyn.max() <= 0.12:
            out.append(f"- The calibrated set meets the dynamic statements (all within {dyn.max() * 100:.0f} %) only with "
                       f"a stiffness contrast the paper does not report: mean smooth / mean nonsmooth = "
                       f"{r['catstudy']:.2f} against 1.2. With tensions, steady-arm stiffness and the first-dropper "
                       "position as the only free data, the paper's static and dynamic statements are not met "
                       "together; its catenary must differ in data it does not give (span, dropper count, "
                       "masses, the load of its stiffness computation).")
    out.append("- The paper's catenary (Manabe & Fujii 1989) is not published; the reconstruction is a typical "
               "Japanese simple catenary, and the calibrated set fits only tensions, steady-arm stiffness and "
               "dropper layout within physical ranges. The model itself (Eq. 9, Table 1) is not bent to match.")
    return "\n".join(out)


def source_report(cfg: dict, out: Path) -> Path:
    """Force-against-speed figures for any stored experiment (``report.source``)."""
    exp = cfg["report"]["source"]
    df = load(cfg["store"]["path"], experiment=exp)
    if df.empty:
        raise ParameterError("report.source", exp, f"no such experiment in the store at {cfg['store']['path']}")
    models = sorted(df["model"].unique())
    plots.force_vs_speed(df, models, out / f"{exp}_force_vs_speed", f"{exp}: maximum and peak-to-peak force")
    lines = [f"# Experiment `{exp}`", "", f"{len(df)} stored cases, models {', '.join(models)}.", "",
             f"![force against speed]({exp}_force_vs_speed.png)", ""]
    atomic_write_text("\n".join(lines), out / "README.md")
    print(f"wrote {out / 'README.md'}")
    return out / "README.md"
