"""One name per quantity (catstudy.framework.names): the verdicts add no copy of a statistic,
a key that ends in its unit keeps one unit, and a store written under the former names
reads under the current ones, without duplicate columns."""
import math

import pandas as pd
import pytest
from conftest import compose

from catstudy.assessment import NUMBERS, assess, criteria_from_dict
from catstudy.errors import ParameterError
from catstudy.framework import grid
from catstudy.framework.names import RENAMED, current_names
from catstudy.framework.store import Store, load
from catstudy.framework.verdicts import assessment_columns
from catstudy.studies import sensitivity as sa

STATS = {"speed_kmh": 300.0, "f_mean_lp_N": 130.0, "f_std_lp_N": 30.0, "f_max_lp_N": 215.0,
         "f_stat_max_lp_N": 220.0, "f_stat_min_lp_N": 40.0, "loss_fraction": 0.0, "speed_ratio_V_c": 0.6}


def _old_row(i):
    """A row as a store written before the renames held it: the verdicts' copies, dt_s, and
    the doubled unit of the low-pass key."""
    return {"experiment": "old", "model": "FEPC", "case_id": f"c{i}", "pantograph_index": 0,
            "f_mean_lp_N": 130.0 + i, "fm_N": 130.0 + i, "f_std_lp_N": 30.0, "sigma_N": 30.0,
            "speed_ratio_V_c": 0.6, "speed_ratio": 0.6, "dt_s": 1e-4, "solver.dt_s": 1e-4,
            "simulation.lowpass_hz_Hz": 20.0}


def test_the_verdicts_add_no_copy_of_a_statistic():
    cfg = compose(["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass"])["assessment"]
    r = assess(STATS, criteria_from_dict(cfg))
    assert not set(r) & set(RENAMED) and not set(NUMBERS) & set(RENAMED)
    assert r["f_std_lp_N"] == 30.0 and r["speed_ratio_V_c"] == 0.6 and r["f_stat_max_lp_N"] == 220.0
    table = assessment_columns(pd.DataFrame([STATS]), cfg)
    assert not set(table.columns) & set(RENAMED) and table.columns.is_unique
    assert table["passes_sigma"].iat[0] is True  # the verdict read f_std_lp_N (30 N <= 0.3 x 130 N)


def test_a_key_that_ends_in_its_unit_keeps_one_unit():
    assert grid.column_name("simulation.lowpass_hz", False) == "simulation.lowpass_hz"
    assert grid.column_name("pantograph.m1", False) == "pantograph.m1_kg"
    case = grid.expand(compose(["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass",
                                "speeds_kmh=[250]"]))[0]
    cols = grid.param_columns(case)
    assert "simulation.lowpass_hz" in cols and not set(cols) & set(RENAMED)
    for c in cols:  # no unit twice, in any case: lowpass_hz_Hz, x_m_m, ...
        parts = c.lower().split("_")
        assert not (len(parts) > 2 and parts[-1] == parts[-2]), c


def test_an_old_store_loads_under_the_current_names(tmp_path):
    store = Store(tmp_path)
    store.write_cases([_old_row(0)])  # an old part file ...
    new = {k: v for k, v in _old_row(1).items() if k not in RENAMED}
    store.write_cases([{**new, "simulation.lowpass_hz": 20.0}])  # ... beside one written after the renames
    df = load(tmp_path)
    assert not set(df.columns) & set(RENAMED) and df.columns.is_unique
    assert df.set_index("case_id")["f_mean_lp_N"].to_dict() == {"c0": 130.0, "c1": 131.0}
    assert df["simulation.lowpass_hz"].tolist() == [20.0, 20.0] and df["solver.dt_s"].tolist() == [1e-4, 1e-4]
    # a former name asked for reads the current column, from old and new files alike
    got = load(tmp_path, columns=["sigma_N", "simulation.lowpass_hz_Hz"])
    assert list(got.columns) == ["f_std_lp_N", "simulation.lowpass_hz"] and got["f_std_lp_N"].tolist() == [30.0, 30.0]
    assert got["simulation.lowpass_hz"].tolist() == [20.0, 20.0]  # the old file's, read under its former name
    assert sorted(load(tmp_path, dt_s=1e-4)["case_id"]) == ["c0", "c1"]


def test_a_former_name_fills_what_the_current_one_lacks():
    df = current_names(pd.DataFrame({"f_std_lp_N": [1.0, math.nan], "sigma_N": [1.0, 2.0], "speed_ratio": [0.5, 0.6]}))
    assert list(df.columns) == ["f_std_lp_N", "speed_ratio_V_c"] and df["f_std_lp_N"].tolist() == [1.0, 2.0]


def test_a_sensitivity_output_under_a_former_name_is_refused_naming_the_current_one():
    cfg = compose(["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass", "speeds_kmh=[300]"])
    cfg["sensitivity"] = {"n": 4, "outputs": ["sigma_N"], "parameters": {"pantograph": {"F0": {"low": 150.0, "high": 190.0}}}}
    with pytest.raises(ParameterError, match="is now called f_std_lp_N") as e:
        sa.problem_of(cfg)
    assert e.value.key == "sensitivity.outputs"
