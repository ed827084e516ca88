"""The CLI commands, as functions of a resolved config dict and an output folder."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..catenary.smooth import SmoothStiffness

from . import build, grid, plots
from .store import atomic_write_parquet, atomic_write_text
from .sweep import run_sweep


def stiffness_summary(table, smooth) -> dict:
    return {"k_max_N_per_m": table.k_max, "k_min_N_per_m": table.k_min, "k_mean_N_per_m": table.k_mean,
            "k_mean_smooth_N_per_m": smooth.k_mean, "ratio_mean_smooth_to_nonsmooth": smooth.k_mean / table.k_mean,
            "ratio_max_local_smooth_to_nonsmooth": float(np.max(smooth(table.x) / table.k)),
            "load_N": table.load, "positions": int(table.x.size),
            "newton_iterations_per_position": float(np.mean(table.newton_iterations))}


def stiffness(cfg: dict, out: Path) -> dict:
    """Nonsmooth table and its Eq. 10 fit; or, for a smooth/constant stiffness given
    directly, that profile alone (no catenary computation)."""
    case = grid.base_case(cfg)
    st = case["stiffness"]
    summary = {}
    if build.needs_catenary(st):
        build.catenary_params(case)
        table = build.nonsmooth_table(case)
        smooth = SmoothStiffness.from_table(table)
        df = pd.concat([pd.DataFrame({"x_m": table.x, "k_N_per_m": table.k, "model": "nonsmooth"}),
                        pd.DataFrame({"x_m": table.x, "k_N_per_m": smooth(table.x), "model": "smooth"})],
                       ignore_index=True)
        summary = stiffness_summary(table, smooth)
        plots.stiffness_figure(table.x, table.k, smooth(table.x), out / "fig4_stiffness.png",
                               droppers=case["catenary"]["droppers"])
    else:
        prof, _ = build.stiffness_profile(case)
        x = np.linspace(0, prof.period, 501)
        df = pd.DataFrame({"x_m": x, "k_N_per_m": prof(x), "model": st["name"]})
    atomic_write_parquet(df, out / "stiffness.parquet")
    atomic_write_text(json.dumps(summary, indent=2), out / "stiffness_summary.json")
    if summary:
        print(f"kmax={summary['k_max_N_per_m']:.1f} N/m  kmin={summary['k_min_N_per_m']:.1f} N/m  "
              f"mean={summary['k_mean_N_per_m']:.1f} N/m  mean smooth/mean nonsmooth="
              f"{summary['ratio_mean_smooth_to_nonsmooth']:.4f}  ({summary['positions']} positions, "
              f"{summary['newton_iterations_per_position']:.2f} Newton iterations each)")
    print(f"wrote {out / 'stiffness.parquet'}")
    return summary


def simulate(cfg: dict, out: Path) -> dict:
    case = grid.base_case(cfg)
    case["speed_kmh"] = float(cfg["speed_kmh"])
    case["experiment"] = cfg.get("experiment_name", "default")
    build.validate_case(case)
    case["case_id"] = grid.case_id(case)
    prof, _ = build.stiffness_profile(case)
    row, res = grid.run_case(case, prof, record=True)
    ts = pd.DataFrame(res.timeseries())
    atomic_write_parquet(ts, out / "timeseries.parquet")
    atomic_write_text(json.dumps({k: v for k, v in row.items()}, indent=2, default=str), out / "stats.json")
    atomic_write_parquet(pd.DataFrame([row]), out / "stats.parquet")
    _, i0 = grid.step_counts(build.settings(case), float(case["catenary"]["span"]))
    plots.force_history(res.t[i0:], res.force[i0:], out / "force.png",
                        f"{case['model']} at {case['speed_kmh']:g} km/h: contact force (steady window)")
    s = res.stats
    print(f"{case['model']} V={case['speed_kmh']:g} km/h: f_max={s['f_max_N']:.2f} N f_min={s['f_min_N']:.2f} N "
          f"f_p2p={s['f_p2p_N']:.2f} N f_mean={s['f_mean_N']:.2f} N losses={s['n_losses']} "
          f"loss_fraction={s['loss_fraction']:.4f}")
    print(f"wrote {out / 'timeseries.parquet'}")
    return row


def sweep(cfg: dict, out: Path) -> pd.DataFrame:
    df = run_sweep(cfg, out)
    cols = ["model", "speed_kmh", "f_max_N", "f_p2p_N", "f_mean_N", "loss_fraction"]
    with pd.option_context("display.max_rows", 40, "display.width", 120):
        print(df[cols].to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    print(f"wrote {out / 'sweep.parquet'} ({len(df)} cases); store: {cfg['store']['path']}")
    return df


def report(cfg: dict, out: Path):
    from .report import build_report

    return build_report(cfg, out)


def optimize(cfg: dict, out: Path):
    from .study import run_study

    return run_study(cfg, out)



