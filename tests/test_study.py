"""Optuna studies: run, resume, best design YAML, constraints, failed trials, calibration."""
import os
import signal
import subprocess
import sys
import time

import optuna
import pytest
import yaml

from catstudy.framework import study as st
from conftest import compose

TINY = ["optimize=pantograph", "speeds_kmh=[150,200]", "simulation.spans=4", "simulation.transient_spans=2",
        "parallel.progress=false", "optimize.n_jobs=1"]


def _cfg(tmp_path, *extra):
    return compose(TINY + [f"store.path={tmp_path / 'store'}", *extra])


def _study(tmp_path, name="pantograph_nswc"):
    return optuna.load_study(study_name=name, storage=f"sqlite:///{(tmp_path / 'store' / 'optuna.db').resolve()}")


def test_tiny_study_runs_and_resumes(tmp_path):
    cfg = _cfg(tmp_path, "optimize.n_trials=3")
    summary = st.run_study(cfg, tmp_path / "run1")
    assert len(_study(tmp_path).trials) == 3
    st.run_study(_cfg(tmp_path, "optimize.n_trials=2"), tmp_path / "run2")
    assert len(_study(tmp_path).trials) == 5  # the rerun continues the same study
    for f in ("summary.md", "summary.json", "history.png", "best_vs_baseline.png"):
        assert (tmp_path / "run2" / f).stat().st_size > 0, f
    assert summary["best"]["trial"] in range(3)
    # every trial's sweep is in the store with its trial number
    from catstudy.framework.store import load

    df = load(tmp_path / "store", experiment="optimize")
    assert set(df["trial"]) == set(range(5))
    params = [tuple(sorted(t.params.items())) for t in _study(tmp_path).trials]
    assert len(set(params)) == 5  # the resumed study does not replay its first trials


def test_best_design_yaml_composes_and_reproduces_objective(tmp_path):
    cfg = _cfg(tmp_path, "optimize.n_trials=3")
    summary = st.run_study(cfg, tmp_path / "run")
    path = tmp_path / "run" / "conf" / "pantograph" / "pantograph_nswc_best.yaml"
    assert yaml.safe_load(path.read_text())["name"] == "pantograph_nswc_best"
    cfg2 = compose(TINY + [f"hydra.searchpath=[file://{tmp_path / 'run' / 'conf'}]", "pantograph=pantograph_nswc_best",
                           f"store.path={tmp_path / 'store2'}"])
    assert cfg2["pantograph"]["name"] == "pantograph_nswc_best"
    obj = st.PantographObjective(cfg2, None)
    df = obj.run({})
    assert st.objective_values(df, obj.objectives)[0] == summary["best"]["values"][0]


def test_reported_best_respects_constraints(tmp_path):
    cfg = _cfg(tmp_path, "optimize.n_trials=4", "optimize.constraints=[no_loss,f_min_positive]",
               "speeds_kmh=[250,400]")
    st.run_study(cfg, tmp_path / "run")
    study = _study(tmp_path)
    best = st.best_trial(study)
    feasible = [t for t in study.trials if t.state.name == "COMPLETE" and st.is_feasible(t)]
    if best is None:
        assert not feasible
    else:
        assert all(c <= 0 for c in best.user_attrs["constraints"])
        assert best.value == min(t.value for t in feasible)


def test_failed_trial_is_recorded_and_study_goes_on(tmp_path):
    cfg = _cfg(tmp_path, "optimize.n_trials=2", "optimize.bounds.m1.low=1e-5", "optimize.pruning=false")
    store = None
    obj = st.PantographObjective(cfg, store)
    study = st.make_study(cfg, tmp_path, 1, True)
    study.enqueue_trial({"m1": 1e-5})  # a head of 0.01 g: beyond the RK4 stability limit at dt = 1e-4 s
    study.optimize(obj, n_trials=2, catch=(Exception,))
    states = [t.state.name for t in study.trials]
    assert states[0] == "FAIL" and "solver.dt" in study.trials[0].user_attrs["fail_reason"]
    assert states[1] == "COMPLETE"


@pytest.mark.slow
def test_killed_study_continues_its_trial_count(tmp_path):
    args = [sys.executable, "-m", "catstudy.cli", "optimize", *TINY[1:], "optimize.n_trials=50",
            f"store.path={tmp_path / 'store'}", f"hydra.run.dir={tmp_path / 'run'}"]
    p = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    db = tmp_path / "store" / "optuna.db"
    deadline = time.time() + 120
    n_done = 0
    while time.time() < deadline and n_done < 2:
        time.sleep(0.2)
        if db.exists():
            try:
                n_done = sum(t.state.name == "COMPLETE" for t in _study(tmp_path).trials)
            except Exception:
                n_done = 0
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    before = len(_study(tmp_path).trials)
    assert before >= 2
    subprocess.run(args[:-3] + ["optimize.n_trials=1", f"store.path={tmp_path / 'store'}",
                                f"hydra.run.dir={tmp_path / 'run2'}"], cwd=tmp_path, check=True, capture_output=True)
    assert len(_study(tmp_path).trials) == before + 1


@pytest.mark.slow
def test_calibration_writes_a_catenary_with_loss_and_provenance(tmp_path):
    cfg = compose(["experiment=calibrate_catenary", "optimize.n_trials=1", "speeds_kmh=[130,210,270,410]",
                   "simulation.spans=4", "simulation.transient_spans=2", "stiffness.points=51",
                   f"store.path={tmp_path / 'store'}", "parallel.progress=false", "optimize.n_jobs=1"])
    res = st.run_calibration(cfg, tmp_path / "run")
    doc = yaml.safe_load((tmp_path / "run" / "manabe_calibrated.yaml").read_text())
    assert doc["name"] == "manabe_calibrated" and doc["contact_wire"]["support"] == "spring"
    assert "calibration_loss" in doc["provenance"] and f"{res['loss']:.4f}" in doc["provenance"]["calibration_loss"]
    from catstudy.catenary.parameters import catenary_from_dict

    catenary_from_dict({k: v for k, v in doc.items() if k not in ("provenance", "dynamics")}).validate()


def test_multi_objective_study_draws_a_pareto_front(tmp_path):
    cfg = _cfg(tmp_path, "optimize.n_trials=4", "optimize.objectives=[worst_cv,f_max]",
               "optimize.study_name=mo")
    summary = st.run_study(cfg, tmp_path / "run")
    study = _study(tmp_path, "mo")
    assert len(study.directions) == 2 and len(study.trials) == 4
    assert (tmp_path / "run" / "pareto.png").stat().st_size > 0
    if summary["best"] is not None:
        assert len(summary["best"]["values"]) == 2


def test_journal_file_storage_resumes(tmp_path):
    url = f"journal://{tmp_path / 'j' / 'study.log'}"
    st.run_study(_cfg(tmp_path, "optimize.n_trials=2", f"optimize.storage={url}"), tmp_path / "r1")
    st.run_study(_cfg(tmp_path, "optimize.n_trials=1", f"optimize.storage={url}"), tmp_path / "r2")
    study = optuna.load_study(study_name="pantograph_nswc", storage=st.open_storage(url))
    assert len(study.trials) == 3
