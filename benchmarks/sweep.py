"""Benchmark: the paper sweep, 4 models x 81 speeds (50-450 km/h by 5), 20 spans with 10
discarded, dt = 1e-4 s, on one core; and per case against a scipy solve_ivp baseline.

Prints cold (JIT compile into an empty numba cache, in a fresh process) and warm (second
process, cache loaded) start-up, the warm wall time of the sweep, integration steps per
second per core, and the speed-up per case over two scipy solve_ivp baselines on a subset
of speeds, both RK45 (rtol 1e-6, atol 1e-9) with event location at contact changes and
output at the same instants:
  * "scipy": the per-case script a user writes, the right-hand side of Eq. 9 in plain
    Python/numpy (written here, independently of catstudy's kernel);
  * "scipy+jit": solve_ivp driving catstudy's compiled right-hand side (the reference
    integrator of the tests, at the looser tolerance).

    python benchmarks/sweep.py [--baseline-speeds 100,250,400]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from _common import REPO, compose

STARTUP = ("import time; t=time.perf_counter(); from catstudy.framework.grid import warm_up; warm_up(); "
           "print(time.perf_counter()-t)")


def startup_seconds(cache_dir):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", STARTUP], env=env, capture_output=True, text=True, cwd=REPO, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def python_baseline(pan, prof, contact, V, dt, n_steps, i_window, rtol=1e-6, atol=1e-9):
    """Eq. 9 with m_c = c_c = F_c = 0 (the paper's case): head + frame, catenary spring at
    the head while in contact; Lagrange contact by events. Returns (f_max, f_p2p)."""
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
    y1, y2 = np.linalg.solve([[k1 + ks0, -k1], [-k1, k1 + k2]], [0.0, F2])  # static equilibrium at x = 0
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
    f = force[i_window:]
    return f.max(), f.max() - f.min()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline-speeds", default="100,250,400")
    args = ap.parse_args()
    from catstudy.dynamics.reference import simulate_reference
    from catstudy.framework import build, grid
    from catstudy.framework.sweep import prepare, profiles_for

    with tempfile.TemporaryDirectory() as cache:
        cold = startup_seconds(cache)
        warm = startup_seconds(cache)
    print(f"kernel start-up: cold (compile into empty cache) {cold:.2f} s, warm (second process) {warm:.2f} s")

    cfg = compose(["experiment=paper_sweep", "parallel.progress=false"])
    cases = prepare(cfg)
    t0 = time.perf_counter()
    profiles, _ = profiles_for(cases)
    t_prof = time.perf_counter() - t0
    grid.warm_up()
    t0 = time.perf_counter()
    results = grid.run_chunk(cases, profiles)
    wall = time.perf_counter() - t0
    steps = sum(r["steps"] for r, _ in results)
    print(f"paper sweep: {len(cases)} cases, {steps / 1e6:.1f} M RK4 steps; stiffness profiles {t_prof:.2f} s")
    print(f"warm wall time on 1 core: {wall:.2f} s  ->  {steps / wall / 1e6:.2f} M steps/s per core, "
          f"{wall / len(cases) * 1e3:.1f} ms per case")

    speeds = [float(v) for v in args.baseline_speeds.split(",")]
    by_key = {(r["model"], r["speed_kmh"]): (c, r) for c, (r, _) in zip(cases, results)}
    ratios, ratios_jit = [], []
    print("per case: ours (RK4 dt=1e-4, compiled) against solve_ivp RK45 rtol=1e-6 atol=1e-9 with events:")
    for model in ("SSNC", "NSWC"):
        for v in speeds:
            case, row = by_key[(model, v)]
            x, k, period, label = profiles[case["profile_key"]]
            from catstudy.dynamics.profile import StiffnessProfile

            system = build.system(case, StiffnessProfile(x, k, period, label))
            settings = build.settings(case)
            t0 = time.perf_counter()
            ours = grid.run_case(case, StiffnessProfile(x, k, period, label))[0]
            t_ours = time.perf_counter() - t0
            t0 = time.perf_counter()
            ref = simulate_reference(system, settings, rtol=1e-6, atol=1e-9, method="RK45")
            t_jit = time.perf_counter() - t0
            n_steps, i_window = grid.step_counts(settings, period)
            t0 = time.perf_counter()
            fmax_py, _ = python_baseline(system.pantograph, system.stiffness, model.endswith("WC"), settings.speed,
                                         settings.dt, n_steps, i_window)
            t_py = time.perf_counter() - t0
            ratios.append(t_py / t_ours)
            ratios_jit.append(t_jit / t_ours)
            print(f"  {model} {v:5.0f} km/h: ours {t_ours * 1e3:6.1f} ms | scipy {t_py:6.2f} s ({t_py / t_ours:5.0f}x) | "
                  f"scipy+jit {t_jit:5.2f} s ({t_jit / t_ours:4.0f}x) | f_max ours {ours['f_max_N']:.2f} N, "
                  f"scipy {fmax_py:.2f} N, scipy+jit {ref.stats['f_max_N']:.2f} N")
    gm = lambda r: np.exp(np.mean(np.log(r)))  # noqa: E731
    print(f"speed-up per case over the scipy baseline: geometric mean {gm(ratios):.0f}x, min {min(ratios):.0f}x "
          f"(goal >= 100x); over scipy+jit: geometric mean {gm(ratios_jit):.0f}x, min {min(ratios_jit):.0f}x")


if __name__ == "__main__":
    main()
