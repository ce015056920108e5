"""The tree reads like the paper: each floor imports only what lies below it, no module imports
another in a circle, and nothing reads another object's private attributes."""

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


def test_no_private_attribute_of_another_object_is_read() -> None:
    # ``argparse._SubParsersAction`` and friends: the standard library's own public-by-use names
    offenders = []
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Attribute)
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
                and node.attr not in ("_asdict", "_replace", "_fields")  # NamedTuple's public API
                and isinstance(node.value, ast.Name)
                and node.value.id not in ("self", "cls", "argparse", "os", "sys")
            ):
                offenders.append(f"{module}:{node.lineno} {node.value.id}.{node.attr}")
    assert not offenders, offenders
