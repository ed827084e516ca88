"""A grid validated, checked and run in one pass: what depends on a config section alone is
built once per grid (models/oned.py ``once``), each case's pantograph once for its validation,
its check and its run; nothing is served for another object, nothing outlives its use, and
every number is the one a case built on its own gives."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from catstudy.dynamics.simulate import simulate
from catstudy.framework import grid
from catstudy.framework.execute import Runner
from catstudy.framework.sweep import prepare, run_sweep
from catstudy.hashing import canonical_json
from catstudy.models import family_of, grid_memo, oned
from conftest import compose

QUICK = ["simulation.spans=4", "simulation.transient_spans=2", "parallel.progress=false"]
VALUES = ["f_max_N", "f_min_N", "f_mean_N", "f_std_N", "f_p2p_N", "loss_fraction", "n_losses"]


def _grid_cfg(store, *extra):
    return compose(QUICK + [f"store.path={store}", "speeds_kmh=[200,280]", "models=[NSWC,SSWC]",
                            "+grid.pantograph.m1=[6.0,6.5,7.0]", "experiment_name=memo", *extra])


def test_an_entry_is_served_only_for_the_very_section_objects():
    section, other = {"m1": 6.5}, {"m1": 6.5}
    memo = {}
    assert oned.once(memo, ("k",), (section,), lambda: "built") == "built"
    assert oned.once(memo, ("k",), (section,), lambda: "again") == "built"  # the same object: found
    assert oned.once(memo, ("k",), (other,), lambda: "other") == "other"  # an equal one is not the same
    # an entry left under another object's id (as after that id was reused) is never served
    memo[("k", id(other))] = (({"m1": 9.9},), "stale")
    assert oned.once(memo, ("k",), (other,), lambda: "fresh") == "fresh"
    assert oned.once(None, ("k",), (section,), lambda: "no memo") == "no memo"


def test_a_build_that_raises_keeps_nothing():
    memo, section = {}, {}

    def bad():
        raise ValueError("refused")

    for _ in range(2):  # every case it concerns is refused on its own
        with pytest.raises(ValueError):
            oned.once(memo, ("k",), (section,), bad)
    assert memo == {}


@pytest.mark.parametrize("backend", ["sequential", "threads"])
def test_each_pantograph_is_built_once_and_the_numbers_are_a_lone_case_s(tmp_path, monkeypatch, backend):
    built = {"pantograph": 0, "contact": 0}
    pantograph, contact_model = oned._pantograph, oned.contact_models.contact_model

    def count(name, f):
        def counted(*a, **k):
            built[name] += 1
            return f(*a, **k)
        return counted

    monkeypatch.setattr(oned, "_pantograph", count("pantograph", pantograph))
    monkeypatch.setattr(oned.contact_models, "contact_model", count("contact", contact_model))
    cfg = _grid_cfg(tmp_path / "s", f"parallel.backend={backend}", "parallel.n_jobs=2", "parallel.chunk_steps=1e4")
    df = run_sweep(cfg)
    assert len(df) == 12
    # 2 models x 3 pantographs x 2 speeds: each (model, pantograph, speed) has its own pantograph
    # object, built for its validation and found again by its check and its run
    assert built["pantograph"] == 12
    assert built["contact"] == 2  # one contact section per model
    monkeypatch.undo()
    runner = Runner()
    for case in prepare(cfg):  # each case on its own, every object built afresh, no memo
        runner.prepare([case])
        profile = oned.profile_from_arrays(runner.shared_of(case))
        alone = simulate(oned.system(case, profile), oned.settings(case)).stats
        row = df[df["case_id"] == case["case_id"]].iloc[0]
        for col in VALUES:
            assert row[col] == alone[col], (case["model"], case["speed_kmh"], col)


def test_a_run_takes_its_pantograph_out_of_the_memo(tmp_path):
    cfg = _grid_cfg(tmp_path / "s", "models=[NSWC]")
    runner = Runner()
    cases = prepare(cfg)
    runner.prepare(cases)
    memo = grid_memo(runner.context, family_of(cases[0]))
    pantographs = [k for k in memo if k[0] == "pantograph"]
    assert len(pantographs) == len(cases) == 6
    for case in cases:
        runner.run(case)
    assert [k for k in memo if k[0] == "pantograph"] == []  # each used once, by its run
    assert memo  # the sections the grid shares stay for the pass (contact, dynamics, settings, profile)


def test_a_subclass_s_own_validate_check_and_shared_key_are_served(tmp_path):
    """The grid forms of the 1-dof family serve a subclass's own plain methods."""
    from catstudy.errors import ParameterError
    from catstudy.models import register_family

    calls = {"check": 0, "shared_key": 0}

    class Strict(oned.OneDofFamily):
        def validate(self, case):
            super().validate(case)
            if case["speed_kmh"] > 250:
                raise ParameterError("speed_kmh", case["speed_kmh"], "this family stops at 250 km/h")

        def shared_key(self, case):
            calls["shared_key"] += 1
            return super().shared_key(case)

        def check(self, case, shared):
            calls["check"] += 1
            super().check(case, shared)

    original = family_of({"stiffness": {"name": "nonsmooth"}})
    register_family(Strict())
    try:
        with pytest.raises(ParameterError, match="speed_kmh"):
            prepare(_grid_cfg(tmp_path / "s", "speeds_kmh=[200,300]"))
        df = run_sweep(_grid_cfg(tmp_path / "s", "speeds_kmh=[200]", "models=[NSWC]"))
        assert len(df) == 3 and calls["shared_key"] >= 3 and calls["check"] == 3
    finally:
        register_family(original)


def test_runs_of_cases_never_checked_in_a_pass_add_nothing_to_the_memo(tmp_path):
    cfg = _grid_cfg(tmp_path / "s", "models=[NSWC]", "speeds_kmh=[250]")
    runner = Runner()
    runner.prepare(prepare(cfg))
    memo = grid_memo(runner.context, family_of(prepare(cfg)[0]))
    size = len(memo)
    for m1 in (5.5, 6.25, 7.5, 8.0):  # an optimiser's trials: new cases, run by the same runner
        (case,) = prepare(compose(QUICK + [f"store.path={tmp_path / 's'}", "speeds_kmh=[250]", "model=NSWC",
                                           f"pantograph.m1={m1}"]))
        rows, _ = runner.run(case)
        fresh, _ = Runner().run(case)
        assert rows[0]["f_max_N"] == fresh[0]["f_max_N"]
    assert len(memo) <= size  # a run takes what its checks built and leaves nothing behind


def test_the_identity_of_cases_sharing_a_memo_is_their_canonical_json():
    cases = grid.expand(compose(QUICK + ["speeds_kmh=[250]", "+grid.pantograph.m1=[6.0,7.0]"]))
    twins = [{**cases[0], "speed_kmh": 250}, {**cases[0], "speed_kmh": 0.0}, {**cases[0], "speed_kmh": -0.0}]
    memo = {}  # an int speed is another identity than 250.0, and -0.0 another than 0.0
    texts = [grid.identity_json(c, memo) for c in cases + twins]
    assert texts == [canonical_json(grid.identity(c)) for c in cases + twins]
    assert len(set(texts)) == 5


def test_the_grid_s_copy_of_a_section_is_a_json_round_trip():
    section = {"a": [1, 2.5, {"b": None}], "t": (1, 2), "n": np.float64(0.5), 3: "int key", "x": math.inf,
               "flag": True, "s": "text"}
    copied = grid._copy(section)
    assert copied == json.loads(json.dumps(section))
    assert type(copied["n"]) is float and copied["t"] == [1, 2] and "3" in copied
    plain = {"a": [1, {"b": [2, 0.5, None, True]}], "c": "d", "e": {"f": np.float64(1.5), "g": (1,)}}
    deep = grid._copy(plain)  # str keys: copied by the recursive path (the odd values by JSON)
    assert deep == json.loads(json.dumps(plain)) and type(deep["e"]["f"]) is float and deep["e"]["g"] == [1]
    deep["a"][1]["b"].append(3)
    deep["e"]["h"] = 0
    assert plain["a"] == [1, {"b": [2, 0.5, None, True]}] and "h" not in plain["e"]  # nothing shared


def test_a_sweep_s_own_table_equals_the_store_s(tmp_path):
    """The result table of a sweep that ran every case is built from its rows in memory; a
    rerun reads the same rows back from the store."""
    cfg = _grid_cfg(tmp_path / "s")
    first = run_sweep(cfg)
    again = run_sweep(cfg)
    pd.testing.assert_frame_equal(first, again)


def test_a_grid_point_owns_what_it_changes_and_shares_the_rest():
    cfg = compose(QUICK + ["speeds_kmh=[250]", "+grid.catenary.contact_wire.tension=[15000.0,16000.0]",
                           "+grid.catenary.droppers.0=[4.0,5.0]"])
    before = json.dumps(cfg, sort_keys=True)
    a, b, c, d = grid.expand(cfg)
    assert json.dumps(cfg, sort_keys=True) == before  # the config is not changed
    assert [x["catenary"]["contact_wire"]["tension"] for x in (a, b, c, d)] == [15000.0, 15000.0, 16000.0, 16000.0]
    assert [x["catenary"]["droppers"][0] for x in (a, b, c, d)] == [4.0, 5.0, 4.0, 5.0]
    assert a["catenary"]["droppers"][1:] == cfg["catenary"]["droppers"][1:]
    for x, y in ((a, b), (a, c), (b, d)):  # on the path of a grid key: each point its own objects
        assert x["catenary"] is not y["catenary"] and x["catenary"]["contact_wire"] is not y["catenary"]["contact_wire"]
        assert x["catenary"]["droppers"] is not y["catenary"]["droppers"]
        assert x["catenary"]["messenger"] is y["catenary"]["messenger"]  # off it: shared, never changed
        assert x["pantograph"] is y["pantograph"]


def test_the_writer_counts_cases_not_rows(tmp_path):
    """What an interrupt reports as saved: cases (an FE case has one row per pantograph)."""
    from catstudy.framework.store import Store
    from catstudy.framework.sweep import _Writer

    rows = [{"case_id": cid, "experiment": "e", "model": "FEPC", "pantograph_index": i, "f_max_N": 1.0 + i}
            for cid in ("a", "b") for i in (0, 1)]
    writer = _Writer(Store(tmp_path / "s"), False, 3600.0)
    writer([(r, None) for r in rows[:2]])
    writer.flush()
    writer([(r, None) for r in rows[2:]])
    writer.flush()
    assert writer.saved == 2 and len(Store(tmp_path / "s").load()) == 4
    table = writer.rows(["a", "b"])  # two flushes: their rows, each case's pantographs once
    assert list(table["pantograph_index"]) == [0, 1, 0, 1] and list(table["case_id"]) == ["a", "a", "b", "b"]
    assert writer.rows(["a", "c"]) is None  # a case it did not write: read the store
    memory = _Writer(None, False, 3600.0)
    memory([(r, None) for r in rows])
    assert memory.saved == 2 and len(memory.rows(["a"])) == 2
