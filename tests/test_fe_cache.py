"""The FE basis cache (catstudy.framework.cache.DirectoryCache): one builder at a time
across processes, entries that read back as written, damaged entries quarantined and
rebuilt, and the physics keeping nothing without a cache."""
import multiprocessing as mp
import time
import warnings

import numpy as np
import pytest

from catstudy.catenary.fe import build_fe_catenary, fe_catenary_from_dict
from catstudy.catenary.fe import cms as cms_module
from catstudy.framework.cache import DirectoryCache
from fe_data import benchmark_dict

NAME = "basis_test"


def _arrays():
    return {"lam": np.arange(5.0) ** 2, "phi": np.arange(12.0).reshape(3, 4), "index": np.arange(4, dtype=np.int64)}


def _slow_build(log):
    def build():
        with open(log, "a") as fh:
            fh.write(f"{time.time()}\n")
        time.sleep(1.0)  # long enough for the other writer to arrive while this one builds
        return _arrays()
    return build


def _writer(folder, log, start, queue):
    start.wait()
    arrays = DirectoryCache(folder).get_or_build(NAME, _slow_build(log))
    queue.put({k: np.array(v) for k, v in arrays.items()})


def test_two_concurrent_writers_build_once_and_both_read_the_entry(tmp_path):
    ctx = mp.get_context("spawn")
    start, queue = ctx.Event(), ctx.Queue()
    log = tmp_path / "builds.log"
    procs = [ctx.Process(target=_writer, args=(tmp_path / "cache", log, start, queue)) for _ in range(2)]
    for p in procs:
        p.start()
    start.set()
    got = [queue.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert len(log.read_text().splitlines()) == 1  # one builder; the other waited and loaded
    for arrays in got:
        for k, v in _arrays().items():
            np.testing.assert_array_equal(arrays[k], v)
            assert arrays[k].dtype == v.dtype
    entries = sorted(p.name for p in (tmp_path / "cache").iterdir())
    assert entries == [NAME, f"{NAME}.lock"]  # no temporary left behind


def test_memo_then_disk_then_build(tmp_path):
    calls = []

    def build():
        calls.append(1)
        return _arrays()

    cache = DirectoryCache(tmp_path)
    first = cache.get_or_build(NAME, build)
    assert cache.get_or_build(NAME, build) is first  # in-process memo
    again = DirectoryCache(tmp_path).get_or_build(NAME, build)  # another process: from disk
    assert len(calls) == 1
    np.testing.assert_array_equal(again["phi"], _arrays()["phi"])
    memo_only = DirectoryCache(None)
    memo_only.get_or_build(NAME, build)
    memo_only.get_or_build(NAME, build)
    assert len(calls) == 2 and not (tmp_path / "quarantine").exists()


@pytest.mark.parametrize("damage", ["truncate", "flip", "manifest"])
def test_damaged_entry_is_quarantined_with_one_warning_and_rebuilt(tmp_path, damage):
    calls = []

    def build():
        calls.append(1)
        return _arrays()

    DirectoryCache(tmp_path).get_or_build(NAME, build)
    entry = tmp_path / NAME
    npy = sorted(entry.glob("*.npy"))[1]
    data = npy.read_bytes()
    if damage == "truncate":
        npy.write_bytes(data[: len(data) - 17])
    elif damage == "flip":
        npy.write_bytes(data[:-8] + bytes(b ^ 0xFF for b in data[-8:]))
    else:
        (entry / "manifest.json").write_text("{not json")
    with pytest.warns(UserWarning, match="does not read back") as record:
        again = DirectoryCache(tmp_path).get_or_build(NAME, build)
    assert len([w for w in record if "does not read back" in str(w.message)]) == 1
    assert len(calls) == 2
    np.testing.assert_array_equal(again["phi"], _arrays()["phi"])
    assert len(list((tmp_path / "quarantine").iterdir())) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        DirectoryCache(tmp_path).get_or_build(NAME, build)  # the rebuilt entry reads back
    assert len(calls) == 2


def test_bad_names_and_builders_are_refused(tmp_path):
    cache = DirectoryCache(tmp_path)
    with pytest.raises(ValueError, match="name"):
        cache.get_or_build("../escape", _arrays)
    with pytest.raises(TypeError, match="dict of named arrays"):
        cache.get_or_build("x", lambda: [1, 2])


def test_basis_through_the_cache_is_the_built_one_and_no_cache_keeps_nothing(tmp_path, monkeypatch):
    cat = build_fe_catenary(fe_catenary_from_dict(benchmark_dict(n_spans=2)), 1.0)
    builds = []
    real = cms_module._build
    monkeypatch.setattr(cms_module, "_build", lambda *a: builds.append(1) or real(*a))
    plain = cms_module.cms_basis(cat, 40.0)
    cms_module.cms_basis(cat, 40.0)
    assert len(builds) == 2  # cache=None: nothing kept
    stored = cms_module.cms_basis(cat, 40.0, cache=DirectoryCache(tmp_path))
    loaded = cms_module.cms_basis(cat, 40.0, cache=DirectoryCache(tmp_path))
    assert len(builds) == 3
    for k, v in plain.to_arrays().items():
        np.testing.assert_array_equal(getattr(loaded, k), v)
        np.testing.assert_array_equal(getattr(stored, k), v)
    other = cms_module.cms_basis(cat, 50.0, cache=DirectoryCache(tmp_path))  # another cut-off: another entry
    assert len(builds) == 4 and other.n_modes > plain.n_modes


def test_layered_cache_keeps_small_entries_for_the_machine_and_large_ones_in_the_store(tmp_path):
    from catstudy.framework.cache import LayeredCache

    store, machine = DirectoryCache(tmp_path / "store"), DirectoryCache(tmp_path / "machine")
    cache = LayeredCache(store, machine, small_bytes=1000)
    small, large = {"k": np.arange(10.0)}, {"phi": np.zeros(1000)}
    assert cache.get("small") is None and not (tmp_path / "store").exists()  # reading creates nothing
    cache.put("small", small)
    cache.get_or_build("large", lambda: large)
    assert (tmp_path / "store" / "small").is_dir() and (tmp_path / "machine" / "small").is_dir()
    assert (tmp_path / "store" / "large").is_dir() and not (tmp_path / "machine" / "large").exists()
    other = LayeredCache(DirectoryCache(tmp_path / "store2"), DirectoryCache(tmp_path / "machine"), small_bytes=1000)
    np.testing.assert_array_equal(other.get("small")["k"], small["k"])  # a new store reads the machine's
    built = other.get_or_build("small", lambda: pytest.fail("built again"))
    np.testing.assert_array_equal(built["k"], small["k"])
    assert (tmp_path / "store2" / "small").is_dir()  # and keeps its own copy once it may write
    assert other.get("large") is None  # a large entry is its store's only


def test_a_new_store_on_the_same_line_reuses_the_stiffness_table(tmp_path, monkeypatch):
    """Through the machine cache (per physics version): the second store's sweep runs no
    nested Newton, and gives the same numbers."""
    from catstudy.framework.sweep import run_sweep
    from catstudy.models import oned
    from conftest import compose

    monkeypatch.setenv("CATSTUDY_CACHE_DIR", str(tmp_path / "machine"))
    over = ["model=NSWC", "speeds_kmh=[200]", "stiffness.points=101", "simulation.spans=4",
            "simulation.transient_spans=2", "parallel.progress=false"]
    first = run_sweep(compose(over + [f"store.path={tmp_path / 'a'}"]))
    monkeypatch.setattr(oned, "nonsmooth_table", lambda case: pytest.fail("the table was computed again"))
    second = run_sweep(compose(over + [f"store.path={tmp_path / 'b'}"]))
    assert second["f_max_N"].tolist() == first["f_max_N"].tolist()
    assert list((tmp_path / "machine").rglob("stiffness_table_*")) and list((tmp_path / "a").rglob("stiffness_table_*"))


def test_an_unusable_machine_cache_warns_once_and_the_store_goes_on(tmp_path, monkeypatch):
    from catstudy.framework.cache import LayeredCache, machine_cache_folder

    (tmp_path / "not_a_folder").write_text("x")
    cache = LayeredCache(DirectoryCache(tmp_path / "store"), DirectoryCache(tmp_path / "not_a_folder" / "v"))
    with pytest.warns(UserWarning, match="machine cache .* not usable"):
        cache.put("small", {"k": np.arange(3.0)})
    assert cache.machine is None and (tmp_path / "store" / "small").is_dir()
    np.testing.assert_array_equal(cache.get("small")["k"], np.arange(3.0))
    monkeypatch.setenv("CATSTUDY_CACHE_DIR", str(tmp_path / "new" / "machine"))
    assert machine_cache_folder() == tmp_path / "new" / "machine" and not (tmp_path / "new").exists()  # creates nothing
    monkeypatch.setenv("CATSTUDY_CACHE_DIR", "relative/dir")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert machine_cache_folder() == tmp_path / "xdg" / "catstudy" / "shared"  # a relative value is ignored
