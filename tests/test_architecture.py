"""The package's architecture: imports point one way, modules stay small, templates/ holds templates.

The import graph is read from the source (every import statement, lazy ones inside functions too), not
from an import at run time: an edge goes from a module to the module it names (for ``from pkg import
name``, ``pkg.name`` when that is a module, else ``pkg``); importing a submodule adds no edge to its
parent packages.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "vangogh_codegen"
MAX_LINES = 600


@dataclass(frozen=True)
class Import:
    source: str  # the importing module
    target: str  # the module imported
    line: int
    lazy: bool  # inside a function body


def _module_name(path: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    is_package = parts[-1] == "__init__"
    return ".".join(parts[:-1] if is_package else parts), is_package


@cache
def modules() -> dict[str, tuple[Path, bool]]:
    """Module name -> (file, is a package), for every module of the package."""
    out = {}
    for path in sorted((ROOT / PACKAGE).rglob("*.py")):
        name, is_package = _module_name(path)
        out[name] = (path, is_package)
    return out


def _lazy_lines(tree: ast.AST) -> set[int]:
    """Line numbers of the import statements inside a function body."""
    return {
        node.lineno
        for fn in ast.walk(tree) if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
        for node in ast.walk(fn) if isinstance(node, (ast.Import, ast.ImportFrom))
    }


@cache
def imports() -> tuple[Import, ...]:
    """Every import of a package module by a package module."""
    mods = modules()
    out: list[Import] = []
    for name, (path, is_pkg) in mods.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        lazy = _lazy_lines(tree)
        package = name if is_pkg else name.rpartition(".")[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base_name = ".".join(base + ([node.module] if node.module else []))
                else:
                    base_name = node.module or ""
                targets = [f"{base_name}.{a.name}" if f"{base_name}.{a.name}" in mods else base_name
                           for a in node.names]
            else:
                continue
            for target in dict.fromkeys(targets):
                if target == PACKAGE or target.startswith(PACKAGE + "."):
                    assert target in mods, f"{path}:{node.lineno} imports {target}, which is not a module"
                    out.append(Import(name, target, node.lineno, node.lineno in lazy))
    return tuple(out)


def graph() -> dict[str, set[str]]:
    g: dict[str, set[str]] = {name: set() for name in modules()}
    for imp in imports():
        if imp.target != imp.source:
            g[imp.source].add(imp.target)
    return g


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``g`` as [a, b, ..., a], or None (depth-first search, colours)."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(g[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(g):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def layer(module: str) -> str:
    """``vangogh_codegen.results.series`` -> ``results``; the package itself -> ``""``."""
    return module.split(".")[1] if "." in module else ""


def _crossing(source_layer: str) -> list[Import]:
    """Imports from ``source_layer`` into other layers."""
    return [i for i in imports() if layer(i.source) == source_layer and layer(i.target) != source_layer]


def _fmt(found: list[Import]) -> str:
    return "; ".join(f"{i.source}:{i.line} -> {i.target}{' (lazy)' if i.lazy else ''}" for i in found)


# ----------------------------------------------------------------------------------------------
# The import graph
# ----------------------------------------------------------------------------------------------


def test_the_graph_is_read():
    """The reader sees the package (sanity check of the AST walk, relative imports resolved)."""
    edges = {(i.source, i.target) for i in imports()}
    assert ("vangogh_codegen.results.result", "vangogh_codegen.results.outputs") in edges  # from .outputs
    assert ("vangogh_codegen.model.layout", "vangogh_codegen.model.naming") in edges  # from . import naming
    assert any(i.lazy for i in imports())


def test_no_import_cycle():
    cycle = find_cycle(graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_find_cycle_finds_one():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


@pytest.mark.parametrize(
    "source, allowed",
    [
        ("model", set()),
        ("results", {"model", "units"}),
        ("symbolic", {"model"}),
    ],
)
def test_layer_imports(source, allowed):
    """``model`` imports nothing of the package; ``results`` only model/units; ``symbolic`` only model."""
    bad = [i for i in _crossing(source) if layer(i.target) not in allowed]
    assert not bad, f"{source} may import only {sorted(allowed) or 'nothing of the package'}: {_fmt(bad)}"


def test_runtime_does_not_import_symbolic_or_codegen():
    """Only the SymPy backend of ``runtime/dynamics.py`` reaches ``symbolic``, lazily (inside a function)."""
    up = [i for i in _crossing("runtime") if layer(i.target) in ("symbolic", "codegen")]
    allowed = [i for i in up if i.source == f"{PACKAGE}.runtime.dynamics" and i.lazy
               and layer(i.target) == "symbolic"]
    bad = [i for i in up if i not in allowed]
    assert not bad, f"runtime imports symbolic/codegen: {_fmt(bad)}"


def _external(top: str) -> list[tuple[str, int, bool]]:
    """(module, line, lazy) of every import of the third-party package ``top``."""
    out = []
    for name, (path, _) in modules().items():
        tree = ast.parse(path.read_text())
        lazy = _lazy_lines(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            else:
                continue
            if any(n == top or n.startswith(top + ".") for n in names):
                out.append((name, node.lineno, node.lineno in lazy))
    return out


def test_sympy_and_matplotlib_stay_in_their_layers():
    """SymPy in symbolic/codegen (and lazily in the SymPy backend of dynamics.py); matplotlib in report."""
    sympy = [(m, n) for m, n, lazy in _external("sympy") if layer(m) not in ("symbolic", "codegen")
             and not (m == f"{PACKAGE}.runtime.dynamics" and lazy)]
    mpl = [(m, n) for m, n, _ in _external("matplotlib") if layer(m) != "report"]
    assert not sympy, f"SymPy imported outside symbolic/codegen: {sympy}"
    assert not mpl, f"matplotlib imported outside report: {mpl}"


def test_nothing_imports_the_cli():
    # ``python -m vangogh_codegen`` (__main__) is the CLI's entry point, not a layer below it
    bad = [i for i in imports() if layer(i.target) == "cli" and layer(i.source) != "cli"
           and i.source != f"{PACKAGE}.__main__"]
    assert not bad, f"the CLI is the top layer: {_fmt(bad)}"


# ----------------------------------------------------------------------------------------------
# Module size and the templates folder
# ----------------------------------------------------------------------------------------------

#: every hand-written Python file of the repository (generated/ holds none; build/ and .venv are not ours)
HAND_WRITTEN = ("vangogh_codegen", "tests", "benchmarks", "examples", "tools")


def _python_modules() -> list:
    paths = sorted(p for d in HAND_WRITTEN for p in (ROOT / d).rglob("*.py") if "__pycache__" not in p.parts)
    assert len(paths) > 60, "the repository's Python files were not found"
    return [pytest.param(p, id=p.relative_to(ROOT).as_posix()) for p in paths]


@pytest.mark.parametrize("path", _python_modules())
def test_module_is_small(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(ROOT)} has {n} lines (> {MAX_LINES}): split it"


def _template_files() -> list:
    paths = sorted(p for p in (ROOT / "templates").rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    return [pytest.param(p, id=p.relative_to(ROOT / "templates").as_posix()) for p in paths]


@pytest.mark.parametrize("path", _template_files())
def test_templates_holds_templates_only(path):
    assert path.suffix == ".jinja", f"{path.relative_to(ROOT)} is not a Jinja template: it belongs elsewhere"


def test_every_package_travels_in_the_wheel():
    """pyproject.toml's package list is every package folder of vangogh_codegen (a new package missing
    from it would be absent from the wheel), plus the generated tree and the templates."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {name for name, (_, is_pkg) in modules().items() if is_pkg}
    assert listed == found | {f"{PACKAGE}._generated", f"{PACKAGE}._templates"}
