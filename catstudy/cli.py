"""``catstudy <command> [hydra overrides] [-m]``.

Commands that compute (stiffness, simulate, sweep, report, optimize, assess) compose
``conf/catstudy.yaml`` with Hydra (``-m`` for multirun, anywhere on the line) and write into
Hydra's run directory (``hydra.run.dir=DIR``); ``store`` inspects a result store, ``browse``
serves a page over one.
"""
from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

HYDRA_COMMANDS = ("stiffness", "simulate", "sweep", "report", "optimize", "assess", "sensitivity")
USAGE = """usage: catstudy {stiffness,simulate,sweep,report,optimize,assess,sensitivity} [key=value ...] [-m]
       catstudy <command> --help       its config groups, presets, main keys and examples
       catstudy store [list|verify|compact] [STORE_PATH]
       catstudy browse [STORE_PATH] [--port N]
       catstudy --version

  stiffness   nonsmooth k(x) of the catenary and its Eq. 10 fit (stiffness.parquet, Fig. 4)
  simulate    one case, e.g. model=NSWC speed_kmh=210 (timeseries.parquet, stats.json, PNG)
  sweep       a grid, e.g. model=SSNC speeds_kmh=[100,150,250,320] (sweep.parquet + store)
  report      the paper report (reports/paper/), or experiment=NAME for another report
  optimize    an Optuna study over pantograph designs (or experiment=calibrate_catenary)
  assess      the EN 50367 / TSI assessment table of a stored sweep
  sensitivity a global sensitivity analysis (SALib: Sobol, Morris), e.g. experiment=sensitivity_pantograph
  store       list the experiments of a store (rows, physics versions), verify every part,
              or compact its small part files into a few large ones
  browse      a local web page over a store: plots, filters, the rows, verdicts, time series
"""


def _commands():
    from . import commands

    return {name: getattr(commands, name) for name in HYDRA_COMMANDS}


def run_command(name: str, cfg: dict, out_dir: Path) -> None:
    """Run a command on its resolved config; every refusal and interrupt is one line."""
    from .errors import ConvergenceError, ParameterError
    from .framework.execute import SweepInterrupted, WorkerVersionError

    try:
        _commands()[name](cfg, out_dir)
    except ParameterError as e:
        _refuse(name, e)
    except (ConvergenceError, WorkerVersionError) as e:
        print(f"catstudy {name}: {e}", file=sys.stderr)
        sys.exit(3)
    except SweepInterrupted as e:
        print(f"interrupted: {e.saved} cases saved, rerun to resume", file=sys.stderr)
        sys.exit(130)
    except KeyboardInterrupt:  # also SIGTERM, as execute.Terminated
        print("interrupted: nothing to save, rerun to resume", file=sys.stderr)
        sys.exit(130)


def _refuse(name: str, error) -> None:
    print(f"catstudy {name}: invalid configuration: {error}", file=sys.stderr)
    sys.exit(2)


def _run_once(name: str, argv: list[str], start) -> None:
    """One run (no -m): compose once (``start``, a :class:`catstudy.startup.StartUp`: in a
    forked child while this process loads the command), run, then record the composed
    configuration in ``<run dir>/.hydra/`` as Hydra would. A refused run writes nothing."""
    from .errors import ParameterError

    try:
        run = start.composed(_commands)  # the command and the physics it runs, beside the child
    except ParameterError as e:
        _refuse(name, e)
    try:
        run_command(name, run.task, run.out_dir)
    finally:
        if run.out_dir.is_dir():  # the command wrote something: record how it was configured
            _record(run.out_dir, run.record)


def _record(out_dir: Path, record: dict) -> None:
    from .framework.store import atomic_write_text

    for rel, text in record.items():
        atomic_write_text(text, out_dir / rel)


def _run_multirun(name: str, argv: list[str]) -> None:
    """Hydra's multirun (launchers, sweepers), after the first job's overrides composed."""
    import hydra

    from .configuration import compose_config, first_job_overrides
    from .errors import ParameterError
    from .paths import conf_dir

    overrides = hydra_argv(name, argv)
    swept = [o for o in overrides if o not in ("-m", "--multirun")]
    try:
        first = compose_config(first_job_overrides(swept), job_name=name)
    except ParameterError as e:
        _refuse(name, e)
    share_cores_among_jobs(first.hydra.launcher, swept)
    sys.argv = [f"catstudy-{name}", *overrides]

    @hydra.main(config_path=str(conf_dir()), config_name="catstudy", version_base="1.3")
    def _app(cfg):
        from hydra.core.hydra_config import HydraConfig
        from omegaconf import OmegaConf

        run_command(name, OmegaConf.to_container(cfg, resolve=True), Path(HydraConfig.get().runtime.output_dir))

    try:
        _app()
    except KeyboardInterrupt:
        from .framework.execute import stop_workers

        stop_workers()
        print(f"interrupted: the multirun stopped; the cases its jobs finished are in the store, rerun to resume",
              file=sys.stderr)
        sys.exit(130)


def share_cores_among_jobs(launcher, overrides: list[str]) -> None:
    """The joblib launcher runs a multirun's jobs in processes at once: tell them how many
    (:data:`~.framework.execute.SHARING_PROCESSES_ENV`, inherited by its workers) so that a
    sweep's parallel.n_jobs=-1 takes its share of the cores, not all of them."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from .framework.execute import SHARING_PROCESSES_ENV, cores, sharing_processes

    if "joblib" not in str(launcher.get("_target_", "")).lower():
        return
    jobs = 1
    for o in OverridesParser.create().parse_overrides(overrides):
        if o.is_sweep_override():
            jobs *= len(list(o.sweep_string_iterator()))
    n = int(launcher.get("n_jobs", -1))
    at_once = min(jobs, cores() + 1 + n if n < 0 else n)  # joblib's n_jobs: -1 every core, -2 all but one
    os.environ[SHARING_PROCESSES_ENV] = str(max(1, at_once) * sharing_processes())


def _has(argv, key: str) -> bool:
    return any(a.lstrip("+").startswith(key + "=") for a in argv)


def hydra_argv(name: str, argv: list[str]) -> list[str]:
    """The argument list handed to Hydra: catstudy's own overrides first (so that ``-m`` may
    stand anywhere), then the user's."""
    from .paths import searchpath_override

    # grid.<param>=[...] adds keys to an open dict: let users omit Hydra's "++"
    user = [("++" + a) if a.startswith("grid.") else a for a in argv]
    extra = [a for a in user if a.startswith("hydra.searchpath=")]  # Hydra takes one: merge the user's into ours
    user = [a for a in user if a not in extra]
    ours = [searchpath_override(*[e.split("=", 1)[1].strip("[]") for e in extra]), f"hydra.job.name={name}"]
    # to the microsecond: runs a second apart (start-up takes less) get folders of their own
    if not _has(user, "hydra.run.dir"):
        ours.append(f"hydra.run.dir=outputs/{name}/${{now:%Y-%m-%d_%H-%M-%S-%f}}")
    if not _has(user, "hydra.sweep.dir"):
        ours.append(f"hydra.sweep.dir=multirun/{name}/${{now:%Y-%m-%d_%H-%M-%S-%f}}")
    if name == "optimize" and not (_has(user, "optimize") or _has(user, "experiment")):
        ours.append("optimize=pantograph")
    if name == "report" and not _has(user, "experiment"):
        ours.append("experiment=paper")
    flags, rest, takes_value = [], [], ("--cfg", "-c", "--package", "-p")
    i = 0
    while i < len(user):  # argparse: Hydra's flags (and their values) before the overrides
        a = user[i]
        if a.startswith("-"):
            flags.append(a)
            if a in takes_value and i + 1 < len(user):
                i += 1
                flags.append(user[i])
            elif a in ("--info", "-i"):  # an optional value: given, or Hydra's default, never our next override
                has_value = i + 1 < len(user) and user[i + 1] in INFO_CHOICES
                flags.append(user[i + 1] if has_value else "all")
                i += has_value
        else:
            rest.append(a)
        i += 1
    return flags + ours + rest


INFO_CHOICES = ("all", "config", "defaults", "defaults-tree", "plugins", "searchpath")  #: Hydra's --info values


def _quiet_resource_tracker() -> None:
    """An interrupted pool leaves its semaphores to multiprocessing's resource tracker,
    which unlinks them at exit and warns about each ("leaked semaphore objects to clean
    up"): after the interrupt line, that warning would be the run's last words. The tracker
    is a child process that inherits the environment, so the filter goes there."""
    import os

    quiet = "ignore:resource_tracker:UserWarning"
    current = os.environ.get("PYTHONWARNINGS", "")
    if quiet not in current:
        os.environ["PYTHONWARNINGS"] = f"{current},{quiet}" if current else quiet


def main(argv=None) -> None:
    """The ``catstudy`` command. As the process's entry point (``argv`` from ``sys.argv``) it
    leaves what start-up loaded frozen until the process exits (a last collection over it
    would cost 0.1 s); called with ``argv`` (in-process), it leaves the garbage collector as
    it found it."""
    in_process = argv is not None
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE)
        return
    if argv[0] in ("-V", "--version"):
        from . import __version__

        print(f"catstudy {__version__}")
        return
    name = argv.pop(0)
    if name == "store":
        from .framework.store_cli import main as store_main

        sys.exit(store_main(argv))
    if name == "browse":
        from .browse.cli import main as browse_main

        sys.exit(browse_main(argv))
    if name not in HYDRA_COMMANDS:
        print(f"catstudy: unknown command {name!r}\n{USAGE}", file=sys.stderr)
        sys.exit(2)
    if any(a in ("-h", "--help") for a in argv):
        from .configuration import command_help

        print(command_help(name))
        return
    from .startup import StartUp, limit_blas_threads

    limit_blas_threads()
    _quiet_resource_tracker()
    multirun = any(a in ("-m", "--multirun") for a in argv)
    inspect = any(a.startswith(("--cfg", "-c", "--info", "--shell-completion", "--package", "-p", "--resolve"))
                  or a == "-i" for a in argv)
    start = None if multirun or inspect else StartUp(name, hydra_argv(name, argv), argv)  # before heavy imports
    try:
        from .framework.execute import raise_terminated

        signal.signal(signal.SIGTERM, raise_terminated)
        if multirun:
            _run_multirun(name, argv)
        elif inspect:
            _hydra_flags(name, argv)  # Hydra's own inspection flags
        else:
            _run_once(name, argv, start)
    finally:
        if start is not None:
            start.close(unfreeze=in_process)


def _hydra_flags(name: str, argv: list[str]) -> None:
    import hydra

    from .framework.schema import register
    from .paths import conf_dir

    register()
    sys.argv = [f"catstudy-{name}", *hydra_argv(name, argv)]

    @hydra.main(config_path=str(conf_dir()), config_name="catstudy", version_base="1.3")
    def _app(cfg):  # pragma: no cover - Hydra prints and exits before a job runs
        pass

    _app()


if __name__ == "__main__":
    main()
