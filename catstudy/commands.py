"""The CLI commands, as functions of a resolved config dict and an output folder."""
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .catenary.smooth import SmoothStiffness
from .framework import grid
from .framework.verdicts import assessment_rows
from .framework.execute import Runner
from .framework.provenance import code_provenance
from .framework.store import Store, atomic_write_parquet, atomic_write_text
from .framework.sweep import context_for, identify, run_sweep, warn
from .framework.trouble import say_trouble
from .models import family_of, oned

if TYPE_CHECKING:
    import pandas as pd


def _print_stiffness(summary: dict) -> None:
    line = (f"kmax={summary['k_max_N_per_m']:.1f} N/m  kmin={summary['k_min_N_per_m']:.1f} N/m  "
            f"mean={summary['k_mean_N_per_m']:.1f} N/m")
    if "ratio_mean_smooth_to_nonsmooth" in summary:
        line += (f"  mean smooth/mean nonsmooth={summary['ratio_mean_smooth_to_nonsmooth']:.4f}  "
                 f"({summary['positions']} positions, {summary['newton_iterations_per_position']:.2f} "
                 "Newton iterations each)")
    print(line)


def stiffness(cfg: dict, out: Path) -> dict:
    """Nonsmooth table and its Eq. 10 fit; or, for a smooth/constant stiffness given
    directly, that profile alone (no catenary computation)."""
    import pandas as pd

    case = grid.base_case(cfg)
    from . import plotting
    from .claims import stiffness_summary

    st = case["stiffness"]
    Store.check_folder(out, "hydra.run.dir")
    if st["name"] not in oned.STIFFNESS_CODE:
        from .errors import ParameterError

        raise ParameterError("stiffness.name", st["name"], f"the stiffness command draws a stiffness profile: "
                             f"{', '.join(sorted(oned.STIFFNESS_CODE))}")
    if oned.needs_catenary(st):
        oned.catenary_params(case)
        table = oned.nonsmooth_table(case)
        smooth = SmoothStiffness.from_table(table)
        x, k_ns, k_s = table.x, table.k, smooth(table.x)
        df = pd.concat([pd.DataFrame({"x_m": x, "k_N_per_m": k_ns, "model": "nonsmooth"}),
                        pd.DataFrame({"x_m": x, "k_N_per_m": k_s, "model": "smooth"})], ignore_index=True)
        summary = stiffness_summary(table, smooth)
        plotting.stiffness_figure(x, k_ns, k_s, out / "fig4_stiffness.png", droppers=case["catenary"]["droppers"])
    else:
        prof, _ = oned.stiffness_profile(case)
        x = np.linspace(0, prof.period, 501)
        k = prof(x)
        df = pd.DataFrame({"x_m": x, "k_N_per_m": k, "model": st["name"]})
        summary = {"k_max_N_per_m": float(k.max()), "k_min_N_per_m": float(k.min()),
                   "k_mean_N_per_m": float(np.trapezoid(k, x) / prof.period), "model": st["name"]}
        plotting.profile_figure(x, k, st["name"], out / "stiffness.png")
    atomic_write_parquet(df, out / "stiffness.parquet")
    atomic_write_text(json.dumps(summary, indent=2), out / "stiffness_summary.json")
    _print_stiffness(summary)
    print(f"wrote {out / 'stiffness.parquet'}")
    return summary


def simulate(cfg: dict, out: Path) -> dict:
    """One case: time series, statistics (one row per pantograph) and its figures."""
    import pandas as pd

    case = grid.base_case(cfg)
    case["speed_kmh"] = float(cfg["speed_kmh"])
    case["experiment"] = cfg.get("experiment_name", "default")
    identify(case)
    Store.check_folder(out, "hydra.run.dir")
    family = family_of(case)
    store = Store.of(cfg["store"])
    runner = Runner(context_for(store, bool(cfg.get("parallel", {}).get("progress", True))))
    runner.prepare([case])
    warn([case])
    runner.warm_up([case])
    case["provenance"] = code_provenance()
    rows, run = runner.run(case, record=True)
    if family.assessed:
        rows = [dict(r, **a) for r, a in zip(rows, assessment_rows(rows, cfg))]
    atomic_write_parquet(pd.DataFrame(run.timeseries()), out / "timeseries.parquet")
    atomic_write_text(json.dumps(rows, indent=2, default=str), out / "stats.json")  # one entry per pantograph
    atomic_write_parquet(pd.DataFrame(rows), out / "stats.parquet")
    family.draw(run, case, out)
    for r in rows:
        verdict = ""
        if family.assessed:
            verdict = f" passes={r.get('passes')}" + (f" ({r['assessment_failures']})" if r.get("assessment_failures") else "")
        print(family.describe(case, r) + verdict)
    print(f"wrote {out / 'timeseries.parquet'}")
    say_trouble(pd.DataFrame(rows))
    return rows[0]


def _table_columns(df: pd.DataFrame, cfg: dict) -> list[str]:
    """The printed columns: model, speed, the pantograph (where a case has several), every
    grid parameter (so rows can be told apart), stats: the mean and σ a verdict judges (of
    the 0-20 Hz force where the rows have it), and the verdict."""
    grid_cols = []
    for key in grid.flatten(cfg.get("grid") or {}):
        grid_cols += [c for c in df.columns if c == key or c.startswith(key + "_")][:1]
    filtered = "f_std_lp_N" in df.columns
    stats = ["f_max_N", "f_p2p_N", "f_mean_lp_N" if filtered else "f_mean_N", "f_std_lp_N" if filtered else "f_std_N",
             "loss_fraction", "passes"]
    pantograph = [c for c in PANTOGRAPH_COLUMNS if c in df.columns]
    return ["model", "speed_kmh", *pantograph, *grid_cols, *[c for c in stats if c in df.columns]]


TABLE_ROWS = 40  #: a sweep prints every row up to this many, else the first and last ones with counts
EDGE_ROWS = 10


def print_table(df: pd.DataFrame, cfg: dict) -> None:
    """The sweep's rows (``sweep.print=all``: every one; else every one up to TABLE_ROWS, above
    that the first and last EDGE_ROWS and the counts of rows by model and by verdict)."""
    import pandas as pd

    shown = df[_table_columns(df, cfg)]
    formats = {c: (lambda v: f"{v:.4f}") if c == "loss_fraction" else (lambda v: f"{v:.2f}")
               for c in shown.columns if shown[c].dtype.kind == "f"}
    every = (cfg.get("sweep") or {}).get("print", "summary") == "all" or len(shown) <= TABLE_ROWS
    with pd.option_context("display.max_rows", None, "display.width", 160):
        if every:
            print(shown.to_string(index=False, formatters=formats))
            return
        edges = pd.concat([shown.head(EDGE_ROWS), shown.tail(EDGE_ROWS)])
        lines = edges.to_string(index=False, formatters=formats).splitlines()
        hidden = len(shown) - 2 * EDGE_ROWS
        print("\n".join(lines[:EDGE_ROWS + 1] + [f"... {hidden} rows not shown (sweep.print=all shows every row) ..."]
                        + lines[EDGE_ROWS + 1:]))
    print(f"{len(shown)} rows: " + ", ".join(f"{m} {n}" for m, n in shown["model"].value_counts().sort_index().items()))
    if "passes" in shown.columns:
        verdicts = shown["passes"].map({True: "pass", False: "fail"}).fillna("not assessed").value_counts()
        print("verdicts: " + ", ".join(f"{n} {v}" for v, n in verdicts.items()))


PANTOGRAPH_COLUMNS = ("pantograph_index", "pantograph", "start_m")
POSITIONS = "simulation.pantograph_positions_m"


def _with_pantographs(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with each row's pantograph role (leading, middle <i>, trailing) and start
    position [m] where some case has several pantographs; else without pantograph_index."""
    if "pantograph_index" not in df.columns or POSITIONS not in df.columns or not (df["pantograph_index"] > 0).any():
        return df.drop(columns=["pantograph_index"], errors="ignore")
    from .models.fe import pantograph_role

    pos = df[POSITIONS].map(lambda p: json.loads(p) if isinstance(p, str) else list(p))
    j = df["pantograph_index"].astype(int)
    return df.assign(pantograph=[pantograph_role(i, len(p)) for i, p in zip(j, pos)],
                     start_m=[float(p[i]) for i, p in zip(j, pos)])


def sweep(cfg: dict, out: Path) -> pd.DataFrame:
    df = run_sweep(cfg, out)
    print_table(_with_pantographs(df), cfg)
    cases = df["case_id"].nunique() if "case_id" in df else len(df)
    rows = f", {len(df)} rows" if len(df) != cases else ""
    print(f"wrote {out / 'sweep.parquet'} ({cases} cases{rows}); store: {cfg['store']['path']}")
    say_trouble(df)
    return df


#: report.kind -> (module, builder)
REPORTS = {"paper": ("catstudy.reports.paper", "build_report"),
           "irregular_wire": ("catstudy.reports.irregular", "build_irregular_report"),
           "fidelity": ("catstudy.reports.fidelity", "build_fidelity_report"),
           "pantograph_spacing": ("catstudy.reports.spacing", "build_spacing_report"),
           "catenary_design": ("catstudy.studies.optimize.catenary_design", "build_catenary_design_report")}


def report(cfg: dict, out: Path):
    """The report named by ``report.kind`` (the paper's, or a study's)."""
    import importlib

    kind = cfg["report"].get("kind", "paper")
    if kind not in REPORTS:
        from .errors import ParameterError

        raise ParameterError("report.kind", kind, f"must be one of {', '.join(REPORTS)}")
    module, fn = REPORTS[kind]
    return getattr(importlib.import_module(module), fn)(cfg, out)


def optimize(cfg: dict, out: Path):
    from .studies.optimize import run_study

    return run_study(cfg, out)


def assess(cfg: dict, out: Path):
    from .framework.assess import run_assess

    return run_assess(cfg, out)


def sensitivity(cfg: dict, out: Path):
    from .studies.sensitivity import run_sensitivity

    return run_sensitivity(cfg, out)
