"""Config composition, grids, the store, multirun, resume, backends, determinism."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ConfigKeyError, ValidationError

from catstudy.framework import grid
from catstudy.framework.names import RENAMED
from catstudy.framework.store import load
from catstudy.framework.execute import chunks
from catstudy.framework.sweep import grid_steps, prepare, run_sweep
from catstudy.errors import ParameterError
from conftest import CONF_DIR, compose, run_cli

QUICK = ["simulation.spans=4", "simulation.transient_spans=2", "parallel.progress=false"]
VALUE_COLUMNS = ["f_max_N", "f_min_N", "f_p2p_N", "f_mean_N", "f_std_N", "loss_fraction", "n_losses"]


ALIASES = {("contact", "noncontact"): "permanent"}


def _options(group):
    return sorted(p.stem for p in (Path(CONF_DIR) / group).glob("*.yaml"))


def _experiment_presets():
    """Every preset: conf/experiment/ and each study folder experiments/<name>/experiment/."""
    from catstudy.paths import experiment_roots

    found = _options("experiment")
    for root in experiment_roots():
        found += [p.stem for p in (root / "experiment").glob("*.yaml")]
    return sorted(found)


@pytest.mark.parametrize("group", ["catenary", "pantograph", "stiffness", "contact", "solver", "sweep"])
def test_every_group_option_composes(group):
    for opt in _options(group):
        cfg = compose([f"{group}={opt}"])
        if group in ("sweep",):
            assert cfg["speeds_kmh"]
        else:
            assert cfg[group]["name"] == ALIASES.get((group, opt), opt)


@pytest.mark.parametrize("model", ["SSNC", "SSWC", "NSNC", "NSWC"])
def test_model_presets_pick_stiffness_and_contact(model):
    cfg = compose([f"model={model}"])
    assert cfg["model"] == model
    assert cfg["stiffness"]["name"] == ("smooth" if model[:2] == "SS" else "nonsmooth")
    assert cfg["contact"]["name"] == ("permanent" if model[2:] == "NC" else "lagrange")


@pytest.mark.parametrize("exp", _experiment_presets())
def test_every_experiment_composes(exp):
    cfg = compose([f"experiment={exp}"])
    assert cfg["experiment_name"] != "default"


def test_paper_sweep_has_324_cases():
    cfg = compose(["experiment=paper_sweep"])
    assert len(prepare(cfg)) == 4 * 81


@pytest.mark.parametrize("launcher", ["joblib", "slurm", "local"])
def test_launcher_configs_compose(launcher):
    cfg = compose([f"hydra/launcher={launcher}"], return_hydra_config=True)
    assert "_target_" in cfg.hydra.launcher


@pytest.mark.parametrize("override,error", [
    ("pantograph.m3=1.0", ConfigCompositionException),
    ("pantograph.m1=heavy", ConfigCompositionException),
    ("catenary.n_spans=2.5", ConfigCompositionException),
    ("contact=sticky", ConfigCompositionException),
])
def test_wrong_key_or_type_fails_at_compose(override, error):
    with pytest.raises(error):
        compose([override])


def test_grid_product_and_zip():
    cfg = compose(QUICK + ["speeds_kmh=[100,200]", "+grid.pantograph.c1=[60,120,240]", "+grid.pantograph.m1=[6,7,8]"])
    cases = prepare(cfg)
    assert len(cases) == 2 * 9
    cfg["grid_zip"] = True
    cases = prepare(cfg)
    assert len(cases) == 2 * 3
    assert {(c["pantograph"]["c1"], c["pantograph"]["m1"]) for c in cases} == {(60, 6), (120, 7), (240, 8)}
    cfg["grid"] = {"pantograph": {"c9": [1, 2]}}
    with pytest.raises(ParameterError, match="grid.pantograph.c9"):
        prepare(cfg)


def test_chunks_cover_all_cases_and_balance():
    cfg = compose(["experiment=paper_sweep"])
    cases = prepare(cfg)
    ch = chunks(cases, [grid_steps(c) for c in cases], 2e6, n_jobs=2)
    ids = [c["case_id"] for chunk in ch for c in chunk]
    assert sorted(ids) == sorted(c["case_id"] for c in cases)
    assert len(ch) >= 8


def test_sweep_store_resume_and_determinism(tmp_path):
    base = QUICK + [f"store.path={tmp_path / 'a'}", "speeds_kmh=[150,250,410]", "models=[SSNC,NSWC]",
                    "experiment_name=unit"]
    df1 = run_sweep(compose(base))
    assert len(df1) == 6 and set(df1["model"]) == {"SSNC", "NSWC"}
    files = sorted((tmp_path / "a").rglob("part-*.parquet"))
    df2 = run_sweep(compose(base))  # a rerun computes nothing
    assert sorted((tmp_path / "a").rglob("part-*.parquet")) == files
    pd.testing.assert_frame_equal(df1, df2)
    # two threads give bit-identical values, and every other column equal (they share one memo of columns)
    df3 = run_sweep(compose(base[:-4] + [f"store.path={tmp_path / 'b'}", "speeds_kmh=[150,250,410]",
                                         "models=[SSNC,NSWC]", "experiment_name=unit", "parallel.n_jobs=2",
                                         "parallel.backend=threads", "parallel.chunk_steps=1e5"]))
    pd.testing.assert_frame_equal(df1[VALUE_COLUMNS + ["case_id"]], df3[VALUE_COLUMNS + ["case_id"]])
    clock = ["started_at_utc", "finished_at_utc", "wall_time_s"]
    pd.testing.assert_frame_equal(df1.drop(columns=clock), df3.drop(columns=clock))
    # provenance and units in the columns
    for col in ("case_id", "config_json", "catstudy_version", "git_commit", "wall_time_s", "started_at_utc",
                "pantograph.m1_kg", "catenary.messenger.tension_N", "solver.dt_s", "simulation.lowpass_hz", "speed_kmh"):
        assert col in df1.columns, col
    assert not set(df1.columns) & set(RENAMED)  # one name per quantity: no dt_s copy, no lowpass_hz_Hz
    got = load(tmp_path / "a", model="NSWC", speed_kmh=250.0)
    assert len(got) == 1 and got["model"].iloc[0] == "NSWC"


def test_timeseries_only_when_asked(tmp_path):
    cfg = compose(QUICK + [f"store.path={tmp_path}", "speeds_kmh=[320]", "experiment=fig10"])
    df = run_sweep(cfg)
    from catstudy.framework.store import load_timeseries

    ts = load_timeseries(tmp_path, df["case_id"].iloc[0])
    assert {"t_s", "x_m", "f_N", "y_c_m", "y_1_m", "y_2_m", "contact", "case_id"} <= set(ts.columns)
    df2 = run_sweep(compose(QUICK + [f"store.path={tmp_path / 'n'}", "speeds_kmh=[320]"]))
    assert not (tmp_path / "n" / "timeseries").exists() and len(df2) == 1


def test_bad_value_gives_one_line_error_and_writes_nothing(tmp_path):
    r = run_cli(["sweep", "pantograph.m1=-6.5", f"store.path={tmp_path / 's'}", f"hydra.run.dir={tmp_path / 'run'}"],
                cwd=tmp_path, check=False)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "pantograph.m1=-6.5" in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "s").exists()
    assert not list((tmp_path / "run").glob("*.parquet"))
    r = run_cli(["sweep", "solver.dt=0.5", f"store.path={tmp_path / 's'}", f"hydra.run.dir={tmp_path / 'run'}"],
                cwd=tmp_path, check=False)
    assert r.returncode == 2 and "solver.dt" in r.stderr and not (tmp_path / "s").exists()
    r = run_cli(["sweep", "pantograph.m3=1", f"hydra.run.dir={tmp_path / 'run2'}"], cwd=tmp_path, check=False)
    assert r.returncode != 0 and "m3" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_real_multirun_with_joblib_launcher(tmp_path):
    r = run_cli(["sweep", "-m", "model=SSNC,SSWC,NSNC,NSWC", "hydra/launcher=joblib", f"store.path={tmp_path / 'st'}",
                 "speeds_kmh=[150,320]", f"hydra.sweep.dir={tmp_path / 'mr'}", *QUICK], cwd=tmp_path)
    assert sorted(p.name for p in (tmp_path / "mr").iterdir() if p.is_dir()) == ["0", "1", "2", "3"]
    df = load(tmp_path / "st")
    assert len(df) == 8 and sorted(df["model"].unique()) == ["NSNC", "NSWC", "SSNC", "SSWC"]
    for j in range(4):
        assert len(pd.read_parquet(tmp_path / "mr" / str(j) / "sweep.parquet")) == 2


@pytest.mark.slow
def test_kill_and_resume_equals_uninterrupted_run(tmp_path):
    args = ["sweep", "model=NSWC", "speeds_kmh=[60,70,80,90,100,110,120,130,140,150,160]", "simulation.spans=6",
            "simulation.transient_spans=3", "parallel.chunk_steps=1", "parallel.progress=false", "experiment_name=kill",
            "store.flush_seconds=0"]
    run_cli(args + [f"store.path={tmp_path / 'ref'}", f"hydra.run.dir={tmp_path / 'r0'}"], cwd=tmp_path)
    killed = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-m", "catstudy.cli", *args, f"store.path={killed}",
                          f"hydra.run.dir={tmp_path / 'r1'}"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(killed.rglob("part-*.parquet"))) < 3:
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    n_before = len(list(killed.rglob("part-*.parquet")))
    assert 3 <= n_before < 11, n_before
    run_cli(args + [f"store.path={killed}", f"hydra.run.dir={tmp_path / 'r2'}"], cwd=tmp_path)
    ref, got = load(tmp_path / "ref"), load(killed)
    assert len(list(killed.rglob("part-*.parquet"))) == 11  # each case computed once
    ref, got = ref.sort_values("case_id").reset_index(drop=True), got.sort_values("case_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(ref[["case_id", *VALUE_COLUMNS]], got[["case_id", *VALUE_COLUMNS]])


@pytest.mark.slow
def test_dask_local_cluster_equals_loky(tmp_path):
    from dask.distributed import LocalCluster

    base = QUICK + ["speeds_kmh=[150,320]", "models=[SSWC,NSWC]", "experiment_name=dask"]
    loky = run_sweep(compose(base + [f"store.path={tmp_path / 'loky'}", "parallel.n_jobs=2"]))
    with LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        dask = run_sweep(compose(base + [f"store.path={tmp_path / 'dask'}", "parallel.backend=dask",
                                         f"parallel.scheduler={cluster.scheduler_address}", "parallel.n_jobs=2"]))
    pd.testing.assert_frame_equal(loky[["case_id", *VALUE_COLUMNS]], dask[["case_id", *VALUE_COLUMNS]])


@pytest.mark.slow
def test_submitit_local_launcher_smoke(tmp_path):
    run_cli(["sweep", "-m", "hydra/launcher=local", "model=SSNC,NSWC", f"store.path={tmp_path / 'st'}",
             "speeds_kmh=[200]", f"hydra.sweep.dir={tmp_path / 'mr'}", *QUICK], cwd=tmp_path)
    assert len(load(tmp_path / "st")) == 2


def test_stiffness_and_simulate_commands_write_their_files(tmp_path):
    run_cli(["stiffness", f"hydra.run.dir={tmp_path / 'k'}", "stiffness.points=101"], cwd=tmp_path)
    df = pd.read_parquet(tmp_path / "k" / "stiffness.parquet")
    assert set(df["model"]) == {"nonsmooth", "smooth"} and {"x_m", "k_N_per_m"} <= set(df.columns)
    assert (tmp_path / "k" / "fig4_stiffness.png").stat().st_size > 1000
    r = run_cli(["stiffness", f"hydra.run.dir={tmp_path / 'k2'}", "stiffness=smooth", "stiffness.k_max=5000",
                 "stiffness.k_min=2000"], cwd=tmp_path)
    assert "Newton" not in r.stdout  # no catenary computation
    assert set(pd.read_parquet(tmp_path / "k2" / "stiffness.parquet")["model"]) == {"smooth"}
    run_cli(["simulate", "model=NSWC", "speed_kmh=210", f"hydra.run.dir={tmp_path / 's'}", *QUICK], cwd=tmp_path)
    ts = pd.read_parquet(tmp_path / "s" / "timeseries.parquet")
    assert {"t_s", "x_m", "f_N", "contact"} <= set(ts.columns) and (ts["f_N"] >= 0).all()
    assert (tmp_path / "s" / "force.png").stat().st_size > 1000


def test_results_load_public_api(tmp_path):
    from catstudy.results import load as public_load

    run_sweep(compose(QUICK + [f"store.path={tmp_path}", "speeds_kmh=[150,250]", "model=SSWC"]))
    df = public_load(tmp_path, model="SSWC", speed_kmh=[150.0])
    assert len(df) == 1 and df["speed_kmh"].iloc[0] == 150.0
    with pytest.raises(KeyError):
        public_load(tmp_path, no_such_column=1)
