"""The folder layout is the architecture: this test keeps the arrows going one way.

It reads every module of ``hrc_bridge`` with :mod:`ast` (no imports are executed), builds the graph of
the package's own imports and checks:

1. no cycle between packages (a package is a folder directly under ``hrc_bridge/``, or a top-level
   module), counting imports wherever they stand;
2. no forbidden arrow (``FORBIDDEN``): the planner is a pure library, messages know no transport, the
   transport knows none of the rooms built on it, and nothing imports a command-line module;
3. imports stand at the top of modules: an import inside a function or class body is allowed only
   for the modules listed in ``LAZY_ALLOWED`` (the one place that lists them, each with its reason:
   optional heavy dependencies, and the few modules whose import must wait).
   The imports not yet moved are counted against ``IN_FUNCTION_BUDGET``: the test fails when the
   count grows; lower the budget as they move, down to 0.
"""

from __future__ import annotations

import ast
import itertools
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "hrc_bridge"

#: (from package, to package): arrows that must not exist
FORBIDDEN: list[tuple[str, set[str]]] = [
    ("planner", {"transport", "baxter", "vision", "bag", "session", "controller", "launch", "actionlib"}),
    ("msg", {"transport", "actionlib", "rospy"}),
    ("transport", {"bag", "planner", "baxter", "vision", "session", "controller", "launch"}),
]

#: modules that may be imported inside a function (a name here covers its submodules): optional or
#: heavy dependencies needed by few code paths, and the modules whose import has to wait for a reason
LAZY_ALLOWED: set[str] = {
    "yaml",  # every rospy process would load it at start-up, for the text form only tools print
    "cv2",  # OpenCV, the heaviest import: of the bag tools only `bag export` of images needs it
    "pybullet",
    "pybullet_data",
    "example_robot_data",
    "matplotlib",
    "dask",
    "distributed",
    "mcap",
    "mcap_ros1",
    "roslibpy",
    "cbor2",
    "websockets",
    # they load pybullet, which prints its build time on stderr when imported: action-provider imports
    # them once its arguments are checked, so that a usage error stays one line
    # (tests/baxter/test_baxter_process.py::test_bad_command_line)
    "hrc_bridge.baxter.actions",
    "hrc_bridge.baxter.model",
    "hrc_bridge.baxter.robot_node",
}


#: in-function imports (of modules not in LAZY_ALLOWED) still to move to module tops; only ever lowered
IN_FUNCTION_BUDGET = 10


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {
        _module_name(p): p
        for p in ROOT.rglob("*.py")
        if "definitions" not in p.parts
    }


def _resolve(module: str, node: ast.ImportFrom, is_package: bool) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def _statements(module: str, path: Path) -> list[tuple[str, list[str], bool, int]]:
    """(module imported from, the names it imports, at top level, line) for every import in ``path``.

    ``import a.b`` names ``a.b``; ``from a import b`` names ``a.b`` (a module or an attribute).
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    top = set()
    for node in tree.body:
        if isinstance(node, ast.If):  # `if TYPE_CHECKING:` and platform switches count as top level
            top.update(id(n) for n in ast.walk(node))
        top.add(id(node))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, [alias.name], id(node) in top, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, node, path.name == "__init__.py")
            found.append((target, [f"{target}.{alias.name}" for alias in node.names], id(node) in top,
                          node.lineno))
    return found


def _imports(module: str, path: Path) -> list[tuple[str, bool, int]]:
    """(imported module, at top level, line) for every import in ``path``."""
    found = []
    for target, names, top, line in _statements(module, path):
        found.append((target, top, line))
        found += [(name, top, line) for name in names if name != target]
    return found


def _lazy_allowed(name: str) -> bool:
    """``name`` or a package above it is in ``LAZY_ALLOWED``."""
    parts = name.split(".")
    return any(".".join(parts[:i]) in LAZY_ALLOWED for i in range(1, len(parts) + 1))


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def _is_cli(module: str) -> bool:
    return module in {"hrc_bridge.cli", "hrc_bridge.__main__"} or module.rsplit(".", 1)[-1] == "cli"


MODULES = _modules()


def _own_edges() -> list[tuple[str, str, int]]:
    edges = []
    for module, path in MODULES.items():
        for target, _top, line in _imports(module, path):
            if target in MODULES and target != module:
                edges.append((module, target, line))
    return edges


EDGES = _own_edges()


def test_no_cycle_between_packages():
    graph: dict[str, set[str]] = defaultdict(set)
    for src, dst, _ in EDGES:
        a, b = _package(src), _package(dst)
        if a != b:
            graph[a].add(b)
    cycles: list[list[str]] = []
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append([*stack[stack.index(nxt):], nxt])
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    examples = {
        " -> ".join(cycle): [f"{s}:{ln} -> {d}" for s, d, ln in EDGES
                             if (_package(s), _package(d)) in itertools.pairwise(cycle)][:4]
        for cycle in cycles
    }
    assert not cycles, f"cycles between packages: {examples}"


@pytest.mark.parametrize(("source", "targets"), FORBIDDEN, ids=[f[0] for f in FORBIDDEN])
def test_forbidden_arrows(source, targets):
    bad = [f"{s}:{ln} -> {d}" for s, d, ln in EDGES if _package(s) == source and _package(d) in targets]
    assert not bad, f"{source} must not import {sorted(targets)}: {bad}"


def test_nothing_imports_a_cli_module():
    bad = [f"{s}:{ln} -> {d}" for s, d, ln in EDGES if _is_cli(d) and not _is_cli(s)]
    assert not bad, f"command-line modules are entry points only: {bad}"


def test_imports_stand_at_the_top_of_modules():
    bad = []
    for module, path in MODULES.items():
        for _target, names, top, line in _statements(module, path):
            if not top and not all(_lazy_allowed(name) for name in names):
                bad.append(f"{path.relative_to(ROOT.parent)}:{line}")
    bad = sorted(set(bad))  # one entry per import statement
    assert len(bad) <= IN_FUNCTION_BUDGET, (
        f"{len(bad)} imports inside functions or classes, over the budget of {IN_FUNCTION_BUDGET} "
        f"(move them to the module top; only LAZY_ALLOWED may stay lazy): {bad}")
