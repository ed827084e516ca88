"""Shared helpers of the benchmark scripts."""
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))


def compose(overrides=()):
    from hydra import compose as hcompose, initialize_config_dir
    from omegaconf import OmegaConf

    from catstudy.cli import CONF_DIR
    from catstudy.framework.schema import register

    register()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return OmegaConf.to_container(hcompose("catstudy", overrides=list(overrides)), resolve=True)
