"""`catstudy browse`: its JSON API in-process (on a store written here, with known values),
the command's help and refusals, its Ctrl-C, and the page in a real browser (Debian's
chromium, headless) over the store of real sweeps."""
import json
import os
import signal
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from contextlib import contextmanager

import numpy as np
import pandas as pd
import pytest

from catstudy.browse.data import Browser
from catstudy.browse.server import BrowseServer
from catstudy.errors import ParameterError
from catstudy.framework.store import Store
from chromium import Chromium
from conftest import run_cli

N = 400  #: rows of the experiment "grid"


def grid_rows(n=N, start=0):
    """``n`` 1-dof-like rows, models alternating SSNC / NSWC, speeds 100..345 km/h, y = row number."""
    i = np.arange(start, start + n)
    return pd.DataFrame({
        "case_id": [f"c{k:06d}" for k in i], "experiment": "grid", "model": np.where(i % 2, "NSWC", "SSNC"),
        "model_family": "1dof", "speed_kmh": 100.0 + 5.0 * (i % 50), "f_std_lp_N": i.astype(float),
        "f_max_N": 100.0 + i, "pantograph.c1_N_s_per_m": np.where(i < n // 4, 60.0, 120.0),
        "physics_version": "p1", "started_at_utc": [f"2026-01-01T00:{k // 60 % 60:02d}:{k % 60:02d}" for k in i],
        "finished_at_utc": [f"2026-01-02T00:{k // 60 % 60:02d}:{k % 60:02d}" for k in i]})


def fe_rows(experiment="fe"):
    """Two FE-shaped rows (the statistics a verdict reads): at 300 km/h σ/Fm = 0.4 fails
    σ ≤ 0.3 Fm; at 250 km/h σ/Fm = 0.2."""
    return pd.DataFrame({
        "case_id": ["fe300", "fe250"], "experiment": experiment, "model": "FEPC", "model_family": "fe",
        "pantograph_index": [0, 0], "speed_kmh": [300.0, 250.0], "f_mean_lp_N": [150.0, 130.0],
        "f_std_lp_N": [60.0, 26.0], "f_max_lp_N": [300.0, 200.0], "f_max_N": [310.0, 210.0],
        "loss_fraction": [0.0, 0.0], "speed_ratio_V_c": [0.6, 0.5], "physics_version": "p1"})


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("browse") / "store"
    s = Store(path)
    s.write_frame(grid_rows(N - 40))
    s.write_frame(grid_rows(60, start=N - 60))  # 20 rows written twice: kept once, as Store.load does
    s.write_frame(fe_rows())
    s.write_timeseries("fe300", "fe", "FEPC", {"t_s": np.arange(50_000) * 1e-4, "f_N_0": np.ones(50_000)})
    return path


@pytest.fixture(scope="module")
def browser(store):
    return Browser(store, runs=[store.parent / "outputs"])


def q(**kw):
    """A query as the server parses it: every value a list; f=[...] for the filters."""
    return {k: v if isinstance(v, list) else [str(v)] for k, v in kw.items()}


def test_the_experiments_are_listed_with_rows_models_versions_and_when_they_ran(browser):
    exps = {e["experiment"]: e for e in browser.experiments()["experiments"]}
    assert set(exps) == {"grid", "fe"}
    assert exps["grid"]["rows"] == N and exps["grid"]["models"] == "NSWC,SSNC" and exps["grid"]["physics_versions"] == "p1"
    assert exps["grid"]["first_started_utc"] == "2026-01-01T00:00:00"
    assert exps["grid"]["last_finished_utc"] == grid_rows(1, start=N - 1)["finished_at_utc"][0]
    assert exps["fe"]["rows"] == 2 and exps["fe"]["first_started_utc"] is None


def test_points_count_every_row_and_the_filters_change_the_count(browser):
    p = browser.points(q(experiment="grid"))
    assert (p["x"], p["y"], p["color"]) == ("speed_kmh", "f_std_lp_N", "model")
    assert p["shown"] == p["matched"] == N and not p["sampled"] and len(p["x_values"]) == N
    assert sorted(p["y_values"]) == list(range(N)) and set(p["colors"]) == {"SSNC", "NSWC"}
    assert browser.points(q(experiment="grid", f=["model:NSWC"]))["shown"] == N // 2
    both = browser.points(q(experiment="grid", f=["model:NSWC", "speed_kmh:200..249"]))
    assert both["shown"] == N // 2 // 5 and "the filters keep 40 of 400 rows" in both["note"]
    assert browser.points(q(experiment="grid", f=["speed_kmh:..104"]))["shown"] == N // 50
    assert browser.points(q(experiment="grid", f=["model:SSNC,NSWC"]))["shown"] == N


def test_a_large_selection_is_sampled_to_the_cap_keeping_the_extremes(store):
    small = Browser(store, max_points=50)
    p = small.points(q(experiment="grid", x="f_max_N", color="pantograph.c1_N_s_per_m"))
    assert p["shown"] == len(p["y_values"]) == 50 and p["matched"] == N and p["sampled"]
    assert p["note"].startswith("showing 50 of 400 points, sampled")
    assert {0.0, float(N - 1)} <= set(p["y_values"])  # the lowest and the highest y are always kept
    assert p["color_kind"] == "category" and set(p["colors"]) <= {"60", "120"}


def test_bad_names_are_refused_in_one_line_naming_the_key(browser):
    for query, start in ((q(experiment="grid", x="speedkmh"), "x='speedkmh': no such numeric column"),
                         (q(experiment="grid", y="model"), "y='model': no such numeric column"),
                         (q(experiment="grid", color="modle"), "color='modle': no such column"),
                         (q(experiment="grid", f=["modle:SSNC"]), "f='modle': no such column"),
                         (q(experiment="grid", f=["speed_kmh:fast"]), "f='speed_kmh:fast': speed_kmh is numeric"),
                         (q(experiment="grid", f=["model"]), "f='model': a filter is column:value"),
                         (q(experiment="gird"), "experiment='gird': no such experiment")):
        with pytest.raises(ParameterError) as e:
            browser.points(query)
        assert str(e.value).startswith(start) and "\n" not in str(e.value), str(e.value)
    with pytest.raises(ParameterError, match=r"^x='speedkmh': .*did you mean speed_kmh\?"):
        browser.points(q(experiment="grid", x="speedkmh"))
    with pytest.raises(ParameterError, match=r"^sort='nope': no such column of the table"):
        browser.rows(q(experiment="grid", sort="nope"))


def test_the_rows_are_sorted_searched_and_paged_here(browser):
    r = browser.rows(q(experiment="grid", sort="f_std_lp_N", desc=1, limit=10, offset=5))
    col = r["columns"].index("f_std_lp_N")
    assert r["matched"] == N and [row[col] for row in r["rows"]] == [float(v) for v in range(N - 6, N - 16, -1)]
    found = browser.rows(q(experiment="grid", q="c00012"))  # c000120 .. c000129 and c00012 itself
    assert found["matched"] == 10 and all(row[0].startswith("c00012") for row in found["rows"])
    with pytest.raises(ParameterError, match="^limit=501: must lie in 1..500"):
        browser.rows(q(experiment="grid", limit=501))


def test_a_rows_verdict_with_its_reasons_or_not_assessed(browser):
    failing = browser.case(q(experiment="fe", case="fe300"))
    v = failing["verdict"]
    assert v["verdict"] == "FAILS" and "passes_sigma" in v["failures"] and "σ" in v["failures"]
    sigma = next(c for c in v["criteria"] if c["criterion"] == "sigma")
    assert sigma["verdict"] == "FAILS" and sigma["value"] == "σ/Fm 0.400"
    uplift = next(c for c in v["criteria"] if c["criterion"] == "uplift")
    assert uplift["verdict"].startswith("not assessed (")  # no S0 in a sweep's row
    passing = browser.case(q(experiment="fe", case="fe250"))["verdict"]
    assert next(c for c in passing["criteria"] if c["criterion"] == "sigma")["verdict"] == "passes"
    one_dof = browser.case(q(experiment="grid", case="c000007"))
    assert one_dof["verdict"]["verdict"] == "not assessed" and "1dof" in one_dof["verdict"]["source"]
    assert one_dof["row"]["f_std_lp_N"] == 7.0 and not one_dof["timeseries"]


def test_a_cases_time_series_figures_and_the_studies_of_the_store(store, browser):
    case = browser.case(q(experiment="fe", case="fe300", p=0))
    assert case["timeseries"] and case["figures"] == []
    ts = browser.timeseries(q(case="fe300"))
    assert ts["samples"] == 50_000 and ts["step"] == 3 and len(ts["columns"]["f_N_0"]) == 16_667
    with pytest.raises(ParameterError, match="^case='fe250': no time series stored"):
        browser.timeseries(q(case="fe250"))
    outside = store.parent / "secret.parquet"  # a path or a pattern never reaches the disk
    pd.DataFrame({"x": [1.0]}).to_parquet(outside)
    for bad in ("../../secret", "*", "fe3[0]0"):
        with pytest.raises(ParameterError, match=r"^case=.*: is not a case id"):
            browser.timeseries(q(case=bad))
        with pytest.raises(ParameterError, match=r"^case=.*: is not a case id"):
            browser.figures(bad)
    figure = store.parent / "outputs" / "sweep" / "t" / "figures" / "fe_FEPC_300kmh_fe300.png"
    figure.parent.mkdir(parents=True)
    figure.write_bytes(b"\x89PNG")
    assert browser.case(q(experiment="fe", case="fe300"))["figures"] == [str(figure)]
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    optuna.create_study(storage=f"sqlite:///{store / 'optuna.db'}", study_name="design")
    (store / "notes.log").write_text("not a journal\n")
    studies = browser.experiments()["studies"]
    assert [(s["studies"], s["command"]) for s in studies] == [
        (["design"], f"optuna-dashboard sqlite:///{(store / 'optuna.db').resolve()}")]


@contextmanager
def serving(browser):
    server = BrowseServer(browser, 0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server.url
    finally:
        server.shutdown()
        server.server_close()


def get(url):
    try:
        with urllib.request.urlopen(url, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def test_the_server_answers_json_and_refuses_a_bad_query_with_status_400(browser):
    with serving(browser) as url:
        status, body = get(url + "api/points?experiment=grid&f=model:SSNC")
        assert status == 200 and json.loads(body)["shown"] == N // 2
        status, body = get(url + "api/points?experiment=grid&y=nope")
        assert status == 400 and json.loads(body)["error"].startswith("y='nope': no such numeric column")
        status, body = get(url)
        assert status == 200 and b'src="plotly.min.js"' in body and b"https://" not in body  # nothing from the network
        status, body = get(url + "plotly.min.js")
        assert status == 200 and len(body) > 1_000_000
        request = urllib.request.Request(url + "api/experiments", headers={"Host": "rebound.example:80"})
        status, body = get(request)  # a page of another name that resolves here (DNS rebinding)
        assert status == 403 and b"127.0.0.1 and localhost only" in body


def test_help_and_refusals_of_the_command(tmp_path):
    r = run_cli(["browse", "--help"], cwd=tmp_path)
    assert r.stdout.startswith("usage: catstudy browse") and "--port" in r.stdout and "examples:" in r.stdout
    (tmp_path / "file").write_text("")
    for args, start in ((["nowhere"], "catstudy browse: invalid configuration: STORE='nowhere': no such folder"),
                        (["file"], "catstudy browse: invalid configuration: STORE='file': is not a folder"),
                        ([".", "--port", "http"], "catstudy browse: invalid configuration: --port='http': must be"),
                        ([".", "--assessment", "ac25"], "catstudy browse: invalid configuration: --assessment='ac25'"),
                        ([".", "--bogus"], "catstudy browse: unrecognized arguments: --bogus")):
        r = run_cli(["browse", *args], cwd=tmp_path, check=False, timeout=60)  # a refusal missed would serve on
        assert r.returncode == 2 and r.stderr.startswith(start) and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert r.stdout == ""
    assert "browse" in run_cli(["--help"], cwd=tmp_path).stdout


def test_ctrl_c_stops_the_server_in_one_line(store):
    p = subprocess.Popen([sys.executable, "-m", "catstudy.cli", "browse", str(store), "--port", "0"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        assert line.startswith(f"catstudy browse: the store {store} at http://127.0.0.1:"), line
        url = line.split(" at ")[1].split()[0]
        status, body = get(url + "api/experiments")
        assert status == 200 and {e["experiment"] for e in json.loads(body)["experiments"]} == {"grid", "fe"}
        os.kill(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and err.strip().splitlines() == [
        "interrupted: catstudy browse stopped (it only reads the store: nothing to save)"], err


def points(browser, other_than=None):
    """The number of points the page drew (it writes it on the plot once Plotly has drawn)."""
    script = 'document.getElementById("plot").dataset.points'
    if other_than is not None:
        return browser.wait(f'{script} !== "{other_than}" && {script}')
    return browser.wait(script)


@pytest.mark.slow
def test_the_page_in_a_real_browser(tmp_path):
    """Real sweeps into a store (SSNC with its time series; SSWC as a second experiment) and
    two FE-shaped rows for a verdict. The page, opened on a view with a filter in its address,
    lists the experiments and plots the filtered points with a failing row's verdict and
    reasons; the filter removed by a click, it plots every point of the experiment and keeps
    the view in its address; a click on a 1-dof row shows "not assessed" and its time series.
    A screenshot is saved."""
    smooth = ["stiffness=smooth", "stiffness.k_max=4600", "stiffness.k_min=2000", "simulation.spans=4",
              "simulation.transient_spans=2", "parallel.progress=false", "store.path=st"]
    run_cli(["sweep", "model=SSNC", "speeds_kmh=[100,150,200]", "store.timeseries=true", *smooth,
             "hydra.run.dir=run1"], cwd=tmp_path)
    run_cli(["sweep", "model=SSWC", "speeds_kmh=[150,250]", "experiment_name=second", *smooth, "hydra.run.dir=run2"],
            cwd=tmp_path)
    Store(tmp_path / "st").write_frame(fe_rows("default"))
    with serving(Browser(tmp_path / "st")) as url:
        browser = Chromium(tmp_path / "profile")
        try:
            browser.open(f"{url}?experiment=default&f=model:FEPC&case=fe300&p=0")
            listed = browser.js('[...document.querySelectorAll("#experiments tbody tr")].map(r => r.dataset.experiment)')
            assert listed == ["default", "second"]
            assert points(browser) == "2" and "the filters keep 2 of 5 rows" in browser.js('document.body.innerText')
            assert browser.js('document.getElementById("verdict").dataset.verdict') == "FAILS"
            assert "σ/Fm 0.400" in browser.js('document.getElementById("criteria").innerText')
            browser.screenshot(tmp_path / "browse.png")
            browser.js('document.querySelector("#filters .chip button").click()')  # remove the filter
            assert points(browser, other_than="2") == "5"
            assert browser.js("location.search") == "?experiment=default&case=fe300&p=0"
            browser.js('[...document.querySelectorAll("#rows tbody tr")].find(r => r.innerText.includes("SSNC")).click()')
            assert browser.wait('document.getElementById("verdict").dataset.verdict === "not assessed"')
            assert int(browser.wait('document.getElementById("timeseries").dataset.samples')) > 100
            assert "&case=" in browser.js("location.search")
        finally:
            browser.close()
    assert (tmp_path / "browse.png").stat().st_size > 10_000


def test_the_readme_browse_lines_parse_as_printed():
    """The README shows `catstudy browse` in text blocks (it serves until Ctrl-C, so the tour's
    test does not run it): each line parses with the command's options as printed."""
    import re
    import shlex

    from catstudy.browse.cli import parser
    from conftest import REPO

    lines = [line.split("  #")[0] for block in re.findall(r"```text\n(.*?)```", (REPO / "README.md").read_text(), re.S)
             for line in block.splitlines() if line.startswith("catstudy browse")]
    assert lines
    for line in lines:
        args = parser().parse_args(shlex.split(line)[2:])
        assert args.store == "results/"
