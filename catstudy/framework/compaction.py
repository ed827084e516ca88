"""Compaction of a store's part files: the small files of an (experiment, model) partition
merged into ``compact-<uuid>.parquet`` files of up to ``COMPACT_ROWS`` rows (row groups of
``ROW_GROUP_ROWS``), without ever losing or doubling a row:

1. under the partition's lock (one compaction at a time per partition, across processes;
   an OS lock, released when its holder dies), the leftovers of a compaction that was
   killed are dealt with: its temporary file removed, the parts its renamed file replaced
   removed;
2. the small live files are grouped by their exact Arrow schema (so a compacted file reads
   back with the dtypes its parts had) and, in listing order, into batches of up to
   ``COMPACT_ROWS`` rows;
3. each batch is streamed into a temporary file whose metadata names the files it replaces
   (``store.REPLACES_KEY``), fsynced, renamed (the instant from which readers read it and
   skip those files: :func:`.store._live`), the folder fsynced, and only then the replaced
   files removed.

A kill at any point leaves either the parts (no compacted file renamed yet) or the
compacted file (its parts skipped, then removed by the next compaction); a file that cannot
be read is quarantined as by any reader, and its cases are computed again. Rows are copied
as they are: duplicates of a case (a case computed twice) are kept, and dropped by
:meth:`.store.Store.load` as before.
"""
from __future__ import annotations

import json
import os
import uuid
from dataclasses import dataclass
from pathlib import Path

from .store import COMPACT_PREFIX, REPLACES_KEY, TMP_SUFFIX, Store, Vanished, fsync_dir, replaced_names

COMPACT_ROWS = 250_000  #: rows of a compacted file at most; a file with fewer than half is compacted again
ROW_GROUP_ROWS = 32_768  #: rows per row group of a compacted file (what verify holds in memory at once)
AUTO_COMPACT_PARTS = 100  #: a sweep compacts a partition of its experiment holding more part files than this


@dataclass
class Compacted:
    """What compacting one partition did."""

    folder: Path
    files_in: int
    rows: int
    files_out: int


def compact(store: Store, experiment: str | None = None, model: str | None = None) -> list[Compacted]:
    """Compact every partition of ``store`` (or of one experiment / model); returns one
    :class:`Compacted` per partition that had at least two small files."""
    folders = sorted({f.parent for f in store.part_files(experiment=experiment, model=model)})
    return [done for folder in folders if (done := compact_partition(store, folder)) is not None]


def compact_if_many(store: Store, experiment: str, limit: int | None = None) -> list[Compacted]:
    """:func:`compact` the partitions of ``experiment`` holding more than ``limit``
    (default ``AUTO_COMPACT_PARTS``) part files; counts files only (no file is opened)."""
    limit = AUTO_COMPACT_PARTS if limit is None else limit
    base = store.path / "cases" / f"experiment={experiment}"
    crowded = [d for d in sorted(base.glob("model=*")) if sum(1 for _ in d.glob("part-*.parquet")) > limit]
    return [done for d in crowded if (done := compact_partition(store, d)) is not None]


def compact_partition(store: Store, folder: Path) -> Compacted | None:
    from filelock import FileLock

    with FileLock(folder / ".compact.lock"):
        finish_interrupted(folder)
        batches = _batches(store, folder)
        if not batches:
            return None
        rows = sum(n for batch in batches for _, n in batch)
        for batch in batches:
            _merge(store, folder, [f for f, _ in batch])
        return Compacted(folder, sum(len(b) for b in batches), rows, len(batches))


def finish_interrupted(folder: Path) -> None:
    """Remove what a killed compaction of ``folder`` left (called under its lock): its
    temporary files, and the files a renamed compacted file replaces."""
    for tmp in folder.glob(f".{COMPACT_PREFIX}*{TMP_SUFFIX}"):
        tmp.unlink(missing_ok=True)
    for f in folder.glob(f"{COMPACT_PREFIX}*.parquet"):
        try:
            names = replaced_names(f)
        except Exception:  # noqa: BLE001 - damaged: its parts (if any are left) stay live, and it is quarantined when read
            continue
        remove_replaced(folder, names)


def _batches(store: Store, folder: Path) -> list[list[tuple[Path, int]]]:
    """The small live files of ``folder`` as batches [(file, rows)] of up to COMPACT_ROWS
    rows, one schema per batch; only batches of two files or more."""
    import pyarrow.parquet as pq

    def footer(f):
        return pq.read_schema(f).remove_metadata(), pq.read_metadata(f).num_rows

    by_schema: dict = {}
    for f in store.part_files(experiment=folder.parent.name.split("=", 1)[1], model=folder.name.split("=", 1)[1]):
        try:
            got = store.read_checked(f, footer)
        except Vanished:
            continue
        if got is not None and got[1] < COMPACT_ROWS // 2:
            by_schema.setdefault(got[0], []).append((f, got[1]))
    batches = []
    for files in by_schema.values():
        batch, rows = [], 0
        for f, n in files:
            if batch and rows + n > COMPACT_ROWS:
                batches.append(batch)
                batch, rows = [], 0
            batch.append((f, n))
            rows += n
        batches.append(batch)
    return [b for b in batches if len(b) > 1]


def _merge(store: Store, folder: Path, files: list[Path]) -> Path:
    """One compacted file of ``files`` (streamed, a row group at a time), renamed into
    place, then ``files`` removed."""
    name = f"{COMPACT_PREFIX}{uuid.uuid4().hex}.parquet"
    tmp = folder / f".{name}.{uuid.uuid4().hex}{TMP_SUFFIX}"
    replaces = _replaces(files)
    try:
        kept = _write_temp(store, tmp, files, replaces)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        rename_into_place(tmp, folder / name)
    finally:
        tmp.unlink(missing_ok=True)
    fsync_dir(folder)
    remove_replaced(folder, [f.name for f in kept])
    return folder / name


def _replaces(files: list[Path]) -> list[str]:
    """The names ``files`` stand for: themselves, and what those that are compacted replace
    and is still on disk (a part a kill left behind; what is gone needs no name, so the
    list does not grow with every compaction)."""
    names = []
    for f in files:
        names.append(f.name)
        if f.name.startswith(COMPACT_PREFIX):
            names.extend(n for n in replaced_names(f) if (f.parent / n).exists())
    return names


def _write_temp(store: Store, tmp: Path, files: list[Path], replaces: list[str]) -> list[Path]:
    """Stream the rows of ``files`` into ``tmp``; returns the files read (one that cannot be
    read is quarantined and left out, as is one a concurrent reader quarantined)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pq.read_schema(files[0])
    meta = {**(schema.metadata or {}), REPLACES_KEY: json.dumps(replaces).encode()}
    kept, pending = [], []
    with pq.ParquetWriter(tmp, schema.with_metadata(meta)) as out:
        for f in files:
            try:
                table = store.read_checked(f, pq.read_table)
            except Vanished:  # quarantined by a concurrent reader
                continue
            if table is None:
                continue
            kept.append(f)
            pending.append(table)
            if sum(t.num_rows for t in pending) >= ROW_GROUP_ROWS:
                pending = [_write_row_groups(out, pa.concat_tables(pending))]
        if pending:
            out.write_table(pa.concat_tables(pending), row_group_size=ROW_GROUP_ROWS)
    return kept


def _write_row_groups(out, table):
    """Write the whole row groups of ``table``; returns the rest."""
    whole = table.num_rows // ROW_GROUP_ROWS * ROW_GROUP_ROWS
    out.write_table(table.slice(0, whole), row_group_size=ROW_GROUP_ROWS)
    return table.slice(whole)


def rename_into_place(tmp: Path, path: Path) -> None:
    """The commit point: from here on readers read ``path`` and skip what it replaces."""
    os.replace(tmp, path)


def remove_replaced(folder: Path, names: list[str]) -> None:
    for n in names:
        try:
            (folder / n).unlink(missing_ok=True)
        except OSError:  # held open elsewhere (Windows): skipped by readers, removed by the next compaction
            pass
    fsync_dir(folder)
