"""The transport core is layered: its modules import one another without a cycle, at module tops.

Read with :mod:`ast` (nothing is imported). An edge ``a -> b`` is an import in ``a`` of ``b`` that
runs: imports under ``if TYPE_CHECKING:`` are typing only and never run, so they are not edges.
``from hrc_bridge.transport import keys`` is an edge to ``keys`` (the package's ``__init__`` only
when it imports a name that is not a module). The package's ``__init__`` imports ``init``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = "hrc_bridge.transport"
ROOT = Path(__file__).resolve().parents[2] / "hrc_bridge" / "transport"
#: optional heavy dependencies that may be imported inside a function (as the architecture test's)
LAZY = {"yaml"}
#: the modules that may import ``node`` (the node is built on everything else)
ABOVE_NODE = {"init", "core", "__init__"}


def _modules() -> dict[str, Path]:
    return {p.stem: p for p in ROOT.glob("*.py")}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(path: Path) -> tuple[list[tuple[str, int]], list[int]]:
    """(transport modules imported at run time, with line), lines of imports inside functions."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    mods = _modules()
    typing_only: set[int] = set()
    top: set[int] = set()
    for stmt in tree.body:
        top.add(id(stmt))
        if isinstance(stmt, ast.If):
            inner = {id(n) for n in ast.walk(stmt)}
            top |= inner
            if _is_type_checking(stmt.test):
                typing_only |= inner
    edges: list[tuple[str, int]] = []
    lazy: list[int] = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Import | ast.ImportFrom):
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif node.module == PACKAGE:
            targets = [f"{PACKAGE}.{a.name}" if a.name in mods else PACKAGE for a in node.names]
        else:
            targets = [node.module or ""]
        if id(node) not in top and not any(t.split(".")[0] in LAZY for t in targets):
            lazy.append(node.lineno)
        if id(node) in typing_only:
            continue
        for target in targets:
            if target == PACKAGE:
                edges.append(("__init__", node.lineno))
            elif target.startswith(PACKAGE + "."):
                edges.append((target.split(".")[2], node.lineno))
    return edges, lazy


GRAPH = {name: _imports(path) for name, path in _modules().items()}


def test_no_import_inside_a_function():
    bad = [f"transport/{name}.py:{line}" for name, (_, lazy) in sorted(GRAPH.items()) for line in lazy]
    assert not bad, f"imports inside functions or classes (only {sorted(LAZY)} may stay lazy): {bad}"


def test_no_cycle_between_transport_modules():
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(name: str, stack: list[str]) -> None:
        state[name] = 1
        for dst, line in GRAPH[name][0]:
            if dst == name:
                continue
            if state.get(dst) == 1:
                raise AssertionError(f"import cycle: {' -> '.join([*stack, f'{dst} ({name}.py:{line})'])}")
            if dst not in state:
                visit(dst, [*stack, dst])
        state[name] = 2
        order.append(name)

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])
    on_package = [f"transport/{src}.py:{line}" for src, (edges, _) in sorted(GRAPH.items())
                  for dst, line in edges if dst == "__init__" and src != "__init__"]
    assert not on_package, f"the package's __init__ is the top, import its modules instead: {on_package}"


def test_only_the_top_imports_the_node():
    bad = [f"transport/{src}.py:{line}" for src, (edges, _) in sorted(GRAPH.items())
           for dst, line in edges if dst in {"node", "init"} and src not in ABOVE_NODE]
    assert not bad, f"the core below the node must find nodes through registration: {bad}"


def test_any_transport_module_alone_gives_the_implicit_node(ros_graph_nocore):
    """Importing one endpoint module (not ``init``, not the facade) is enough for ``node=None``."""
    code = ("from hrc_bridge.transport import registration, session\n"
            "import hrc_bridge.transport.topics\n"
            "node = registration.get_node()\n"
            "print(node.name, node.clock is not None, node.log is not None, flush=True)\n"
            "registration.reset()\n"
            "session.close_session()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env=ros_graph_nocore.env)
    name, clock, log = [*done.stdout.split(), "", "", ""][:3]
    assert name.startswith("/hrc_bridge_") and clock == log == "True", (done.returncode, done.stderr)
