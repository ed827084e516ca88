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

Compaction (:mod:`.compaction`, ``catstudy store compact``; a sweep compacts its partition
when it holds more than ``AUTO_COMPACT_PARTS`` part files) merges the small part files of a
partition into ``compact-<uuid>.parquet`` files of up to ``COMPACT_ROWS`` rows. A compacted
file names the files it replaces in its Parquet key-value metadata (``REPLACES_KEY``); from
the instant it is renamed into place, readers skip those files, which are removed after.
A reader lists and reads the files of a partition as one snapshot: a file that vanishes
while it is read (compacted or quarantined meanwhile), or a compacted file that is there
after the reads but was not before the listing, makes it list and read again, so no row is
served twice or missed.

Reading: :meth:`Store.load` (``columns=[...]`` reads only those columns, plus the key
columns it deduplicates on; ``experiment``/``model`` read only those partition folders),
:func:`load` (the same with column-equality filters), :meth:`Store.summary` (reads two
small columns and the footers; :meth:`Store.summary_records` the same as dicts),
:meth:`Store.verify` (decodes every row group, one at a time), :meth:`Store.read_part` (one file, or None when it was unreadable and is quarantined).
"""
from __future__ import annotations

import errno
import os
import re
import sys
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ParameterError
from .names import current_name, current_names, with_former_names

if TYPE_CHECKING:
    import pandas as pd

TMP_SUFFIX = ".tmp"
ORPHAN_AGE_S = 3600.0  # a temporary file older than this belongs to a dead writer
COMPACT_PREFIX = "compact-"
REPLACES_KEY = b"catstudy.replaces"  #: a compacted file's metadata: JSON list of the file names it replaces
SNAPSHOT_TRIES = 20  # listings a reader tries before giving up (each one lost to a concurrent compaction)


def fsync_dir(folder: Path) -> None:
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
    fsync_dir(path.parent)
    return path


def atomic_write_parquet(df: pd.DataFrame, path: Path) -> Path:
    return _atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False))


def atomic_write_text(text: str, path: Path) -> Path:
    return _atomic_write(path, lambda tmp: tmp.write_text(text))


def _partition(root: Path, table: str, experiment: str, model: str) -> Path:
    return Path(root) / table / f"experiment={experiment}" / f"model={model}"


def _experiment_of(f: Path) -> str:
    return f.parent.parent.name.split("=", 1)[1]


def _model_of(f: Path) -> str:
    return f.parent.name.split("=", 1)[1]


def replaced_names(f: Path) -> list[str]:
    """The names of the files (in its folder) that the compacted file ``f`` replaces."""
    import json

    import pyarrow.parquet as pq

    meta = pq.read_schema(f).metadata or {}
    return json.loads(meta.get(REPLACES_KEY, b"[]"))


def _live(files: list[Path]) -> list[Path]:
    """``files`` less those a compacted file among them replaces (a compaction killed
    between its rename and the removal of its parts leaves them behind)."""
    replaced = set()
    for f in files:
        if f.name.startswith(COMPACT_PREFIX):
            try:
                replaced.update(f.parent / n for n in replaced_names(f))
            except Exception:  # noqa: BLE001 - a damaged compacted file replaces nothing; reading it quarantines it
                pass
    return [f for f in files if f not in replaced]


class Vanished(Exception):
    """A listed file disappeared before it was read (compacted or quarantined meanwhile)."""


class Store:
    """Append-only writer and reader of one store folder."""

    def __init__(self, path):
        self.path = Path(path)

    @classmethod
    def of(cls, store_cfg: dict) -> "Store | None":
        """The store a run's ``store`` section writes to (None with ``store.write=false``)."""
        return cls(store_cfg.get("path", "results")) if store_cfg.get("write", True) else None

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
        files = sorted(p for p in base.glob(f"{exp}/{mod}/*.parquet") if not p.name.startswith("."))
        return _live(files) if table == "cases" else files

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
        """One part file (``columns``: those of them it has), or None after quarantining it
        when it cannot be read (or when it vanished meanwhile)."""
        try:
            return self.read_checked(f, lambda f: _read_frame(f, columns))
        except Vanished:
            return None

    def read_checked(self, f: Path, read):
        """``read(f)``; None after quarantining ``f`` when it is damaged; raises
        :class:`Vanished` when ``f`` is gone. Only a file that a plain decode of every row
        group also fails on is damaged: an error of the machine (memory, open files,
        permissions) or of ``read`` itself is raised, and the file stays."""
        try:
            return read(f)
        except (MemoryError, PermissionError):
            raise
        except Exception as e:  # noqa: BLE001 - pyarrow raises several types for damaged files
            if not f.exists():  # compacted, or moved by a concurrent reader
                raise Vanished(f) from e
            if isinstance(e, OSError) and e.errno in (errno.EMFILE, errno.ENFILE, errno.ENOMEM):
                raise
            if read is not _decode_row_groups and _decodes(f):
                raise
            self.quarantine(f, e)
            return None

    def snapshot(self, read, table: str = "cases", experiment: str | None = None, model: str | None = None) -> list:
        """``read(f)`` of every live file, from one listing in which none vanished before it
        was read (None results, from quarantined files, left out)."""
        for _ in range(SNAPSHOT_TRIES):
            compacted = self._compacted(table, experiment, model)
            files = self.part_files(table, experiment, model)
            try:
                out = [r for f in files if (r := self.read_checked(f, read)) is not None]
            except Vanished:
                continue
            if not self._compacted(table, experiment, model) - compacted:
                return out
            # a compacted file renamed since: the listing may have missed both it and the parts it
            # replaced (renamed, then the parts removed, while the folder was being scanned)
        raise RuntimeError(f"the files of {self.path / table} kept changing while being read "
                           f"({SNAPSHOT_TRIES} listings)")

    def _compacted(self, table, experiment, model) -> set:
        exp = "*" if experiment is None else experiment
        mod = "*" if model is None else model
        return set((self.path / table).glob(f"experiment={exp}/model={mod}/{COMPACT_PREFIX}*.parquet"))

    def case_ids(self, experiment: str | None = None) -> set:
        import pyarrow.parquet as pq

        ids = set()
        for column in self.snapshot(lambda f: pq.read_table(f, columns=["case_id"])["case_id"], experiment=experiment):
            ids.update(column.to_numpy(zero_copy_only=False))
        return ids

    def has_timeseries(self, case_id: str) -> bool:
        return any((self.path / "timeseries").glob(f"experiment=*/model=*/{case_id}.parquet"))

    def load(self, experiment: str | None = None, model: str | None = None, columns=None) -> pd.DataFrame:
        """The rows (first of each (experiment, case_id, pantograph_index)) of the partitions
        named (all by default). ``columns``: only these (those the store has), read from the
        files alone; the key columns are read too, for the deduplication, and then dropped
        unless asked for."""
        import pandas as pd

        wanted = None if columns is None else list(dict.fromkeys(map(current_name, columns)))
        read = None if wanted is None else list(dict.fromkeys([*KEY_COLUMNS, *wanted]))
        frames = self.snapshot(lambda f: _read_frame(f, read), experiment=experiment, model=model)
        if not frames:
            return pd.DataFrame()
        df = one_row_each(pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0])
        return df if wanted is None else df[[c for c in wanted if c in df.columns]]

    def summary(self) -> pd.DataFrame:
        """Experiments with their row counts (distinct cases, per pantograph), models,
        physics versions and the time of the last row (``last_run_utc``); reads two small
        columns of each file and its footer's statistics, not the rows."""
        import pandas as pd

        return pd.DataFrame(self.summary_records(), columns=list(SUMMARY_COLUMNS))

    def summary_records(self) -> list[dict]:
        """:meth:`summary` as one dict per experiment (without importing pandas)."""
        by_experiment: dict = {}
        for f, keys, versions, last in self.snapshot(_file_summary):
            e = by_experiment.setdefault(_experiment_of(f), {"keys": [], "models": set(), "versions": set(), "last": []})
            e["keys"].append(keys)
            e["models"].add(_model_of(f))
            e["versions"].update(versions)
            e["last"].append(last)
        return [{"experiment": exp, "rows": _distinct([c for k in e["keys"] for c in k.chunks]),
                 "models": ",".join(sorted(e["models"])), "physics_versions": ",".join(sorted(e["versions"])),
                 "last_run_utc": max(e["last"])} for exp, e in sorted(by_experiment.items())]

    def verify(self) -> tuple[int, list[Path]]:
        """Decode every part and time-series file, one row group at a time (memory bounded
        by a row group); (files read, files quarantined)."""
        bad, n = [], 0
        for table in ("cases", "timeseries"):
            for f in self.part_files(table):
                n += 1
                try:
                    self.read_checked(f, _decode_row_groups)
                except Vanished:
                    continue
                if not f.exists():
                    bad.append(f)
        return n, bad


KEY_COLUMNS = ("experiment", "case_id", "pantograph_index")  #: a row is the first of its key (those present)
SUMMARY_COLUMNS = ("experiment", "rows", "models", "physics_versions", "last_run_utc")


def _read_frame(f: Path, columns=None) -> pd.DataFrame:
    """A parquet file as pandas, its columns under their current names (:mod:`.names`: a
    file written before a rename reads as one written after); ``columns``: only those of
    them the file has (under a current or a former name)."""
    import pandas as pd

    if columns is not None:
        import pyarrow.parquet as pq

        have = set(pq.read_schema(f).names)
        columns = [c for c in with_former_names(columns) if c in have]
    return current_names(pd.read_parquet(f, columns=columns))


def _file_summary(f: Path):
    """(f, its rows' keys, its physics versions, its largest finished_at_utc), from the
    key and physics_version columns and the footer's statistics of finished_at_utc."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    with pq.ParquetFile(f) as pf:
        names = pf.schema_arrow.names
        table = pf.read(columns=[c for c in ("case_id", "pantograph_index", "physics_version") if c in names])
        keys = table["case_id"].cast(pa.large_string())
        if "pantograph_index" in names:
            pantograph = table["pantograph_index"].cast(pa.large_string()).fill_null("")
            keys = pc.binary_join_element_wise(keys, pantograph, pa.scalar(":", pa.large_string()))  # one string type
        versions = set(pc.unique(table["physics_version"]).to_pylist()) if "physics_version" in names else set()
        last = _largest("finished_at_utc", pf) if "finished_at_utc" in names else None
    return f, keys, {"(none)" if v is None else v for v in versions} or {"(none)"}, last or "(none)"


def _distinct(chunks: list) -> int:
    """Distinct values of Arrow arrays (concatenated here: ``pa.chunked_array`` imports pandas)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    return len(pc.unique(pa.concat_arrays(chunks))) if chunks else 0


def _largest(column: str, pf) -> str | None:
    """The largest value of a string column: from the row groups' statistics, or read."""
    import pyarrow.compute as pc

    j, meta, tops = pf.schema_arrow.names.index(column), pf.metadata, []
    for i in range(meta.num_row_groups):
        stats = meta.row_group(i).column(j).statistics
        if stats is None or not stats.has_min_max:
            return pc.max(pf.read(columns=[column])[column]).as_py()
        tops.append(stats.max)
    return max(tops, default=None)


def _decodes(f: Path) -> bool:
    """True when every row group of ``f`` decodes."""
    try:
        _decode_row_groups(f)
    except Exception:  # noqa: BLE001 - any failure: damaged
        return False
    return True


def _decode_row_groups(f: Path) -> int:
    import pyarrow.parquet as pq

    with pq.ParquetFile(f) as pf:
        for i in range(pf.num_row_groups):
            pf.read_row_group(i)
        return pf.metadata.num_rows


def one_row_each(df: pd.DataFrame) -> pd.DataFrame:
    """The first row of each (experiment, case, pantograph) of a concatenation of parts."""
    key = [c for c in KEY_COLUMNS if c in df]
    return df.drop_duplicates(key).reset_index(drop=True)


def load(path, columns=None, **filters) -> pd.DataFrame:
    """All stored cases under ``path``, optionally filtered by column equality
    (a list or tuple value means "any of"); deduplicated on (experiment, case_id).
    ``columns``: only these (and the filtered ones), read from the files alone."""
    exp = filters["experiment"] if isinstance(filters.get("experiment"), str) else None
    model = filters["model"] if isinstance(filters.get("model"), str) else None
    columns = None if columns is None else [current_name(c) for c in columns]
    filters = {current_name(k): v for k, v in filters.items()}
    read = None if columns is None else [*columns, *filters]
    df = Store(path).load(experiment=exp, model=model, columns=read)
    if df.empty:
        return df
    for key, value in filters.items():
        if key not in df.columns:
            raise KeyError(f"filter {key!r}: no such column in the store at {path}")
        df = df[df[key].isin(value if isinstance(value, (list, tuple, set)) else [value])]
    if columns is not None:
        df = df[[c for c in dict.fromkeys(columns) if c in df.columns]]
    return df.reset_index(drop=True)


CASE_ID = re.compile(r"[0-9A-Za-z_-]{1,64}")  #: a case id (grid.case_id: 16 hex digits): no path, no pattern


def load_timeseries(path, case_id: str) -> pd.DataFrame:
    """The stored time series of ``case_id`` (KeyError when none; a string that is no case id
    is no case: nothing outside the store is ever read)."""
    import pandas as pd

    if not isinstance(case_id, str) or not CASE_ID.fullmatch(case_id):
        raise KeyError(f"{case_id!r} is not a case id (letters, digits, _ and - only)")
    files = list((Path(path) / "timeseries").glob(f"experiment=*/model=*/{case_id}.parquet"))
    if not files:
        raise KeyError(f"no time series stored for case_id={case_id} under {path}")
    return pd.read_parquet(files[0])
