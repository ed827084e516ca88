"""Adaptive reference integrator: scipy ``solve_ivp`` (DOP853, tight tolerances) with
event location at every contact change, restarted in the new mode. Slow; used by the
tests to check the RK4 kernel and as the baseline of ``benchmarks/sweep.py``."""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from . import kernel as K
from .simulate import SimulationResult, SimulationSettings, System, static_state, step_counts, window_statistics


def simulate_reference(system: System, settings: SimulationSettings, rtol: float = 1e-10,
                       atol: float = 1e-13, method: str = "DOP853") -> SimulationResult:
    """Same case as :func:`catstudy.dynamics.simulate.simulate`, sampled at the same instants."""
    system.validate()
    settings.validate()
    P = system.parameter_tuple()
    kind = int(system.contact.code)
    xs, ks, L = system.stiffness.x, system.stiffness.k, float(system.stiffness.period)
    geo = system.stiffness.geometry()
    V = settings.speed
    n_steps, i_window = step_counts(settings, L)
    t_samples = np.arange(n_steps + 1) * settings.dt
    t_end = t_samples[-1]
    s, mode = static_state(system)
    mode = mode if kind == 1 else 1
    s = K.project_array(0.0, s, mode, P, kind, xs, ks, geo, V)
    force = np.zeros(n_steps + 1)
    contact = np.zeros(n_steps + 1, np.int8)
    state = np.zeros((n_steps + 1, 6))
    t, losses_in_window, i_next = 0.0, 0, 0
    while True:
        m = mode

        def rhs(tt, y):
            return K.deriv_array(tt, y, m, P, kind, xs, ks, geo, V)[0]

        events = None
        if kind == 1:
            if m == 1:
                def ev(tt, y):
                    return K.deriv_array(tt, y, 1, P, kind, xs, ks, geo, V)[1]
            else:
                def ev(tt, y):
                    return K.gap_array(tt, y, P, xs, ks, geo, V)
            ev.terminal, ev.direction = True, -1
            events = [ev]
        t_eval = t_samples[i_next:]
        sol = solve_ivp(rhs, (t, t_end), s, method=method, t_eval=t_eval, events=events,
                        rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"reference integrator failed: {sol.message}")
        for j, tt in enumerate(sol.t):
            y = K.project_array(tt, sol.y[:, j].copy(), m, P, kind, xs, ks, geo, V)
            mu = K.deriv_array(tt, y, m, P, kind, xs, ks, geo, V)[1]
            force[i_next + j] = mu
            state[i_next + j] = y
            contact[i_next + j] = K.in_contact(kind, m, mu)
        i_next += sol.t.size
        if sol.status != 1:
            break
        t = float(sol.t_events[0][0])
        s = sol.y_events[0][0].copy()
        if m == 1:
            mode = 0
            if t >= i_window * settings.dt - 1e-15:
                losses_in_window += 1
        else:
            mode = 1
            s = K.impact_array(s, P)
        s = K.project_array(t, s, mode, P, kind, xs, ks, geo, V)
        if i_next > n_steps:
            break
    w = slice(i_window, None)
    stats = window_statistics(force[w], contact[w])
    if kind == 1:
        stats["n_losses"] = losses_in_window
        if losses_in_window:
            stats["f_min_N"] = 0.0
            stats["f_p2p_N"] = stats["f_max_N"]
    t = t_samples
    return SimulationResult(stats, t, V * t, force, state, contact, steps=n_steps)

