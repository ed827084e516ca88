"""No POSIX-only module on any import path (engineers run Windows too): with ``fcntl`` made
unimportable and ``os.fork`` removed, as on Windows, every module of the package imports and
a small FE sweep runs through the CLI and stores its rows. And the FE cache's lock (an OS
lock through ``filelock``) held by a process that is killed blocks no one."""
import json
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

from catstudy.framework.cache import DirectoryCache
from test_fe_framework import SHORT

# What Windows lacks, taken away before anything is imported.
WITHOUT_POSIX = """
import os, sys
sys.modules["fcntl"] = None  # `import fcntl` raises ImportError
del os.fork
del os.getloadavg
"""


def _run_without_posix(body: str, cwd, timeout=120) -> subprocess.CompletedProcess:
    code = WITHOUT_POSIX + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_every_module_imports_and_an_fe_sweep_runs_without_fcntl_and_fork(tmp_path):
    store = tmp_path / "st"
    args = ["sweep", *SHORT, "speeds_kmh=[250]", f"store.path={store}",
            f"hydra.run.dir={tmp_path / 'run'}"]
    r = _run_without_posix(f"""
        import importlib, pkgutil, json
        import catstudy
        names = [m.name for m in pkgutil.walk_packages(catstudy.__path__, "catstudy.")]
        for name in names:
            importlib.import_module(name)
        import catstudy.startup as startup
        forked = []
        real = startup.ComposeAhead.result
        startup.ComposeAhead.result = lambda self: forked.append(self.pid is not None) or real(self)
        from catstudy.cli import main
        main({args!r})
        print(json.dumps({{"modules": len(names), "forked": forked}}))
        """, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    said = json.loads(r.stdout.strip().splitlines()[-1])
    assert said["modules"] > 50 and said["forked"] == [False]  # the plain start-up path
    from catstudy.framework.store import load

    df = load(store)
    assert len(df) == 1 and set(df["model"]) == {"FEPC"} and np.isfinite(df["f_max_N"]).all()


HOLDER = """
import sys, time
from pathlib import Path
from catstudy.framework.cache import DirectoryCache

def build():
    Path(sys.argv[2]).write_text("holding")
    time.sleep(600)  # killed long before

DirectoryCache(sys.argv[1]).get_or_build("basis_test", build)
"""


def test_a_killed_builder_leaves_a_lock_that_blocks_no_one(tmp_path):
    folder, holding = tmp_path / "cache", tmp_path / "holding"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder), str(holding)])
    try:
        deadline = time.monotonic() + 60
        while not holding.exists() and holder.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert holding.exists(), "the holder never took the lock"
    finally:
        holder.kill()  # SIGKILL on POSIX, TerminateProcess on Windows: no clean-up runs
        holder.wait()
    assert (folder / "basis_test.lock").exists()  # the holder's lock file stays behind
    got = {}
    waiter = threading.Thread(target=lambda: got.update(DirectoryCache(folder).get_or_build(
        "basis_test", lambda: {"x": np.arange(3.0)})), daemon=True)
    waiter.start()
    waiter.join(timeout=30)
    assert not waiter.is_alive(), "the dead holder's lock still blocks"
    np.testing.assert_array_equal(got["x"], np.arange(3.0))


def test_the_studies_run_where_the_machine_has_no_load_average(tmp_path, monkeypatch):
    """Windows has no ``os.getloadavg``: a study records None and goes on to its own checks."""
    import os

    from catstudy.errors import ParameterError
    from catstudy.studies.optimize.catenary_design import run_catenary_design
    from catstudy.studies.sensitivity import run_sensitivity
    from conftest import compose

    monkeypatch.delattr(os, "getloadavg")
    store = f"store.path={tmp_path / 'st'}"
    with pytest.raises(ParameterError, match="sensitivity.method"):
        run_sensitivity(compose(["experiment=sensitivity_pantograph", store, "sensitivity.method=fast"]))
    with pytest.raises(ParameterError, match="catenary.contact_wire.support"):
        run_catenary_design(compose(["experiment=catenary_design", store, "catenary.contact_wire.support=fixed"]),
                            tmp_path / "rec")
