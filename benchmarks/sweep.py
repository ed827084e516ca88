"""Benchmark: the paper sweep (4 models x 81 speeds, 50-450 km/h by 5, 20 spans with 10
discarded, dt = 1e-4 s) against a minimal specialised kernel, and per case against scipy.

Printed, all measured in this run:
  * start-up: time to the first simulate() in a fresh process, with an empty numba cache
    (cold) and with the cache filled (warm);
  * the sweep on one core: a minimal kernel (4 states, one uniform-table lookup per RK4
    stage, contact f = max(0, k y1), no event location; written here), catstudy's
    compiled kernel alone, catstudy's simulate() per case (set-up and checks included),
    and the whole CLI (``catstudy sweep experiment=paper_sweep``, warm: a first run into a
    throwaway store fills the caches (numba's, and the machine cache that keeps the
    stiffness tables for every store), a second into a fresh empty store is timed), each as
    a time and a ratio to the minimal kernel;
  * per case (a shorter run of the same case, --baseline-spans) against two scipy
    solve_ivp baselines with event location at contact changes:
    "naive", the per-case script of the first benchmark (Eq. 9 in Python, np.interp at
    every evaluation, RK45 rtol 1e-6, output at every 1e-4 s); "fair", what a competent
    user writes: the right-hand side of Eq. 9 compiled with numba, DOP853 at a tolerance
    giving our accuracy, dense output evaluated only over the statistics window. Both are
    written here, independently of catstudy's kernel; the f_max agreement with catstudy is
    printed next to each time.

    python benchmarks/sweep.py [--quick] [--no-cli] [--baseline-speeds 250,400] [--baseline-spans 4]
                               [--rtol 1e-8]
(about 3 min on 2 busy cores; --quick about 1 min)
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from numba import njit

from _common import REPO, compose, Record

STARTUP = """import time; t = time.perf_counter()
from catstudy.dynamics.contact import contact_model
from catstudy.dynamics.pantograph import PantographParams
from catstudy.dynamics.profile import StiffnessProfile
from catstudy.dynamics.simulate import SimulationSettings, System, simulate
for c in ("lagrange", "permanent"):
    s = System(PantographParams(6.5, 120, 39000, 8.5, 30, 0, 54), StiffnessProfile.constant(3000.0, 50.0),
               contact_model(c))
    simulate(s, SimulationSettings(400.0, spans=1, transient_spans=0, dt=1e-3))
print(time.perf_counter() - t)"""


def startup_seconds(cache_dir=None):
    env = dict(os.environ, **({"NUMBA_CACHE_DIR": cache_dir} if cache_dir else {}))
    out = subprocess.run([sys.executable, "-c", STARTUP], env=env, capture_output=True, text=True, cwd=REPO, check=True)
    return float(out.stdout.strip().splitlines()[-1])


# ---- the minimal kernel -------------------------------------------------------------
@njit(cache=True)
def _k_at(x, ks, inv_dx, n):
    u = x * inv_dx
    j = int(u)
    f = u - j
    i = j % n
    return ks[i] + (ks[i + 1] - ks[i]) * f


@njit(cache=True)
def _acc(y1, v1, y2, v2, k, m1, c1, k1, m2, c2, k2, F2):
    mu = max(0.0, k * y1)
    fs = c1 * (v1 - v2) + k1 * (y1 - y2)
    return (-fs - mu) / m1, (F2 + fs - c2 * v2 - k2 * y2) / m2, mu


@njit(cache=True, nogil=True)
def minimal_kernel(m1, c1, k1, m2, c2, k2, F2, ks, inv_dx, V, dt, n_steps, i_window, y1, v1, y2, v2):
    """Head and frame of Eq. 9 (m_c = c_c = F_c = F_1 = 0), contact f = max(0, k y1), RK4
    with k at t + h/2 and t + h; returns (f_max, f_min, f_mean, f_std) over the window."""
    n = ks.size - 1
    k = _k_at(0.0, ks, inv_dx, n)
    fmax, fmin, s1, s2, cnt = -np.inf, np.inf, 0.0, 0.0, 0
    for i in range(n_steps + 1):
        if i > 0:
            t = (i - 1) * dt
            km = _k_at(V * (t + 0.5 * dt), ks, inv_dx, n)
            kb = _k_at(V * (t + dt), ks, inv_dx, n)
            a1, a2, _ = _acc(y1, v1, y2, v2, k, m1, c1, k1, m2, c2, k2, F2)
            h2 = 0.5 * dt
            b1, b2, _ = _acc(y1 + h2 * v1, v1 + h2 * a1, y2 + h2 * v2, v2 + h2 * a2, km, m1, c1, k1, m2, c2, k2, F2)
            c1_, c2_, _ = _acc(y1 + h2 * (v1 + h2 * a1), v1 + h2 * b1, y2 + h2 * (v2 + h2 * a2), v2 + h2 * b2, km,
                               m1, c1, k1, m2, c2, k2, F2)
            u1, u2 = v1 + h2 * b1, v2 + h2 * b2  # stage-3 velocities
            d1, d2, _ = _acc(y1 + dt * u1, v1 + dt * c1_, y2 + dt * u2, v2 + dt * c2_, kb, m1, c1, k1, m2, c2, k2, F2)
            w = dt / 6.0
            y1n = y1 + w * (v1 + 2.0 * (v1 + h2 * a1) + 2.0 * u1 + v1 + dt * c1_)
            y2n = y2 + w * (v2 + 2.0 * (v2 + h2 * a2) + 2.0 * u2 + v2 + dt * c2_)
            v1 = v1 + w * (a1 + 2.0 * b1 + 2.0 * c1_ + d1)
            v2 = v2 + w * (a2 + 2.0 * b2 + 2.0 * c2_ + d2)
            y1, y2, k = y1n, y2n, kb
        if i >= i_window:
            mu = max(0.0, k * y1)
            fmax, fmin = max(fmax, mu), min(fmin, mu)
            s1 += mu
            s2 += mu * mu
            cnt += 1
    mean = s1 / cnt
    return fmax, fmin, mean, np.sqrt(max(s2 / cnt - mean * mean, 0.0))


def catstudy_kernel_args(system, st):
    """(catstudy's compiled kernel, its arguments, steps, window start) for one case, as simulate() calls it."""
    from catstudy.dynamics.simulate import static_state, steady_windows, step_counts

    n, iw = step_counts(st, system.stiffness.period)
    ia, ib = steady_windows(st, system.stiffness.period)
    run, xs, ks, geo = system.kernel()
    s0, on = static_state(system)
    return run, (system.parameter_tuple(), xs, ks, geo, st.speed, st.dt, n, iw, ia, ib,
                 tuple(float(v) for v in s0), on, False), n, iw


def minimal_args(system, settings, n_steps, i_window):
    p, prof = system.pantograph, system.stiffness
    dx = float(prof.geometry()[2])
    assert dx > 0 and prof.x[0] == 0.0, "the minimal kernel takes a uniform table from x = 0"
    k0 = float(prof.k[0])
    y1, y2 = np.linalg.solve([[p.k1 + k0, -p.k1], [-p.k1, p.k1 + p.k2]], [0.0, p.F2])
    return (p.m1, p.c1, p.k1, p.m2, p.c2, p.k2, p.F2, np.append(prof.k, prof.k[0]), 1.0 / dx, settings.speed,
            settings.dt, n_steps, i_window, y1, 0.0, y2, 0.0)


# ---- scipy baselines ----------------------------------------------------------------
def naive_baseline(pan, prof, contact, V, dt, n_steps, i_window, rtol=1e-6, atol=1e-9):
    """The first benchmark's per-case script: Eq. 9 in Python with np.interp at every
    evaluation, output requested at every sample. Returns f_max [N]."""
    from scipy.integrate import solve_ivp

    m1, c1, k1, m2, c2, k2, F2 = pan.m1, pan.c1, pan.k1, pan.m2, pan.c2, pan.k2, pan.F2
    xs, ks, L = prof.x, prof.k, prof.period

    def kc(t):
        return np.interp((V * t) % L, xs, ks, period=L)

    def rhs(t, y, on):
        y1, v1, y2, v2 = y
        mu = kc(t) * y1 if on else 0.0
        fs = c1 * (v1 - v2) + k1 * (y1 - y2)
        return [v1, (-fs - mu) / m1, v2, (F2 + fs - c2 * v2 - k2 * y2) / m2]

    ks0 = kc(0.0)
    y1, y2 = np.linalg.solve([[k1 + ks0, -k1], [-k1, k1 + k2]], [0.0, F2])
    y = [y1, 0.0, y2, 0.0]
    t_s = np.arange(n_steps + 1) * dt
    force = np.zeros(n_steps + 1)
    t, on, i = 0.0, True, 0
    while i <= n_steps:
        ev = (lambda tt, yy, _: kc(tt) * yy[0]) if on else (lambda tt, yy, _: -yy[0])
        ev.terminal, ev.direction = True, -1
        sol = solve_ivp(rhs, (t, t_s[-1]), y, args=(on,), t_eval=t_s[i:], events=[ev] if contact else None,
                        rtol=rtol, atol=atol)
        if on:
            force[i:i + sol.t.size] = [kc(tt) * yy for tt, yy in zip(sol.t, sol.y[0])]
        i += sol.t.size
        if sol.status != 1:
            break
        t, y, on = sol.t_events[0][0], sol.y_events[0][0], not on
    return force[i_window:].max()


@njit(cache=True)
def _eq9_compiled(t, y, on, m1, c1, k1, m2, c2, k2, F2, xs, ks, L, V):
    x = (V * t) % L
    k = np.interp(x, xs, ks)  # xs padded with the periodic copy at L
    y1, v1, y2, v2 = y[0], y[1], y[2], y[3]
    mu = k * y1 if on else 0.0
    fs = c1 * (v1 - v2) + k1 * (y1 - y2)
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = v1, (-fs - mu) / m1, v2, (F2 + fs - c2 * v2 - k2 * y2) / m2
    return out


def fair_baseline(pan, prof, contact, V, dt, n_steps, i_window, rtol, atol):
    """A competent user's solve_ivp: compiled right-hand side, DOP853, contact changes as
    terminal events on y1 = 0 (mu = k y1), dense output evaluated only at the window's
    samples. Returns f_max [N]."""
    from scipy.integrate import solve_ivp

    xs, ks, L = np.append(prof.x, prof.period), np.append(prof.k, prof.k[0]), float(prof.period)
    args = (pan.m1, pan.c1, pan.k1, pan.m2, pan.c2, pan.k2, pan.F2, xs, ks, L, V)
    k0 = float(prof.k[0])
    y1, y2 = np.linalg.solve([[pan.k1 + k0, -pan.k1], [-pan.k1, pan.k1 + pan.k2]], [0.0, pan.F2])
    y, t, on = np.array([y1, 0.0, y2, 0.0]), 0.0, True
    t_w = np.arange(i_window, n_steps + 1) * dt
    fmax = -np.inf

    def ev(tt, yy, *_):
        return yy[0]
    ev.terminal = True
    while t < t_w[-1]:
        ev.direction = -1 if on else 1
        sol = solve_ivp(_eq9_compiled, (t, t_w[-1]), y, method="DOP853", args=(on, *args),
                        events=[ev] if contact else None, dense_output=True, rtol=rtol, atol=atol)
        sel = t_w[(t_w >= t) & (t_w <= sol.t[-1])]
        if on and sel.size:
            k = np.interp((V * sel) % L, xs, ks)
            fmax = max(fmax, float(np.max(k * sol.sol(sel)[0])))
        if sol.status != 1:
            break
        t, y, on = sol.t_events[0][0], sol.y_events[0][0], not on
    return max(fmax, 0.0) if contact else fmax


# ---- the sweep ----------------------------------------------------------------------
def paper_cases():
    """[(case, System, SimulationSettings)] of experiment=paper_sweep, through the framework."""
    from catstudy.framework.execute import Runner
    from catstudy.framework.sweep import prepare
    from catstudy.models import oned

    cases = prepare(compose(["experiment=paper_sweep", "parallel.progress=false"]))
    runner = Runner()
    runner.prepare(cases)
    out = []
    for c in cases:
        prof = oned.profile_from_arrays(runner.shared_of(c))
        out.append((c, oned.system(c, prof), oned.settings(c)))
    return out


def time_kernels(cases):
    from catstudy.dynamics.simulate import simulate

    prepared = []
    for case, system, st in cases:
        run, args, n, iw = catstudy_kernel_args(system, st)
        prepared.append((run, args, minimal_args(system, st, n, iw), n))
    for run, args, margs, _ in prepared[:8]:  # compile / load both
        run(*args[:6], 10, 0, 0, 11, *args[10:])
        minimal_kernel(*margs[:11], 10, 0, *margs[13:])
    t0 = time.perf_counter()
    mins = [minimal_kernel(*m) for _, _, m, _ in prepared]
    t_min = time.perf_counter() - t0
    from design_grid import threaded
    from catstudy.framework.execute import cores

    t_min_all = min(threaded(lambda m: minimal_kernel(*m), [p[2] for p in prepared], cores()) for _ in range(3))
    t0 = time.perf_counter()
    ours = [run(*a)[0] for run, a, _, _ in prepared]
    t_kernel = time.perf_counter() - t0
    t0 = time.perf_counter()
    sims = [simulate(system, st).stats for _, system, st in cases]
    t_sim = time.perf_counter() - t0
    steps = sum(p[3] for p in prepared)
    wc = [i for i, (c, *_) in enumerate(cases) if c["model"].endswith("WC")]
    dev = max(abs(mins[i][0] / sims[i]["f_max_N"] - 1) for i in wc)
    assert all(o[0] == s["f_max_N"] for o, s in zip(ours, sims))
    return t_min, t_min_all, t_kernel, t_sim, steps, dev, sims


def time_cli(*extra):
    cmd = [sys.executable, "-m", "catstudy.cli", "sweep", "experiment=paper_sweep", "parallel.progress=false", *extra]
    times = []
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, CATSTUDY_CACHE_DIR=f"{d}/machine")  # this run's own machine cache
        for i in range(4):  # warm-up into a throwaway store, then timed into fresh ones: the best of 3
            t0 = time.perf_counter()
            subprocess.run([*cmd, f"store.path={d}/store{i}"], cwd=d, check=True, capture_output=True, text=True,
                           env=env)
            times.append(time.perf_counter() - t0)
    return min(times[1:])


def main():
    rec = Record("sweep", "Paper sweep: catstudy against a minimal kernel and scipy")
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline-speeds", default="250,400")
    ap.add_argument("--baseline-spans", type=int, default=4, help="spans of the scipy comparison (half discarded)")
    ap.add_argument("--rtol", type=float, default=1e-8, help="tolerance of the fair scipy baseline")
    ap.add_argument("--quick", action="store_true", help="one baseline speed, no cold start-up, CLI on all cores only")
    ap.add_argument("--no-cli", action="store_true")
    args = ap.parse_args()
    from catstudy.dynamics.simulate import SimulationSettings, simulate, step_counts
    from catstudy.framework.execute import cores

    if not args.quick:
        with tempfile.TemporaryDirectory() as cache:
            cold = startup_seconds(cache)
        rec.say(f"start-up to the first simulate(): cold (empty numba cache) {cold:.2f} s, "
              f"warm {startup_seconds():.2f} s")
    else:
        rec.say(f"start-up to the first simulate(), warm: {startup_seconds():.2f} s")

    cases = paper_cases()
    t_min, t_min_all, t_kernel, t_sim, steps, dev, sims = time_kernels(cases)
    n = cores()
    rows = [("minimal kernel (4 states, no event location)", t_min, t_min), ("catstudy kernel", t_kernel, t_min),
            ("catstudy simulate() per case", t_sim, t_min),
            (f"minimal kernel on {n} cores (threads, best of 3)", t_min_all, t_min_all)]
    if not args.no_cli:
        rows.append((f"CLI catstudy sweep experiment=paper_sweep ({n} cores; goal <= 1.2x)", time_cli(), t_min_all))
        if not args.quick:
            rows.append(("CLI, parallel.n_jobs=1 (against 1 core)", time_cli("parallel.n_jobs=1"), t_min))
            rows.append(("CLI fixed cost: one case (models=[SSNC] speeds_kmh=[450])",
                         time_cli("models=[SSNC]", "speeds_kmh=[450]"), t_min))
    rec.say(f"paper sweep: {len(cases)} cases, {steps / 1e6:.1f} M RK4 steps, warm; each ratio against the minimal "
            f"kernel on the same cores (1, or {n}); CLI timings the best of 3; load average {os.getloadavg()[0]:.1f}")
    for name, t, base in rows:
        rec.say(f"  {name:58s} {t:7.2f} s  {t / base:5.2f}x  ({steps / t / 1e6:5.1f} M steps/s)")
    rec.say(f"  (minimal kernel f_max within {dev:.1e} of catstudy's on the WC models: it switches contact only "
          "at step ends)")

    speeds = [float(v) for v in args.baseline_speeds.split(",")][: 1 if args.quick else None]
    rtol, atol = args.rtol, args.rtol * 1e-3
    nb = args.baseline_spans
    rec.say(f"per case ({nb} spans, {nb // 2} discarded), ours (RK4 dt = 1e-4 s) against solve_ivp with events; "
          f"fair: DOP853 rtol {rtol:g} atol {atol:g} m, compiled RHS, dense output over the window only; "
          "f_max agreement relative to ours:")
    naive_r, fair_r, fair_acc = [], [], []
    by_key = {(c["model"], c["speed_kmh"]): (c, s, st, row) for (c, s, st), row in zip(cases, sims)}
    for model in ("SSNC", "NSWC"):
        for v in speeds:
            case, system, _, _ = by_key[(model, v)]
            st = SimulationSettings(v, spans=nb, transient_spans=nb // 2)
            n, iw = step_counts(st, system.stiffness.period)
            t0 = time.perf_counter()
            row = simulate(system, st).stats
            t_ours = time.perf_counter() - t0
            contact = system.contact.unilateral
            fair_baseline(system.pantograph, system.stiffness, contact, st.speed, st.dt, 20, 10, rtol, atol)  # JIT
            t0 = time.perf_counter()
            f_fair = fair_baseline(system.pantograph, system.stiffness, contact, st.speed, st.dt, n, iw, rtol, atol)
            t_fair = time.perf_counter() - t0
            t0 = time.perf_counter()
            f_naive = naive_baseline(system.pantograph, system.stiffness, contact, st.speed, st.dt, n, iw)
            t_naive = time.perf_counter() - t0
            fm = row["f_max_N"]
            naive_r.append(t_naive / t_ours)
            fair_r.append(t_fair / t_ours)
            fair_acc.append(abs(f_fair / fm - 1))
            rec.say(f"  {model} {v:5.0f} km/h: ours {t_ours * 1e3:6.1f} ms | naive {t_naive:6.2f} s "
                  f"({t_naive / t_ours:5.0f}x, f_max {abs(f_naive / fm - 1):.1e} off) | fair {t_fair:6.2f} s "
                  f"({t_fair / t_ours:5.0f}x, f_max {abs(f_fair / fm - 1):.1e} off)")
    gm = lambda r: float(np.exp(np.mean(np.log(r))))  # noqa: E731
    rec.say(f"speed-up per case: over the naive scipy script geometric mean {gm(naive_r):.0f}x (min {min(naive_r):.0f}x); "
          f"over the fair scipy baseline {gm(fair_r):.0f}x (min {min(fair_r):.0f}x) at f_max agreement "
          f"<= {max(fair_acc):.1e}")

    rec.save()


if __name__ == "__main__":
    main()
