"""What a new user meets on the command line: configuration errors of every kind in one
line (exit 2, the nearest valid names, nothing written), --help with every preset,
--version, and an interrupted multirun's last line."""
import os
import signal
import subprocess
import sys
import time

import pytest

from catstudy import __version__
from catstudy.configuration import explain, group_options
from conftest import run_cli


@pytest.mark.parametrize("args,key,hint", [
    (["modle=NSWC"], "modle", "did you mean model=NSWC"),                      # a typo of a group
    (["catenary=foo"], "catenary", "benchmark_2015"),                           # an unknown group option
    (["model=NSCW"], "model", "did you mean model=NSWC"),
    (["pantograph.mass1=6"], "pantograph.mass1", "pantograph.masses"),          # an unknown key
    (["pantograph.m1=abc"], "pantograph.m1", "wrong type"),                     # a wrong type
    (["speeds_kmh=[1,2"], "overrides", "cannot be read"),                        # bad syntax
    (["-m", "model=SSNC,NSCW"], "model", "did you mean model=NSWC"),            # a multirun's second job
])
def test_a_configuration_error_is_one_line_with_exit_2_and_writes_nothing(tmp_path, args, key, hint):
    r = run_cli(["sweep", *args, f"store.path={tmp_path / 'st'}"], cwd=tmp_path, check=False)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert lines[0].startswith(f"catstudy sweep: invalid configuration: {key}=") and hint in lines[0], lines[0]
    assert "+" + key not in lines[0] and "Traceback" not in r.stderr  # no Hydra "+key" hint
    assert list(tmp_path.iterdir()) == []  # no run folder, no multirun folder, no store


def test_help_lists_every_preset_and_is_short():
    r = run_cli(["sweep", "--help"], cwd=".")
    lines = r.stdout.splitlines()
    assert len(lines) < 120 and "usage: catstudy sweep" in lines[0]
    presets = group_options("experiment")
    assert {"paper", "paper_sweep", "sensitivity_pantograph", "calibrate_catenary", "irregular_wire"} <= set(presets)
    line = next(ln for ln in lines if ln.strip().startswith("experiment"))
    assert all(p in line for p in presets)
    assert "examples:" in r.stdout and "--cfg job" in r.stdout
    assert run_cli(["--version"], cwd=".").stdout.strip() == f"catstudy {__version__}"


def test_the_composed_configuration_stays_available():
    r = run_cli(["sweep", "--cfg", "job", "model=NSWC"], cwd=".")
    assert "pantograph:" in r.stdout and "m1: 6.5" in r.stdout


def test_runs_started_within_one_second_get_folders_of_their_own(tmp_path):
    args = ["stiffness", "stiffness=smooth", "stiffness.k_max=4600", "stiffness.k_min=2000"]
    for _ in range(3):
        run_cli(args, cwd=tmp_path)
    runs = sorted((tmp_path / "outputs" / "stiffness").iterdir())
    assert len(runs) == 3 and all((r / "stiffness.parquet").exists() and (r / ".hydra").is_dir() for r in runs)


def test_hydra_info_runs_with_and_without_its_value():
    for args in (["--info", "config", "model=NSWC"], ["--info"], ["-i", "searchpath"]):
        r = run_cli(["sweep", *args], cwd=".")
        assert "Config search path" in r.stdout, (args, r.stderr[-2000:])


def test_explain_names_the_key_for_a_group_typo_without_a_cli():
    from hydra.errors import MissingConfigException

    e = explain(MissingConfigException("x", "catenary/benchmark2015", ["benchmark_2015", "manabe_simple"]), [])
    assert e.key == "catenary" and "did you mean catenary=benchmark_2015" in str(e)


@pytest.mark.slow
def test_an_interrupted_multirun_ends_with_one_line_and_exit_130(tmp_path):
    args = ["sweep", "-m", "model=SSNC,NSWC", "hydra/launcher=joblib", f"store.path={tmp_path / 'st'}",
            f"speeds_kmh=[{','.join(str(v) for v in range(60, 300, 4))}]", "simulation.spans=100",
            "simulation.transient_spans=50", "solver.dt=5e-6", "parallel.progress=false",
            f"hydra.sweep.dir={tmp_path / 'mr'}"]
    p = subprocess.Popen([sys.executable, "-m", "catstudy.cli", *args], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None and not (tmp_path / "mr").exists():
        time.sleep(0.2)
    time.sleep(2.5)  # the jobs are running
    os.kill(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert p.returncode == 130 and lines and lines[-1].startswith("interrupted:"), err[-3000:]
    assert "Traceback" not in err and "leaked" not in err, err[-3000:]


def test_output_subdir_null_records_no_hydra_folder(tmp_path):
    """The committed report folders are written with hydra.output_subdir=null: no .hydra/ there."""
    base = [sys.executable, "-m", "catstudy.cli", "stiffness", "stiffness=smooth", "stiffness.k_max=4600",
            "stiffness.k_min=2000"]
    for name, extra in (("plain", []), ("null", ["hydra.output_subdir=null"])):
        r = subprocess.run([*base, f"hydra.run.dir={tmp_path / name}", *extra], cwd=tmp_path, capture_output=True,
                           text=True)
        assert r.returncode == 0, r.stderr
    assert (tmp_path / "plain" / ".hydra" / "config.yaml").exists()
    assert (tmp_path / "null" / "stiffness.parquet").exists() and not (tmp_path / "null" / ".hydra").exists()


def test_every_module_imports_silently_in_a_fresh_interpreter():
    """The CLI tests run commands in forks of a server that imported catstudy once
    (tests/cli_server.py), which would hide an import-time error or print: here every
    module is imported by a new interpreter, which must say nothing."""
    code = ("import importlib, pkgutil, catstudy\n"
            "for m in pkgutil.walk_packages(catstudy.__path__, 'catstudy.'):\n"
            "    importlib.import_module(m.name)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == "", r.stderr[-3000:]


def test_the_commands_the_fork_tests_run_also_run_from_a_cold_start(tmp_path):
    """What no other test starts as a real process (stiffness, optimize and report are):
    simulate, store list / verify on the store of a one-case sweep, and assess (its one-line
    refusal of a 1-dof model)."""
    base = [sys.executable, "-m", "catstudy.cli"]
    quick = ["model=SSNC", "speed_kmh=200", "stiffness=smooth", "stiffness.k_max=4600", "stiffness.k_min=2000",
             "simulation.spans=3", "simulation.transient_spans=1"]
    for args, code in ((["simulate", *quick, f"hydra.run.dir={tmp_path / 'sim'}"], 0),
                       (["sweep", *quick[:1], "speeds_kmh=[200]", *quick[2:], "store.path=st",
                         f"hydra.run.dir={tmp_path / 'sw'}"], 0),
                       (["store", "list", "st"], 0), (["store", "verify", "st"], 0),
                       (["assess", "model=NSWC", "speeds_kmh=[200]", "store.path=st"], 2)):
        r = subprocess.run([*base, *args], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert r.returncode == code, f"catstudy {' '.join(args)}: {r.stderr[-2000:]}"
    assert (tmp_path / "sim" / "stats.json").exists()
    assert "model=FE" in r.stderr and len(r.stderr.strip().splitlines()) == 1
