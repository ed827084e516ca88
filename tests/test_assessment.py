"""Assessment of run statistics against the TSI Energy / EN 50367 criteria.

Every criterion gets a constructed case that fails it alone; the band is checked against the
formula Fm(v) = a v^2 + b evaluated by hand; the NQ limits against TSI Table 4.2.12 as read;
every verdict says its value and limit; bad config values name their key."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from catstudy.assessment import (CRITERIA, MARGINS, Criteria, assess, assess_table, criteria_from_dict, criterion_rows,
                                 describe, design_speed_kmh, failures, why_not_assessed)
from catstudy.errors import ParameterError

CONF = Path(__file__).resolve().parents[1] / "conf" / "assessment"


def load(name, **change):
    d = yaml.safe_load((CONF / f"{name}.yaml").read_text())
    return criteria_from_dict(d) if not change else dataclasses.replace(criteria_from_dict(d), **change)


@pytest.fixture
def ac():
    # a line with 200 mm of free space for steady-arm uplift: S0 <= 100 mm
    return load("ac_25kv", uplift_space_mm=200.0)


# At 300 km/h the AC band is [0.00047*300^2 + 60, 0.00097*300^2 + 70] = [102.3, 157.3] N.
GOOD = dict(speed_kmh=300.0, f_mean_lp_N=130.0, f_std_lp_N=30.0, loss_fraction=0.0,
            s0_mm=60.0, speed_ratio_V_c=0.65, f_max_N=220.0, f_min_N=40.0, f_max_lp_N=215.0)


def verdicts(result):
    return {k: result[f"passes_{k}"] for k in CRITERIA}


def test_a_run_that_meets_every_criterion_passes(ac):
    r = assess(GOOD, ac)
    assert verdicts(r) == {k: True for k in CRITERIA}
    assert r["passes"] is True
    assert r["fm_target_min_N"] == pytest.approx(102.3)
    assert r["fm_target_max_N"] == pytest.approx(157.3)
    assert r["sigma_ratio"] == pytest.approx(30.0 / 130.0)
    assert r["f_stat_min_lp_N"] == pytest.approx(40.0)
    assert r["loss_percent"] == 0.0 and r["uplift_limit_mm"] == pytest.approx(100.0)


@pytest.mark.parametrize("criterion, change", [
    ("mean_force", dict(f_mean_lp_N=160.0, f_std_lp_N=30.0)),   # above 157.3 N
    ("mean_force", dict(f_mean_lp_N=100.0, f_std_lp_N=20.0)),   # below 102.3 N
    ("sigma", dict(f_std_lp_N=39.1)),                           # 39.1/130 = 0.3008 > 0.3
    ("loss", dict(loss_fraction=0.0021)),                       # 0.21 % > 0.2 % (v >= 250 km/h)
    ("fmax", dict(f_max_lp_N=351.0)),                           # > 350 N
    ("uplift", dict(s0_mm=100.5)),                      # > 200 mm / 2
    ("wave_speed", dict(speed_ratio_V_c=0.71)),                 # > 0.7
])
def test_each_criterion_fails_alone(ac, criterion, change):
    r = assess({**GOOD, **change}, ac)
    assert r[f"passes_{criterion}"] is False
    assert all(v is True for k, v in verdicts(r).items() if k != criterion), verdicts(r)
    assert r["passes"] is False


def test_statistical_minimum_fails_alone_when_sigma_limit_is_looser(ac):
    # With sigma <= 0.3 Fm, Fm - 3 sigma >= 0.1 Fm > 0: at the cited values the statistical
    # minimum can only fail together with sigma. With a looser sigma limit it fails alone.
    loose = dataclasses.replace(ac, sigma_max_ratio=0.4)
    r = assess({**GOOD, "f_std_lp_N": 45.0}, loose)   # 130 - 135 = -5 N
    assert r["passes_stat_min"] is False and r["f_stat_min_lp_N"] == pytest.approx(-5.0)
    assert all(v is True for k, v in verdicts(r).items() if k != "stat_min")
    both = assess({**GOOD, "f_std_lp_N": 45.0}, ac)
    assert both["passes_stat_min"] is False and both["passes_sigma"] is False


def test_statistical_minimum_is_strict(ac):
    loose = dataclasses.replace(ac, sigma_max_ratio=0.4)
    at_zero = assess({**GOOD, "f_mean_lp_N": 120.0, "f_std_lp_N": 40.0}, loose)  # exactly 0 N
    assert at_zero["f_stat_min_lp_N"] == 0.0 and at_zero["passes_stat_min"] is False
    above = assess({**GOOD, "f_mean_lp_N": 120.0, "f_std_lp_N": 39.9}, loose)
    assert above["passes_stat_min"] is True


@pytest.mark.parametrize("v, lo, hi", [
    (0.0, 60.0, 70.0),
    (200.0, 0.00047 * 40000 + 60, 0.00097 * 40000 + 70),    # 78.8, 108.8 N
    (250.0, 0.00047 * 62500 + 60, 0.00097 * 62500 + 70),    # 89.375, 130.625 N
    (320.0, 0.00047 * 102400 + 60, 0.00097 * 102400 + 70),  # 108.128, 169.328 N
])
def test_ac_band_at_known_speeds(ac, v, lo, hi):
    got_lo, got_hi = ac.fm_band(v)
    assert float(got_lo) == pytest.approx(lo, rel=1e-12)
    assert float(got_hi) == pytest.approx(hi, rel=1e-12)


def test_band_applies_up_to_360_kmh_and_is_flagged_beyond(ac):
    inside = assess({**GOOD, "speed_kmh": 360.0, "speed_ratio_V_c": 0.65}, ac)
    assert inside["fm_target_max_N"] == pytest.approx(0.00097 * 360**2 + 70)
    r = assess({**GOOD, "speed_kmh": 370.0}, ac)
    assert math.isnan(r["fm_target_max_N"]) and r["passes_mean_force"] is None
    assert r["passes"] is None
    assert describe(r)["passes_mean_force"] == ("passes_mean_force: not assessed (speed 370 km/h beyond the 360 km/h "
                                                "of the Fm curves (TSI 4.2.11; assessment.mean_force.speed_max_kmh))")


def test_missing_statistics_leave_their_criteria_unassessed(ac):
    r = assess({"speed_kmh": 300.0, "f_mean_lp_N": 130.0}, ac)
    assert r["passes_mean_force"] is True
    assert all(r[f"passes_{k}"] is None for k in CRITERIA if k != "mean_force")
    assert r["passes"] is None
    # a failure still decides the overall verdict when others are unknown
    r = assess({"speed_kmh": 300.0, "f_mean_lp_N": 200.0, "f_std_lp_N": float("nan")}, ac)
    assert r["passes_sigma"] is None and r["passes"] is False


def test_no_uplift_space_in_the_config_means_uplift_unassessed():
    r = assess(GOOD, load("ac_25kv"))
    assert r["passes_uplift"] is None and math.isnan(r["uplift_limit_mm"]) and r["passes"] is None


def test_wave_speed_ratio_from_wave_speed_when_ratio_missing(ac):
    stats = {k: v for k, v in GOOD.items() if k != "speed_ratio_V_c"}
    assert assess({**stats, "wave_speed_kmh": 400.0}, ac)["passes_wave_speed"] is False  # 0.75
    assert assess({**stats, "wave_speed_kmh": 450.0}, ac)["passes_wave_speed"] is True   # 0.667
    assert assess(stats, ac)["passes_wave_speed"] is None
    assert assess(GOOD, ac)["speed_ratio_max"] == 0.7


# TSI Table 4.2.12 (consolidated 2023), NQ at maximum line speed: v >= 250 km/h: 0.2 %;
# 250 > v > 160 km/h: 0.1 % AC, 0.2 % DC; v <= 160 km/h: 0.1 %
@pytest.mark.parametrize("name, v, limit", [
    ("ac_25kv", 100.0, 0.1), ("ac_25kv", 160.0, 0.1), ("ac_25kv", 160.5, 0.1), ("ac_25kv", 249.9, 0.1),
    ("ac_25kv", 250.0, 0.2), ("ac_25kv", 320.0, 0.2),
    ("dc_3kv", 160.0, 0.1), ("dc_3kv", 160.5, 0.2), ("dc_3kv", 249.9, 0.2), ("dc_3kv", 250.0, 0.2),
    ("dc_1_5kv", 120.0, 0.1), ("dc_1_5kv", 200.0, 0.2),
])
def test_nq_limit_per_speed_band_as_the_tsi_table(name, v, limit):
    assert float(load(name).loss_limit_percent(v)) == limit


def test_loss_verdict_follows_the_band():
    dc, ac = load("dc_3kv"), load("ac_25kv", uplift_space_mm=200.0)
    stats = {**GOOD, "loss_fraction": 0.0015}                  # 0.15 %
    assert assess({**stats, "speed_kmh": 160.0}, dc)["passes_loss"] is False
    assert assess({**stats, "speed_kmh": 200.0}, dc)["passes_loss"] is True
    assert assess({**stats, "speed_kmh": 200.0}, ac)["passes_loss"] is False   # AC: 0.1 % below 250 km/h
    assert assess({**stats, "speed_kmh": 250.0}, ac)["passes_loss"] is True


def test_dc_configs_without_a_band_do_not_claim_a_pass():
    for name in ("dc_3kv", "dc_1_5kv"):
        r = assess({**GOOD, "speed_kmh": 200.0}, dataclasses.replace(load(name), uplift_space_mm=200.0))
        assert r["passes_mean_force"] is None
        assert all(r[f"passes_{k}"] is True for k in CRITERIA if k != "mean_force")
        assert r["passes"] is None


# Rows with known statistics and their verdicts and margins worked out by hand from the TSI
# limits (assessment-facts.md: σ <= 0.3 Fm; NQ <= 0.2 % at v >= 250 km/h, AC 0.1 % for
# 160 < v < 250 km/h, 0.1 % at v <= 160 km/h; Fmax <= 350 N at rigid parts; the Fm curves up to
# 360 km/h) and the preset's band Fm(v) = [0.00047 v^2 + 60, 0.00097 v^2 + 70] N; S0 <= 200/2 mm.
HAND = [
    # 300 km/h: band [102.3, 157.3] N; every criterion inside its limit
    (dict(speed_kmh=300.0, f_mean_lp_N=130.0, f_std_lp_N=30.0, loss_fraction=0.0, s0_mm=60.0, f_max_lp_N=215.0,
          speed_ratio_V_c=0.65),
     dict(mean_force=True, sigma=True, stat_min=True, loss=True, uplift=True, fmax=True, wave_speed=True), True,
     dict(fm_margin_N=27.3, sigma_ratio_margin=0.3 - 30 / 130, stat_min_margin_N=40.0, loss_margin_percent=0.2,
          uplift_margin_mm=40.0, fmax_margin_N=135.0, speed_ratio_margin=0.05)),
    # 200 km/h: band [78.8, 108.8] N, NQ 0.1 % (AC, 160 < v < 250): 0.12 % fails; no S0: not assessed
    (dict(speed_kmh=200.0, f_mean_lp_N=100.0, f_std_lp_N=25.0, loss_fraction=0.0012, s0_mm=None, f_max_lp_N=180.0,
          speed_ratio_V_c=0.45),
     dict(mean_force=True, sigma=True, stat_min=True, loss=False, uplift=None, fmax=True, wave_speed=True), False,
     dict(fm_margin_N=8.8, sigma_ratio_margin=0.05, stat_min_margin_N=25.0, loss_margin_percent=-0.02,
          uplift_margin_mm=math.nan, fmax_margin_N=170.0, speed_ratio_margin=0.25)),
    # 150 km/h: band [70.575, 91.825] N: 95 N above it; σ/Fm 0.316; Fmax 360 N; S0 101 mm > 100 mm
    (dict(speed_kmh=150.0, f_mean_lp_N=95.0, f_std_lp_N=30.0, loss_fraction=0.0005, s0_mm=101.0, f_max_lp_N=360.0,
          speed_ratio_V_c=0.4),
     dict(mean_force=False, sigma=False, stat_min=True, loss=True, uplift=False, fmax=False, wave_speed=True), False,
     dict(fm_margin_N=-3.175, sigma_ratio_margin=0.3 - 30 / 95, stat_min_margin_N=5.0, loss_margin_percent=0.05,
          uplift_margin_mm=-1.0, fmax_margin_N=-10.0, speed_ratio_margin=0.3)),
    # 370 km/h: beyond the curves (mean force not assessed); loss 0.19 % <= 0.2 %; V/c 0.75 fails
    (dict(speed_kmh=370.0, f_mean_lp_N=150.0, f_std_lp_N=40.0, loss_fraction=0.0019, s0_mm=80.0, f_max_lp_N=300.0,
          speed_ratio_V_c=0.75),
     dict(mean_force=None, sigma=True, stat_min=True, loss=True, uplift=True, fmax=True, wave_speed=False), False,
     dict(fm_margin_N=math.nan, sigma_ratio_margin=0.3 - 40 / 150, stat_min_margin_N=30.0, loss_margin_percent=0.01,
          uplift_margin_mm=20.0, fmax_margin_N=50.0, speed_ratio_margin=-0.05)),
    # 250 km/h: band [89.375, 130.625] N; NQ 0.2 % from 250 km/h on; every criterion passes but S0 is unknown
    (dict(speed_kmh=250.0, f_mean_lp_N=120.0, f_std_lp_N=20.0, loss_fraction=0.0015, s0_mm=float("nan"),
          f_max_lp_N=200.0, speed_ratio_V_c=0.6),
     dict(mean_force=True, sigma=True, stat_min=True, loss=True, uplift=None, fmax=True, wave_speed=True), None,
     dict(fm_margin_N=10.625, sigma_ratio_margin=0.3 - 20 / 120, stat_min_margin_N=60.0, loss_margin_percent=0.05,
          uplift_margin_mm=math.nan, fmax_margin_N=150.0, speed_ratio_margin=0.1)),
]


def _same(got, want):
    return (math.isnan(want) and math.isnan(got)) or got == pytest.approx(want, abs=1e-9)


def test_table_verdicts_and_margins_are_the_hand_computed_ones(ac):
    cols = {k: np.array([r[k] for r, *_ in HAND], dtype=object) for k in HAND[0][0]}
    table = assess_table(cols, ac)
    for i, (_, verdict, overall, margins) in enumerate(HAND):
        assert {k: table[f"passes_{k}"][i] for k in CRITERIA} == verdict, i
        assert table["passes"][i] is overall, i
        for key, want in margins.items():
            assert _same(table[key][i], want), (i, key, table[key][i], want)
    assert set(MARGINS.values()) == set(HAND[0][3])


@pytest.mark.parametrize("stats, verdict, overall, margins", HAND)
def test_one_run_gives_the_hand_computed_verdicts(ac, stats, verdict, overall, margins):
    r = assess(stats, ac)
    assert {k: r[f"passes_{k}"] for k in CRITERIA} == verdict and r["passes"] is overall
    assert all(_same(r[k], v) for k, v in margins.items()), {k: r[k] for k in margins}
    for k in CRITERIA:  # a margin >= 0 exactly where the criterion passes (> 0 for the strict stat_min)
        m = r[MARGINS[k]]
        assert verdict[k] is (None if math.isnan(m) else bool(m > 0 if k == "stat_min" else m >= 0)), k


def test_every_verdict_says_its_value_and_limit(ac):
    r = assess({**GOOD, "f_mean_lp_N": 163.3, "f_std_lp_N": 57.7}, ac)
    lines = describe(r)
    assert lines["passes_sigma"] == "passes_sigma: σ 57.7 N > 0.3 Fm = 49.0 N"
    assert lines["passes_mean_force"] == "passes_mean_force: Fm 163.3 N outside [102.3 N, 157.3 N] at 300 km/h"
    assert lines["passes_stat_min"] == "passes_stat_min: Fm - 3σ -9.8 N <= 0.0 N"
    assert failures(r) == [lines["passes_mean_force"], lines["passes_sigma"], lines["passes_stat_min"]]
    assert lines["passes_fmax"] == "passes_fmax: Fmax 215.0 N <= 350 N (the most at rigid components)"
    assert lines["passes_loss"] == "passes_loss: contact loss 0.000 % <= NQ limit 0.20 % at 300 km/h"
    assert lines["passes_uplift"] == "passes_uplift: S0 60.0 mm <= space / factor = 100.0 mm"
    assert set(lines) == {f"passes_{k}" for k in CRITERIA} | {"fmax_within_statistical"}
    assert failures(assess(GOOD, ac)) == []
    none = describe(assess(GOOD, load("ac_25kv")))
    assert none["passes_uplift"].startswith("passes_uplift: not assessed (")


def test_fmax_is_reported_against_fm_plus_3_sigma_and_the_rigid_limit(ac):
    r = assess({**GOOD, "f_max_lp_N": 230.0}, ac)            # Fm + 3 sigma = 130 + 90 = 220 N
    assert r["f_stat_max_lp_N"] == pytest.approx(220.0) and r["fmax_rigid_limit_N"] == 350.0
    assert r["fmax_within_statistical"] is False and r["passes_fmax"] is True and r["passes"] is True
    assert "Fmax 230.0 N > Fm + 3σ = 220.0 N" in describe(r)["fmax_within_statistical"]
    assert assess(GOOD, ac)["fmax_within_statistical"] is True


def test_fm_target_curves(ac):
    assert float(ac.fm_target(300.0)) == pytest.approx(0.00097 * 300**2 + 70)
    assert float(ac.fm_target(300.0, "lower")) == pytest.approx(0.00047 * 300**2 + 60)
    assert float(ac.fm_target(300.0, "mid")) == pytest.approx(0.5 * (102.3 + 157.3))
    assert math.isnan(float(ac.fm_target(400.0)))


def test_omegaconf_mapping_is_accepted():
    from omegaconf import OmegaConf
    cfg = OmegaConf.load(CONF / "ac_25kv.yaml")
    assert criteria_from_dict(cfg) == load("ac_25kv")


@pytest.mark.parametrize("path, value", [
    ("system", "AD"),
    ("sigma_max_ratio", 0.0),
    ("sigma_max_ratio", 1.5),
    ("statistical_min_N", "zero"),
    ("speed_ratio_max", -0.7),
    ("loss.max_percent_high", -0.1),
    ("loss.max_percent_low", 150.0),
    ("loss.low_speed_kmh", float("nan")),
    ("loss.high_speed_kmh", 100.0),         # below low_speed_kmh
    ("loss.speed_threshold_kmh", 160.0),    # replaced (three NQ bands)
    ("loss.max_percent_above", 0.1),        # replaced
    ("fmax_rigid_limit_N", 0.0),
    ("steady_arm_uplift.factor", 0.5),
    ("steady_arm_uplift.space_mm", -10.0),
    ("mean_force.speed_max_kmh", -1.0),
    ("mean_force.speed_min_kmh", -5.0),
    ("mean_force.upper_b_N", 10.0),         # upper curve below the lower one
    ("mean_force.lower_b_N", None),         # a partial band
    ("mean_force.lower_a_N_per_kmh2", float("inf")),
    ("voltage_V", 0.0),
    ("tolerance", 1.0),                     # unknown key
    ("loss.max_percent", 0.1),              # unknown key in a section
])
def test_bad_config_values_name_their_key(path, value):
    d = yaml.safe_load((CONF / "ac_25kv.yaml").read_text())
    *head, last = path.split(".")
    node = d
    for h in head:
        node = node[h]
    node[last] = value
    with pytest.raises(ParameterError) as e:
        criteria_from_dict(d)
    assert e.value.key == f"assessment.{path}"


@pytest.mark.parametrize("name", ["ac_25kv", "dc_3kv", "dc_1_5kv"])
def test_every_config_value_has_a_source_and_a_verified_flag(name):
    d = yaml.safe_load((CONF / f"{name}.yaml").read_text())
    assert d["name"] == name
    criteria_from_dict(d)
    expected = {"system", "mean_force", "mean_force_speed_range", "sigma_max_ratio", "statistical_min_N", "loss",
                "steady_arm_uplift", "s0_run", "fmax_rigid_limit_N", "speed_ratio_max"}
    assert set(d["sources"]) == expected
    for key, entry in d["sources"].items():
        assert isinstance(entry["source"], str) and entry["source"], key
        assert isinstance(entry["verified"], bool), key


def test_criteria_are_frozen(ac):
    with pytest.raises(dataclasses.FrozenInstanceError):
        ac.sigma_max_ratio = 0.5
    with pytest.raises(ParameterError):
        Criteria(name="x", system="AC", uplift_factor=0.9)


def test_the_limits_the_presets_mark_unverified_are_flagged_with_their_verdicts(ac):
    # ac_25kv.yaml: sources.mean_force and sources.statistical_min_N say verified: false
    assert ac.unverified == ("mean_force", "stat_min")
    assert load("dc_3kv").unverified == ("mean_force", "stat_min")
    r = assess({**GOOD, "f_mean_lp_N": 163.3, "f_std_lp_N": 57.7}, ac)
    lines = describe(r, ac)
    assert lines["passes_mean_force"].endswith("at 300 km/h (Fm band not verified)")
    assert lines["passes_sigma"] == "passes_sigma: σ 57.7 N > 0.3 Fm = 49.0 N"  # verified: no flag
    assert failures(r, ac)[0] == lines["passes_mean_force"]
    rows = {c["criterion"]: c for c in criterion_rows(r, ac)}
    assert rows["mean_force"]["verdict"] == "FAILS (Fm band not verified)"
    assert rows["stat_min"]["verdict"] == "FAILS (Fm − 3σ limit not verified)"
    assert rows["sigma"]["verdict"] == "FAILS"


def test_every_criterion_is_shown_with_value_limit_and_margin(ac):
    rows = criterion_rows(assess(GOOD, ac), ac)
    assert [c["criterion"] for c in rows] == list(CRITERIA)
    shown = {c["criterion"]: (c["value"], c["limit"], c["margin"], c["verdict"]) for c in rows}
    assert shown == {
        "mean_force": ("Fm 130.0 N", "102.3–157.3 N at 300 km/h", "+27.3 N", "passes (Fm band not verified)"),
        "sigma": ("σ/Fm 0.231", "≤ 0.3", "+0.069", "passes"),
        "stat_min": ("Fm − 3σ 40.0 N", "> 0.0 N", "+40.0 N", "passes (Fm − 3σ limit not verified)"),
        "loss": ("loss 0.000 %", "≤ 0.20 %", "+0.200 %", "passes"),
        "uplift": ("S0 60.0 mm", "≤ 100.0 mm", "+40.0 mm", "passes"),
        "fmax": ("Fmax 215.0 N", "≤ 350 N", "+135.0 N", "passes"),
        "wave_speed": ("V/c 0.650", "≤ 0.7", "+0.050", "passes"),
    }


@pytest.mark.parametrize("criterion, config, stats, reason", [
    ("uplift", "ac_25kv", GOOD, "set assessment.steady_arm_uplift.space_mm"),
    ("mean_force", "dc_3kv", GOOD, "no Fm band: set assessment.mean_force.lower_a_N_per_kmh2, lower_b_N, "
                                   "upper_a_N_per_kmh2 and upper_b_N"),
    ("loss", "dc_3kv", {**GOOD, "speed_kmh": 200.0}, "set assessment.loss.max_percent_mid"),
    ("sigma", "dc_3kv", {**GOOD, "f_std_lp_N": None}, "f_std_lp_N or f_mean_lp_N missing"),
])
def test_a_criterion_not_assessed_names_the_key_that_would_let_it_be(criterion, config, stats, reason):
    change = {"loss_max_percent_mid": None} if criterion == "loss" else {}
    criteria = load(config, **change)
    r = assess(stats, criteria)
    assert r[f"passes_{criterion}"] is None
    assert why_not_assessed(criterion, r, criteria) == reason
    assert describe(r, criteria)[f"passes_{criterion}"] == f"passes_{criterion}: not assessed ({reason})"
    row = next(c for c in criterion_rows(r, criteria) if c["criterion"] == criterion)
    assert row["verdict"] == f"not assessed ({reason})"


def test_the_design_speed_is_the_lines_key_and_refused_when_missing():
    cat = Path(__file__).resolve().parents[1] / "conf" / "catenary"
    speeds = {n: yaml.safe_load((cat / f"{n}.yaml").read_text()).get("design_speed_kmh")
              for n in ("adif_c350", "cn_350_stitched", "benchmark_2015")}
    assert speeds == {"adif_c350": 350.0, "cn_350_stitched": 350.0, "benchmark_2015": None}  # no source: not set
    assert design_speed_kmh({"design_speed_kmh": 320}) == 320.0
    for bad in (None, -5.0, "fast", float("nan")):
        with pytest.raises(ParameterError) as e:
            design_speed_kmh({"design_speed_kmh": bad})
        assert e.value.key == "catenary.design_speed_kmh"
    d = yaml.safe_load((CONF / "ac_25kv.yaml").read_text())
    d["s0_run"]["design_speed_kmh"] = 320.0  # the former key: never a silent second one
    with pytest.raises(ParameterError, match="replaced by catenary.design_speed_kmh") as e:
        criteria_from_dict(d)
    assert e.value.key == "assessment.s0_run.design_speed_kmh"


def test_a_design_speed_outside_the_fm_curves_is_refused():
    from catstudy.framework.assess import s0_speed_and_target

    ac = yaml.safe_load((CONF / "ac_25kv.yaml").read_text())
    assert s0_speed_and_target({"assessment": ac, "catenary": {"design_speed_kmh": 320.0}}) == (
        320.0, pytest.approx(0.00097 * 320**2 + 70))
    with pytest.raises(ParameterError) as e:
        s0_speed_and_target({"assessment": ac, "catenary": {"design_speed_kmh": 380.0}})
    assert e.value.key == "catenary.design_speed_kmh" and "0-360 km/h" in e.value.reason
    with pytest.raises(ParameterError, match="catenary.design_speed_kmh"):
        s0_speed_and_target({"assessment": ac, "catenary": {}})
    dc = yaml.safe_load((CONF / "dc_3kv.yaml").read_text())  # no band: no S0 run, no design speed asked for
    speed, target = s0_speed_and_target({"assessment": dc, "catenary": {}})
    assert speed is None and math.isnan(target)


def test_a_sources_entry_without_a_true_or_false_verified_flag_is_refused():
    d = yaml.safe_load((CONF / "ac_25kv.yaml").read_text())
    d["sources"]["loss"]["verified"] = "yes"
    with pytest.raises(ParameterError) as e:
        criteria_from_dict(d)
    assert e.value.key == "assessment.sources.loss.verified"


FE_SHORT = ["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass", "catenary.n_spans=4",
            "simulation.window_spans=[1,3]", "parallel.progress=false"]


@pytest.mark.slow
def test_s0_puts_each_of_two_different_pantographs_at_the_upper_fm_limit():
    """TSI 4.2.12 note 2: every pantograph of the S0 run at the upper Fm limit. Two different
    pantographs (the benchmark's and one with a lighter, stiffer head) need different uplifts;
    a separate simulation of the returned run config (not the solver's own runs) gives each
    one's filtered mean force within 0.5 N of the target; the leading one starts at least a
    span before the window."""
    from dataclasses import replace

    from catstudy.dynamics.fe import simulate_fe
    from catstudy.framework.sweep import prepare
    from catstudy.models import fe as femodel
    from conftest import compose

    case = prepare(compose(FE_SHORT + ["speeds_kmh=[300]"]))[0]
    light = {**case["pantograph"], "name": "light_head", "masses": [5.0, 9.0, 6.0], "stiffnesses": [10000.0, 15500.0, 160.0]}
    case["pantographs"] = [case["pantograph"], light]
    target = 0.00097 * 300**2 + 70  # the AC upper curve at 300 km/h, 157.3 N
    run = femodel.s0_case(case, 300.0, target, 55.0, 2)
    _, options = femodel.catenary(run)
    chains = femodel.pantographs(run)
    stats = simulate_fe(femodel.assemble(run), chains, femodel.contact(run), femodel.settings(run, options)).stats
    assert [abs(s["f_mean_lp_N"] - target) <= 0.5 for s in stats] == [True, True], [s["f_mean_lp_N"] for s in stats]
    uplifts = [p["F0"] for p in run["pantographs"]]
    assert [p["name"] for p in run["pantographs"]] == ["benchmark_3mass", "light_head"]
    assert abs(uplifts[0] - uplifts[1]) > 1.0  # each its own: not one uplift for both
    assert [c.F0 for c in chains] == uplifts  # the run's chains carry the solved uplifts, no aerodynamic term on top
    assert min(femodel.run_in_m(run)) >= float(run["catenary"]["span"])
    mean = float(np.mean(uplifts))  # one uplift for both (the former S0): neither at the limit
    one = simulate_fe(femodel.assemble(run), [replace(c, F0=mean) for c in chains], femodel.contact(run),
                      femodel.settings(run, options)).stats
    assert all(abs(s["f_mean_lp_N"] - target) > 0.5 for s in one), [s["f_mean_lp_N"] for s in one]


def test_a_pantograph_started_less_than_a_span_before_the_window_is_warned_of():
    from catstudy.framework.sweep import prepare
    from catstudy.models import family_of
    from conftest import compose

    base = ["model=FE", "catenary=benchmark_2015", "pantograph=benchmark_3mass", "speeds_kmh=[300]"]
    near = prepare(compose(base + ["simulation.pantograph_positions_m=[200,0]"]))  # window from 4 x 55 = 220 m
    lines = family_of(near[0]).warnings(near)
    assert len(lines) == 1 and "1 case(s)" in lines[0]
    assert "the leading (starts at 200 m) at 300 km/h, 20 m before the window from 220 m" in lines[0]
    far = prepare(compose(base + ["simulation.pantograph_positions_m=[165,0]"]))  # 55 m: one span, enough
    assert family_of(far[0]).warnings(far) == []


def test_assess_without_the_lines_design_speed_is_refused_in_one_line_before_any_work(tmp_path):
    from conftest import run_cli

    r = run_cli(["assess", *FE_SHORT, "speeds_kmh=[300]", "store.path=st"], tmp_path, check=False)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "catenary.design_speed_kmh=None: is not given" in r.stderr
    assert not (tmp_path / "st").exists()  # nothing read, nothing run


def test_the_s0_runs_own_numerical_trouble_is_said_labelled_as_the_s0_run(monkeypatch, capsys):
    """The S0 run's rows never reach the judged table: their trouble (here 3 unresolved steps)
    is said on its own line, labelled as the S0 run."""
    import json

    import pandas as pd

    from catstudy.framework import assess, sweep
    from catstudy.models import fe as femodel
    from conftest import compose

    cfg = compose(FE_SHORT + ["speeds_kmh=[300]", "+catenary.design_speed_kmh=300", "store.write=false"])
    cases = sweep.prepare(cfg)
    monkeypatch.setattr(femodel.FEFamily, "s0_case", lambda self, case, *a, **k: json.loads(json.dumps(case)))

    def s0_run(runs, _cfg):
        return pd.DataFrame([dict(case_id=r["case_id"], model="FE", speed_kmh=300.0, pantograph_index=j,
                                  uplift_max_mm=50.0, f_mean_lp_N=157.3, n_unresolved_steps=3, n_inconsistent_steps=0,
                                  steady_rel_diff=0.001, steady_state_reached=True) for r in runs for j in (0, 1)])

    monkeypatch.setattr(sweep, "run_cases", s0_run)
    capsys.readouterr()
    s0 = assess.s0_rows(cfg, cases)
    assert s0["s0_mm"].tolist() == [50.0]
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith("warning:")]
    assert len(err) == 1 and err[0].startswith("warning: S0 run: 1 of 1 cases: unresolved steps in 1 (FE 300 km/h"), err


def test_the_s0_line_key_holds_the_simulation_settings_but_the_starts_the_s0_run_sets_itself():
    """Two cases that differ in simulation.lowpass_hz (or window_spans, or solver.dt) need two S0
    runs; in simulation.pantograph_positions_m alone (which the S0 run sets) one."""
    from catstudy.framework.assess import _line_key
    from catstudy.framework.sweep import prepare
    from conftest import compose

    def key(*extra):
        return _line_key(prepare(compose(FE_SHORT + ["speeds_kmh=[300]", *extra]))[0])

    base = key()
    assert key("simulation.lowpass_hz=15") != base != key("simulation.lowpass_hz=20") != key("simulation.lowpass_hz=15")
    assert key("simulation.window_spans=[1,2]") != base and key("solver.dt=0.00025") != base
    assert key("simulation.pantograph_positions_m=[40,0]") == key("simulation.pantograph_positions_m=[0]") == base


def test_a_row_label_names_its_case_only_where_two_rows_would_read_the_same():
    import pandas as pd

    from catstudy.framework.assess import _labels

    table = pd.DataFrame({"case_id": ["aaaaaaaa11", "bbbbbbbb22", "cccccccc33", "cccccccc33"], "model": "FE",
                          "speed_kmh": [300.0, 300.0, 250.0, 250.0], "pantograph_index": [0, 0, 0, 1],
                          "catenary.name": "benchmark_2015", "pantograph.name": "benchmark_3mass"})
    assert _labels(table) == ["FE benchmark_2015 benchmark_3mass 300 km/h alone (case aaaaaaaa)",
                              "FE benchmark_2015 benchmark_3mass 300 km/h alone (case bbbbbbbb)",
                              "FE benchmark_2015 benchmark_3mass 250 km/h leading",
                              "FE benchmark_2015 benchmark_3mass 250 km/h trailing"]
