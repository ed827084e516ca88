"""Benchmark: peak memory (VmHWM / ru_maxrss of the sweep process) of 1-dof sweeps of 10^3,
10^4 and 10^5 short cases through the CLI (SSNC, grid.pantograph.c1 x 500 speeds, 2 spans with
1 discarded, dt as default, store on, default parallel settings), and their wall time.

    python benchmarks/sweep_memory.py [counts, default 1000,10000,100000]
"""
import os
import subprocess
import sys
import tempfile

from _common import Record

SPEEDS = 500


def peak_rss_mib(cmd, cwd) -> tuple[float, float, str]:
    """(peak RSS [MiB], wall [s], stderr) of ``cmd`` run in a fresh child of a fresh Python
    (ru_maxrss of RUSAGE_CHILDREN is the largest child's: one child per measurement)."""
    probe = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
             "r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, time.perf_counter() - t, r.returncode); "
             "sys.stderr.write(r.stderr)")
    r = subprocess.run([sys.executable, "-c", probe, *cmd], cwd=cwd, capture_output=True, text=True, check=True)
    kib, wall, rc = r.stdout.split()
    assert rc == "0", r.stderr[-2000:]
    return int(kib) / 1024, float(wall), r.stderr


def main():
    counts = [int(c) for c in (sys.argv[1] if len(sys.argv) > 1 else "1000,10000,100000").split(",")]
    rec = Record("sweep_memory", "Peak memory of 1-dof sweeps of 10^3-10^5 cases")
    rec.say(f"SSNC, grid.pantograph.c1 x {SPEEDS} speeds (100-349.5 km/h), 2 spans (1 discarded), dt default, "
            f"store on, default parallel settings; load average {os.getloadavg()[0]:.1f} at the start")
    speeds = ",".join(f"{100 + 0.5 * i:g}" for i in range(SPEEDS))
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["CATSTUDY_CACHE_DIR"] = f"{tmp}/machine"
        for n in counts:
            c1 = ",".join(f"{60 + 120 * i / max(n // SPEEDS - 1, 1):.8g}" for i in range(n // SPEEDS))
            cmd = [sys.executable, "-m", "catstudy.cli", "sweep", "model=SSNC", f"grid.pantograph.c1=[{c1}]",
                   f"speeds_kmh=[{speeds}]", "simulation.spans=2", "simulation.transient_spans=1",
                   "parallel.progress=false", f"store.path={tmp}/store{n}", f"hydra.run.dir={tmp}/run{n}"]
            mib, wall, err = peak_rss_mib(cmd, tmp)
            said = [line for line in err.splitlines() if line.startswith("sweep:")]
            rec.say(f"  {n:7d} cases: peak RSS {mib:7.1f} MiB, {wall:6.1f} s ({n / wall:6.0f} cases/s; {said[:1]})")
            rec.value(f"peak_rss_mib_{n}", mib)
    rec.say(f"load average {os.getloadavg()[0]:.1f} at the end")
    rec.save()


if __name__ == "__main__":
    main()
