"""The paper report from a small stored sweep."""
import pandas as pd
import pytest

from catstudy.errors import ParameterError
from catstudy.framework import analysis
from catstudy.framework.report import build_report
from conftest import compose

SMALL = ["experiment=paper", "speeds_kmh=[130,210,270,320,410]", "simulation.spans=4", "simulation.transient_spans=2",
         "report.include_calibrated=false", "stiffness.points=101", "parallel.n_jobs=1"]


@pytest.mark.slow
def test_report_from_small_store(tmp_path):
    cfg = compose(SMALL + [f"store.path={tmp_path / 'store'}", f"report.out_dir={tmp_path / 'rep'}"])
    with pytest.raises(ParameterError, match="lacks .* experiment 'paper_sweep'"):
        build_report({**cfg, "report": {**cfg["report"], "recompute": False}}, tmp_path)
    assert not (tmp_path / "rep" / "README.md").exists()
    build_report(cfg, tmp_path)
    rep = tmp_path / "rep"
    figs = ["fig4_stiffness", "fig5_SSWC_vs_SSNC", "fig6_SSWC_vs_SSNC_timeseries", "fig7_NSNC_vs_SSNC",
            "fig8_NSNC_vs_SSNC_timeseries", "fig9_NSWC_vs_SSNC", "fig10_NSWC_vs_SSNC_timeseries"]
    for f in figs:
        assert (rep / "reconstruction" / f"{f}.png").stat().st_size > 5000, f
    text = (rep / "README.md").read_text()
    for _, claim, _, _ in analysis.PAPER_CLAIMS:
        assert text.count(f"| {claim} [") == 1, claim
    claims = pd.read_csv(rep / "reconstruction" / "claims.csv")
    assert len(claims) == len(analysis.PAPER_CLAIMS)
    parts = sorted((tmp_path / "store").rglob("*.parquet"))
    # rebuilt from the store alone: no simulation, no new result file
    build_report({**cfg, "report": {**cfg["report"], "recompute": False}}, tmp_path)
    assert sorted((tmp_path / "store").rglob("*.parquet")) == parts
    assert "## Catenary set: reconstruction" in (rep / "README.md").read_text()


def test_source_report_for_any_stored_experiment(tmp_path):
    from catstudy.framework.sweep import run_sweep

    run_sweep(compose(["experiment=smoke", "simulation.spans=4", "simulation.transient_spans=2", "parallel.progress=false",
                       f"store.path={tmp_path / 'store'}"]))
    cfg = compose([f"store.path={tmp_path / 'store'}", f"report.out_dir={tmp_path / 'rep'}", "+report.source=smoke"])
    build_report(cfg, tmp_path)
    assert (tmp_path / "rep" / "smoke_force_vs_speed.png").stat().st_size > 5000
    with pytest.raises(ParameterError, match="report.source"):
        build_report({**cfg, "report": {**cfg["report"], "source": "nothing"}}, tmp_path)


def test_peak_and_onset_readers():
    speeds = [100, 110, 120, 130, 140]
    assert analysis.peak_in_window(speeds, [1, 3, 2, 5, 4], 100, 125) == 110
    assert pd.isna(analysis.peak_in_window(speeds, [1, 2, 3, 4, 5], 100, 140))  # monotone: no peak
    df = pd.DataFrame({"model": "NSWC", "speed_kmh": speeds, "loss_fraction": [0, 0, 0.1, 0, 0.2],
                       "f_p2p_N": 1.0, "f_max_N": 1.0})
    assert analysis.loss_onset(df) == 120
