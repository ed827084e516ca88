"""Parquet result store: one row per case, partitioned by experiment and model.

Layout under ``store.path``::

    cases/experiment=<name>/model=<label>/part-<uuid>.parquet
    timeseries/experiment=<name>/model=<label>/<case_id>.parquet
    quarantine/...                      (unreadable files, moved aside with a warning)

Every file is written to a temporary name in the same folder, flushed to disk (fsync) and
renamed, so a killed run never leaves a broken file; orphaned temporary files are removed.
Files are never rewritten, so concurrent jobs (Hydra multirun) never clobber each other.
A part file that cannot be read is moved to ``quarantine/`` with one warning naming it;
the cases it held are missing from then on and a rerun computes them again.
"""
from __future__ import annotations

import os
import sys
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ParameterError

if TYPE_CHECKING:
    import pandas as pd

TMP_SUFFIX = ".tmp"
ORPHAN_AGE_S = 3600.0  # a temporary file older than this belongs to a dead writer


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _atomic_write(path: Path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}{TMP_SUFFIX}")
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    _fsync_dir(path.parent)
    return path


def atomic_write_parquet(df: pd.DataFrame, path: Path) -> Path:
    return _atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False))


def atomic_write_text(text: str, path: Path) -> Path:
    return _atomic_write(path, lambda tmp: tmp.write_text(text))


def _partition(root: Path, table: str, experiment: str, model: str) -> Path:
    return Path(root) / table / f"experiment={experiment}" / f"model={model}"


def _experiment_of(f: Path) -> str:
    return f.parent.parent.name.split("=", 1)[1]


class Store:
    """Append-only writer and reader of one store folder."""

    def __init__(self, path):
        self.path = Path(path)

    # -- checks made before any work ------------------------------------------------
    @staticmethod
    def check_folder(path: Path, key: str) -> None:
        """``path`` is, or can become, a writable folder (raises ParameterError naming ``key``)."""
        p = Path(path)
        if p.exists() and not p.is_dir():
            raise ParameterError(key, str(p), "exists and is not a folder")
        probe = p
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
            raise ParameterError(key, str(p), f"is not writable ({probe} does not accept new files)")

    def check_writable(self) -> None:
        self.check_folder(self.path, "store.path")

    # -- writing --------------------------------------------------------------------
    def write_cases(self, rows: list[dict]) -> list[Path]:
        """One new part file per (experiment, model) group of ``rows``."""
        import pandas as pd

        return self.write_frame(pd.DataFrame(rows)) if rows else []

    def write_frame(self, df: pd.DataFrame) -> list[Path]:
        """:meth:`write_cases` of rows already in a DataFrame."""
        out = []
        if df.empty:
            return out
        if df["experiment"].nunique(dropna=False) == 1 and df["model"].nunique(dropna=False) == 1:  # the usual case
            groups = [((df["experiment"].iat[0], df["model"].iat[0]), df)]
        else:
            groups = df.groupby(["experiment", "model"], sort=True)
        for (exp, model), g in groups:
            name = f"part-{uuid.uuid4().hex}.parquet"
            out.append(atomic_write_parquet(g.reset_index(drop=True), _partition(self.path, "cases", exp, model) / name))
        return out

    def write_timeseries(self, case_id: str, experiment: str, model: str, columns: dict) -> Path:
        import pandas as pd

        df = pd.DataFrame(columns)
        df.insert(0, "case_id", case_id)
        return atomic_write_parquet(df, _partition(self.path, "timeseries", experiment, model) / f"{case_id}.parquet")

    # -- reading --------------------------------------------------------------------
    def part_files(self, table: str = "cases", experiment: str | None = None, model: str | None = None) -> list[Path]:
        base = self.path / table
        if not base.exists():
            return []
        self.remove_orphans(base)
        exp = f"experiment={experiment}" if experiment is not None else "experiment=*"
        mod = f"model={model}" if model is not None else "model=*"
        return sorted(p for p in base.glob(f"{exp}/{mod}/*.parquet") if not p.name.startswith("."))

    def remove_orphans(self, base: Path) -> int:
        """Delete temporary files left by writers that died (older than ORPHAN_AGE_S)."""
        n, now = 0, time.time()
        for tmp in base.rglob(f".*{TMP_SUFFIX}"):
            try:
                if now - tmp.stat().st_mtime > ORPHAN_AGE_S:
                    tmp.unlink()
                    n += 1
            except OSError:
                pass
        return n

    def quarantine(self, f: Path, error: Exception) -> Path:
        dest = self.path / "quarantine" / f.relative_to(self.path)
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.replace(f, dest)
        print(f"warning: unreadable store file {f} ({type(error).__name__}) moved to {dest}; "
              "its cases will be computed again", file=sys.stderr)
        return dest

    def read_part(self, f: Path, columns=None) -> pd.DataFrame | None:
        """One part file, or None after quarantining it when it cannot be read."""
        import pandas as pd

        try:
            return pd.read_parquet(f, columns=columns)
        except Exception as e:  # noqa: BLE001 - pyarrow raises several types for damaged files
            if not f.exists():  # moved by a concurrent reader
                return None
            self.quarantine(f, e)
            return None

    def case_ids(self, experiment: str | None = None) -> set:
        ids = set()
        for f in self.part_files(experiment=experiment):
            df = self.read_part(f, columns=["case_id"])
            if df is not None:
                ids.update(df["case_id"])
        return ids

    def has_timeseries(self, case_id: str) -> bool:
        return any((self.path / "timeseries").glob(f"experiment=*/model=*/{case_id}.parquet"))

    def load(self, experiment: str | None = None, model: str | None = None) -> pd.DataFrame:
        import pandas as pd

        frames = [df for f in self.part_files(experiment=experiment, model=model)
                  if (df := self.read_part(f)) is not None]
        if not frames:
            return pd.DataFrame()
        return one_row_each(pd.concat(frames, ignore_index=True))

    def summary(self) -> pd.DataFrame:
        """Experiments with their row counts, models and physics versions."""
        import pandas as pd

        df = self.load()
        if df.empty:
            return pd.DataFrame(columns=["experiment", "rows", "models", "physics_versions"])
        if "physics_version" not in df.columns:
            df["physics_version"] = "(none)"
        g = df.groupby("experiment")
        return pd.DataFrame({"rows": g.size(), "models": g["model"].agg(lambda s: ",".join(sorted(set(s)))),
                             "physics_versions": g["physics_version"].agg(
                                 lambda s: ",".join(sorted(set(s.fillna("(none)")))))}).reset_index()

    def verify(self) -> tuple[int, list[Path]]:
        """Read every part and time-series file; (files read, files quarantined)."""
        bad, n = [], 0
        for table in ("cases", "timeseries"):
            for f in self.part_files(table):
                n += 1
                if self.read_part(f) is None and not f.exists():
                    bad.append(f)
        return n, bad


def one_row_each(df: pd.DataFrame) -> pd.DataFrame:
    """The first row of each (experiment, case, pantograph) of a concatenation of parts."""
    key = ["experiment", "case_id"] + (["pantograph_index"] if "pantograph_index" in df else [])
    return df.drop_duplicates(key).reset_index(drop=True)


def load(path, **filters) -> pd.DataFrame:
    """All stored cases under ``path``, optionally filtered by column equality
    (a list or tuple value means "any of"); deduplicated on (experiment, case_id)."""
    exp = filters["experiment"] if isinstance(filters.get("experiment"), str) else None
    model = filters["model"] if isinstance(filters.get("model"), str) else None
    df = Store(path).load(experiment=exp, model=model)
    if df.empty:
        return df
    for key, value in filters.items():
        if key not in df.columns:
            raise KeyError(f"filter {key!r}: no such column in the store at {path}")
        df = df[df[key].isin(value if isinstance(value, (list, tuple, set)) else [value])]
    return df.reset_index(drop=True)


def load_timeseries(path, case_id: str) -> pd.DataFrame:
    import pandas as pd

    files = list((Path(path) / "timeseries").glob(f"experiment=*/model=*/{case_id}.parquet"))
    if not files:
        raise KeyError(f"no time series stored for case_id={case_id} under {path}")
    return pd.read_parquet(files[0])
