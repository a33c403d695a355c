"""Hierarchical task models (HTM): the human's task as a tree of leaves and combinations.

A leaf is one subtask the human performs; it carries what a supportive robot needs to know about it:
the objects it *consumes* (parts), *uses* (tools, which stay on the workspace) or *consumes some of*,
and which hold helps (``'h'``, ``'v'`` or ``None``). Inner nodes combine children:

* :class:`Sequential` - the children in order;
* :class:`Parallel` - the children in any order;
* :class:`Alternative` - exactly one child (with optional probabilities).

:meth:`HTM.flatten` turns the tree into the DAG of leaves that the supportive POMDP walks on.
JSON uses the original layout (``name, id, parent, combination,
attributes, children``) extended with ``conditions`` and ``hold`` on leaves and an optional top-level
``objects`` list, so that a JSON file alone defines a plannable task.

Fixes over the original (ScazLab/task-models):

* Parallel nodes work: the original expanded them into permutations of *plain* actions that lost
  their conditions (``AttributeError`` in the supportive model); here the leaves keep everything.
* Alternative probabilities are kept (the original constructor overwrote them with uniform ones).
* The JSON carries conditions and hold type, writes the agent, and round-trips; a leaf is a node
  without ``combination`` (the original keyed on non-empty ``attributes`` and loaded none of its own
  sample files).
* The DAG lists are in DFS order (the original built alternative unions through a ``set``).
* Bad input raises :class:`HTMError` with one line naming the node.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Union

from hrc_bridge.errors import HrcBridgeError

CONSUMES = 0
USES = 1
CONSUMES_SOME = 2
KIND_NAMES = {"consumes": CONSUMES, "uses": USES, "consumes_some": CONSUMES_SOME}
KIND_OF = {v: k for k, v in KIND_NAMES.items()}
HOLDS = {"h": "hold H", "v": "hold V"}
#: Parallel nodes are expanded into the orderings of their children; beyond this many children the
#: expansion (n!) is refused with an error rather than exhausting memory.
MAX_PARALLEL_CHILDREN = 6


class HTMError(HrcBridgeError, ValueError):
    """A task model that cannot be built or loaded; the message is one line naming the node."""


@dataclass(frozen=True)
class Condition:
    """``kind`` (:data:`CONSUMES`, :data:`USES` or :data:`CONSUMES_SOME`) applied to object ``obj``."""

    kind: int
    obj: str


@dataclass
class Leaf:
    """One subtask of the human, with the objects it needs and the hold that helps it."""

    name: str
    conditions: tuple[Condition, ...]
    hold: str | None = None
    agent: str = "human"

    def __post_init__(self) -> None:
        self.conditions = tuple(self.conditions)
        if not self.conditions:
            raise HTMError(f"leaf '{self.name}' has no conditions")
        if self.hold not in (None, "h", "v"):
            raise HTMError(f"leaf '{self.name}': hold must be 'h', 'v' or null, not {self.hold!r}")


@dataclass
class Sequential:
    """Children done in order."""

    name: str
    children: list[Node]
    kind = "Sequential"


@dataclass
class Parallel:
    """Children done in any order (every ordering equally likely)."""

    name: str
    children: list[Node]
    kind = "Parallel"


@dataclass
class Alternative:
    """Exactly one child is done; ``probabilities`` (default uniform) say which."""

    name: str
    children: list[Node]
    probabilities: list[float] | None = None
    kind = "Alternative"

    def __post_init__(self) -> None:
        if self.probabilities is not None:
            p = [float(x) for x in self.probabilities]
            if len(p) != len(self.children) or any(x < 0 for x in p) or not math.isclose(sum(p), 1.0):
                raise HTMError(f"node '{self.name}': probabilities must be {len(self.children)} "
                               "non-negative numbers summing to 1")
            self.probabilities = p

    @property
    def proba(self) -> list[float]:
        n = len(self.children)
        return list(self.probabilities) if self.probabilities is not None else [1.0 / n] * n


Node = Union[Leaf, Sequential, Parallel, Alternative]  # noqa: UP007 - a runtime alias on 3.10
COMBINATIONS: dict[str, type] = {"Sequential": Sequential, "Parallel": Parallel, "Alternative": Alternative}


@dataclass
class TaskDAG:
    """The HTM flattened to its leaves, the shape the POMDP walks on.

    ``leaves[i]`` is DAG leaf i (DFS order); ``successors[i]`` with ``successor_probs[i]`` lists the
    leaves that may follow it (empty: the task ends and the model's *clean* state follows);
    ``init``/``init_probs`` the possible first leaves. ``source[i]`` is the index of the HTM leaf
    (DFS order over the tree, before parallel expansion) that DAG leaf i copies, so beliefs over
    duplicated leaves can be reported per HTM leaf.
    """

    leaves: list[Leaf]
    successors: list[list[int]]
    successor_probs: list[list[float]]
    init: list[int]
    init_probs: list[float]
    source: list[int]
    htm_leaf_names: list[str]


@dataclass
class HTM:
    """A named task model; ``objects`` fixes the object order of the state (default: first use)."""

    name: str
    root: Node
    objects: list[str] | None = field(default=None)

    def __post_init__(self) -> None:
        _validate(self.root, set())
        used = [c.obj for leaf in self.leaves() for c in leaf.conditions]
        if self.objects is not None:
            known = set(self.objects)
            for leaf in self.leaves():
                for c in leaf.conditions:
                    if c.obj not in known:
                        raise HTMError(f"leaf '{leaf.name}': unknown object '{c.obj}' "
                                       f"(declared objects: {', '.join(self.objects)})")
            if len(known) != len(self.objects):
                raise HTMError(f"task '{self.name}': duplicate entries in objects")
        else:
            self.objects = list(dict.fromkeys(used))

    def leaves(self) -> Iterator[Leaf]:
        """The leaves of the tree in DFS order."""
        stack: list[Node] = [self.root]
        while stack:
            node = stack.pop()
            if isinstance(node, Leaf):
                yield node
            else:
                stack.extend(reversed(node.children))

    # ---------------------------------------------------------------------------------------- DAG
    def flatten(self) -> TaskDAG:
        """Flatten to the DAG of leaves; parallel nodes become alternatives over their orderings."""
        htm_leaves = list(self.leaves())
        index_of = {id(leaf): i for i, leaf in enumerate(htm_leaves)}
        leaves: list[Leaf] = []
        source: list[int] = []
        succ: list[list[int]] = []
        sprob: list[list[float]] = []

        def visit(node: Node) -> tuple[list[tuple[int, float]], list[int]]:
            """Return (first leaves with their probabilities, last leaves) of ``node``."""
            if isinstance(node, Leaf):
                i = len(leaves)
                leaves.append(node)
                source.append(index_of[id(node)])
                succ.append([])
                sprob.append([])
                return [(i, 1.0)], [i]
            if isinstance(node, Parallel):
                orders = list(itertools.permutations(node.children))
                node = Alternative(node.name, [Sequential(f"{node.name} order-{k}", list(o))
                                               for k, o in enumerate(orders)])
            if isinstance(node, Sequential):
                parts = [visit(c) for c in node.children]
                for (_, ends), (first_next, _) in itertools.pairwise(parts):
                    for i in ends:
                        succ[i] = [j for j, _ in first_next]
                        sprob[i] = [p for _, p in first_next]
                return parts[0][0], parts[-1][1]
            first: list[tuple[int, float]] = []
            last: list[int] = []
            for child, p in zip(node.children, node.proba, strict=True):
                f, lst = visit(child)
                first.extend((i, p * q) for i, q in f)
                last.extend(lst)
            return first, last

        init, _ = visit(self.root)
        return TaskDAG(leaves, succ, sprob, [i for i, _ in init], [p for _, p in init], source,
                       [leaf.name for leaf in htm_leaves])

    # --------------------------------------------------------------------------------------- JSON
    def as_dictionary(self) -> dict[str, Any]:
        """The JSON document: ``{name, objects, nodes}`` in the original node layout plus conditions."""
        counter = itertools.count()

        def node_dict(node: Node, parent: int | None) -> dict[str, Any]:
            idx = next(counter)
            if isinstance(node, Leaf):
                return {"name": node.name, "id": idx, "parent": parent, "combination": None,
                        "attributes": [node.agent],
                        "conditions": [[KIND_OF[c.kind], c.obj] for c in node.conditions],
                        "hold": node.hold, "children": []}
            d: dict[str, Any] = {"name": node.name, "id": idx, "parent": parent,
                                 "combination": node.kind, "attributes": []}
            if isinstance(node, Alternative) and node.probabilities is not None:
                d["probabilities"] = list(node.probabilities)
            d["children"] = [node_dict(c, idx) for c in node.children]
            return d

        return {"name": self.name, "objects": list(self.objects or []), "nodes": node_dict(self.root, None)}

    @classmethod
    def from_dictionary(cls, doc: Any, source: str = "<dict>") -> HTM:
        """Build from the JSON document; raises :class:`HTMError` naming the faulty node."""
        if not isinstance(doc, dict) or "nodes" not in doc:
            raise HTMError(f"{source}: not an HTM document (expected an object with 'nodes')")
        objects = doc.get("objects")
        if objects is not None and (not isinstance(objects, list)
                                    or not all(isinstance(o, str) for o in objects)):
            raise HTMError(f"{source}: 'objects' must be a list of names")
        root = _node_from_dict(doc["nodes"], source, "nodes")
        return cls(str(doc.get("name", Path(source).stem)), root, objects)

    def to_json(self) -> str:
        """The JSON text (indented, with each condition pair on one line)."""
        text = json.dumps(self.as_dictionary(), indent=1)
        text = re.sub(r'\[\n\s+("[a-z_]+"),\n\s+("[^"\n]*")\n\s+\]', r"[\1, \2]", text)
        return re.sub(r'"attributes": \[\n\s+("[^"\n]*")\n\s+\]', r'"attributes": [\1]', text) + "\n"

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> HTM:
        """Load an HTM JSON file."""
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise HTMError(f"{p}: cannot read: {exc.strerror}") from exc
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise HTMError(f"{p}: malformed JSON at line {exc.lineno} column {exc.colno}: "
                           f"{exc.msg}") from exc
        return cls.from_dictionary(doc, str(p))


def _validate(node: Any, seen: set[int]) -> None:
    if id(node) in seen:
        raise HTMError(f"node '{getattr(node, 'name', node)}' appears twice in the tree")
    seen.add(id(node))
    if isinstance(node, Leaf):
        return
    if not isinstance(node, Sequential | Parallel | Alternative):
        raise HTMError(f"not an HTM node: {node!r}")
    if not node.children:
        raise HTMError(f"{node.kind.lower()} node '{node.name}' has no children")
    if isinstance(node, Parallel) and len(node.children) > MAX_PARALLEL_CHILDREN:
        raise HTMError(f"parallel node '{node.name}' has {len(node.children)} children; "
                       f"at most {MAX_PARALLEL_CHILDREN} are supported (n! orderings)")
    for child in node.children:
        _validate(child, seen)


def _node_from_dict(d: Any, source: str, where: str) -> Node:
    if not isinstance(d, dict):
        raise HTMError(f"{source}: {where}: a node must be a JSON object")
    name = d.get("name")
    label = f"node '{name}'" if isinstance(name, str) else f"{where} (unnamed node)"
    if not isinstance(name, str) or not name:
        raise HTMError(f"{source}: {label}: missing 'name'")
    comb = d.get("combination")
    children = d.get("children", [])
    if not isinstance(children, list):
        raise HTMError(f"{source}: {label}: 'children' must be a list")
    if comb is None:
        if children:
            raise HTMError(f"{source}: {label}: has children but no 'combination'")
        conds = d.get("conditions")
        if not conds:
            raise HTMError(f"{source}: {label}: leaf without conditions")
        parsed = []
        for c in conds:
            if (not isinstance(c, list | tuple) or len(c) != 2 or not isinstance(c[1], str)
                    or c[0] not in KIND_NAMES):
                raise HTMError(f"{source}: {label}: bad condition {c!r} "
                               f"(expected [kind, object], kind in {', '.join(KIND_NAMES)})")
            parsed.append(Condition(KIND_NAMES[c[0]], c[1]))
        attrs = [a for a in d.get("attributes", []) if a != "highlighted"]
        hold = d.get("hold")
        if hold not in (None, "h", "v"):
            raise HTMError(f"{source}: {label}: hold must be 'h', 'v' or null, not {hold!r}")
        return Leaf(name, tuple(parsed), hold, str(attrs[0]) if attrs else "human")
    if comb not in COMBINATIONS:
        raise HTMError(f"{source}: {label}: unknown combination {comb!r} "
                       f"(expected one of {', '.join(COMBINATIONS)})")
    if not children:
        raise HTMError(f"{source}: {label}: {comb} node without children")
    kids = [_node_from_dict(c, source, f"{where}.children[{i}]") for i, c in enumerate(children)]
    try:
        if comb == "Alternative":
            return Alternative(name, kids, d.get("probabilities"))
        return COMBINATIONS[comb](name, kids)
    except HTMError as exc:
        raise HTMError(f"{source}: {exc}") from exc


# ------------------------------------------------------------------------------ the paper's leaves
def assemble_leg(leg: str = "leg", hold: str | None = "h", name: str | None = None) -> Leaf:
    """``AssembleLeg``: uses joints, screwdriver, screws; consumes the leg; helped by hold H."""
    return Leaf(name or f"Assemble {leg}",
                (Condition(USES, "joints"), Condition(CONSUMES, "leg"),
                 Condition(USES, "screwdriver"), Condition(USES, "screws")), hold)


def assemble_leg_to_top(leg: str, bring_top: bool = False) -> Leaf:
    """``AssembleLegToTop``: [consumes top] + uses screwdriver and screws; helped by hold V."""
    conds = ([Condition(CONSUMES, "top")] if bring_top else []) + [
        Condition(USES, "screwdriver"), Condition(USES, "screws")]
    return Leaf(f"Assemble {leg} to top", tuple(conds), "v")


def live_task() -> HTM:
    """The live experiment: 4 x (assemble leg i, assemble leg i to top), the top brought first."""
    legs: list[Node] = [
        Sequential(f"Leg {i}", [assemble_leg(f"leg-{i}"), assemble_leg_to_top(f"leg-{i}", i == 0)])
        for i in range(4)]
    return HTM("live", Sequential("Build table", legs), ["joints", "leg", "screwdriver", "screws", "top"])


MULTITASK_OBJECTS = ["joints", "leg", "screwdriver", "screws"]


def _hold_sequence(letters: str, name: str) -> Sequential:
    return Sequential(name, [assemble_leg("leg", hold=h, name="Assemble leg") for h in letters])


def sequence_task(n_subtasks: int = 20) -> HTM:
    """Multitask ``sequence``: 20 x assemble leg (hold H)."""
    root = Sequential("Sequence", [assemble_leg(f"leg-{i}") for i in range(n_subtasks)])
    return HTM("sequence", root, list(MULTITASK_OBJECTS))


def uniform_task() -> HTM:
    """Multitask ``uniform``: an alternative over all 16 hold sequences of length 4."""
    seqs = ["".join(p) for p in itertools.product("hv", repeat=4)]
    return HTM("uniform", Alternative("Uniform", [_hold_sequence(s, s) for s in seqs]),
               list(MULTITASK_OBJECTS))


def alternative_task() -> HTM:
    """Multitask ``alternative``: hvvv | hhhh | vhhv | vvhv (the paper's BCCC / BBBB / CBBC / CCBC)."""
    seqs = ["hvvv", "hhhh", "vhhv", "vvhv"]
    return HTM("alternative", Alternative("Alternative", [_hold_sequence(s, s) for s in seqs]),
               list(MULTITASK_OBJECTS))


def preference_task() -> HTM:
    """The preference study: the single leaf assemble leg."""
    return HTM("preference", assemble_leg("leg"), list(MULTITASK_OBJECTS))


BUILTIN_TASKS = {"live": live_task, "sequence": sequence_task, "uniform": uniform_task,
                 "alternative": alternative_task, "preference": preference_task}


def task_names() -> list[str]:
    return list(BUILTIN_TASKS)


def load_task(name_or_path: str) -> HTM:
    """Load a shipped task by name (``live``, ``sequence``, ...) or an HTM JSON file by path."""
    if name_or_path in BUILTIN_TASKS:
        ref = resources.files("hrc_bridge.planner") / "tasks" / f"{name_or_path}.json"
        with resources.as_file(ref) as path:
            return HTM.load(path)
    return HTM.load(name_or_path)


def write_builtin_tasks(folder: str | Path, names: Sequence[str] | None = None) -> list[Path]:
    """(Re)write the shipped task JSON files from their Python definitions."""
    out = []
    for name in names or BUILTIN_TASKS:
        path = Path(folder) / f"{name}.json"
        BUILTIN_TASKS[name]().save(path)
        out.append(path)
    return out
