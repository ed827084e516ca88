"""Parquet result store: one row per case, partitioned by experiment and model.

Layout under ``store.path``::

    cases/experiment=<name>/model=<label>/part-<uuid>.parquet
    timeseries/experiment=<name>/model=<label>/<case_id>.parquet

Every file is written to a temporary name in the same folder and renamed, so a
killed run never leaves a broken file; readers skip temporary files. Files are never
rewritten, so concurrent jobs (Hydra multirun) never clobber each other.
"""
from __future__ import annotations

import os
import uuid
from pathlib import Path

import pandas as pd

TMP_SUFFIX = ".tmp"


def atomic_write_parquet(df: pd.DataFrame, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}{TMP_SUFFIX}")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)
    return path


def atomic_write_text(text: str, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}{TMP_SUFFIX}")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def _partition(root: Path, table: str, experiment: str, model: str) -> Path:
    return Path(root) / table / f"experiment={experiment}" / f"model={model}"


def _part_files(root: Path, table: str = "cases"):
    base = Path(root) / table
    if not base.exists():
        return []
    return sorted(p for p in base.glob("experiment=*/model=*/*.parquet") if not p.name.startswith("."))


class Store:
    """Append-only writer and reader of one store folder."""

    def __init__(self, path):
        self.path = Path(path)

    def write_cases(self, rows: list[dict]) -> list[Path]:
        """One new part file per (experiment, model) group of ``rows``."""
        if not rows:
            return []
        df = pd.DataFrame(rows)
        out = []
        for (exp, model), g in df.groupby(["experiment", "model"], sort=True):
            name = f"part-{uuid.uuid4().hex}.parquet"
            out.append(atomic_write_parquet(g.reset_index(drop=True), _partition(self.path, "cases", exp, model) / name))
        return out

    def write_timeseries(self, case_id: str, experiment: str, model: str, columns: dict) -> Path:
        df = pd.DataFrame(columns)
        df.insert(0, "case_id", case_id)
        return atomic_write_parquet(df, _partition(self.path, "timeseries", experiment, model) / f"{case_id}.parquet")

    def case_ids(self, experiment: str | None = None) -> set:
        ids = set()
        for f in _part_files(self.path):
            if experiment is None or f.parent.parent.name == f"experiment={experiment}":
                ids.update(pd.read_parquet(f, columns=["case_id"])["case_id"])
        return ids

    def has_timeseries(self, case_id: str) -> bool:
        return any((self.path / "timeseries").glob(f"experiment=*/model=*/{case_id}.parquet"))


def load(path, **filters) -> pd.DataFrame:
    """All stored cases under ``path``, optionally filtered by column equality
    (a list or tuple value means "any of")."""
    files = _part_files(path)
    if "experiment" in filters and isinstance(filters["experiment"], str):
        files = [f for f in files if f.parent.parent.name == f"experiment={filters['experiment']}"]
    if "model" in filters and isinstance(filters["model"], str):
        files = [f for f in files if f.parent.name == f"model={filters['model']}"]
    if not files:
        return pd.DataFrame()
    df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    for key, value in filters.items():
        if key not in df.columns:
            raise KeyError(f"filter {key!r}: no such column in the store at {path}")
        df = df[df[key].isin(value if isinstance(value, (list, tuple, set)) else [value])]
    return df.drop_duplicates("case_id").reset_index(drop=True)


def load_timeseries(path, case_id: str) -> pd.DataFrame:
    files = list((Path(path) / "timeseries").glob(f"experiment=*/model=*/{case_id}.parquet"))
    if not files:
        raise KeyError(f"no time series stored for case_id={case_id} under {path}")
    return pd.read_parquet(files[0])
