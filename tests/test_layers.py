"""The tree reads like the paper: each floor imports only what lies below it, no module imports its
own package or another in a circle, and nothing reads another object's private attributes, through
any expression."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "oi"

#: Floors, bottom to top: a package may import its own floor's modules and lower floors only.
FLOORS: dict[str, int] = {
    "errors": 0, "utils": 0, "planning": 0, "learn": 0,
    "envs": 1,
    "options": 2, "explorers": 2,
    "agents": 3,
    "runners": 4,
    "experiments": 5, "models": 5,
    "cli": 6,
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[str]:
    """Every ``oi`` module a file imports, at module level or inside functions (not under
    ``TYPE_CHECKING``)."""
    tree = ast.parse(path.read_text())
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped.update(id(n) for child in node.body for n in ast.walk(child))
    found = []
    package = _module_name(path).rsplit(".", 0 if path.name == "__init__.py" else 1)[0]
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "oi"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module or ""
            if module.split(".")[0] == "oi":
                found.append(module)
    return found


MODULES = {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _floor(module: str) -> int | None:
    parts = module.split(".")
    return FLOORS.get(parts[1]) if len(parts) > 1 else None


def test_every_package_has_a_floor() -> None:
    packages = {m.split(".")[1] for m in MODULES if m.count(".") >= 1}
    assert packages <= set(FLOORS), sorted(packages - set(FLOORS))


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _floor(m) is not None))
def test_no_import_runs_upward(module: str) -> None:
    own = _floor(module)
    upward = [m for m in _imports(MODULES[module]) if (_floor(m) or 0) > own]  # type: ignore[operator]
    assert not upward, f"{module} (floor {own}) imports {upward}"


def test_no_import_circles() -> None:
    graph = {m: {i for i in _imports(p) if i in MODULES and i != m} for m, p in MODULES.items()}
    # oi/__init__ re-exports the public API; a package's __init__ importing its own modules is
    # not a circle of concerns
    for m in graph:
        graph[m] = {i for i in graph[m] if not (m == "oi" or i == "oi" or m.startswith(i + "."))}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycle = [*stack[stack.index(nxt):], nxt]
                raise AssertionError(f"import circle: {' -> '.join(cycle)}")
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


#: Bases through which a private attribute may be read: the object itself, and the standard
#: library's public-by-use names (``argparse._SubParsersAction``, ``os._exit``, ``sys._getframe``).
OWN_BASES = ("self", "cls", "argparse", "os", "sys")
#: NamedTuple's public API.
PUBLIC_UNDERSCORED = ("_asdict", "_replace", "_fields", "_make")


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__") and name not in PUBLIC_UNDERSCORED


def private_reads(source: str, module: str) -> list[str]:
    """Private names read from another object (through any expression: ``a._x``, ``f()._x``,
    ``a.b._x``, ``xs[0]._x``) or imported from another module (``from m import _x``)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Attribute) and _is_private(node.attr):
            if not (isinstance(node.value, ast.Name) and node.value.id in OWN_BASES):
                found.append(f"{module}:{node.lineno} {ast.unparse(node)}")
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "oi":
            found += [f"{module}:{node.lineno} from {node.module} import {a.name}"
                      for a in node.names if _is_private(a.name)]
    return found


def own_package_imports(source: str, module: str) -> list[str]:
    """Names a module imports from a package it lies in (its ``__init__``), not submodules:
    ``from oi.agents import preset`` inside ``oi.agents.tabular.io`` runs the package's
    ``__init__`` from inside it, a circle waiting to happen. The top-level ``oi`` (the version, the
    environments' registration) is the library's front door and may be imported anywhere."""
    parts = module.split(".")
    ancestors = {".".join(parts[:i]) for i in range(2, len(parts))}
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module in ancestors:
            found += [f"{module}:{node.lineno} from {node.module} import {a.name}" for a in node.names
                      if f"{node.module}.{a.name}" not in MODULES]
        elif isinstance(node, ast.Import):
            found += [f"{module}:{node.lineno} import {a.name}" for a in node.names if a.name in ancestors]
    return found


def test_no_private_attribute_of_another_object_is_read() -> None:
    offenders = [f for module, path in MODULES.items() for f in private_reads(path.read_text(), module)]
    assert not offenders, offenders


def test_no_module_imports_its_own_package() -> None:
    offenders = [f for module, path in MODULES.items() if path.name != "__init__.py"
                 for f in own_package_imports(path.read_text(), module)]
    assert not offenders, offenders


@pytest.mark.parametrize("source", [
    "x = obj._hidden", "x = make()._hidden", "x = a.b._hidden", "x = xs[0]._hidden",
    "from oi.agents.config import _typed",
])
def test_private_reads_are_caught(source: str) -> None:
    assert private_reads(source, "oi.example")


@pytest.mark.parametrize("source", ["x = self._mine", "x = cls._mine", "x = p._replace(a=1)",
                                    "x = obj.__name__"])
def test_own_and_public_reads_pass(source: str) -> None:
    assert not private_reads(source, "oi.example")


def test_own_package_imports_are_caught() -> None:
    assert own_package_imports("from oi.agents import preset", "oi.agents.tabular.io")
    assert own_package_imports("import oi.agents.tabular", "oi.agents.tabular.io")
    assert not own_package_imports("from oi.agents.tabular import kernels", "oi.agents.tabular.io")
    assert not own_package_imports("from oi.agents.config import preset", "oi.agents.tabular.io")
