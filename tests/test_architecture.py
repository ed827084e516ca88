"""The layers of the package and the directions of their imports:

physics (catenary, dynamics) <- models (the families) <- framework <- reports, studies <- commands <- cli
                                                                 framework <- browse (the page over a store) <- cli

Physics imports no framework library (Hydra, Optuna, joblib, Parquet, pandas); no layer
imports one above it (lazy imports inside functions count); reports and studies do not
import each other; what several layers share (errors, validation, hashing, paths, claims,
plotting) sits beside them and imports none of them.
"""
import ast
import sys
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


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports_of(path: Path, modules: set) -> set:
    """Modules of the package that ``path`` imports, at module level or inside functions (a
    lazy import hides a cycle at import time, not in the design)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if node.module:
                out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
    ancestors = {name.rsplit(".", i)[0] for i in range(1, name.count(".") + 1)}
    return {m for m in out if m in modules and m != name and m not in ancestors}


def test_package_has_no_import_cycle():
    files = [f for f in ROOT.rglob("*.py") if "conf" not in f.parts and "experiments" not in f.parts]
    modules = {_module_name(f) for f in files}
    graph = {_module_name(f): _imports_of(f, modules) for f in files}
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                cycle = stack[stack.index(n):] + [n]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_cycle_detector_can_fail(tmp_path, monkeypatch):
    pkg = tmp_path / "catstudy"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("from .a import x\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", pkg)
    with pytest.raises(AssertionError, match="import cycle"):
        test_package_has_no_import_cycle()


#: package prefix -> the catstudy packages it must never import
LAYERS = {
    "catstudy.catenary": ("catstudy.models", "catstudy.framework", "catstudy.reports", "catstudy.studies",
                          "catstudy.commands", "catstudy.cli", "catstudy.plotting", "catstudy.claims"),
    "catstudy.dynamics": ("catstudy.models", "catstudy.framework", "catstudy.reports", "catstudy.studies",
                          "catstudy.commands", "catstudy.cli", "catstudy.plotting", "catstudy.claims"),
    "catstudy.models": ("catstudy.framework", "catstudy.reports", "catstudy.studies", "catstudy.commands",
                        "catstudy.cli"),
    "catstudy.framework": ("catstudy.reports", "catstudy.studies", "catstudy.commands", "catstudy.cli", "catstudy.browse"),
    "catstudy.reports": ("catstudy.studies", "catstudy.commands", "catstudy.cli", "catstudy.browse"),
    "catstudy.studies": ("catstudy.reports", "catstudy.commands", "catstudy.cli", "catstudy.browse"),
    "catstudy.commands": ("catstudy.cli",),
    "catstudy.browse": ("catstudy.reports", "catstudy.studies", "catstudy.commands", "catstudy.cli"),
    "catstudy.startup": ("catstudy.models", "catstudy.framework", "catstudy.reports", "catstudy.studies",
                         "catstudy.commands", "catstudy.cli"),
    "catstudy.plotting": ("catstudy.models", "catstudy.framework", "catstudy.reports", "catstudy.studies",
                          "catstudy.commands", "catstudy.catenary", "catstudy.dynamics"),
    "catstudy.claims": ("catstudy.models", "catstudy.framework", "catstudy.reports", "catstudy.studies",
                        "catstudy.commands"),
}


def _graph(root=None):
    root = root or ROOT
    files = [f for f in root.rglob("*.py") if "conf" not in f.parts and "experiments" not in f.parts]
    modules = {_module_name(f) for f in files}
    return {_module_name(f): _imports_of(f, modules) for f in files}


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _violations(graph) -> list[str]:
    return [f"{m} -> {n}" for m, imports in sorted(graph.items()) for layer, banned in LAYERS.items()
            if _within(m, layer) for n in sorted(imports) if any(_within(n, b) for b in banned)]


def test_layers_import_only_downwards():
    graph = _graph()
    assert {"catstudy.models.base", "catstudy.framework.sweep", "catstudy.reports.paper",
            "catstudy.studies.optimize.design", "catstudy.commands"} <= set(graph)
    bad = _violations(graph)
    assert not bad, "imports against the layering: " + ", ".join(bad)


def test_the_framework_never_asks_which_model_it_holds():
    """No framework module names a model family: it calls the family interface only."""
    import re

    words = re.compile(r"\bis_fe\b|stiffness\W+name\W+==|== *[\"']fe[\"']|models\.(fe|oned)\b|build_fe|\bFEFamily\b|\bOneDofFamily\b")
    hits = [f"{f.name}: {m.group(0)}" for f in (ROOT / "framework").rglob("*.py") for m in words.finditer(f.read_text())]
    assert not hits, hits


def test_the_layer_check_can_fail(tmp_path, monkeypatch):
    pkg = tmp_path / "catstudy"
    (pkg / "framework").mkdir(parents=True)
    (pkg / "reports").mkdir()
    for f in (pkg / "__init__.py", pkg / "framework" / "__init__.py", pkg / "reports" / "__init__.py"):
        f.write_text("")
    (pkg / "reports" / "page.py").write_text("")
    (pkg / "framework" / "sweep.py").write_text("def f():\n    from ..reports import page\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", pkg)
    assert "catstudy.framework.sweep -> catstudy.reports.page" in _violations(_graph(pkg))


def _private_uses() -> list[str]:
    """Every use of another module's private name (``_name``, not dunder): ``from M import
    _name`` and ``m._name`` where ``m`` is a module of the package bound by an import. A
    private name is private to its module."""
    files = sorted(ROOT.rglob("*.py"))
    modules = {_module_name(f) for f in files}
    private = lambda n: n.startswith("_") and not n.startswith("__")  # noqa: E731
    out = []
    for f in files:
        name = _module_name(f)
        package = name if f.name == "__init__.py" else name.rsplit(".", 1)[0]
        tree = ast.parse(f.read_text())
        bound = {}  # local name -> module of the package
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                bound.update({(a.asname or a.name): a.name for a in node.names if a.name in modules})
            elif isinstance(node, ast.ImportFrom):
                base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
                mod = ".".join(base + ([node.module] if node.module else []))
                for a in node.names:
                    if f"{mod}.{a.name}" in modules:
                        bound[a.asname or a.name] = f"{mod}.{a.name}"
                    elif mod in modules and private(a.name):
                        out.append(f"{name}: from {mod} import {a.name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and private(node.attr) and isinstance(node.value, ast.Name):
                owner = bound.get(node.value.id)
                if owner is not None and owner != name:
                    out.append(f"{name}: {owner}.{node.attr}")
    return out


def test_no_private_name_is_used_outside_its_module():
    bad = _private_uses()
    assert not bad, "private names used outside their module: " + ", ".join(bad)


def test_the_private_name_check_can_fail(tmp_path, monkeypatch):
    pkg = tmp_path / "catstudy"
    (pkg / "framework").mkdir(parents=True)
    for f in (pkg / "__init__.py", pkg / "framework" / "__init__.py"):
        f.write_text("")
    (pkg / "framework" / "grid.py").write_text("def _flatten(d):\n    return d\n")
    (pkg / "framework" / "store.py").write_text("from .grid import _flatten\n")
    (pkg / "commands.py").write_text("def f():\n    from .framework import grid\n    return grid._flatten({})\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", pkg)
    assert _private_uses() == ["catstudy.commands: catstudy.framework.grid._flatten",
                                  "catstudy.framework.store: from catstudy.framework.grid import _flatten"]
