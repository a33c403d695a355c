"""The launch configuration: parameters, the processes to start, and the node-type table.

A launch file loads into a :class:`LaunchConfig` (what roslaunch's ``ROSLaunchConfig`` holds):
parameters by full name, the :class:`NodeSpec` of every process, the nodes skipped because they
have no counterpart here, and the packages ``$(find)`` resolved. :data:`NODE_TYPES` maps the
original system's ``pkg``/``type`` pairs to hrc_bridge subcommands, so its node lines work
unchanged; :func:`node_command` decides what a node line runs.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrc_bridge.commands import COMMANDS
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.rospack import Package, find_node

__all__ = [
    "HRC_BRIDGE_NODES",
    "NODE_TYPES",
    "LaunchConfig",
    "LaunchError",
    "NodeSpec",
    "NodeType",
    "node_command",
    "node_type",
    "subcommand_available",
]


class LaunchError(HrcBridgeError):
    """A problem in a launch file or with running it, reported as ``FILE:LINE: message``."""

    def __init__(self, message: str, file: str | Path | None = None, line: int | None = None):
        self.message, self.file, self.line = message, str(file) if file else None, line
        where = f"{self.file}:{line}: " if self.file and line else f"{self.file}: " if self.file else ""
        super().__init__(f"{where}{message}")


# -------------------------------------------------------------------------------------------------
# The node-type table


@dataclass(frozen=True)
class NodeType:
    """What a launch file's ``pkg``/``type`` starts here: an hrc_bridge subcommand, or nothing.

    ``command`` is the ``hrc-bridge`` subcommand and its fixed leading args (empty: the node is
    skipped, ``note`` says why); ``ros_args`` says whether remaps and ``__name:=`` are appended
    (False for tools whose parsers take no ROS arguments); ``optional`` names the subcommand that
    must be registered for the node to run (else it is skipped with a note).
    """

    command: tuple[str, ...] = ()
    note: str = ""
    ros_args: bool = True
    optional: bool = False

    @property
    def skipped(self) -> bool:
        return not self.command


_HRC = "human_robot_collaboration"
#: The original system's executables and ours. ``pkg="hrc_bridge"`` additionally accepts every
#: node-like subcommand in :data:`HRC_BRIDGE_NODES` as ``type``.
NODE_TYPES: dict[tuple[str, str], NodeType] = {
    (_HRC, "modular_action_provider"): NodeType(("action-provider",)),
    (_HRC, "hsv_detector"): NodeType(("hsv-detector",)),
    (_HRC, "supportive.py"): NodeType(("supportive-controller",)),
    (_HRC, "baxter_display"): NodeType(
        note="the head display /robot/xdisplay is drawn by the action provider"
    ),
    ("aruco_ros", "marker_publisher"): NodeType(("aruco-detector",)),
    ("svox_tts", "svox_tts"): NodeType(note="/svox_tts/speech is served by the action provider"),
    ("ros_speech2text", "s2t.py"): NodeType(
        note="speech transcripts come from the builder (simulated human)"
    ),
    ("rosbag", "record"): NodeType(("bag", "record"), ros_args=False),
    ("rosbag", "play"): NodeType(("bag", "play"), ros_args=False),
    ("image_view", "image_view"): NodeType(note="no GUI viewer; use 'hrc-bridge topic echo' or a bag"),
    ("rosbridge_server", "rosbridge_websocket"): NodeType(("rosbridge",), optional=True),
    ("rosapi", "rosapi_node"): NodeType(note="rosapi's services are served by 'hrc-bridge rosbridge'"),
}
HRC_BRIDGE_NODES = frozenset(
    {
        "action-provider",
        "builder",
        "aruco-detector",
        "hsv-detector",
        "supportive-controller",
        "policy-controller",
        "replay-peer",
        "ros1-bridge",
        "rosbridge",
        "bag",
        "topic",
        "service",
        "param",
        "exec",
    }
)
_TOOLS = frozenset({"bag", "topic", "service", "param"})  # their parsers take no ROS args


def node_type(pkg: str, type_: str) -> NodeType | None:
    """The :class:`NodeType` of ``pkg``/``type`` in the table, or None if it has none."""
    if pkg == "hrc_bridge":
        if type_ not in HRC_BRIDGE_NODES:
            return None
        return NodeType((type_,), ros_args=type_ not in _TOOLS, optional=type_ == "rosbridge")
    return NODE_TYPES.get((pkg, type_))


def subcommand_available(name: str) -> bool:
    """Whether ``hrc-bridge NAME`` is registered in :data:`hrc_bridge.commands.COMMANDS` (a
    subcommand another part of the project adds later, such as ``rosbridge``, counts once it is)."""
    return name in COMMANDS


@dataclass(frozen=True)
class NodeCommand:
    """What one node line runs: ``argv`` (empty when skipped), ``ros_args``, and ``note``."""

    argv: tuple[str, ...]
    ros_args: bool
    note: str = ""

    @property
    def skipped(self) -> bool:
        return not self.argv


def node_command(
    pkg: str,
    type_: str,
    package: Package | None,
    python: str,
    commands: Callable[[str], bool],
    *,
    executables_first: bool = False,
) -> NodeCommand:
    """Decide what node ``pkg``/``type`` runs.

    A type of :data:`NODE_TYPES` runs its subcommand; any other type is looked up as rosrun does,
    an executable file of that name under a package found on the package path (``package``),
    run under ``hrc-bridge exec``. ``executables_first`` (rosrun) looks for the executable before
    the table. ``commands(name)`` says whether an ``hrc-bridge`` subcommand is registered.

    Raises:
        LaunchError: no counterpart and no executable, or several executables of that name.
    """
    kind = node_type(pkg, type_)
    found: list[Path] = []
    if package is not None and package.on_path and (executables_first or kind is None):
        found = find_node(package.path, type_)
        if len(found) > 1:
            listed = ", ".join(str(p) for p in found)
            raise LaunchError(f"multiple executables named [{type_}] in package [{pkg}]: {listed}")
    if found:
        return NodeCommand((python, "-m", "hrc_bridge", "exec", "--", str(found[0])), True)
    if kind is not None:
        if kind.skipped:
            return NodeCommand((), False, kind.note)
        if kind.optional and not commands(kind.command[0]):
            return NodeCommand((), False, f"'hrc-bridge {kind.command[0]}' is not available in this install")
        return NodeCommand((python, "-m", "hrc_bridge", *kind.command), kind.ros_args)
    if package is not None and package.on_path:
        raise LaunchError(
            f"node type {pkg}/{type_} has no counterpart in hrc_bridge and no executable of that "
            f"name is in package {pkg} ({package.path}; chmod +x a script to run it)"
        )
    raise LaunchError(f"unknown node type {pkg}/{type_}: no counterpart in hrc_bridge")


# -------------------------------------------------------------------------------------------------
# Names


def ns_join(ns: str, name: str) -> str:
    """``name`` resolved in namespace ``ns`` (global names stay as they are)."""
    if name.startswith("/"):
        return name
    return (ns if ns.endswith("/") else ns + "/") + name


def canonical_ns(ns: str) -> str:
    """``ns`` with single slashes and a trailing one."""
    ns = re.sub("/+", "/", ns)
    return ns if ns.endswith("/") else ns + "/"


_NAME_RE = re.compile(r"^[~/]?[A-Za-z_][A-Za-z0-9_/]*$")


def check_name(name: str, what: str, err: Callable[[str], LaunchError]) -> None:
    """Raise ``err(...)`` unless ``name`` is a legal ROS name."""
    if not _NAME_RE.match(name) or "//" in name:
        raise err(f"illegal {what} {name!r}")


# -------------------------------------------------------------------------------------------------
# The configuration


@dataclass
class NodeSpec:
    """One process of a launch: what to run and how to supervise it."""

    name: str  # resolved node name, e.g. /modular_action_provider
    pkg: str
    type: str
    argv: list[str]  # full command line
    env: dict[str, str] = field(default_factory=dict)  # added to the launcher's environment
    respawn: bool = False
    respawn_delay: float = 0.0
    required: bool = False
    output: str = "log"
    file: str = ""
    line: int = 0

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


@dataclass
class LaunchConfig:
    """Everything a launch file defines: parameters, processes, and what was skipped."""

    params: dict[str, Any] = field(default_factory=dict)  # full name -> value
    deleted: list[str] = field(default_factory=list)
    nodes: list[NodeSpec] = field(default_factory=list)
    skipped: list[tuple[NodeSpec, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    args: dict[str, str] = field(default_factory=dict)  # the top-level file's resolved args
    packages: dict[str, Package] = field(default_factory=dict)  # what $(find) and pkg= resolved

    def get(self, name: str) -> Any:
        """The value of parameter ``name``: a leaf, or the dictionary of the leaves below it."""
        if name in self.params:
            return self.params[name]
        prefix = canonical_ns(name)
        tree: dict[str, Any] = {}
        for key, value in self.params.items():
            if key.startswith(prefix):
                *parents, leaf = key[len(prefix) :].split("/")
                node = tree
                for part in parents:
                    node = node.setdefault(part, {})
                node[leaf] = value
        if not tree:
            raise KeyError(name)
        return tree

    def node(self, name: str) -> NodeSpec:
        """The node called ``name`` (with or without its leading slash)."""
        for node in self.nodes:
            if node.name == name or node.name == "/" + name.lstrip("/"):
                return node
        raise KeyError(name)
