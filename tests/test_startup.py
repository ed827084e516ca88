"""A run's start-up (catstudy.startup): the configuration a forked child composes is the one
this process would compose, a refusal comes back as the same error, any other failure of the
child leaves the composing here, and an unwanted child is stopped; start-up leaves the
garbage collector on, and imports pandas only once the kernels run."""
import os
import subprocess
import sys
import time

import pytest

from catstudy import startup
from catstudy.cli import hydra_argv
from catstudy.errors import ParameterError

ARGS = ["model=NSWC", "speeds_kmh=[200,250]", "pantograph.m1=7.25"]


def _args(tmp_path, *extra):
    """(Hydra overrides, the user's arguments) of a sweep."""
    argv = [*ARGS, f"hydra.run.dir={tmp_path / 'run'}", f"store.path={tmp_path / 'st'}", *extra]
    return hydra_argv("sweep", argv), argv


def test_the_child_composes_what_this_process_composes(tmp_path):
    here = startup.compose_run("sweep", *_args(tmp_path))
    ahead = startup.ComposeAhead("sweep", *_args(tmp_path))
    try:
        child = ahead.result()
    finally:
        ahead.close()
    assert child is not None and child.task == here.task and child.out_dir == here.out_dir
    assert child.record == here.record and set(here.record) == {".hydra/config.yaml", ".hydra/hydra.yaml",
                                                                ".hydra/overrides.yaml"}
    assert child.task["pantograph"]["m1"] == 7.25 and child.out_dir == tmp_path / "run"
    null = startup.compose_run("sweep", *_args(tmp_path, "hydra.output_subdir=null"))
    assert null.record == {}


def test_a_refusal_comes_back_as_the_same_error(tmp_path):
    with pytest.raises(ParameterError) as here:
        startup.compose_run("sweep", *_args(tmp_path, "model=NSCW"))
    ahead = startup.ComposeAhead("sweep", *_args(tmp_path, "model=NSCW"))
    try:
        with pytest.raises(ParameterError) as child:
            ahead.result()
    finally:
        ahead.close()
    assert (child.value.key, child.value.value, child.value.reason) == (here.value.key, here.value.value,
                                                                        here.value.reason)
    assert str(child.value) == str(here.value) and "did you mean model=NSWC" in str(child.value)


def _raises(name, overrides, argv):
    raise RuntimeError("not a refusal")


def _dies(name, overrides, argv):
    os._exit(3)


def _talks(name, overrides, argv):
    print("from the child")
    print("a warning", file=sys.stderr)
    return startup.ComposedRun({"a": 1}, startup.Path("/nowhere"))


@pytest.mark.parametrize("compose,expect", [(_raises, None), (_dies, None), (_talks, "said")])
def test_any_other_outcome_of_the_child_leaves_the_composing_here(monkeypatch, compose, expect):
    monkeypatch.setattr(startup, "compose_run", compose)  # the fork copies the patched module
    ahead = startup.ComposeAhead("sweep", [], [])
    try:
        got = ahead.result()
    finally:
        ahead.close()
    if expect is None:
        assert got is None
    else:
        assert got.task == {"a": 1} and got.said == ("from the child\n", "a warning\n")


def test_an_unwanted_child_is_stopped_and_reaped(monkeypatch):
    monkeypatch.setattr(startup, "compose_run", lambda *args: time.sleep(60))
    ahead = startup.ComposeAhead("sweep", [], [])
    pid = ahead.pid
    assert pid is not None
    t0 = time.monotonic()
    ahead.close()
    assert time.monotonic() - t0 < 5 and ahead.pid is None
    with pytest.raises(ChildProcessError):  # reaped: no zombie left
        os.waitpid(pid, os.WNOHANG)


def test_start_up_leaves_the_collector_on_and_pandas_unloaded_until_the_run(tmp_path):
    """A refused sweep has imported its command (and the physics) but not pandas, which
    the run loads while its kernels run (framework.execute.import_in_background)."""
    code = ("import gc, sys\nfrom catstudy.cli import main\n"
            f"try:\n    main(['sweep', 'model=NSCW', 'store.path={tmp_path / 'st'}'])\n"
            "except SystemExit as e:\n    code = e.code\n"
            "print(code, gc.isenabled(), 'catstudy.commands' in sys.modules, 'numba' in sys.modules, "
            "'pandas' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.stdout.split() == ["2", "True", "True", "True", "False"], r.stdout + r.stderr[-2000:]
    assert "did you mean model=NSWC" in r.stderr and list(tmp_path.iterdir()) == []


def test_import_in_background_loads_what_is_missing_and_swallows_a_failure(tmp_path, monkeypatch):
    from catstudy.framework.execute import import_in_background

    (tmp_path / "catstudy_probe_module.py").write_text("VALUE = 3\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "catstudy_probe_module", raising=False)
    thread = import_in_background(("catstudy_no_such_module", "catstudy_probe_module"))
    thread.join(30)
    assert "catstudy_no_such_module" not in sys.modules and sys.modules["catstudy_probe_module"].VALUE == 3
    assert import_in_background(("catstudy_probe_module",)) is None  # all loaded: no thread


def test_nothing_is_forked_beside_another_thread_or_kept_past_the_timeout(monkeypatch):
    import threading

    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        ahead = startup.ComposeAhead("sweep", [], [])
        assert ahead.pid is None and ahead.result() is None
    finally:
        release.set()
        other.join()
    monkeypatch.setattr(startup, "compose_run", lambda *args: time.sleep(60))
    ahead = startup.ComposeAhead("sweep", [], [])
    try:
        t0 = time.monotonic()
        assert ahead.result(timeout_s=0.5) is None and time.monotonic() - t0 < 5
    finally:
        ahead.close()
    assert ahead.pid is None
