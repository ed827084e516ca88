"""``catstudy store [list|verify|compact] [STORE_PATH]``: what a result store holds; a check
that reads every file of it (unreadable ones are quarantined); the small part files of each
partition merged into a few large ones (no row lost, safe to interrupt)."""
from __future__ import annotations

import argparse
import sys

from .store import SUMMARY_COLUMNS, Store


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="catstudy store", description=__doc__)
    ap.add_argument("action", nargs="?", default="list", choices=["list", "verify", "compact"])
    ap.add_argument("path", nargs="?", default="results", help="the store folder (default: results)")
    a = ap.parse_args(argv)
    store = Store(a.path)
    if not store.path.is_dir():
        print(f"catstudy store: no store at {store.path}", file=sys.stderr)
        return 2
    if a.action == "verify":
        n, bad = store.verify()
        print(f"{store.path}: {n} files read, {len(bad)} unreadable (moved to {store.path / 'quarantine'})")
        return 1 if bad else 0
    if a.action == "compact":
        return _compact(store)
    records = store.summary_records()  # no pandas: the listing of a big store is mostly start-up
    if not records:
        print(f"{store.path}: no cases stored")
        return 0
    print(_table(records))
    return 0


def _table(records: list[dict]) -> str:
    """Records as right-aligned columns under their names (as pandas' to_string)."""
    cells = [list(SUMMARY_COLUMNS)] + [[str(r[c]) for c in SUMMARY_COLUMNS] for r in records]
    widths = [max(len(row[j]) for row in cells) for j in range(len(SUMMARY_COLUMNS))]
    return "\n".join(" ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells)


def _compact(store: Store) -> int:
    import time

    from .compaction import compact

    t0 = time.perf_counter()
    done = compact(store)
    for c in done:
        print(f"{c.folder.relative_to(store.path)}: {c.files_in} files ({c.rows} rows) -> {c.files_out}")
    print(f"{store.path}: {len(done)} partitions compacted in {time.perf_counter() - t0:.1f} s")
    return 0
