"""The FE model as a first-class model of the framework: compose, validate before work,
sweep into the store, resume, figures, assessment columns, several pantographs."""
import json

import pandas as pd
import pytest

from catstudy.errors import ParameterError
from catstudy.framework.names import RENAMED
from catstudy.framework.store import load
from catstudy.framework.sweep import prepare, run_sweep
from conftest import compose, run_cli

SHORT = ["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass", "catenary.n_spans=4",
         "simulation.window_spans=[1,3]", "parallel.progress=false"]


def test_fe_preset_composes_and_labels_by_contact():
    cases = prepare(compose(SHORT + ["speeds_kmh=[250]"]))
    assert [c["model"] for c in cases] == ["FEPC"]
    assert cases[0]["solver"]["name"] == "newmark" and cases[0]["fe"]["element_length"] == 0.25
    cases = prepare(compose(SHORT + ["speeds_kmh=[250]", "contact=lagrange"]))
    assert [c["model"] for c in cases] == ["FEWC"]


def test_fe_options_change_the_fe_case_only():
    fe = prepare(compose(SHORT + ["speeds_kmh=[250]"]))[0]["case_id"]
    fe2 = prepare(compose(SHORT + ["speeds_kmh=[250]", "fe.element_length=0.5"]))[0]["case_id"]
    one = prepare(compose(["model=NSWC", "speeds_kmh=[250]"]))[0]["case_id"]
    one2 = prepare(compose(["model=NSWC", "speeds_kmh=[250]", "fe.element_length=0.5"]))[0]["case_id"]
    assert fe != fe2 and one == one2


@pytest.mark.parametrize("override,key", [
    ("fe.element_length=10", "fe.element_length"),           # longer than a dropper spacing
    ("catenary.dropper.axial_stiffness=-1", "catenary.dropper.axial_stiffness"),
    ("catenary.droppers=[4.5,60]", "catenary.droppers"),      # outside the 55 m span
    ("simulation.window_spans=[2,6]", "simulation.window_spans"),  # beyond the 4-span section
    ("contact=permanent", "contact.name"),
    ("solver=rk4", "solver.name"),
    ("solver.dt=0.01", "solver.dt"),                          # 5 steps per 20 Hz period: too coarse
    ("solver.dt=5e-3", "solver.dt"),                          # 1.7 steps per period of the 120 Hz cut-off
    ("solver.dt=2e-3 fe.method=direct", "solver.dt"),          # Courant number 1.02
    ("contact.stiffness=0", "contact.stiffness"),             # not the 50 kN/m default: refused
    ("contact.stiffness=-5e4", "contact.stiffness"),
    ("simulation.window_spans=[0,1]", "simulation.window_spans"),  # no interior support to read the uplift at
    ("simulation.lowpass_hz=0", "simulation.lowpass_hz"),
])
def test_bad_fe_input_fails_before_work(tmp_path, override, key):
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        run_sweep(compose(SHORT + ["speeds_kmh=[250]", f"store.path={tmp_path / 's'}", *override.split()]))
    assert not (tmp_path / "s").exists()  # nor its fe_cache: no modal basis was computed


@pytest.mark.parametrize("over", [[], ["fe.method=direct"], ["contact=lagrange"],
                                  ["catenary.n_spans=18", "simulation.window_spans=[8,10]",
                                   "simulation.pantograph_positions_m=[200,0]"]])
def test_the_readme_fe_cases_pass_validation(over):
    """The README's FE commands (dt 0.5 ms, 0.25 m elements, 120 Hz cut-off) over the paper
    sweep's 50-450 km/h pass every check of a case, the time-step checks included."""
    cases = prepare(compose(["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass",
                             "sweep=paper_speeds", *over]))
    assert len(cases) == 81 and max(c["speed_kmh"] for c in cases) == 450


def test_bad_fe_input_on_the_cli_is_one_line(tmp_path):
    r = run_cli(["sweep", *SHORT, "speeds_kmh=[250]", "fe.element_length=10", f"store.path={tmp_path / 's'}",
                 f"hydra.run.dir={tmp_path / 'run'}"], cwd=tmp_path, check=False)
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "fe.element_length" in lines[0], r.stderr
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_fe_sweep_stores_resumes_and_draws(tmp_path):
    args = ["sweep", *SHORT, "speeds_kmh=[200,280]", f"store.path={tmp_path / 'st'}",
            f"hydra.run.dir={tmp_path / 'run'}"]
    run_cli(args, cwd=tmp_path)
    df = load(tmp_path / "st")
    assert len(df) == 2 and set(df["model"]) == {"FEPC"} and set(df["stiffness_model"]) == {"fe"}
    for col in ("f_mean_lp_N", "f_std_lp_N", "f_max_lp_N", "f_min_lp_N", "f_max_N", "f_min_N", "loss_fraction",
                "uplift_max_mm", "dropper_slack_events", "wave_speed_kmh", "speed_ratio_V_c", "pantograph_index",
                "physics_version", "git_commit", "fe.element_length_m"):
        assert col in df.columns, col
    sweep = pd.read_parquet(tmp_path / "run" / "sweep.parquet")
    assert {"passes", "passes_sigma", "passes_mean_force"} <= set(sweep.columns)
    assert not set(sweep.columns) & set(RENAMED)  # one name per quantity: no statistic copied under a second name
    import pyarrow.parquet as pq

    for part in (tmp_path / "st").rglob("part-*.parquet"):  # as written, before any reader maps a former name
        assert not set(pq.read_schema(part).names) & set(RENAMED), part
    assert len(list((tmp_path / "run" / "figures").glob("fe_FEPC_*kmh_*.png"))) == 2
    parts = sorted((tmp_path / "st").rglob("part-*.parquet"))
    run_cli(args[:-1] + [f"hydra.run.dir={tmp_path / 'run2'}"], cwd=tmp_path)
    assert sorted((tmp_path / "st").rglob("part-*.parquet")) == parts  # resume: nothing recomputed
    # `catstudy assess` of FE rows (its S0 run): the README's FE block and test_assess_judges_... below


@pytest.mark.slow
def test_fe_simulate_writes_series_stats_and_figure(tmp_path):
    run_cli(["simulate", *SHORT, "speed_kmh=250", f"hydra.run.dir={tmp_path / 's'}"],
            cwd=tmp_path)
    rows = json.loads((tmp_path / "s" / "stats.json").read_text())
    assert rows[0]["model"] == "FEPC" and rows[0]["pantograph_index"] == 0 and "passes" in rows[0]
    ts = pd.read_parquet(tmp_path / "s" / "timeseries.parquet")
    assert {"t_s", "x_m_0", "f_N_0", "w_contact_m_0"} <= set(ts.columns)
    assert list((tmp_path / "s").glob("fe_FEPC_250kmh_*.png"))


@pytest.mark.slow
def test_two_pantographs_give_one_row_each(tmp_path):
    cfg = compose(SHORT + ["catenary.n_spans=6", "simulation.window_spans=[3,4]",
                           "simulation.pantograph_positions_m=[100,0]", "speeds_kmh=[250]", f"store.path={tmp_path}",
                           "store.timeseries=true"])
    df = run_sweep(cfg)
    assert sorted(df["pantograph_index"]) == [0, 1] and df["case_id"].nunique() == 1
    assert len(load(tmp_path)) == 2  # the store keeps both rows of the case
    from catstudy.framework.store import load_timeseries

    ts = load_timeseries(tmp_path, df["case_id"].iloc[0])  # one series per case, both pantographs in it
    assert len(ts) > 1000 and {"f_N_0", "f_N_1", "x_m_1"} <= set(ts.columns)


@pytest.mark.parametrize("over,key", [("simulation.pantograph_positions_m=[200,0]", "simulation.pantograph_positions_m"),
                                      ("+pantographs=[{},{}]", "pantographs")])
def test_several_pantographs_on_a_1dof_model_are_refused(tmp_path, over, key):
    """The 1-dof stiffness models have no waves: their pantographs would not interact."""
    with pytest.raises(ParameterError, match=f"{key}=.*several pantographs need model=FE"):
        run_sweep(compose(["model=NSWC", over, "speeds_kmh=[200]", f"store.path={tmp_path}"]))
    assert not list(tmp_path.rglob("*.parquet"))


def test_assess_judges_the_rows_of_its_configuration_with_reasons_and_a_true_s0_run(tmp_path, capsys):
    """Rows of another catenary in the same experiment are not judged; each failing criterion
    comes with its value and limit; S0 is the two-pantograph run at the upper Fm, not the
    uplift of the row's own run."""
    from catstudy.commands import assess

    over = SHORT + [f"store.path={tmp_path / 'st'}", "speeds_kmh=[200]"]
    run_sweep(compose(over))
    run_sweep(compose(over + ["catenary.contact_wire.tension=22000"]))  # another line, same experiment
    cfg = compose(over + ["assessment.steady_arm_uplift.space_mm=200", "assessment.s0_run.spacing_m=30",
                          "catenary.design_speed_kmh=200"])
    table = assess(cfg, tmp_path / "a")
    assert pd.read_parquet(tmp_path / "a" / "assessment.parquet")["case_id"].tolist() == table["case_id"].tolist()
    assert len(table) == 1 and table["case_id"].isin({c["case_id"] for c in prepare(cfg)}).all()
    row = table.iloc[0]
    s0 = load(tmp_path / "st", experiment="default_S0")
    assert len(s0) == 2 and row["s0_mm"] == pytest.approx(s0["uplift_max_mm"].max())  # two pantographs
    assert s0["f_mean_lp_N"].mean() == pytest.approx(row["fm_target_max_N"], abs=1.0)  # at the upper Fm
    assert row["s0_mm"] != pytest.approx(row["uplift_max_mm"])  # not the row's own uplift
    assert row["passes_uplift"] == (row["s0_mm"] <= 100.0)
    assert row["passes_mean_force"] is False  # Fm 169 N above the upper curve at 200 km/h
    out = capsys.readouterr().out
    assert "passes_mean_force: Fm" in row["assessment_failures"] and "outside" in row["assessment_failures"]
    assert "passes_mean_force: Fm" in row["assessment_failures"] and "(Fm band not verified)" in row["assessment_failures"]
    lines = out.splitlines()
    for criterion in ("mean_force", "sigma", "stat_min", "loss", "uplift", "fmax", "wave_speed"):  # each with its numbers
        assert sum(line.startswith(f"  {criterion} ") for line in lines) == 1, out
    assert any(line.startswith("  mean_force ") and "FAILS (Fm band not verified)" in line for line in lines), out
    verdict = next(line for line in lines if line.startswith("verdict: "))
    assert "1 fail" in verdict and "Fm band not verified" in verdict


def test_the_sweep_line_counts_cases_not_rows(tmp_path, monkeypatch, capsys):
    """A case with two pantographs is one case of two rows: the closing line says both."""
    import pandas as pd

    from catstudy import commands

    rows = pd.DataFrame({"case_id": ["a", "a", "b"], "model": "FEPC", "speed_kmh": 300.0, "pantograph_index": [0, 1, 0],
                         "simulation.pantograph_positions_m": ["[110, 0]", "[110, 0]", "[0]"], "f_max_N": 1.0})
    monkeypatch.setattr(commands, "run_sweep", lambda cfg, out: rows)
    commands.sweep({"store": {"path": "st"}}, tmp_path)
    assert "(2 cases, 3 rows); store: st" in capsys.readouterr().out
