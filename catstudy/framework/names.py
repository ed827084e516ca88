"""One name per quantity in the results schema, and how older stores and tables read under it.

A statistic keeps its own name (``f_mean_lp_N``, ``f_std_lp_N``, ``f_max_lp_N``,
``f_stat_min_lp_N``, ``f_stat_max_lp_N``, ``speed_ratio_V_c``); the verdicts no longer add a
copy of it under a second name, a row no longer repeats ``solver.dt_s`` as ``dt_s``, and a
parameter whose key ends in its unit keeps that one name (``simulation.lowpass_hz``, not
``simulation.lowpass_hz_Hz``). :data:`RENAMED` maps each former name to the current one;
:func:`current_names` applies it to a frame read from a store or a ``sweep.parquet``
written before, so that it has the current columns and no copies.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

if TYPE_CHECKING:
    import pandas as pd

#: former column name -> the current name of the same quantity
RENAMED = {
    "fm_N": "f_mean_lp_N",
    "sigma_N": "f_std_lp_N",
    "stat_min_N": "f_stat_min_lp_N",
    "fmax_N": "f_max_lp_N",
    "fmax_statistical_N": "f_stat_max_lp_N",
    "speed_ratio": "speed_ratio_V_c",
    "dt_s": "solver.dt_s",
    "simulation.lowpass_hz_Hz": "simulation.lowpass_hz",
}
_FORMER = {new: [old for old, n in RENAMED.items() if n == new] for new in set(RENAMED.values())}


def current_name(name: str) -> str:
    """The current name of a column (``sigma_N`` -> ``f_std_lp_N``; a current name as is)."""
    return RENAMED.get(name, name)


def with_former_names(columns: Iterable[str]) -> list[str]:
    """``columns`` in their current names, each followed by its former names (what to read
    from a file that may be older)."""
    out = []
    for c in map(current_name, columns):
        out += [c, *_FORMER.get(c, ())]
    return list(dict.fromkeys(out))


def current_names(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with every former column under its current name: renamed where the current
    one is absent; dropped where it is there (its missing values filled from the former)."""
    old = [c for c in df.columns if c in RENAMED]
    if not old:
        return df
    df = df.copy()
    for c in old:
        new = RENAMED[c]
        if new in df.columns:
            df[new] = df[new].where(df[new].notna(), df[c])
            df = df.drop(columns=c)
        else:
            df = df.rename(columns={c: new})
    return df
