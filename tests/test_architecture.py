"""The physics packages never import the framework (Hydra, Optuna, joblib, Parquet, pandas)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "catstudy"
FORBIDDEN = {"hydra", "omegaconf", "optuna", "joblib", "pyarrow", "pandas", "dask", "tqdm", "matplotlib"}


def _imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0 and node.module:
                yield node.module
            elif node.level >= 2 and (node.module or "").startswith("framework"):
                yield "catstudy.framework"


@pytest.mark.parametrize("package", ["catenary", "dynamics"])
def test_physics_does_not_import_the_framework(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    for f in files:
        for name in _imports(f):
            top = name.split(".")[0]
            assert top not in FORBIDDEN and not name.startswith("catstudy.framework"), f"{f}: imports {name}"
