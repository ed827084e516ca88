"""The EN 50367 / TSI verdicts as table columns: ``passes_*``, the numbers behind them, the
failing criteria with value and limit and the limits they rest on that are not verified
(:mod:`catstudy.assessment` applied to stored rows)."""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd


def assessment_columns(df: pd.DataFrame, criteria_cfg: dict) -> pd.DataFrame:
    """``passes_<criterion>``, ``passes``, the numbers behind them, ``assessment_failures``
    (the failing criteria with value and limit, "; "-joined) and ``assessment_unverified``
    (the limits not verified that a verdict of the row rests on, e.g. "Fm band") for every
    row of ``df``."""
    from ..assessment import assess_table, criteria_from_dict
    from .names import current_names

    criteria = criteria_from_dict(criteria_cfg)
    df = current_names(df)  # a table written before a rename: its statistics under their names, no copies
    cols = assess_table({c: df[c].to_numpy() for c in df.columns}, criteria)
    out = df.assign(**{k: v for k, v in cols.items() if k not in df.columns or k.startswith("passes")})
    texts = [_texts({k: cols[k][i] for k in cols}, criteria) for i in range(len(df))]
    out["assessment_failures"] = [t[0] for t in texts]
    out["assessment_unverified"] = [t[1] for t in texts]
    return out


def _texts(result: dict, criteria) -> tuple:
    from ..assessment import LIMIT_NAMES, failures

    unverified = [LIMIT_NAMES[k] for k in criteria.unverified if result.get(f"passes_{k}") is not None]
    return "; ".join(failures(result, criteria)), ", ".join(unverified)


def assessment_rows(rows: list[dict], cfg: dict) -> list[dict]:
    """The assessment of each row (``passes_*``, the numbers behind them, the failures)."""
    from ..assessment import assess, criteria_from_dict

    criteria = criteria_from_dict(cfg["assessment"])
    out = []
    for r in rows:
        a = assess(r, criteria)
        failed, unverified = _texts(a, criteria)
        out.append({**a, "assessment_failures": failed, "assessment_unverified": unverified})
    return out
