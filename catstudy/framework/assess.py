"""``catstudy assess``: the EN 50367 / TSI assessment of the stored rows of this configuration.

The rows judged are those of the cases the configuration produces (the same case ids as
``catstudy sweep`` with the same overrides), so rows of other catenaries, pantographs,
positions or physics versions are never judged together. S0 is not read off those rows: it
is its own run (TSI 4.2.12 note 2: at least two pantographs at the upper Fm limit at the OCL
design speed, ``catenary.design_speed_kmh``, each with its own solved uplift), made here
(stored under ``<experiment>_S0``, resumable) for each catenary and pantograph of the
configuration. Every verdict comes with what it rests on: each criterion's value, limit and
margin, the limits that are not verified, and for a criterion not assessed the key that would
let it be.
"""
from __future__ import annotations

import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..hashing import digest
from .store import Store, atomic_write_parquet, load
from .trouble import say_trouble
from .verdicts import assessment_columns

#: at most this many rows (case and pantograph) are printed criterion by criterion; the
#: table written holds every one
PRINTED_ROWS = 30


def pantograph_label(index, n: int) -> str:
    """leading / trailing (middle ones numbered from the front) of ``n`` pantographs."""
    i = int(index)
    if n <= 1:
        return "alone"
    return "leading" if i == 0 else "trailing" if i == n - 1 else f"number {i + 1}"


#: the simulation keys the S0 run sets itself (:meth:`ModelFamily.s0_case`): its pantographs'
#: starts; ``window_spans`` is kept, since the S0 run keeps the case's own where the section takes it
S0_SETS = ("pantograph_positions_m",)


def _line_key(case: dict) -> str:
    """What S0 depends on: the line (catenary, FE options), the pantographs, the contact, the
    solver and the simulation settings (but those the S0 run sets itself, :data:`S0_SETS`)."""
    simulation = {k: v for k, v in (case.get("simulation") or {}).items() if k not in S0_SETS}
    return digest({**{k: case.get(k) for k in ("catenary", "fe", "pantograph", "pantographs", "contact", "solver",
                                               "stiffness")}, "simulation": simulation})


def s0_speed_and_target(cfg: dict) -> tuple:
    """(design speed [km/h], upper Fm there [N]) of the S0 run; (None, NaN) when the criteria
    have no Fm band (no S0 run: the uplift is not assessed). ParameterError, before any work,
    when the line's design speed is missing or outside the Fm curves."""
    from ..assessment import criteria_from_dict, design_speed_kmh

    criteria = criteria_from_dict(cfg["assessment"])
    if not criteria.has_band():
        return None, math.nan
    speed = design_speed_kmh(cfg["catenary"])
    target = float(criteria.fm_target(speed, "upper"))
    if not math.isfinite(target):
        raise ParameterError("catenary.design_speed_kmh", speed, f"lies outside the {criteria.fm_speed_min_kmh:g}-"
                             f"{criteria.fm_speed_max_kmh:g} km/h of the Fm curves (assessment.mean_force): no upper "
                             "Fm limit for the S0 run")
    return speed, target


def s0_rows(cfg: dict, cases: list[dict]) -> pd.DataFrame:
    """The S0 run of every line of ``cases`` (stored under ``<experiment>_S0``); one row per
    line with ``s0_mm`` (the largest steady-arm uplift of its pantographs [mm]), the run's
    speed, spacing and target and the range of its pantographs' mean forces."""
    from ..assessment import criteria_from_dict, design_spacing_m
    from ..models import family_of
    from .sweep import context_for, identify, run_cases

    columns = ["line_key", "s0_case_id", "s0_mm", "s0_speed_kmh", "s0_spacing_m", "s0_target_fm_N", "s0_fm_min_N",
               "s0_fm_max_N", "s0_pantographs"]
    speed, target = s0_speed_and_target(cfg)
    if speed is None:
        return pd.DataFrame({"line_key": [_line_key(c) for c in cases]}).drop_duplicates().assign(
            **{k: np.nan for k in columns[1:]})
    criteria = criteria_from_dict(cfg["assessment"])
    spacing = float(criteria.s0_spacing_m or design_spacing_m(speed))
    n = int(criteria.s0_pantographs)
    store = Store.of(cfg["store"])
    context = context_for(store, progress=False)
    lines, runs = {}, []
    for c in cases:
        key = _line_key(c)
        if key in lines:
            continue
        print(f"assess: S0 run of {c['catenary'].get('name', 'the catenary')}: {n} pantographs {spacing:g} m apart at "
              f"the design speed {speed:g} km/h (catenary.design_speed_kmh), each at the upper Fm {target:.1f} N "
              "(solving each one's uplift, then stored)", flush=True)
        run = family_of(c).s0_case(c, speed, target, spacing, n, context.cache)
        run["experiment"] = f"{c['experiment']}_S0"
        identify(run)
        lines[key] = run["case_id"]
        runs.append(run)
    s0cfg = {**cfg, "store": {**cfg["store"], "figures": False}}
    df = run_cases(runs, s0cfg)
    say_trouble(df, label="S0 run")
    out = []
    for key, case_id in lines.items():
        g = df[df["case_id"] == case_id]
        out.append(dict(zip(columns, (key, case_id, float(g["uplift_max_mm"].max()), speed, spacing, target,
                                      float(g["f_mean_lp_N"].min()), float(g["f_mean_lp_N"].max()), len(g)))))
    return pd.DataFrame(out, columns=columns)


def run_assess(cfg: dict, out: Path) -> pd.DataFrame:
    """The assessment of the stored rows of the cases this configuration produces."""
    from ..models import family_of
    from .sweep import prepare, warn

    Store.check_folder(Path(out), "hydra.run.dir")
    cases = prepare(cfg)
    not_assessed = sorted({c["model"] for c in cases if not family_of(c).assessed})
    if not_assessed:
        raise ParameterError("model", not_assessed[0], "catstudy assess judges FE runs (model=FE): the 1-dof models "
                                                        "carry no waves, uplift or several pantographs")
    s0_speed_and_target(cfg)  # the line's design speed, refused before any work when missing
    ids = {c["case_id"]: c for c in cases}
    exp = cfg.get("experiment_name", "default")
    stored = load(cfg["store"]["path"], experiment=exp)
    rows = stored[stored["case_id"].isin(ids)] if len(stored) else stored
    missing = len(ids) - (rows["case_id"].nunique() if len(rows) else 0)
    if rows.empty:
        raise ParameterError("experiment_name", exp, f"none of the {len(ids)} cases of this configuration is in the store "
                             f"{cfg['store']['path']}: run `catstudy sweep` with the same overrides first")
    if missing:
        print(f"assess: {missing} of the {len(ids)} cases of this configuration are not in the store (run "
              "`catstudy sweep` with the same overrides to add them); judging the others", file=sys.stderr)
    judged = [ids[i] for i in sorted(set(rows["case_id"]))]
    warn(judged)
    s0 = s0_rows(cfg, judged)
    line = {cid: _line_key(c) for cid, c in ids.items()}
    rows = rows.assign(line_key=rows["case_id"].map(line)).merge(s0, on="line_key", how="left")
    table = assessment_columns(rows, cfg["assessment"])
    _print(table, cfg["assessment"])
    atomic_write_parquet(table, Path(out) / "assessment.parquet")
    print(f"wrote {Path(out) / 'assessment.parquet'}")
    say_trouble(table)
    return table


def _labels(table: pd.DataFrame) -> list[str]:
    """One label per row: model, catenary, pantograph, speed, position (and the case id where
    two rows would read the same)."""
    n = table.groupby("case_id")["case_id"].transform("size") if "pantograph_index" in table else pd.Series(1, table.index)
    index = table["pantograph_index"] if "pantograph_index" in table else pd.Series(0, table.index)
    labels = [f"{r['model']} {r.get('catenary.name', '')} {r.get('pantograph.name', '')} {r['speed_kmh']:g} km/h "
              f"{pantograph_label(i, k)}" for (_, r), i, k in zip(table.iterrows(), index, n)]
    twice = {lab for lab, k in Counter(labels).items() if k > 1}
    return [f"{lab} (case {cid[:8]})" if lab in twice else lab for lab, cid in zip(labels, table["case_id"])]


def _verdict_text(ok) -> str:
    return "passes" if ok is True else "FAILS" if ok is False else "not all assessed"


def _print(table: pd.DataFrame, criteria_cfg: dict) -> None:
    """Every criterion of every row (up to PRINTED_ROWS rows) with value, limit, margin and
    verdict; then the verdict line (counts, failing criteria, limits not verified, what is not
    assessed and the key that would let it be) and the S0 line."""
    from ..assessment import CRITERIA, criteria_from_dict, criterion_rows

    criteria = criteria_from_dict(criteria_cfg)
    order = table.assign(_label=_labels(table)).sort_values(["model", "speed_kmh", "_label"])
    lines = []
    for _, r in order.head(PRINTED_ROWS).iterrows():
        result = r.to_dict()
        lines.append((f"{r['_label']}: {_verdict_text(result.get('passes'))}", "", "", "", ""))
        lines += [(f"  {c['criterion']}", c["value"], c["limit"], c["margin"], c["verdict"])
                  for c in criterion_rows(result, criteria)]
    header = ("criterion", "value", "limit", "margin", "verdict")
    widths = [max(len(x[i]) for x in [header, *[row for row in lines if row[1]]]) for i in range(5)]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip())
    for row in lines:
        print(row[0] if not row[1] else "  ".join(x.ljust(w) for x, w in zip(row, widths)).rstrip())
    if len(order) > PRINTED_ROWS:
        print(f"... and {len(order) - PRINTED_ROWS} more rows: every criterion's value, limit and margin of every row "
              "is in assessment.parquet (columns passes_*, *_margin_*)")
    passes = list(table["passes"])
    failed = {k: int((table[f"passes_{k}"] == False).sum()) for k in CRITERIA}  # noqa: E712
    failing = ", ".join(f"{k} {m}" for k, m in failed.items() if m)
    print(f"verdict: {passes.count(True)} of {len(table)} rows pass, {passes.count(False)} fail"
          + (f" ({failing})" if failing else "") + f", {sum(p is None for p in passes)} not all assessed; "
          f"{_unverified(table, criteria)}; not assessed: {_not_assessed(table, criteria)}")
    print(_s0_line(table))


def _unverified(table: pd.DataFrame, criteria) -> str:
    """'Fm band not verified, ...' for the limits not verified that a verdict of the table rests on."""
    from ..assessment import LIMIT_NAMES

    used = [k for k in criteria.unverified if table[f"passes_{k}"].map(lambda v: v is not None).any()]
    return ", ".join(f"{LIMIT_NAMES[k]} not verified" for k in used) or "every limit used is verified"


def _not_assessed(table: pd.DataFrame, criteria=None) -> str:
    """'uplift (set assessment.steady_arm_uplift.space_mm)' for each criterion some row could not judge."""
    from ..assessment import CRITERIA, why_not_assessed

    out = []
    for k in CRITERIA:
        unjudged = table[table[f"passes_{k}"].map(lambda v: v is None)]
        if len(unjudged):
            reasons = sorted({why_not_assessed(k, r.to_dict(), criteria) for _, r in unjudged.iterrows()})
            out.append(f"{k} ({'; '.join(reasons)})")
    return ", ".join(out) or "none"


def _s0_line(table: pd.DataFrame) -> str:
    runs = table.dropna(subset=["s0_mm"]).drop_duplicates("line_key") if "s0_mm" in table else table.iloc[:0]
    if runs.empty:
        return "S0: not run (it needs an upper Fm limit at the design speed: assessment.mean_force)"
    parts = [f"{r['s0_mm']:.1f} mm ({r.get('catenary.name', 'the line')}: {int(r['s0_pantographs'])} pantographs "
             f"{r['s0_spacing_m']:g} m apart at {r['s0_speed_kmh']:g} km/h, each at the upper Fm {r['s0_target_fm_N']:.1f} N:"
             f" their Fm {r['s0_fm_min_N']:.1f}-{r['s0_fm_max_N']:.1f} N)" for _, r in runs.iterrows()]
    return f"S0: {'; '.join(parts)}; the runs are stored under <experiment>_S0"
