"""parallel.n_jobs: every core by default, its share where sweeps run side by side (the
jobs of a joblib multirun, Optuna's trial threads), said in one line."""
import os

import cli_server
import pytest
from conftest import compose

from catstudy.cli import share_cores_among_jobs
from catstudy.errors import ParameterError
from catstudy.framework import execute
from catstudy.framework.execute import SHARING_PROCESSES_ENV, sharing_cores, worker_count
from catstudy.framework.schema import ParallelConf


@pytest.mark.parametrize("n_jobs, available, processes, threads, workers", [
    (-1, 8, 1, 1, 8),  # every core
    (-1, 8, 4, 1, 2),  # one of 4 multirun jobs
    (-1, 8, 1, 3, 2),  # one of 3 trial threads
    (-1, 8, 2, 2, 2),  # both
    (-1, 2, 3, 1, 1),  # never fewer than one
    (3, 8, 4, 2, 3),  # as the user asked
])
def test_worker_count_shares_the_cores(n_jobs, available, processes, threads, workers):
    assert worker_count(n_jobs, available, processes, threads) == workers


def test_default_is_every_core():
    assert ParallelConf().n_jobs == -1


def test_trial_threads_share(monkeypatch):
    monkeypatch.delenv(SHARING_PROCESSES_ENV, raising=False)
    with sharing_cores(4):
        assert worker_count(-1, available=8) == 2
        with sharing_cores(2):
            assert worker_count(-1, available=8) == 1
    assert worker_count(-1, available=8) == 8


def test_processes_from_the_environment(monkeypatch):
    monkeypatch.setenv(SHARING_PROCESSES_ENV, "3")
    assert worker_count(-1, available=6, threads=1) == 2
    monkeypatch.setenv(SHARING_PROCESSES_ENV, "zero")
    with pytest.raises(ParameterError, match=SHARING_PROCESSES_ENV):
        worker_count(-1, available=6)


def test_joblib_multirun_tells_its_jobs(monkeypatch):
    monkeypatch.setattr(execute, "cores", lambda: 8)
    monkeypatch.delenv(SHARING_PROCESSES_ENV, raising=False)
    joblib = {"_target_": "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher", "n_jobs": -1}
    share_cores_among_jobs(joblib, ["model=SSNC,NSWC,SSWC", "speeds_kmh=[100]"])
    assert os.environ[SHARING_PROCESSES_ENV] == "3"  # 3 jobs at once: 8 // 3 = 2 workers each
    monkeypatch.delenv(SHARING_PROCESSES_ENV)
    share_cores_among_jobs(dict(joblib, n_jobs=2), ["model=SSNC,NSWC,SSWC"])
    assert os.environ[SHARING_PROCESSES_ENV] == "2"
    monkeypatch.delenv(SHARING_PROCESSES_ENV)
    share_cores_among_jobs({"_target_": "hydra._internal.core_plugins.basic_launcher.BasicLauncher"},
                            ["model=SSNC,NSWC"])  # one job after the other
    assert SHARING_PROCESSES_ENV not in os.environ


def _sweep(store, *extra):
    from catstudy.framework.sweep import run_sweep

    return run_sweep(compose(["model=SSNC", "speeds_kmh=[200,250,300,350]", "parallel.progress=false",
                              f"store.path={store}", *extra]))


def test_the_default_says_its_workers(tmp_path, monkeypatch, capfd):
    monkeypatch.setattr(execute, "cores", lambda: 2)
    monkeypatch.setenv(SHARING_PROCESSES_ENV, "1")
    df = _sweep(tmp_path / "s")
    assert len(df) == 4
    assert "sweep: 4 cases on 2 threads\n" in capfd.readouterr().err
    monkeypatch.setenv(SHARING_PROCESSES_ENV, "2")  # e.g. two test workers: one each, in this thread
    _sweep(tmp_path / "t")
    assert "sweep:" not in capfd.readouterr().err


@pytest.mark.slow
def test_a_joblib_multirun_gives_each_job_its_share(tmp_path):
    """Two jobs at once on the joblib launcher: each sweep runs on cores // 2 workers."""
    if execute.cores() < 2:
        pytest.skip("needs 2 cores")
    env = dict(os.environ, **{SHARING_PROCESSES_ENV: "1"})  # this test process alone: the multirun shares
    r = cli_server.run(["sweep", "-m", "hydra/launcher=joblib", "model=SSNC,NSWC", "speeds_kmh=[200,250,300,350]",
                        "parallel.progress=false", f"store.path={tmp_path / 'store'}"], tmp_path, timeout=240, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    shown = [line for line in r.stderr.splitlines() if line.startswith("sweep: ")]
    workers = execute.cores() // 2
    assert shown == ([f"sweep: 4 cases on {workers} threads"] * 2 if workers > 1 else []), r.stderr[-2000:]


def test_progress_lines_where_stderr_is_no_terminal(capsys):
    """A log gets a line every PROGRESS_LINE_S seconds (rate, time left), not a bar."""
    now = [0.0]
    progress = execute.ProgressLines(100, True, every_s=10, clock=lambda: now[0])
    now[0] = 5.0
    progress.update(10)  # too soon
    now[0] = 10.0
    progress.update(10)
    now[0] = 12.0
    progress.update(30)  # too soon after the last line
    assert capsys.readouterr().err == "sweep: 20 of 100 cases, 2.0 cases/s, 40 s left\n"
    now[0] = 30.0
    progress.update(50)  # the end: nothing left to tell
    execute.ProgressLines(100, False, every_s=0, clock=lambda: now[0]).update(1)  # progress off
    assert capsys.readouterr().err == ""


def test_optuna_trial_threads_take_their_share(monkeypatch):
    """optimize.n_jobs=2: each trial (in one of Optuna's 2 threads) gets half the cores."""
    import optuna

    from catstudy.studies.optimize import storage

    monkeypatch.delenv(SHARING_PROCESSES_ENV, raising=False)
    seen = []

    def objective(trial):
        seen.append(worker_count(-1, available=8))
        return trial.suggest_float("x", 0.0, 1.0)

    storage.optimize(optuna.create_study(), objective, {"optimize": {"n_trials": 4, "n_jobs": 2},
                                                        "parallel": {"progress": False}})
    assert seen == [4] * 4 and worker_count(-1, available=8) == 8


def test_threads_hold_a_few_cases_per_thread(monkeypatch):
    """A threaded sweep queues a few cases per thread, not all: the rows of a finished case
    are held only until handed on (memory bounded by the threads, not by the sweep)."""
    started, ahead = [], []

    def run_chunk(chunk, *args, **kwargs):
        started.append(chunk[0])
        return [({"case_id": chunk[0]}, None)]

    monkeypatch.setattr(execute, "run_chunk", run_chunk)
    handed = []

    def on_result(res):
        handed.append(res)
        ahead.append(len(started) - len(handed))

    execute.run_in_threads([list(range(500))], {}, None, False, on_result, lambda res: None, 2)
    assert len(handed) == 500 and max(ahead) <= execute.THREAD_TASKS_IN_FLIGHT * 2
