"""``catstudy <command> [hydra overrides]``: stiffness | simulate | sweep | report | optimize.

Each command composes ``conf/catstudy.yaml`` with Hydra (``-m`` for multirun works as
usual) and writes into Hydra's run directory (``hydra.run.dir=DIR``).
"""
from __future__ import annotations

import sys
from pathlib import Path

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")
USAGE = """usage: catstudy {stiffness,simulate,sweep,report,optimize} [hydra overrides] [-m]

  stiffness   nonsmooth k(x) of the catenary and its Eq. 10 fit (stiffness.parquet, Fig. 4)
  simulate    one case, e.g. model=NSWC speed_kmh=210 (timeseries.parquet, stats.json, PNG)
  sweep       a grid, e.g. model=SSNC speeds_kmh=[100,150,250,320] (sweep.parquet + store)
  report      the paper report (reports/paper/)
  optimize    an Optuna study over pantograph designs
"""


def _commands():
    from .framework import commands

    return {"stiffness": commands.stiffness, "simulate": commands.simulate, "sweep": commands.sweep,
            "report": commands.report, "optimize": commands.optimize}


def run_command(name: str, cfg) -> None:
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    from .errors import ConvergenceError, ParameterError

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    d = OmegaConf.to_container(cfg, resolve=True)
    try:
        _commands()[name](d, out_dir)
    except ParameterError as e:
        print(f"catstudy {name}: invalid configuration: {e}", file=sys.stderr)
        sys.exit(2)
    except ConvergenceError as e:
        print(f"catstudy {name}: {e}", file=sys.stderr)
        sys.exit(3)


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE)
        return
    name = argv.pop(0)
    if name not in ("stiffness", "simulate", "sweep", "report", "optimize"):
        print(f"catstudy: unknown command {name!r}\n{USAGE}", file=sys.stderr)
        sys.exit(2)
    import hydra

    from .framework.grid import limit_blas_threads
    from .framework.schema import register

    limit_blas_threads()
    register()
    # grid.<param>=[...] adds keys to an open dict: let users omit Hydra's "++"
    argv = [("++" + a) if a.startswith("grid.") else a for a in argv]
    if name == "optimize" and not any(a.startswith(("optimize=", "experiment=")) for a in argv):
        argv.insert(0, "optimize=pantograph")
    if name == "report" and not any(a.startswith("experiment=") for a in argv):
        argv.insert(0, "experiment=paper")
    sys.argv = [f"catstudy-{name}", *argv, f"hydra.job.name={name}"]

    @hydra.main(config_path=CONF_DIR, config_name="catstudy", version_base="1.3")
    def _app(cfg):
        run_command(name, cfg)

    _app()


if __name__ == "__main__":
    main()
