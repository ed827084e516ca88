"""The paper report: Figs. 4-10 and a paper-against-catstudy table, built from the store.

Runs (or, with ``report.recompute=false``, only reads) for each catenary set:
``<experiment_name>_sweep[_<set>]`` (4 models x the paper speeds) and
``<experiment_name>_timeseries[_<set>]`` (4 models x 210, 320 km/h with time series).
With ``report.source`` set to any stored experiment, draws force-against-speed for the
models found there instead.

The README it writes depends only on the configuration, the code and the stored rows:
no time stamp, wall time, commit or library version (those go to
``report_provenance.json`` in the run directory), so a rebuild on the same commit gives
the same bytes. Every catstudy number in it is computed by this run or read from its
store; every sentence that states a finding names the test behind it.
"""
from __future__ import annotations

import hashlib
import json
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
from ..paths import conf_dir
from .. import claims as analysis
from .. import plotting as plots
from ..framework.execute import Runner
from ..framework.provenance import code_provenance
from ..framework.store import Store, atomic_write_text, load, load_timeseries
from ..framework.sweep import context_for, prepare, run_sweep
from ..models import oned

PAIRS = [("SSWC", 5, 6), ("NSNC", 7, 8), ("NSWC", 9, 10)]
REFERENCE = "SSNC"
FLAG = 0.10  # |relative deviation| above which a claim is listed as not matched
PROVENANCE_FILE = "report_provenance.json"
_PACKAGE = Path(__file__).resolve().parents[1]  # catstudy/
_RESULT_WORDS = ("deviation", "loss", "vs paper", "objective", "trial value")


class MixedVersionsError(ParameterError):
    """Rows of one experiment computed by different physics versions."""


def _progress(msg: str) -> None:
    print(f"report: {msg}", flush=True)


def _conf_file(*parts: str) -> Path | None:
    """A packaged or repository config file, wherever the installation keeps it."""
    for root in (conf_dir(), _PACKAGE / "conf", _PACKAGE.parent / "conf"):
        p = root.joinpath(*parts)
        if p.exists():
            return p
    return None


def catenary_sets(cfg: dict) -> list[tuple[str, dict]]:
    """(label, catenary config): the composed one, and the calibrated set when it exists
    and differs."""
    sets = [("reconstruction" if cfg["catenary"]["name"] == "manabe_simple" else cfg["catenary"]["name"],
             cfg["catenary"])]
    calibrated = _conf_file("catenary", "manabe_calibrated.yaml")
    if cfg["report"].get("include_calibrated", True) and calibrated is not None \
            and cfg["catenary"]["name"] != "manabe_calibrated":
        # through the schema, as a composed catenary is: the same defaults (no stitch wire, no
        # overlap), so that the two sets differ only where their files do
        from ..framework.schema import CatenaryConf

        merged = OmegaConf.merge(OmegaConf.structured(CatenaryConf), OmegaConf.load(calibrated))
        sets.append(("calibrated", OmegaConf.to_container(merged, resolve=True)))
    return sets


def _configs(cfg, label, catenary):
    base = dict(cfg, catenary=catenary, models=list(analysis.PAPER_MODELS))
    suffix = "" if label == "reconstruction" else f"_{label}"
    sweep_cfg = dict(base, experiment_name=f"{cfg['experiment_name']}_sweep{suffix}",
                     store=dict(cfg["store"], timeseries=False))
    ts_cfg = dict(base, experiment_name=f"{cfg['experiment_name']}_timeseries{suffix}",
                  speeds_kmh=list(cfg["report"]["timeseries_speeds_kmh"]), store=dict(cfg["store"], timeseries=True))
    return sweep_cfg, ts_cfg


def _frame(c: dict, recompute: bool) -> pd.DataFrame:
    exp, store = c["experiment_name"], c["store"]["path"]
    ids = {x["case_id"] for x in prepare(c)}
    if recompute:
        stored = load(store, experiment=exp)
        have = set(stored["case_id"]) if len(stored) else set()
        _progress(f"  {exp}: {len(ids)} cases, {len(ids - have)} to compute")
        t0 = time.perf_counter()
        df = run_sweep(c)
        _progress(f"  {exp}: done in {time.perf_counter() - t0:.1f} s")
        return df
    df = load(store, experiment=exp)
    missing = ids - (set(df["case_id"]) if len(df) else set())
    if missing:
        raise ParameterError("report.recompute", False,
                             f"the store at {store} lacks {len(missing)} of {len(ids)} cases of experiment "
                             f"'{exp}'; run `catstudy report` with report.recompute=true (or the sweep) first")
    _progress(f"  {exp}: {len(ids)} cases read from the store")
    return df[df["case_id"].isin(ids)].reset_index(drop=True)


def check_one_version(df: pd.DataFrame, experiment: str, what: str) -> list[str]:
    """The physics versions of ``df``'s rows; MixedVersionsError if more than one (a row
    without one counts as its own version). Frames without the column pass unchecked."""
    if "physics_version" not in df.columns or df.empty:
        return []
    v = df["physics_version"]
    versions = sorted(set(v.dropna().astype(str))) + (["<none recorded>"] if v.isna().any() else [])
    if len(versions) > 1:
        raise MixedVersionsError(
            "store.path", experiment,
            f"{what}: the rows of experiment '{experiment}' were computed by {len(versions)} physics versions "
            f"({', '.join(versions)}); a figure mixes none. Recompute them with the current code "
            f"(report.recompute=true, or `catstudy sweep` for that experiment) or use a fresh store")
    return versions


def _stiffness(sweep_cfg):
    """Nonsmooth table of the sweep's catenary (as the sweep computes it), its Eq. 10 fit
    and their summary."""
    case = next(c for c in prepare(dict(sweep_cfg, models=["NSNC"], speeds_kmh=sweep_cfg["speeds_kmh"][:1])))
    runner = Runner(context_for(Store.of(sweep_cfg["store"]), progress=False))  # the table the sweeps keep
    runner.prepare([case])
    runner.warm_up([case])  # a table computed here is kept for the sweeps
    table = next(iter(oned.stiffness_tables(runner.context).values()))
    smooth = SmoothStiffness.from_table(table)
    return table, smooth, analysis.stiffness_summary(table, smooth)


def _timeseries_series(cfg, df_ts, pair_model, span):
    series = {}
    for _, row in df_ts[df_ts["model"].isin([REFERENCE, pair_model])].iterrows():
        ts = load_timeseries(cfg["store"]["path"], row["case_id"])
        v = row["speed_kmh"] / 3.6
        t0 = cfg["simulation"]["transient_spans"] * span / v
        sel = (ts["t_s"] >= t0) & (ts["t_s"] <= t0 + 2 * span / v)  # two spans of the steady window
        series[(row["model"], row["speed_kmh"])] = (ts["t_s"][sel].to_numpy() - t0, ts["f_N"][sel].to_numpy())
    return series


def _fmt(v, unit):
    if not np.isfinite(v):
        return "not found"
    return f"{v:.3f}" if unit == "-" else f"{v:.0f}"


def _dev(d) -> str:
    return f"{d * 100:+.0f} %" if np.isfinite(d) else "—"


def _digest(items) -> str:
    return hashlib.sha256(json.dumps(sorted(map(str, items))).encode()).hexdigest()[:16]


def build_report(cfg: dict, run_dir: Path) -> Path:
    t_start = time.perf_counter()
    out = Path(cfg["report"]["out_dir"])
    if cfg["report"].get("source"):
        return source_report(cfg, out, run_dir)
    recompute = bool(cfg["report"]["recompute"])
    sections = []
    sets = [(label, catenary, *_roles(label, catenary)) for label, catenary in catenary_sets(cfg)]  # bad lists: before work
    for label, catenary, roles, recorded in sets:
        sub = out / label
        sweep_cfg, ts_cfg = _configs(cfg, label, catenary)
        _progress(f"[{label}] stiffness table of `{catenary['name']}`")
        table, smooth, summary = _stiffness(sweep_cfg)
        plots.stiffness_figure(table.x, table.k, smooth(table.x), sub / "fig4_stiffness",
                               title=f"Fig. 4 ({label}): stiffness along the centre span", droppers=catenary["droppers"])
        _progress(f"[{label}] sweeps ({'computing what the store lacks' if recompute else 'from the store only'})")
        df, df_ts = _frame(sweep_cfg, recompute), _frame(ts_cfg, recompute)
        versions = check_one_version(df, sweep_cfg["experiment_name"], "Figs. 5, 7, 9 and the claims table")
        versions_ts = check_one_version(df_ts, ts_cfg["experiment_name"], "Figs. 6, 8, 10")
        _progress(f"[{label}] figures 5-10")
        span = float(catenary["span"])
        for model, fig_speed, fig_ts in PAIRS:
            plots.force_vs_speed(df, [REFERENCE, model], sub / f"fig{fig_speed}_{model}_vs_SSNC",
                                 f"Fig. {fig_speed} ({label}): {model} against SSNC", reference=REFERENCE)
            plots.timeseries_pair(_timeseries_series(cfg, df_ts, model, span),
                                  sub / f"fig{fig_ts}_{model}_vs_SSNC_timeseries",
                                  f"Fig. {fig_ts} ({label}): contact force, {model} and SSNC", reference=REFERENCE)
        tab = analysis.claims(df, summary, cfg["pantograph"], span)
        if roles:
            tab["calibration_role"] = tab["key"].map(roles)
        tab.to_csv(sub / "claims.csv", index=False)
        sections.append(dict(label=label, catenary=catenary, summary=summary, df=df, claims=tab, roles=roles,
                             recorded=recorded, exp=sweep_cfg["experiment_name"], exp_ts=ts_cfg["experiment_name"],
                             versions=sorted(set(versions) | set(versions_ts)),
                             cases_hash=_digest(list(df["case_id"]) + list(df_ts["case_id"]))))
    _progress("writing the README")
    text = markdown(cfg, sections)
    atomic_write_text(text, out / "README.md")
    elapsed = time.perf_counter() - t_start
    prov = _write_provenance(cfg, run_dir, sections, elapsed)
    if prov.get("git_dirty"):
        _progress(f"the working tree has uncommitted changes: {out / 'README.md'} is not that of commit "
                  f"{prov.get('git_commit') or 'n/a'}")
    _progress(f"wrote {out / 'README.md'} in {elapsed:.1f} s (build provenance: {Path(run_dir) / PROVENANCE_FILE})")
    return out / "README.md"


def _roles(label: str, catenary: dict) -> tuple[dict, bool]:
    """Claim roles of a calibrated set ({} for a set that was not calibrated)."""
    prov = catenary.get("provenance") or {}
    roles, recorded = analysis.claim_roles(prov)
    if recorded or label == "calibrated" or "calibrated" in str(catenary.get("name", "")):
        return roles, recorded
    return {}, False


def _write_provenance(cfg, run_dir, sections, elapsed) -> dict:
    """What changes from build to build (time, commit, dirty flag, library versions):
    a JSON file in the run directory, never in the committed report."""
    import hydra
    import numba
    import scipy

    prov = dict(code_provenance())
    prov.update({"built_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"), "elapsed_s": round(elapsed, 2),
                 "report_out_dir": str(cfg["report"]["out_dir"]), "store_path": str(cfg["store"]["path"]),
                 "recompute": bool(cfg["report"].get("recompute", True)), "n_jobs": cfg.get("parallel", {}).get("n_jobs"),
                 "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
                 "numba": numba.__version__, "hydra": hydra.__version__, "pandas": pd.__version__,
                 "experiments": {s["label"]: {"sweep": s["exp"], "timeseries": s["exp_ts"],
                                              "physics_versions": s["versions"]} for s in sections}})
    atomic_write_text(json.dumps(prov, indent=2, default=str), Path(run_dir) / PROVENANCE_FILE)
    return prov


# ---------------------------------------------------------------------------- markdown

def markdown(cfg: dict, sections: list[dict]) -> str:
    """The README text: a pure function of the configuration and the sections' data."""
    lines = ["# Reproduction of López-García, Carnicero & Maroño (2007)", "",
             "*Influence of stiffness and contact modelling on catenary–pantograph system dynamics*, "
             "J. Sound Vib. 299 (2007) 806–821. Generated by `catstudy report`. Every catstudy number below was "
             "computed by this build or read from its store; paper values are those its text states "
             "(`catstudy.claims.PAPER_CLAIMS`); parameters are the configuration's.", "",
             "## Paper against catstudy", "", _method_text(), ""]
    lines += claims_table(sections)
    for s in sections:
        lines.append(f"\nCalibration loss (sum of squared relative deviations, unreadable claims count 1) of "
                     f"**{s['label']}**, all claims: {analysis.calibration_loss(s['claims']):.3f}.")
    lines.append("")
    for s in sections:
        if s["roles"]:
            lines += held_out_text(s)
    lines += ["### Contact loss: the swept speeds at which it occurs", "",
              "Consecutive swept speeds with contact loss form one interval (test: permanent contact — force "
              "below zero, f_min < 0; unilateral contact — loss_fraction > 0, read from the stored contact "
              "model of each row).", ""]
    lines += loss_table(sections)
    lines += ["", "### Local maxima of the maximum contact force, whole swept range", "",
              "Interior local maxima of f_max(V), most prominent first, as speed (prominence: height above the "
              "higher of the two lowest points that separate it from a higher one or from the ends).", ""]
    lines += maxima_table(sections)
    lines += ["", "### Findings", "", findings_text(sections), ""]
    for s in sections:
        lines += _set_text(s)
    versions = sorted({v for s in sections for v in s["versions"]})
    lines += ["## Run", "",
              f"- catstudy {__version__}; physics version of the rows: "
              f"{', '.join(f'`{v}`' for v in versions) if versions else 'not recorded'}",
              f"- solver {cfg['solver']['name']}, dt = {cfg['solver']['dt']:g} s, {cfg['simulation']['spans']} spans "
              f"with {cfg['simulation']['transient_spans']} discarded; pantograph `{cfg['pantograph']['name']}`",
              f"- build time, git commit, dirty flag and library versions: `{PROVENANCE_FILE}` in the run "
              "directory of `catstudy report` (not committed, so that this file is the same for every build of "
              "one commit)", "",
              "## Citation", "",
              "O. López-García, A. Carnicero, J.L. Maroño, Influence of stiffness and contact modelling on "
              "catenary–pantograph system dynamics, Journal of Sound and Vibration 299 (2007) 806–821.", ""]
    return "\n".join(lines)


def _method_text() -> str:
    return ("Deviation = (catstudy − paper) / paper. Noncontact peaks: the largest maximum contact force within "
            f"±{analysis.NC_WINDOW * 100:.0f} % of V = 3.6 f0 L / n (span-passing frequency V/L = f0/n, f0 the lower "
            "eigenfrequency of the pantograph on the mean smooth (SSNC) or nonsmooth (NSNC) stiffness), if it is a "
            "local maximum. SSWC maxima: no theory places them, so the whole swept range is searched and the two most "
            "prominent local maxima of f_max(V) are taken, lower speed first. Contact loss: the lowest swept speed "
            "with loss (intervals below). Force levels: the largest f_max in the 270–450 km/h range the paper names.")


def claims_table(sections: list[dict]) -> list[str]:
    """The paper-against-catstudy table: one row per claim of PAPER_CLAIMS."""
    head, rule = ["claim", "paper"], 2
    for s in sections:
        head += [s["label"] + (" (fitted)" if s["roles"] else ""), "dev."]
        rule += 2
        if s["roles"]:
            head.append(f"{s['label']}: used in its fit")
            rule += 1
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * rule]
    for i, (key, text, paper, unit) in enumerate(analysis.PAPER_CLAIMS):
        cells = [f"{text} [{unit}]", _fmt(paper, unit)]
        for s in sections:
            r = s["claims"].iloc[i]
            cells += [_fmt(r["catstudy"], unit), _dev(r["deviation"])]
            if s["roles"]:
                cells.append("fitted" if s["roles"][key] == "fitted" else "held out: prediction")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def held_out_text(s: dict) -> list[str]:
    """The calibrated set's claims split into those it was fitted to and those held out."""
    tab, roles, lb = s["claims"], s["roles"], s["label"]
    fitted = [k for k in analysis.CLAIM_KEYS if roles[k] == "fitted"]
    held = [k for k in analysis.CLAIM_KEYS if roles[k] != "fitted"]
    lines = [f"### The {lb} set: a fit, and a prediction on held-out claims", ""]
    if not s["recorded"]:
        return lines + [f"`{s['catenary']['name']}` records no `provenance.fitted_claims` or `held_out_claims`, so "
                        f"it counts as fitted to all {len(fitted)} claims: its agreement with the paper is the fit "
                        "itself, not a test of the model. No claim is held out.", ""]
    lines += [f"`{s['catenary']['name']}` was fitted to {len(fitted)} claims (`{'`, `'.join(fitted)}`): agreement "
              f"there is the fit, not a test. The {len(held)} claims below were not used in the fit; they are its "
              "prediction.", ""]
    if held:
        lines += ["| held-out claim | unit | paper | " + lb + " | dev. |", "|---|---|---|---|---|"]
        for _, r in tab[tab["key"].isin(held)].iterrows():
            lines.append(f"| {r['claim']} | {r['unit']} | {_fmt(r['paper'], r['unit'])} | "
                         f"{_fmt(r['catstudy'], r['unit'])} | {_dev(r['deviation'])} |")
    lines += ["", f"Loss over the fitted claims: {analysis.calibration_loss(tab, fitted):.3f}; over the held-out "
              f"claims: {analysis.calibration_loss(tab, held):.3f} (same definition as above).", ""]
    return lines


def loss_table(sections: list[dict]) -> list[str]:
    lines = ["| model | " + " | ".join(s["label"] for s in sections) + " |", "|" + "---|" * (1 + len(sections))]
    for m in analysis.PAPER_MODELS:
        cells = []
        for s in sections:
            g = s["df"][s["df"]["model"] == m]
            cells.append(analysis.format_intervals(analysis.loss_intervals(g)) if len(g) else "not run")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return lines


def maxima_table(sections: list[dict]) -> list[str]:
    lines = ["| model | " + " | ".join(s["label"] for s in sections) + " |", "|" + "---|" * (1 + len(sections))]
    for m in analysis.PAPER_MODELS:
        cells = []
        for s in sections:
            g = s["df"][s["df"]["model"] == m]
            mx = analysis.local_maxima(g["speed_kmh"], g["f_max_N"]) if len(g) else None
            bad = _unsteady(g)
            cells.append("none" if mx is None or mx.empty else ", ".join(
                f"{r.speed_kmh:g} km/h ({r.prominence:.0f} N{', not steady' if (m, r.speed_kmh) in bad else ''})"
                for r in mx.itertuples()))
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return lines


def _unsteady(df: pd.DataFrame) -> set:
    """(model, speed) of the rows whose steady window was not steady (stored flag)."""
    if "steady_state_reached" not in df.columns or df.empty:
        return set()
    bad = df[df["steady_state_reached"].notna() & ~df["steady_state_reached"].astype(bool)]
    return set(zip(bad["model"], bad["speed_kmh"].astype(float)))


def _numerics(s: dict) -> str:
    """Cases the solver flagged: no steady state in the window, or steps left unresolved."""
    df, parts = s["df"], []
    bad = sorted(_unsteady(df))
    if "steady_state_reached" in df.columns:
        where = ", ".join(f"{m} at {v:g} km/h" for m, v in bad)
        parts.append(f"{len(bad)} of {len(df)} cases did not reach a steady state in the window" + (f" ({where})" if bad
                     else "") + " (test: the stored `steady_state_reached` flag, which compares the statistics of "
                     "the window's two halves)")
    for col, what in (("n_unresolved_steps", "steps left unresolved"), ("n_inconsistent_steps", "inconsistent steps")):
        if col in df.columns:
            n = int((df[col].fillna(0) > 0).sum())
            parts.append(f"{n} cases with {what} (test: `{col}` > 0)")
    return f"- **{s['label']}**, numerics: " + "; ".join(parts) + "." if parts else ""


def findings_text(sections: list[dict]) -> str:
    """Statements computed from the data, each with its test."""
    out = []
    for s in sections:
        out.append(_numerics(s))
        tab = s["claims"]
        bad = tab[~np.isfinite(tab["deviation"]) | (tab["deviation"].abs() > FLAG)]
        if bad.empty:
            out.append(f"- **{s['label']}**: every claim within {FLAG * 100:.0f} % (test: |deviation| ≤ {FLAG:g}).")
        else:
            items = "; ".join(f"{r['claim']} ({_fmt(r['catstudy'], r['unit'])} vs {_fmt(r['paper'], r['unit'])} "
                              f"{r['unit']})" for _, r in bad.iterrows())
            out.append(f"- **{s['label']}**: {len(bad)} of {len(tab)} claims more than {FLAG * 100:.0f} % off or not "
                       f"read off (test: |deviation| > {FLAG:g} or no value): {items}.")
        out.append(_coincidence(s))
    base = sections[0]["catenary"]
    for s in sections[1:]:
        keys = _differing_keys(base, s["catenary"])
        out.append(f"- **{s['label']}** differs from **{sections[0]['label']}** in the catenary data "
                   f"{', '.join(f'`{k}`' for k in keys) if keys else '(none)'} (test: the two configurations "
                   "compared key by key, names and provenance left out); pantograph, models and solver are the "
                   "same configuration for both sets.")
    return "\n".join(x for x in out if x)


def _coincidence(s: dict) -> str:
    """Largest |f_max(SSWC) - f_max(SSNC)| over the speeds where neither loses contact."""
    df = s["df"]
    a, b = df[df["model"] == "SSWC"], df[df["model"] == REFERENCE]
    if a.empty or b.empty:
        return ""
    a = a.assign(lost=analysis.has_loss(a)).set_index("speed_kmh")
    b = b.assign(lost=analysis.has_loss(b)).set_index("speed_kmh")
    common = a.index.intersection(b.index)
    keep = [v for v in common if not a.loc[v, "lost"] and not b.loc[v, "lost"]]
    if not keep:
        return f"- **{s['label']}**: SSWC and SSNC share no swept speed without contact loss."
    d = float(np.max(np.abs(a.loc[keep, "f_max_N"].to_numpy() - b.loc[keep, "f_max_N"].to_numpy())))
    return (f"- **{s['label']}**: at the {len(keep)} swept speeds where neither SSWC nor SSNC loses contact, their "
            f"maximum forces differ by at most {'0 N (identical)' if d == 0 else f'{d:.2g} N'} (test: max |Δf_max| over those speeds; Fig. 5's lower panel "
            "shows the difference at every speed).")


def _flat(d: dict, prefix="") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _differing_keys(a: dict, b: dict) -> list[str]:
    fa, fb = (_flat({k: v for k, v in d.items() if k not in ("name", "provenance")}) for d in (a, b))
    return sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))


def provenance_entries(prov: dict | None) -> tuple[list[tuple[str, str]], int]:
    """Provenance entries shown as text: strings only, and none that carries a result (a
    claim key, a deviation, a loss, 'vs paper'); the claim lists are shown in the claims
    table instead. Returns (entries, number left out)."""
    shown, left = [], 0
    for k, v in (prov or {}).items():
        if k in ("fitted_claims", "held_out_claims"):
            continue
        text = f"{k} {v}".lower()
        if not isinstance(v, str) or any(w in text for w in _RESULT_WORDS) \
                or any(c.lower() in text for c in analysis.CLAIM_KEYS):
            left += 1
            continue
        shown.append((k, " ".join(v.split())))
    return shown, left


def _set_text(s: dict) -> list[str]:
    label, catenary, summary = s["label"], s["catenary"], s["summary"]
    cw = catenary["contact_wire"]
    lines = [f"## Catenary set: {label} (`{catenary['name']}`)", "",
             f"Span {catenary['span']:g} m, {catenary['n_spans']} spans, droppers at "
             f"{', '.join(f'{d:g}' for d in catenary['droppers'])} m; messenger {catenary['messenger']['tension']:.0f} N, "
             f"contact wire {cw['tension']:.0f} N, contact-wire support `{cw['support']}`"
             + (f" ({cw['support_stiffness']:.0f} N/m)" if cw['support'] == 'spring' else "") + ".", "",
             f"Stiffness (centre span, μ = {summary['load_N']:g} N): k_max = {summary['k_max_N_per_m']:.0f} N/m, "
             f"k_min = {summary['k_min_N_per_m']:.0f} N/m, mean nonsmooth = {summary['k_mean_N_per_m']:.0f} N/m, "
             f"mean smooth = {summary['k_mean_smooth_N_per_m']:.0f} N/m.", ""]
    shown, left = provenance_entries(catenary.get("provenance"))
    if shown or left:
        lines += ["Provenance of the data (as the configuration states it):", ""]
        lines += [f"- `{k}`: “{v}”" for k, v in shown]
        if left:
            lines.append(f"- ({left} entries that carry results left out: results come from this build only)")
        lines.append("")
    lines += [f"Store experiments: `{s['exp']}`, `{s['exp_ts']}`; hash of their case ids: `{s['cases_hash']}`.", ""]
    figs = [("fig4_stiffness", "Fig. 4: nonsmooth and smooth stiffness")]
    figs += [(f"fig{a}_{m}_vs_SSNC", f"Fig. {a}: {m} against SSNC, maximum and peak-to-peak force; lower panel: "
              f"{m} − SSNC") for m, a, _ in PAIRS]
    figs += [(f"fig{b}_{m}_vs_SSNC_timeseries", f"Fig. {b}: {m} and SSNC time series") for m, _, b in PAIRS]
    for name, cap in figs:
        lines += [f"**{cap}**", "", f"![{cap}]({label}/{name}.png)", ""]
    return lines


def source_report(cfg: dict, out: Path, run_dir: Path | None = None) -> Path:
    """Force-against-speed figures for any stored experiment (``report.source``)."""
    exp = cfg["report"]["source"]
    _progress(f"reading experiment `{exp}` from {cfg['store']['path']}")
    df = load(cfg["store"]["path"], experiment=exp)
    if df.empty:
        raise ParameterError("report.source", exp, f"no such experiment in the store at {cfg['store']['path']}")
    versions = check_one_version(df, exp, "the force-against-speed figure")
    models = sorted(df["model"].unique())
    ref = REFERENCE if REFERENCE in models and len(models) > 1 else None
    _progress(f"figure of {len(models)} models, {len(df)} cases")
    plots.force_vs_speed(df, models, out / f"{exp}_force_vs_speed", f"{exp}: maximum and peak-to-peak force",
                         reference=ref)
    lines = [f"# Experiment `{exp}`", "", f"{len(df)} stored cases, models {', '.join(models)}"
             + (f"; physics version {', '.join(f'`{v}`' for v in versions)}" if versions else "") + ".", "",
             f"![force against speed]({exp}_force_vs_speed.png)", "", "| model | contact loss |", "|---|---|"]
    for m in models:
        g = df[df["model"] == m]
        loss = ("withheld (contact=lagrange: a rigid head)" if analysis.raw_withheld(g).all()
                else analysis.format_intervals(analysis.loss_intervals(g)))
        lines.append(f"| {m} | {loss} |")
    atomic_write_text("\n".join(lines) + "\n", out / "README.md")
    _progress(f"wrote {out / 'README.md'}")
    return out / "README.md"
