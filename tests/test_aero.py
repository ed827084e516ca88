"""Speed-dependent aerodynamic uplift F(V) = a V^2 + b V + c on the head and the frame."""
import pytest

from catstudy.dynamics.aero import AeroUplift, aero_from_dict
from catstudy.errors import ParameterError
from catstudy.framework.sweep import run_sweep
from conftest import compose

AERO = ["pantograph.aero_head_a_N_per_kmh2=0.0002", "pantograph.aero_head_c_N=3",
        "pantograph.aero_frame_b_N_per_kmh=0.02"]


def test_uplift_law_and_validation():
    a = AeroUplift(0.0002, 0.02, 3.0)
    assert a.force(250.0) == pytest.approx(0.0002 * 250**2 + 0.02 * 250 + 3.0)
    assert aero_from_dict({})["head"].is_zero
    with pytest.raises(ParameterError, match="pantograph.aero_frame_c_N"):
        aero_from_dict({"aero_frame_c_N": float("nan")})


def _expected(v):
    return 0.0002 * v**2 + 3.0 + 0.02 * v


@pytest.mark.parametrize("model", ["NSWC", "SSNC"])
def test_mean_force_of_1dof_models_rises_by_the_uplift(tmp_path, model):
    base = ["simulation.spans=6", "simulation.transient_spans=3", "parallel.progress=false", f"model={model}",
            "speeds_kmh=[150,250]", f"store.path={tmp_path}"]
    plain = run_sweep(compose(base)).set_index("speed_kmh")
    aero = run_sweep(compose(base + AERO)).set_index("speed_kmh")
    for v in (150.0, 250.0):  # k2 = 0: no spring to the roof, the mean force carries every constant force
        gain = aero.loc[v, "f_mean_N"] - plain.loc[v, "f_mean_N"]
        assert gain == pytest.approx(_expected(v), rel=0.005)


@pytest.mark.slow
def test_mean_force_of_the_fe_model_rises_by_the_uplift(tmp_path):
    base = ["model=FE", "catenary=benchmark_2015", "catenary.n_spans=4", "simulation.window_spans=[1,3]",
            "pantograph=manabe_2dof", "fe.method=direct", "parallel.progress=false", "speeds_kmh=[200]",
            f"store.path={tmp_path}", "store.figures=false"]
    plain = run_sweep(compose(base))
    aero = run_sweep(compose(base + AERO))
    gain = float(aero["f_mean_N"].iloc[0] - plain["f_mean_N"].iloc[0])
    assert gain == pytest.approx(_expected(200.0), rel=0.005)


@pytest.mark.parametrize("pantograph", ["manabe_2dof", "benchmark_3mass"])
def test_fe_uplift_that_turns_negative_names_the_aero_key(tmp_path, pantograph):
    """A downforce larger than the static uplift is refused before work, under its own key."""
    cfg = compose(["model=FE", "catenary=benchmark_2015", f"pantograph={pantograph}", "speeds_kmh=[300]",
                   "pantograph.aero_head_c_N=-500", f"store.path={tmp_path}"])
    with pytest.raises(ParameterError, match=r"pantograph\.aero_head_c_N=-500"):
        run_sweep(cfg)
    assert not list(tmp_path.rglob("*.parquet"))
