"""What a sweep draws and prints (issue 30, item 4): the figures of a few FE cases by default
(store.figures), a summary above TABLE_ROWS rows (sweep.print=all: every row), the filtered
statistics a verdict judges, a loss fraction that does not round to zero."""
import numpy as np
import pandas as pd
import pytest

from catstudy.commands import EDGE_ROWS, TABLE_ROWS, print_table
from catstudy.errors import ParameterError
from catstudy.framework.sweep import check_output, drawn, figure_count, prepare
from conftest import compose

FE = ["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass", "catenary.n_spans=4",
      "simulation.window_spans=[1,3]", "speeds_kmh=[100,150,200,250,300]"]


def test_a_sweep_draws_a_few_cases_spread_over_it_unless_told():
    cases = prepare(compose(FE))
    speeds = lambda cs: [c["speed_kmh"] for c in cs]  # noqa: E731
    assert speeds(drawn(cases, figure_count(compose(FE)["store"]["figures"]))) == [100, 300]  # the default: 2
    assert speeds(drawn(cases, 3)) == [100, 200, 300]
    assert speeds(drawn(cases, figure_count("all"))) == speeds(drawn(cases, figure_count(True))) == speeds(cases)
    assert drawn(cases, figure_count("none")) == drawn(cases, figure_count(False)) == drawn(cases, 0) == []
    assert drawn(prepare(compose(["model=NSWC", "speeds_kmh=[100,200]"])), None) == []  # 1-dof: no case figures


@pytest.mark.parametrize("key, value", [("store.figures", "3x"), ("store.figures", -1), ("sweep.print", "al")])
def test_what_a_sweep_draws_and_prints_is_checked_before_work(key, value):
    with pytest.raises(ParameterError, match=rf"{key}="):
        check_output(compose(FE + [f"{key}={value}"]))


def _rows(n, filtered=True):
    df = pd.DataFrame({"model": ["NSWC"] * (n // 2) + ["SSNC"] * (n - n // 2), "speed_kmh": np.arange(n) + 100.0,
                       "f_max_N": 80.0, "f_p2p_N": 40.0, "f_mean_N": 54.0, "f_std_N": 9.0, "loss_fraction": 0.0015,
                       "passes": [True, False] * (n // 2) + [True] * (n % 2)})
    return df.assign(f_mean_lp_N=53.0, f_std_lp_N=7.5) if filtered else df


def test_a_long_sweep_prints_its_first_and_last_rows_and_the_counts(capsys):
    print_table(_rows(100), {})
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert f"... {100 - 2 * EDGE_ROWS} rows not shown (sweep.print=all shows every row) ..." in out
    assert " 100.00 " in lines[1] and " 199.00 " in out and " 150.00 " not in out
    assert "100 rows: NSWC 50, SSNC 50" in out and "verdicts: 50 pass, 50 fail" in out
    assert len(lines) == 1 + 2 * EDGE_ROWS + 1 + 2
    print_table(_rows(100), {"sweep": {"print": "all"}})
    assert len(capsys.readouterr().out.splitlines()) == 1 + 100
    print_table(_rows(TABLE_ROWS), {})
    assert len(capsys.readouterr().out.splitlines()) == 1 + TABLE_ROWS


def test_the_table_shows_what_the_verdicts_judge(capsys):
    print_table(_rows(3), {})
    header, first = capsys.readouterr().out.splitlines()[:2]
    assert "f_std_lp_N" in header and "f_mean_lp_N" in header and "f_std_N " not in header + " "
    assert "0.0015" in first and "7.50" in first  # a loss of 0.15 % is not 0.00
    print_table(_rows(3, filtered=False), {})
    assert "f_std_N" in capsys.readouterr().out.splitlines()[0]
