"""The EN 50367 / TSI verdicts as table columns: ``passes_*``, the numbers behind them and
the failing criteria with value and limit (:mod:`catstudy.assessment` applied to stored rows)."""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd


def assessment_columns(df: pd.DataFrame, criteria_cfg: dict) -> pd.DataFrame:
    """``passes_<criterion>``, ``passes``, the numbers behind them and ``assessment_failures``
    (the failing criteria with value and limit, "; "-joined) for every row of ``df``."""
    from ..assessment import assess_table, criteria_from_dict, failures

    criteria = criteria_from_dict(criteria_cfg)
    cols = assess_table({c: df[c].to_numpy() for c in df.columns}, criteria)
    out = df.assign(**{k: v for k, v in cols.items() if k not in df.columns or k.startswith("passes")})
    keys = list(cols)
    out["assessment_failures"] = ["; ".join(failures({k: cols[k][i] for k in keys})) for i in range(len(df))]
    return out


def assessment_rows(rows: list[dict], cfg: dict) -> list[dict]:
    """The assessment of each row (``passes_*``, the numbers behind them, the failures)."""
    from ..assessment import assess, criteria_from_dict, failures

    criteria = criteria_from_dict(cfg["assessment"])
    out = []
    for r in rows:
        a = assess(r, criteria)
        out.append({**a, "assessment_failures": "; ".join(failures(a))})
    return out
