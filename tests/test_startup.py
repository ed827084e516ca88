"""A run's start-up (catstudy.startup): the configuration a forked child composes is the one
this process would compose, a refusal comes back as the same error, any other outcome of the
child leaves the composing here, an unwanted or silent child is stopped, and nothing is
forked beside another thread; start-up leaves the garbage collector as it found it, and
imports pandas only once the kernels run.

The fork scenarios run in a fresh interpreter each (tests/startup_scenarios.py): a test
process that ran other tests may hold threads (tqdm's monitor, loky's manager), beside
which nothing is forked."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


def scenario(name: str, tmp_path) -> dict:
    r = subprocess.run([sys.executable, str(HERE / "startup_scenarios.py"), name, str(tmp_path)],
                       capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_the_child_composes_what_this_process_composes(tmp_path):
    got = scenario("same", tmp_path)
    assert got["forked"] and got["child"] is not None
    child, here = got["child"], got["here"]
    assert child["task"] == here["task"] and child["out_dir"] == here["out_dir"] == str(tmp_path / "run")
    assert child["record"] == here["record"]
    assert set(here["record"]) == {".hydra/config.yaml", ".hydra/hydra.yaml", ".hydra/overrides.yaml"}
    assert child["task"]["pantograph"]["m1"] == 7.25 and "m1: 7.25" in child["record"][".hydra/config.yaml"]
    assert got["null_record"] == {}


def test_a_refusal_comes_back_as_the_same_error(tmp_path):
    got = scenario("refusal", tmp_path)
    assert got["forked"] and got["child"] == got["here"]
    assert got["child"][:3] == ["refused", "model", "NSCW"] and "NSWC" in got["child"][3]


@pytest.mark.parametrize("name", ["raises", "dies"])
def test_any_other_failure_of_the_child_leaves_the_composing_here(tmp_path, name):
    got = scenario(name, tmp_path)
    assert got["forked"] and got["got"] is None


def test_what_the_child_printed_comes_back_with_its_run(tmp_path):
    got = scenario("talks", tmp_path)
    assert got["forked"] and got["got"]["task"] == {"a": 1}
    assert got["got"]["said"] == ["from the child\n", "a warning\n"]


def test_an_unwanted_child_is_stopped_and_reaped(tmp_path):
    got = scenario("unwanted", tmp_path)
    assert got["forked"] and got["reaped"] and got["close_s"] < 5


def test_a_silent_child_is_given_up_at_the_deadline(tmp_path):
    got = scenario("timeout", tmp_path)
    assert got["forked"] and got["got"] is None and 0.4 < got["wait_s"] < 5


def test_nothing_is_forked_beside_another_thread(tmp_path):
    got = scenario("beside_a_thread", tmp_path)
    assert not got["forked"] and got["got"] is None


def test_start_up_leaves_the_collector_on_and_pandas_unloaded_until_the_run(tmp_path):
    """A refused sweep has imported its command (and the physics) but not pandas, which
    the run loads while its kernels run (framework.execute.import_in_background); the
    collector is on and nothing is left frozen. A caller's disabled collector stays off."""
    code = ("import gc, sys\nfrom catstudy.cli import main\n"
            "def refused():\n"
            f"    try:\n        main(['sweep', 'model=NSCW', 'store.path={tmp_path / 'st'}'])\n"
            "    except SystemExit as e:\n        return e.code\n"
            "code = refused()\n"
            "print(code, gc.isenabled(), gc.get_freeze_count(), 'catstudy.commands' in sys.modules, "
            "'numba' in sys.modules, 'pandas' in sys.modules)\n"
            "gc.disable()\nrefused()\nprint(gc.isenabled())\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.stdout.split() == ["2", "True", "0", "True", "True", "False", "False"], r.stdout + r.stderr[-2000:]
    assert "did you mean model=NSWC" in r.stderr and list(tmp_path.iterdir()) == []


def test_import_in_background_loads_what_is_missing_and_passes_over_a_failure(tmp_path, monkeypatch):
    from catstudy.framework.execute import import_in_background

    (tmp_path / "catstudy_probe_module.py").write_text("VALUE = 3\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "catstudy_probe_module", raising=False)
    thread = import_in_background(("catstudy_no_such_module", "catstudy_probe_module"))
    thread.join(30)
    assert "catstudy_no_such_module" not in sys.modules and sys.modules["catstudy_probe_module"].VALUE == 3
    assert import_in_background(("catstudy_probe_module",)) is None  # all loaded: no thread
