"""Dynamics of Eq. 9: closed forms, limit cases, RK4 against the adaptive reference, invariants."""
import numpy as np
import pytest

from catstudy.dynamics import kernel as K
from catstudy.dynamics.contact import contact_model
from catstudy.dynamics.pantograph import CatenaryDynamics
from catstudy.dynamics.profile import StiffnessProfile
from catstudy.dynamics.reference import simulate_reference
from catstudy.dynamics.simulate import SimulationSettings, System, rk4_dt_limit, simulate
from catstudy.errors import ParameterError
from conftest import MANABE, paper_system, pantograph

MODELS = ("SSNC", "SSWC", "NSNC", "NSWC")


@pytest.mark.parametrize("contact", ["noncontact", "lagrange", "penalty"])
def test_constant_stiffness_force_settles_to_F2(contact):
    s = System(pantograph(), StiffnessProfile.constant(3000.0, 50.0), contact_model(contact))
    r = simulate(s, SimulationSettings(150.0, spans=4, transient_spans=2))
    assert r.stats["f_mean_N"] == pytest.approx(54.0, rel=1e-9)
    assert r.stats["f_p2p_N"] < 1e-8


@pytest.mark.parametrize("model", MODELS)
def test_very_low_speed_gives_static_force(profiles, model):
    r = simulate(paper_system(profiles, model), SimulationSettings(1.5, spans=2, transient_spans=1))
    assert r.stats["f_max_N"] == pytest.approx(54.0, rel=0.01)
    assert r.stats["f_min_N"] == pytest.approx(54.0, rel=0.01)


def test_harmonic_force_matches_closed_form_frequency_response():
    """Constant stiffness, F2 + A sin(w t): contact-force amplitude from the 2-dof
    receptance with the catenary spring at the head."""
    k, A = 3000.0, 5.0
    for f_hz in (1.0, 2.6, 9.0):
        s = System(pantograph(F2_amplitude=A, F2_frequency=f_hz), StiffnessProfile.constant(k, 50.0),
                   contact_model("noncontact"))
        r = simulate(s, SimulationSettings(36.0, spans=6, transient_spans=4))  # 20 s transient
        w = 2 * np.pi * f_hz
        p = MANABE
        Z = np.array([[-p["m1"] * w**2 + 1j * w * p["c1"] + p["k1"] + k, -(1j * w * p["c1"] + p["k1"])],
                      [-(1j * w * p["c1"] + p["k1"]), -p["m2"] * w**2 + 1j * w * (p["c1"] + p["c2"]) + p["k1"]]])
        y1 = np.linalg.solve(Z, [0.0, A])[0]
        amp = abs(k * y1)
        assert (r.stats["f_max_N"] - r.stats["f_min_N"]) / 2 == pytest.approx(amp, rel=2e-3), f_hz


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_rk4_matches_adaptive_reference(profiles, model):
    for v in (150.0, 320.0, 410.0):  # 320 and 410 km/h lose contact
        s = paper_system(profiles, model)
        settings = SimulationSettings(v, spans=4, transient_spans=2)
        a, b = simulate(s, settings), simulate_reference(s, settings)
        for key in ("f_max_N", "f_p2p_N"):
            assert a.stats[key] == pytest.approx(b.stats[key], rel=5e-3), (model, v, key)
        assert a.stats["n_losses"] == b.stats["n_losses"]


@pytest.mark.parametrize("model", MODELS)
def test_halving_dt_changes_fmax_less_than_0p1_percent(profiles, model):
    s = paper_system(profiles, model)
    a = simulate(s, SimulationSettings(320.0, spans=6, transient_spans=3, dt=1e-4))
    b = simulate(s, SimulationSettings(320.0, spans=6, transient_spans=3, dt=5e-5))
    assert a.stats["f_max_N"] == pytest.approx(b.stats["f_max_N"], rel=1e-3)


def test_contact_force_never_negative_and_p2p_equals_max_on_loss(profiles):
    for model in ("SSWC", "NSWC"):
        r = simulate(paper_system(profiles, model), SimulationSettings(410.0, spans=6, transient_spans=3, record=True))
        assert r.force.min() >= 0.0
        assert r.stats["n_losses"] > 0
        assert r.stats["f_p2p_N"] == r.stats["f_max_N"]
    nc = simulate(paper_system(profiles, "SSNC"), SimulationSettings(410.0, spans=6, transient_spans=3))
    assert nc.stats["f_min_N"] < 0  # permanent contact pulls the wire down at high speed


def test_lagrange_equals_permanent_contact_without_loss(profiles):
    settings = SimulationSettings(150.0, spans=6, transient_spans=3, record=True)
    nc = simulate(paper_system(profiles, "NSNC"), settings)
    assert nc.force.min() > 0  # no loss anywhere, transient included
    wc = simulate(paper_system(profiles, "NSWC"), settings)
    np.testing.assert_array_equal(wc.force, nc.force)


def test_penalty_tends_to_lagrange_for_stiff_contact(profiles):
    settings = SimulationSettings(320.0, spans=6, transient_spans=3)
    lag = simulate(System(pantograph(), profiles["NS"], contact_model("lagrange")), settings)
    pen = simulate(System(pantograph(), profiles["NS"], contact_model("penalty", stiffness=1e9)), settings)
    soft = simulate(System(pantograph(), profiles["NS"], contact_model("penalty", stiffness=2e4)), settings)
    assert pen.stats["f_max_N"] == pytest.approx(lag.stats["f_max_N"], rel=1e-3)
    assert abs(soft.stats["f_max_N"] / lag.stats["f_max_N"] - 1) > 1e-2


@pytest.mark.parametrize("F1", [0.0, 12.0])
def test_mean_force_over_whole_spans_equals_static_uplift(profiles, F1):
    for model in MODELS:
        r = simulate(paper_system(profiles, model, F1=F1), SimulationSettings(250.0))
        assert r.stats["f_mean_N"] == pytest.approx(54.0 + F1, rel=5e-3), model


def test_impact_conserves_momentum_and_loses_energy():
    P = System(pantograph(), StiffnessProfile.constant(3000.0), contact_model("lagrange"),
               CatenaryDynamics(m_c=3.0)).parameter_tuple()
    s = (0.0, -0.4, 0.0, 1.1, 0.0, 0.0)
    before = P[K.M1] * s[3] + P[K.MC] * s[1]
    ke_before = 0.5 * P[K.M1] * s[3] ** 2 + 0.5 * P[K.MC] * s[1] ** 2
    s = K.impact(s, P)
    assert P[K.M1] * s[3] + P[K.MC] * s[1] == pytest.approx(before, rel=1e-15)
    assert s[1] == s[3]
    assert 0.5 * (P[K.M1] + P[K.MC]) * s[3] ** 2 < ke_before


def test_catenary_mass_run_gains_no_energy():
    """Undamped, unforced system with a catenary mass, released with the head below the
    wire: energy is constant between impacts and drops at each plastic impact."""
    k, mc = 3000.0, 2.0
    pan = pantograph(c1=0.0, c2=0.0, F2=0.0, k2=500.0)
    s = System(pan, StiffnessProfile.constant(k, 50.0), contact_model("lagrange"), CatenaryDynamics(m_c=mc))
    s0 = np.array([0.0, 0.0, -0.02, 0.6, 0.0, 0.0])
    r = simulate(s, SimulationSettings(36.0, spans=1, transient_spans=0, dt=2e-5, record=True), initial=(s0, 0))
    y = r.state
    E = (0.5 * mc * y[:, 1] ** 2 + 0.5 * k * y[:, 0] ** 2 + 0.5 * pan.m1 * y[:, 3] ** 2
         + 0.5 * pan.m2 * y[:, 5] ** 2 + 0.5 * pan.k1 * (y[:, 2] - y[:, 4]) ** 2 + 0.5 * pan.k2 * y[:, 4] ** 2)
    assert r.stats["n_losses"] > 2
    assert np.all(np.diff(E) < 1e-9 * E[0])  # never gains
    assert E[-1] < 0.95 * E[0]  # the impacts dissipated


def _lower_eigenfrequency_hz(k):
    p = MANABE
    Kk = np.array([[p["k1"] + k, -p["k1"]], [-p["k1"], p["k1"] + p["k2"]]])
    M = np.diag([p["m1"], p["m2"]])
    return np.sqrt(np.min(np.linalg.eigvals(np.linalg.solve(M, Kk)).real)) / (2 * np.pi)


@pytest.mark.slow
def test_ssnc_maxima_at_span_passing_to_eigenfrequency_1_half_third(profiles):
    f0 = _lower_eigenfrequency_hz(profiles["smooth"].k0)
    L = profiles["table"].span
    for n in (1, 2, 3):
        v_pred = 3.6 * f0 * L / n  # span-passing frequency V/L = f0/n
        speeds = np.arange(0.8 * v_pred, 1.2 * v_pred, 0.01 * v_pred)
        fmax = [simulate(paper_system(profiles, "SSNC"), SimulationSettings(v, spans=14, transient_spans=7)).stats["f_max_N"]
                for v in speeds]
        v_peak = speeds[int(np.argmax(fmax))]
        assert 0.9 * v_pred < v_peak < 1.1 * v_pred, (n, v_pred, v_peak)
        assert 0 < int(np.argmax(fmax)) < len(speeds) - 1  # an interior maximum


def test_bad_dynamic_input_names_the_key(profiles):
    s = paper_system(profiles, "SSWC")
    limit = rk4_dt_limit(s)
    assert 1e-3 < limit < 0.1
    with pytest.raises(ParameterError, match="solver.dt"):
        simulate(s, SimulationSettings(100.0, dt=1.01 * limit))
    with pytest.raises(ParameterError, match="speed_kmh"):
        simulate(s, SimulationSettings(0.0))
    with pytest.raises(ParameterError, match="pantograph.m1"):
        simulate(paper_system(profiles, "SSWC", m1=-1.0), SimulationSettings(100.0))
    with pytest.raises(ParameterError, match="pantograph.c2"):
        simulate(paper_system(profiles, "SSWC", c2=-1.0), SimulationSettings(100.0))
    with pytest.raises(ParameterError, match="simulation.transient_spans"):
        simulate(s, SimulationSettings(100.0, spans=5, transient_spans=5))


def test_dt_limit_is_the_rk4_stability_boundary():
    """Just below the derived limit the run stays bounded; far above it, it blows up."""
    s = System(pantograph(), StiffnessProfile.constant(3000.0, 50.0), contact_model("noncontact"))
    limit = rk4_dt_limit(s)
    from catstudy.dynamics.simulate import static_state
    s0, mode = static_state(s)
    s0 = s0 + np.array([0, 0, 1e-3, 0, 0, 0])
    P = s.parameter_tuple()
    for dt, bounded in ((0.99 * limit, True), (1.05 * limit, False)):
        stats, mu, *_ = K.simulate_kernel(P, 0, s.stiffness.x, s.stiffness.k, s.stiffness.geometry(), 10.0, dt, 20000, 0,
                                          tuple(s0), 1, True)
        assert (np.max(np.abs(mu)) < 1e3) == bounded, dt


@pytest.mark.parametrize("offset", [0.0, 0.5])
def test_kernel_stiffness_lookup_matches_periodic_interpolation(offset):
    """O(1) uniform lookup and binary search both equal numpy's periodic interpolation."""
    n, L = 40, 50.0
    x = (np.arange(n) + offset) * L / n
    k = 3000 + 1000 * np.cos(2 * np.pi * x / L) + 200 * np.sin(7 * x)
    prof = StiffnessProfile(x, k, L)
    geo = prof.geometry()
    assert geo[2] > 0  # recognised as uniform
    xq = np.linspace(-3.0, 3 * L + 1.3, 4001)
    for g in (geo, np.array([L, 0.0, 0.0])):
        got = np.array([K.stiffness_at(v, x, k, g) for v in xq])
        np.testing.assert_allclose(got, prof(xq), rtol=1e-12)


def test_lowpass_statistics_keep_slow_and_remove_fast_oscillations():
    """0-20 Hz filter (EN 50317 practice) on a synthetic force: 3 Hz passes, 70 Hz is removed."""
    from catstudy.dynamics.simulate import lowpass_statistics

    dt = 1e-4
    t = np.arange(0, 10, dt)
    f = 54 + 10 * np.sin(2 * np.pi * 3 * t) + 8 * np.sin(2 * np.pi * 70 * t)
    st = lowpass_statistics(f, dt, 20.0)
    assert (st["f_max_lp_N"] - st["f_min_lp_N"]) / 2 == pytest.approx(10.0, rel=5e-3)
    assert st["f_mean_lp_N"] == pytest.approx(54.0, rel=1e-4)  # filtfilt edge padding
    assert st["f_std_lp_N"] == pytest.approx(10 / np.sqrt(2), rel=5e-3)


def test_simulation_returns_lowpass_columns(profiles):
    r = simulate(paper_system(profiles, "NSWC"), SimulationSettings(250.0, spans=4, transient_spans=2, lowpass_hz=20.0))
    assert r.stats["f_max_lp_N"] < r.stats["f_max_N"]  # the dropper peaks are above 20 Hz
    assert r.stats["f_mean_lp_N"] == pytest.approx(r.stats["f_mean_N"], rel=1e-3)
