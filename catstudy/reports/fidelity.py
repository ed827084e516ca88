"""The paper's question against a catenary with waves: SSNC, SSWC, NSNC, NSWC measured
against the FE model on the same catenary data (``catstudy report experiment=fidelity``).

For each catenary set: the four paper models (stiffness from the paper's statics of the same
data, and its Eq. 10 fit) and the FE model (penalty and Lagrange contact), one pantograph,
one speed grid. Every number of the page is read from the store (computed when missing).
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..claims import raw_withheld
from ..errors import ParameterError
from ..models import CONTACT_CODE
from ..models import fe as build_fe
from ..models import oned
from ..paths import preset
from ..framework.store import Store, atomic_write_text, load_timeseries
from ..framework.sweep import context_for, run_sweep
from ..framework.trouble import with_trouble

SIMPLIFIED = ("SSNC", "SSWC", "NSNC", "NSWC")
METRICS = {"f_max_N": "maximum", "f_p2p_N": "peak-to-peak", "f_std_N": "standard deviation"}
TOLERANCES = (0.10, 0.20)


def _say(msg: str) -> None:
    print(f"[fidelity] {msg}", flush=True)


def _catenary(name: str, n_spans: int) -> dict:
    from ..paths import conf_dir

    if not (conf_dir() / "catenary" / f"{name}.yaml").exists():
        raise ParameterError("report.fidelity.catenaries", name, f"no catenary config conf/catenary/{name}.yaml")
    return dict(preset("catenary", name), n_spans=int(n_spans))


def _options(cfg: dict) -> dict:
    f = dict(cfg["report"].get("fidelity") or {})
    for key in ("catenaries", "n_spans", "fe_contacts", "reference_contact", "window_spans", "spans_1dof",
                "transient_spans_1dof", "timeseries_speeds_kmh", "quasi_static_speed_kmh"):
        if key not in f:
            raise ParameterError(f"report.fidelity.{key}", None, "is required (see experiments/fidelity)")
    if f["reference_contact"] not in f["fe_contacts"]:
        raise ParameterError("report.fidelity.reference_contact", f["reference_contact"],
                             f"must be one of report.fidelity.fe_contacts={f['fe_contacts']}")
    if f["reference_contact"] == "lagrange":
        raise ParameterError("report.fidelity.reference_contact", "lagrange",
                             "the FE model with Kuhn-Tucker contact (a rigid head) withholds the raw statistics the "
                             "table compares: use penalty")
    return f


def _configs(cfg: dict, f: dict, cat_name: str, speeds, timeseries: bool) -> list[dict]:
    """Sweep configs: the 1-dof paper models, then the FE model with each contact."""
    cat = _catenary(cat_name, f["n_spans"])
    tag = "ts" if timeseries else "sweep"
    store = dict(cfg["store"], timeseries=timeseries, figures=False)
    sim_1dof = dict(cfg["simulation"], spans=int(f["spans_1dof"]), transient_spans=int(f["transient_spans_1dof"]))
    one = dict(cfg, catenary=cat, models=list(SIMPLIFIED), speeds_kmh=list(speeds), simulation=sim_1dof,
               experiment_name=f"{cfg['experiment_name']}_{cat_name}_1dof_{tag}", store=store, grid={})
    out = [one]
    for c in f["fe_contacts"]:
        sim_fe = dict(cfg["simulation"], window_spans=list(f["window_spans"]))
        out.append(dict(cfg, catenary=cat, models=[f"FE{CONTACT_CODE[c]}"], speeds_kmh=list(speeds),
                        simulation=sim_fe, experiment_name=f"{cfg['experiment_name']}_{cat_name}_fe_{tag}",
                        store=store, grid={}))
    return out


def _frames(cfg, f, cat_name):
    sweep = pd.concat([run_sweep(c) for c in _configs(cfg, f, cat_name, cfg["speeds_kmh"], False)], ignore_index=True)
    ts = pd.concat([run_sweep(c) for c in _configs(cfg, f, cat_name, f["timeseries_speeds_kmh"], True)],
                   ignore_index=True)
    return _leading(sweep), _leading(ts)


def _leading(df: pd.DataFrame) -> pd.DataFrame:
    """The leading pantograph's rows (one per case), with f_p2p_N where rows were stored without it."""
    if "pantograph_index" in df:
        df = df[df["pantograph_index"].fillna(0) == 0].reset_index(drop=True)
    return df.assign(f_p2p_N=df["f_p2p_N"].fillna(df["f_max_N"] - df["f_min_N"]))


def within_up_to(speeds, rel_dev, tol: float) -> float:
    """Highest speed V* such that |deviation| <= tol at every swept speed <= V* (NaN if the
    lowest speed already fails)."""
    speeds, rel_dev = np.asarray(speeds, float), np.abs(np.asarray(rel_dev, float))
    order = np.argsort(speeds)
    speeds, rel_dev = speeds[order], rel_dev[order]
    bad = np.flatnonzero(~(rel_dev <= tol))
    if bad.size == 0:
        return float(speeds[-1])
    return float(speeds[bad[0] - 1]) if bad[0] > 0 else float("nan")


def deviations(sweep: pd.DataFrame, reference: str) -> pd.DataFrame:
    """Relative deviation (model - FE) / FE of every metric, per simplified model and speed."""
    ref = sweep[sweep["model"] == reference].set_index("speed_kmh")
    rows = []
    for m in SIMPLIFIED:
        g = sweep[sweep["model"] == m].set_index("speed_kmh")
        common = g.index.intersection(ref.index)
        for v in sorted(common):
            row = {"model": m, "speed_kmh": float(v), "speed_ratio_V_c": float(ref.loc[v, "speed_ratio_V_c"])}
            for metric in METRICS:
                row[f"dev_{metric}"] = float((g.loc[v, metric] - ref.loc[v, metric]) / ref.loc[v, metric])
            rows.append(row)
    return pd.DataFrame(rows)


def fidelity_table(dev: pd.DataFrame, catenary: str, v_c_limit: float) -> pd.DataFrame:
    """Per simplified model: highest speed within 10 / 20 % of FE on the maximum and the
    standard deviation, and the RMS deviation over the swept speeds up to ``v_c_limit`` c."""
    rows = []
    for m, g in dev.groupby("model", sort=False):
        row = {"catenary": catenary, "model": m}
        for metric in ("f_max_N", "f_std_N"):
            for tol in TOLERANCES:
                row[f"{metric}_within_{int(tol * 100)}pct_up_to_kmh"] = within_up_to(g["speed_kmh"], g[f"dev_{metric}"], tol)
            ok = g["speed_ratio_V_c"] <= v_c_limit
            row[f"{metric}_rms_dev"] = float(np.sqrt(np.mean(g.loc[ok, f"dev_{metric}"] ** 2)))
        rows.append(row)
    return pd.DataFrame(rows)


def nonsmooth_closer(table: pd.DataFrame) -> list[str]:
    """Sentences answering "is the nonsmooth model closer to FE than the smooth one?", each
    from the RMS deviations of the table (same contact model, same catenary)."""
    out = []
    for cat, g in table.groupby("catenary", sort=False):
        g = g.set_index("model")
        for contact, ns, ss in (("permanent contact", "NSNC", "SSNC"), ("Lagrange contact", "NSWC", "SSWC")):
            for metric, word in (("f_max_N", "maximum"), ("f_std_N", "standard deviation")):
                a, b = g.loc[ns, f"{metric}_rms_dev"], g.loc[ss, f"{metric}_rms_dev"]
                verdict = "closer to FE" if a < b else "not closer to FE"
                out.append(f"- {cat}, {contact}, {word}: the nonsmooth model is **{verdict}** than the smooth one "
                           f"(RMS deviation {ns} {a * 100:.1f} % against {ss} {b * 100:.1f} %).")
    return out


def nonsmooth_profile(cfg: dict, catenary: dict):
    """The nonsmooth k(x) of the paper's statics for a catenary (the sweep's stiffness
    settings), its table shared with the sweeps through the store's cache."""
    case = {"catenary": catenary, "stiffness": dict(cfg["stiffness"], name="nonsmooth")}
    cache = context_for(Store.of(cfg["store"]), progress=False).cache
    return oned.stiffness_profile(case, oned.cached_nonsmooth_table(case, cache))[0]


def quasi_static_check(cfg: dict, f: dict, cat_name: str) -> dict:
    """At a low speed the FE model's contact force and the nonsmooth model's agree: the mean
    contact force, and the FE contact-point uplift against F / k(x) of the paper's statics."""
    v = float(f["quasi_static_speed_kmh"])
    cfgs = _configs(cfg, f, cat_name, [v], True)
    one = run_sweep(dict(cfgs[0], models=["NSWC"]))
    fe = run_sweep(cfgs[1])
    fe = fe[fe["pantograph_index"].fillna(0) == 0] if "pantograph_index" in fe else fe
    ts = load_timeseries(cfg["store"]["path"], fe["case_id"].iloc[0])
    cat = _catenary(cat_name, f["n_spans"])
    span = float(cat["span"])
    x, force = ts["x_m_0"].to_numpy(), ts["f_N_0"].to_numpy()
    sel = (x >= f["window_spans"][0] * span) & (x <= f["window_spans"][1] * span)
    model = build_fe.assemble({"catenary": cat, "fe": cfg.get("fe") or {}})
    uplift_fe = ts["w_contact_m_0"].to_numpy()[sel] - model.static_height(x[sel])
    uplift_ns = force[sel] / nonsmooth_profile(cfg, cat)(x[sel])
    rms = float(np.sqrt(np.mean((uplift_fe - uplift_ns) ** 2) / np.mean(uplift_ns ** 2)))
    mean_dev = float(fe["f_mean_N"].iloc[0] / one["f_mean_N"].iloc[0] - 1.0)
    return {"catenary": cat_name, "speed_kmh": v, "f_mean_fe_N": float(fe["f_mean_N"].iloc[0]),
            "f_mean_nonsmooth_N": float(one["f_mean_N"].iloc[0]), "f_mean_rel_dev": mean_dev,
            "uplift_rms_rel_dev": rms, "passes_2pct": bool(rms <= 0.02)}


def stiffness_comparison(cfg: dict, f: dict, path) -> dict:
    """k(x) along the centre span of the benchmark catenary from the nested Newton and the
    FE statics: the figure, and the numbers for the page."""
    from ..catenary.fe import fe_static_stiffness
    from . import fidelity_plots as fp

    name = "benchmark_2015" if "benchmark_2015" in f["catenaries"] else f["catenaries"][-1]
    cat = _catenary(name, f["n_spans"])
    span = float(cat["span"])
    x = np.linspace(0.0, span, 221)[1:-1]
    k_nn = nonsmooth_profile(cfg, cat)(x)
    model = build_fe.assemble({"catenary": cat, "fe": cfg.get("fe") or {}})
    k_fe = fe_static_stiffness(model, (f["n_spans"] // 2) * span + x)
    fp.stiffness_figure(x, k_nn, k_fe, cat["droppers"], name, path)
    return {"catenary": name, "max_rel_dev": float(np.max(np.abs(k_fe / k_nn - 1))), "k_max_newton": float(k_nn.max()),
            "k_max_fe": float(k_fe.max()), "k_min_newton": float(k_nn.min()), "k_min_fe": float(k_fe.min())}


def build_fidelity_report(cfg: dict, run_dir: Path) -> Path:
    from . import fidelity_plots as fp

    t0 = time.perf_counter()
    f = _options(cfg)
    out = Path(cfg["report"]["out_dir"])
    reference = f"FE{CONTACT_CODE[f['reference_contact']]}"
    tables, devs, checks, frames = [], {}, [], {}
    for name in f["catenaries"]:
        _say(f"{name}: paper models and FE model over {len(cfg['speeds_kmh'])} speeds (store: {cfg['store']['path']})")
        sweep, ts = _frames(cfg, f, name)
        frames[name] = (sweep, ts)
        dev = deviations(sweep, reference)
        devs[name] = dev
        tables.append(fidelity_table(dev, name, 0.7))
        _say(f"{name}: quasi-static check at {f['quasi_static_speed_kmh']} km/h")
        checks.append(quasi_static_check(cfg, f, name))
        fp.metrics_figure(sweep, name, out / f"{name}_metrics")
        fp.deviation_figure(dev, name, reference, out / f"{name}_deviation")
        fp.timeseries_figure(ts, cfg, f, name, out / f"{name}_timeseries")
    table = pd.concat(tables, ignore_index=True)
    _say("stiffness of the benchmark catenary: nested Newton and FE statics")
    stiff = stiffness_comparison(cfg, f, out / "stiffness_nested_newton_vs_fe")
    table.to_csv(out / "fidelity_table.csv", index=False)
    atomic_write_text(json.dumps(checks, indent=2), out / "quasi_static_check.json")
    text = with_trouble(_markdown(cfg, f, table, checks, frames, stiff, reference),
                        pd.concat([s for s, _ in frames.values()], ignore_index=True))
    atomic_write_text(text, out / "README.md")
    _say(f"wrote {out / 'README.md'} in {time.perf_counter() - t0:.0f} s")
    return out / "README.md"


def _fmt_speed(v) -> str:
    return "below the lowest speed" if not np.isfinite(v) else f"{v:.0f}"


def _withheld_sentence(frames) -> str:
    """' FEWC ... withholds ...' for the models whose rows withheld their raw statistics, else ''."""
    sweeps = pd.concat([s for s, _ in frames.values()], ignore_index=True)
    models = sorted(set(sweeps.loc[raw_withheld(sweeps), "model"]))
    if not models:
        return ""
    return (f" {', '.join(models)} (FE with Kuhn-Tucker contact, a rigid head) withholds its raw statistics: its raw "
            "peaks, σ and contact loss do not converge with the time step, so the figures' maximum, peak-to-peak and "
            "σ panels show it as withheld (its 0-20 Hz statistics are in the store).")


def _markdown(cfg, f, table, checks, frames, stiff, reference) -> str:
    speeds = cfg["speeds_kmh"]
    lines = ["# Fidelity of the paper's simplified models against a catenary with waves", "",
             "Generated by `catstudy report experiment=fidelity` from the store; every number below was computed "
             "by that command or read from its store.", "",
             f"Each catenary set is run as the four paper models (1-dof catenary: nonsmooth k(x) from the paper's "
             f"nested-Newton statics of the same data, and its Eq. 10 cosine fit; {f['spans_1dof']} spans, "
             f"{f['transient_spans_1dof']} discarded) and as the FE model (messenger, contact wire and droppers as "
             f"beams, {f['n_spans']} spans, window spans {f['window_spans'][0]}-{f['window_spans'][1]}), with the "
             f"pantograph `{cfg['pantograph']['name']}`, at {len(speeds)} speeds {min(speeds):g}-{max(speeds):g} km/h. "
             f"The reference is {reference} (FE, {f['reference_contact']} contact). Statistics are of the unfiltered "
             "force, as in the paper. Above 0.7 c (c the contact-wire wave speed) only the FE model is meaningful: "
             "the RMS deviations below count speeds up to 0.7 c only."
             + _withheld_sentence(frames), "",
             "## Where the simplified models stay close to FE", "",
             "| catenary | model | max within 10 % up to [km/h] | max within 20 % up to [km/h] | "
             "σ within 10 % up to [km/h] | σ within 20 % up to [km/h] | RMS dev. max | RMS dev. σ |",
             "|---|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        lines.append(f"| {r['catenary']} | {r['model']} | {_fmt_speed(r['f_max_N_within_10pct_up_to_kmh'])} | "
                     f"{_fmt_speed(r['f_max_N_within_20pct_up_to_kmh'])} | {_fmt_speed(r['f_std_N_within_10pct_up_to_kmh'])} | "
                     f"{_fmt_speed(r['f_std_N_within_20pct_up_to_kmh'])} | {r['f_max_N_rms_dev'] * 100:.1f} % | "
                     f"{r['f_std_N_rms_dev'] * 100:.1f} % |")
    lines += ["", "\"Within x % up to V\": the deviation from FE stays within x % at every swept speed up to V.", "",
              "## Is the nonsmooth stiffness closer to FE than the smooth one?", "",
              *nonsmooth_closer(table), "",
              "## Quasi-static limit", ""]
    for c in checks:
        lines.append(f"- {c['catenary']} at {c['speed_kmh']:g} km/h: contact-point uplift of the FE model against "
                     f"F / k(x) of the paper's statics: RMS difference {c['uplift_rms_rel_dev'] * 100:.2f} % — "
                     f"{'within' if c['passes_2pct'] else 'NOT within'} 2 % (mean contact force FE "
                     f"{c['f_mean_fe_N']:.2f} N, nonsmooth model {c['f_mean_nonsmooth_N']:.2f} N: with k2 = 0 the mean "
                     "force equals the static uplift F2 in any model, so it is no test).")
    lines += ["", f"## Stiffness of `{stiff['catenary']}`: nested Newton and FE statics", "",
              f"Largest difference along the span: {stiff['max_rel_dev'] * 100:.2f} % "
              f"(k_max {stiff['k_max_newton']:.0f} / {stiff['k_max_fe']:.0f} N/m, k_min {stiff['k_min_newton']:.0f} / "
              f"{stiff['k_min_fe']:.0f} N/m, nested Newton / FE).", "",
              "![stiffness](stiffness_nested_newton_vs_fe.png)", ""]
    for name, (sweep, _) in frames.items():
        c = float(sweep["wave_speed_kmh"].iloc[0])
        lines += [f"## {name} (wave speed c = {c:.0f} km/h, 0.7 c = {0.7 * c:.0f} km/h)", "",
                  f"![metrics]({name}_metrics.png)", "", f"![deviation]({name}_deviation.png)", "",
                  f"![time series]({name}_timeseries.png)", ""]
    return "\n".join(lines)
