"""Benchmark: `catstudy browse` on a large store. A synthetic store of ROWS rows (one
experiment, two models, 40 statistics and 40 parameter columns, provenance strings) is
written through Store.write_frame in PARTS part files in a scratch folder (removed after);
then the JSON API's answers are timed in-process (first call: the columns read from the
files; again: from memory) and the page's load in headless chromium (from the address
opened to the page ready: plot drawn, table and case filled).

    python benchmarks/browse.py [ROWS] [PARTS,...]      (default 1000000 100,4)

100 part files stand for a store as sweeps leave it; 4 for one whose partition was compacted.
"""
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd

from _common import REPO, Record

from catstudy.browse.data import Browser
from catstudy.browse.server import BrowseServer
from catstudy.framework.store import Store


def part(start: int, n: int) -> pd.DataFrame:
    rng = np.random.default_rng(start)
    i = np.arange(start, start + n)
    cols = {"case_id": [f"{k:016x}" for k in i], "experiment": "big", "model": np.where(i % 2, "NSWC", "SSNC"),
            "model_family": "1dof", "speed_kmh": 100.0 + (i % 250), "physics_version": "bench",
            "git_commit": "0" * 40, "config_json": [f'{{"case": {k}, "pantograph": {{"c1": {k % 97}}}}}' for k in i],
            "started_at_utc": "2026-12-22T00:00:00+00:00", "finished_at_utc": "2026-12-22T00:00:01+00:00"}
    for j in range(40):
        cols[f"stat_{j}_N"] = rng.normal(100.0, 10.0, n)
    cols["f_std_lp_N"], cols["f_max_N"] = rng.normal(20.0, 5.0, n), rng.normal(150.0, 20.0, n)
    for j in range(40):
        cols[f"pantograph.p{j}_kg"] = np.full(n, float(j)) if j else (i % 7).astype(float)
    return pd.DataFrame(cols)


def timed(rec: Record, label: str, call):
    t0 = time.perf_counter()
    out = call()
    seconds = time.perf_counter() - t0
    rec.say(f"{label}: {seconds:.3f} s")
    rec.value(label, seconds)
    return out


def page_loads(url: str, profile: str) -> list:
    """Seconds from the address opened to the page ready (plot drawn, table and case filled),
    twice, in one headless chromium (tests/chromium.py)."""
    if shutil.which("chromium") is None:
        return []
    sys.path.insert(0, str(REPO / "tests"))
    from chromium import Chromium

    browser = Chromium(profile)
    try:
        return [browser.open(url, timeout=300) for _ in range(2)]
    finally:
        browser.close()


def measure(rec: Record, rows: int, parts: int, scratch: Path) -> None:
    store = Store(scratch / f"store-{parts}")
    per = rows // parts
    t0 = time.perf_counter()
    for k in range(parts):
        store.write_frame(part(k * per, per))
    size = sum(f.stat().st_size for f in store.part_files()) / 1e6
    rec.say(f"store: {per * parts} rows, 1 experiment, {parts} part files, {size:.0f} MB, "
            f"{len(part(0, 1).columns)} columns (written in {time.perf_counter() - t0:.1f} s)")
    b = timed(rec, f"{parts} parts: Browser(store)", lambda: Browser(store.path))
    q = {"experiment": ["big"]}
    timed(rec, f"{parts} parts: api/experiments, first (Store.summary)", lambda: b.experiments())
    timed(rec, f"{parts} parts: api/experiments, again", lambda: b.experiments())
    timed(rec, f"{parts} parts: api/columns, first (the keys read, deduplicated)", lambda: b.columns(q))
    p = timed(rec, f"{parts} parts: api/points, first (x, y, colour read)", lambda: b.points(q))
    rec.say(f"  {p['note']}")
    timed(rec, f"{parts} parts: api/points, again", lambda: b.points(q))
    f = timed(rec, f"{parts} parts: api/points model:NSWC, speed_kmh:150..200", lambda: b.points(
        {**q, "f": ["model:NSWC", "speed_kmh:150..200"]}))
    rec.say(f"  {f['note']}")
    timed(rec, f"{parts} parts: api/points coloured by a parameter (one more column read)", lambda: b.points(
        {**q, "color": ["pantograph.p0_kg"]}))
    timed(rec, f"{parts} parts: api/rows sorted by f_max_N, descending (first page, 5 more columns read)",
          lambda: b.rows({**q, "sort": ["f_max_N"], "desc": ["1"]}))
    timed(rec, f"{parts} parts: api/rows sorted by f_std_lp_N (from memory)", lambda: b.rows({**q, "sort": ["f_std_lp_N"]}))
    timed(rec, f"{parts} parts: api/rows searched for a case id", lambda: b.rows({**q, "q": ["00000000000f4"]}))
    timed(rec, f"{parts} parts: api/case (its part file read whole)", lambda: b.case({**q, "case": [f"{rows // 2:016x}"]}))
    server = BrowseServer(Browser(store.path), 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        loads = page_loads(f"{server.url}?experiment=big&case={rows // 2:016x}", str(scratch / f"profile-{parts}"))
    finally:
        server.shutdown()
        server.server_close()
    rec.say(f"{parts} parts: page (a case open), a fresh server and browser: " + (
        f"ready {loads[0]:.2f} s after the address was opened; again (the columns in the server's memory, "
        f"Plotly.js in the browser's cache): {loads[1]:.2f} s" if loads else "chromium absent"))
    rec.value(f"{parts} parts: page first", loads[0] if loads else None)
    rec.value(f"{parts} parts: page again", loads[1] if loads else None)
    shutil.rmtree(store.path)


def main():
    rows = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    layouts = [int(n) for n in (sys.argv[2] if len(sys.argv) > 2 else "100,4").split(",")]
    rec = Record("browse", "catstudy browse on a large store")
    scratch = Path(tempfile.mkdtemp(prefix="catstudy-browse-bench-"))
    try:
        for parts in layouts:
            measure(rec, rows, parts, scratch)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    rec.save()


if __name__ == "__main__":
    main()
