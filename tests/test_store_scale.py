"""Issue 30, item 5: a store of many rows. Compaction keeps every row exactly once, also
when killed at any point; readers never see a row twice or miss one while it runs; list,
verify, column-pruned loads and quarantine on a compacted store. (Timings on 10^6 rows:
benchmarks/store.py.)"""
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from catstudy.framework import compaction, store as store_module, store_cli
from catstudy.framework.compaction import compact
from catstudy.framework.store import Store, load
from catstudy.framework.sweep import run_sweep
from conftest import REPO, compose

PARTS, ROWS = 12, 40
COLS = ["speed_kmh", "f_max_N", "note"]


def _part(index: int, rows: int = ROWS, model: str = "SSNC", note=None) -> pd.DataFrame:
    ids = range(index * rows, (index + 1) * rows)
    return pd.DataFrame({"case_id": [f"{i:016x}" for i in ids], "experiment": "big", "model": model,
                         "speed_kmh": [float(i % 400) for i in ids], "f_max_N": [100.0 + i / 7 for i in ids],
                         "physics_version": "v1", "finished_at_utc": f"2026-12-22T10:{index:02d}:00+00:00",
                         "note": note})


def _store(tmp_path) -> Store:
    """PARTS part files of ROWS rows in one partition, one case of the first part written twice
    (as a rerun that recomputes a case does), one part of another model."""
    st = Store(tmp_path / "s")
    for i in range(PARTS):
        st.write_frame(_part(i))
    st.write_frame(_part(0).iloc[:1])  # a case written twice: load keeps one
    st.write_frame(_part(PARTS, model="NSWC"))
    return st


def _sorted(df):
    return df.sort_values(["model", "case_id"]).reset_index(drop=True)


def _sorted_by(df, col):
    return df.sort_values(col).reset_index(drop=True)


def _files(st, model="SSNC"):
    """Every file of a partition but the compaction's lock: parts, compacted, temporary."""
    return sorted(f for f in (st.path / "cases" / "experiment=big" / f"model={model}").iterdir()
                  if f.name != ".compact.lock")


def _served_rows(st) -> int:
    """Rows of the files a reader reads (from their metadata): a row served twice counts twice."""
    import pyarrow.parquet as pq

    return sum(pq.read_metadata(f).num_rows for f in st.part_files())


def test_compaction_keeps_every_row_exactly_once(tmp_path):
    st = _store(tmp_path)
    before, served = _sorted(st.load()), _served_rows(st)
    done = compact(st)
    assert [(c.files_in, c.rows, c.files_out) for c in done] == [(PARTS + 1, PARTS * ROWS + 1, 1)]
    after = _sorted(st.load())
    pd.testing.assert_frame_equal(before, after)
    assert len(after) == (PARTS + 1) * ROWS
    assert _served_rows(st) == served
    names = [f.name for f in _files(st)]
    assert len(names) == 1 and names[0].startswith("compact-")
    assert len(_files(st, "NSWC")) == 1  # a lone part is left as it is
    assert compact(st) == []  # nothing small left to merge


def test_parts_of_different_schemas_are_compacted_apart(tmp_path):
    """A column None in some parts and numbers in others: one compacted file per schema, so
    the load has the dtypes it had (object, None kept as None)."""
    st = Store(tmp_path / "s")
    for i in range(4):
        st.write_frame(_part(i, note=None if i % 2 else 1.5))
    before = _sorted(st.load())
    assert [c.files_out for c in compact(st)] == [2]
    pd.testing.assert_frame_equal(before, _sorted(st.load()))


def test_a_big_partition_is_compacted_into_files_of_at_most_compact_rows(tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    monkeypatch.setattr(compaction, "COMPACT_ROWS", 100)
    monkeypatch.setattr(compaction, "ROW_GROUP_ROWS", 32)
    st = _store(tmp_path)
    before = _sorted(st.load())
    compact(st)
    sizes = {f: pq.read_metadata(f).num_rows for f in st.part_files(model="SSNC")}
    assert max(sizes.values()) <= 100 and sum(sizes.values()) == PARTS * ROWS + 1
    assert pq.read_metadata(next(iter(sizes))).row_group(0).num_rows == 32
    pd.testing.assert_frame_equal(before, _sorted(st.load()))
    big = {f for f, n in sizes.items() if n >= 50}  # half COMPACT_ROWS or more: not compacted again
    st.write_frame(_part(100, rows=10))
    st.write_frame(_part(101, rows=10))
    assert compact(st)[0].files_in >= 2
    assert big <= set(st.part_files(model="SSNC"))
    assert len(st.load()) == len(before) + 20


KILL = {  # where a compaction is killed (SIGKILL), in the subprocess below
    "writing": "pq.ParquetWriter.write_table = lambda *a, **k: die()",
    "before_rename": "compaction.rename_into_place = lambda *a: die()",
    "after_rename": ("real = compaction.rename_into_place\n"
                     "compaction.rename_into_place = lambda tmp, path: (real(tmp, path), die())"),
    "removing": ("real = compaction.remove_replaced\n"
                 "compaction.remove_replaced = lambda folder, names: (real(folder, names[:3]), die()) if names else None"),
}
SCRIPT = """import os, signal, sys
import pyarrow.parquet as pq
from catstudy.framework import compaction
from catstudy.framework.store import Store
def die():
    os.kill(os.getpid(), signal.SIGKILL)
{patch}
compaction.compact(Store(sys.argv[1]))
"""


@pytest.mark.parametrize("where", sorted(KILL))
def test_a_compaction_killed_anywhere_loses_no_row_and_serves_none_twice(tmp_path, where):
    st = _store(tmp_path)
    before, served = _sorted(st.load()), _served_rows(st)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-c", SCRIPT.format(patch=KILL[where]), str(st.path)], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stderr[-2000:]
    assert _served_rows(st) == served  # every row once: the parts, or the compacted file (its parts skipped)
    pd.testing.assert_frame_equal(before, _sorted(st.load()))
    assert int(st.summary().set_index("experiment").loc["big", "rows"]) == (PARTS + 1) * ROWS
    done = compact(st)  # the next one completes (or finishes what was committed)
    assert [c.files_out for c in done] == ([] if where in ("after_rename", "removing") else [1])
    left = [f.name for f in _files(st)]
    assert len(left) == 1 and left[0].startswith("compact-"), left
    pd.testing.assert_frame_equal(before, _sorted(st.load()))


def test_a_compacted_file_compacted_again_and_killed_before_its_removal(tmp_path):
    """A compacted file merged into a new one, killed after the rename: the old one is
    skipped like a part, then removed."""
    st = _store(tmp_path)
    compact(st)
    st.write_frame(_part(100))
    before, served = _sorted(st.load()), _served_rows(st)
    r = subprocess.run([sys.executable, "-c", SCRIPT.format(patch=KILL["after_rename"]), str(st.path)],
                       env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True, text=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stderr[-2000:]
    assert len([f for f in _files(st) if f.name.startswith("compact-")]) == 2
    assert _served_rows(st) == served
    pd.testing.assert_frame_equal(before, _sorted(st.load()))
    compact(st)
    assert len(_files(st)) == 1


def test_a_reader_during_a_compaction_sees_every_row_once(tmp_path, monkeypatch):
    """A compaction runs while a load is reading the parts: the files it has listed vanish;
    it lists again and reads the compacted file."""
    st = _store(tmp_path)
    before = _sorted(st.load())
    real_read, calls = store_module._read_frame, []

    def read_while_compacting(f, columns=None):
        calls.append(f)
        if len(calls) == 3:
            compact(Store(st.path))
        return real_read(f, columns)

    monkeypatch.setattr(store_module, "_read_frame", read_while_compacting)
    pd.testing.assert_frame_equal(before, _sorted(st.load()))
    assert len(calls) == 3 + 2 and calls[-1].name.startswith("compact-")  # listed again: NSWC's part, the compacted file


def test_a_reader_whose_listing_missed_a_compaction_reads_again(tmp_path, monkeypatch):
    """A compaction renamed its file and removed its parts while the folder was being
    scanned: the listing holds neither. A compacted file there after the reads, not read, makes
    the reader list again."""
    st = _store(tmp_path)
    before = _sorted(st.load())
    real_listing, calls = Store.part_files, []

    def racing_listing(self, table="cases", experiment=None, model=None):
        calls.append(table)
        files = real_listing(self, table, experiment, model)
        if len(calls) == 1:
            compact(Store(st.path))
            return [f for f in files if f.parent.name != "model=SSNC"]
        return files

    monkeypatch.setattr(Store, "part_files", racing_listing)
    pd.testing.assert_frame_equal(before, _sorted(st.load()))


def test_column_pruned_load_equals_the_full_load(tmp_path):
    st = _store(tmp_path)
    for step in ("parts", "compacted"):
        full = st.load()
        pd.testing.assert_frame_equal(st.load(columns=COLS), full[COLS], obj=step)
        pd.testing.assert_frame_equal(st.load(experiment="big", model="NSWC", columns=["f_max_N", "no_such"]),
                                      full[full["model"] == "NSWC"][["f_max_N"]].reset_index(drop=True), obj=step)
        mine = load(st.path, columns=["f_max_N"], model="SSNC", speed_kmh=[1.0, 2.0])
        want = full[(full["model"] == "SSNC") & full["speed_kmh"].isin([1.0, 2.0])][["f_max_N"]]
        pd.testing.assert_frame_equal(_sorted_by(mine, "f_max_N"), _sorted_by(want, "f_max_N"), obj=step)
        compact(st)


def test_list_and_verify_after_compaction(tmp_path, capsys):
    st = _store(tmp_path)
    table = st.summary()
    compact(st)
    pd.testing.assert_frame_equal(st.summary(), table)
    assert table.to_dict("records") == [{"experiment": "big", "rows": (PARTS + 1) * ROWS, "models": "NSWC,SSNC",
                                         "physics_versions": "v1", "last_run_utc": "2026-12-22T10:12:00+00:00"}]
    assert store_cli.main(["list", str(st.path)]) == 0
    assert "big" in capsys.readouterr().out
    assert st.verify() == (2, [])
    victim = st.part_files(model="SSNC")[0]
    damaged = bytearray(victim.read_bytes())
    damaged[len(damaged) // 3:len(damaged) // 3 + 64] = b"\xff" * 64  # in the data pages: the footer reads
    victim.write_bytes(bytes(damaged))
    assert st.verify() == (2, [victim])


def test_store_compact_command(tmp_path, capsys):
    st = _store(tmp_path)
    assert store_cli.main(["compact", str(st.path)]) == 0
    out = capsys.readouterr().out
    assert f"experiment=big/model=SSNC: {PARTS + 1} files ({PARTS * ROWS + 1} rows) -> 1" in out
    assert store_cli.main(["compact", str(tmp_path / "nothing")]) == 2


QUICK = ["simulation.spans=4", "simulation.transient_spans=2", "parallel.progress=false", "model=SSNC",
         "speeds_kmh=[150,200,250,300,350]", "experiment_name=scale", "store.flush_seconds=0",
         "parallel.chunk_steps=1000", "parallel.n_jobs=1"]


def _parts(path):
    return sorted(Path(path).rglob("*.parquet"))


def test_a_sweep_compacts_a_crowded_partition_and_resumes_from_it(tmp_path, monkeypatch, capsys):
    cfg = compose(QUICK + [f"store.path={tmp_path}"])
    monkeypatch.setattr(compaction, "AUTO_COMPACT_PARTS", 10)
    df1 = run_sweep(cfg)
    assert len(_parts(tmp_path)) == 5  # one part per case: not crowded
    monkeypatch.setattr(compaction, "AUTO_COMPACT_PARTS", 3)
    run_sweep(compose(QUICK[:4] + ["speeds_kmh=[400]", *QUICK[5:], f"store.path={tmp_path}"]))
    assert "6 part files of cases/experiment=scale/model=SSNC compacted into 1" in capsys.readouterr().err
    files = _parts(tmp_path)
    assert len(files) == 1 and files[0].name.startswith("compact-")
    df2 = run_sweep(cfg)  # resume: every case found in the compacted file, nothing computed
    assert _parts(tmp_path) == files
    cols = ["case_id", "speed_kmh", "f_max_N", "f_std_N"]
    pd.testing.assert_frame_equal(df1[cols], df2[cols])


def test_a_damaged_compacted_file_is_quarantined_and_its_cases_recomputed(tmp_path, capsys):
    cfg = compose(QUICK + [f"store.path={tmp_path}"])
    df1 = run_sweep(cfg)
    compact(Store(tmp_path))
    victim, = _parts(tmp_path)
    victim.write_bytes(b"PAR1 this is not parquet")
    capsys.readouterr()
    df2 = run_sweep(cfg)
    err = capsys.readouterr().err
    assert err.count("unreadable store file") == 1 and victim.name in err
    assert not victim.exists() and len(list((tmp_path / "quarantine").rglob("compact-*.parquet"))) == 1
    cols = ["case_id", "f_max_N", "f_std_N"]
    pd.testing.assert_frame_equal(df1[cols], df2[cols])


def test_the_summary_counts_the_rows_of_several_pantographs_and_quarantines_nothing(tmp_path):
    """FE rows (one per pantograph) key on case_id:pantograph_index: the key join takes the
    string types pyarrow reads back (a plain ':' separator was refused and every FE part file
    was quarantined)."""
    st = Store(tmp_path / "s")
    fe = _part(0, rows=5, model="FEPC")
    st.write_frame(pd.concat([fe.assign(pantograph_index=0), fe.assign(pantograph_index=1)], ignore_index=True))
    summary = st.summary()
    assert int(summary["rows"].sum()) == 10
    assert not (tmp_path / "s" / "quarantine").exists()


@pytest.mark.parametrize("error", [MemoryError("no memory"), ValueError("a bug of the reader")])
def test_an_error_that_is_not_damage_quarantines_nothing(tmp_path, error):
    """A sound file whose reader fails (a bug, the machine out of memory) stays where it is and
    the error is raised: only a file that no plain decode reads is moved to quarantine."""
    st = Store(tmp_path / "s")
    (f,) = st.write_frame(_part(0))

    def failing(_):
        raise error

    with pytest.raises(type(error)):
        st.read_checked(f, failing)
    assert f.exists() and not (tmp_path / "s" / "quarantine").exists()
    assert len(st.load()) == ROWS
