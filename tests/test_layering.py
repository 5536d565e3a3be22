"""The package imports one way: profiles -> track -> contact -> conicity/stress -> design -> optimize/dynamics
-> problem -> cli (the BRIEF's layering). A module may import its own layer or any layer below, never above."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "rpo"
#: rank of each layered sub-package/module (a ``package.module`` key ranks one module of a package that spans
#: layers); the helpers outside the chain (plotting, plausibility, wear, rundir) are not ranked, so neither their
#: imports nor imports of them are checked
LAYERS = {
    "errors": 0,
    "profiles": 1,
    "track": 2,
    "contact": 3,
    "conicity": 4,
    "stress": 4,
    "design": 5,
    # the wheel population: its definition beside the profiles, its verification above contact/conicity/stress
    "population.fleet": 1,
    "population": 5,
    "optimize": 6,
    "dynamics": 6,
    "grinding": 6,
    "life": 6.5,  # above dynamics (creep forces) and wear, below problem
    "problem": 7,
    "cli": 8,
}


def _module(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, source: str) -> list[tuple[int, str]]:
    """(line, imported module) of every import in ``source`` (the text of ``path``), relative imports resolved."""
    mod = _module(path)
    package = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            name = ".".join(base + ([node.module] if node.module else []))
            if name == "rpo":  # `from rpo import plotting`
                found += [(node.lineno, f"rpo.{a.name}") for a in node.names]
            else:
                found.append((node.lineno, name))
    return found


def _rank(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "rpo" or len(parts) < 2:
        return None
    return LAYERS.get(".".join(parts[1:3]), LAYERS.get(parts[1]))


def _upward(path: Path, source: str) -> list[str]:
    own = _rank(_module(path))
    return [f"{path.name}:{line} imports {m}" for line, m in _imports(path, source) if (_rank(m) or -1) > own]


def test_the_checker_sees_absolute_relative_and_package_imports_upward() -> None:
    fake = PACKAGE / "contact" / "fake.py"
    source = "import numpy\nfrom rpo.track import SIDES\nfrom rpo.design.pipeline import rrd_error\n"
    source += "from ..design import splice\nfrom . import sweep\nfrom rpo import problem\nimport rpo.cli\n"
    assert _upward(fake, source) == [
        "fake.py:3 imports rpo.design.pipeline",
        "fake.py:4 imports rpo.design",
        "fake.py:6 imports rpo.problem",
        "fake.py:7 imports rpo.cli",
    ]
    fleet = PACKAGE / "population" / "fleet.py"
    assert _upward(fleet, "from rpo.profiles.profile import Profile\nfrom rpo.population.verify import x\n") == [
        "fleet.py:2 imports rpo.population.verify"
    ]


RANKED = sorted(p for p in PACKAGE.rglob("*.py") if _rank(_module(p)) is not None)


@pytest.mark.parametrize("path", RANKED, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_layer_above_its_own(path: Path) -> None:
    assert not _upward(path, path.read_text(encoding="utf-8"))


def _graph() -> dict[str, set[str]]:
    """Module -> the rpo modules it imports (function-level imports included: a cycle is a cycle either way).

    ``from package import name`` depends on the module ``package.name`` where there is one, else on the package.
    """
    modules = {_module(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for mod, path in modules.items():
        own = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                parent = own[: len(own) - node.level + 1] if node.level else []
                base = ".".join(parent + ([node.module] if node.module else []))
                names = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            else:
                continue
            for name in names:
                while name and name not in modules:  # `import rpo.x.y.f`-like names: their module
                    name = name.rpartition(".")[0]
                if name and name != mod and name != "rpo":
                    deps.add(name)
        graph[mod] = deps
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_sees_a_cycle_through_three_modules() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def test_no_import_cycle_between_modules() -> None:
    """Not even through an import inside a function (rpo/problem/dynamics.py and run.py had one)."""
    assert _cycles(_graph()) == []
