"""``hrc-bridge launch``: the subset of roslaunch XML that the original system's launch files use.

A launch file is parsed into a :class:`LaunchConfig` (parameters plus the processes to start), and
a :class:`Launcher` runs it: an embedded parameter server (:class:`hrc_bridge.transport.core.Core`)
loaded with the parameters, one process group per node, output prefixed with the node name, respawn,
``required`` nodes, and an orderly shutdown (SIGINT, then SIGTERM, then SIGKILL, as roslaunch).

Supported tags: ``launch``, ``arg`` (``default``/``value``/``doc``), ``param`` (``value``, ``type``,
``textfile``; ``command`` is refused), ``rosparam`` (``command="load|delete"``, ``file``, ``param``,
``ns``, ``subst_value``, inline YAML), ``node`` (``pkg``, ``type``, ``name``, ``ns``, ``args``,
``output``, ``respawn``, ``respawn_delay``, ``required``, ``launch-prefix``; children ``param``,
``rosparam``, ``remap``, ``env``), ``group`` (``ns``), ``include`` (``file``, ``ns``,
``pass_all_args``; children ``arg``, ``env``), ``remap`` and ``env`` at any scope; ``machine`` and
``test`` are skipped with a note. Every tag takes ``if``/``unless``. Substitutions: ``$(arg x)``,
``$(find pkg)``, ``$(env X)``, ``$(optenv X default)``, ``$(anon name)``, ``$(dirname)``,
``$(eval expr)``.

The original's ``pkg``/``type`` pairs map to our executables (:data:`NODE_TYPES`), so the original
launch files' node lines work unchanged; nodes without a counterpart here (GUI viewers, the websocket
bridge) are skipped with a note instead of failing. Errors in a launch file are one line naming the
file and the line (:class:`LaunchError`).
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
import xml.parsers.expat
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

__all__ = [
    "NODE_TYPES",
    "LaunchConfig",
    "LaunchError",
    "Launcher",
    "NodeSpec",
    "NodeType",
    "find_launch_file",
    "free_port",
    "load_launch",
    "main",
]

PACKAGE_DIR = Path(__file__).resolve().parent
#: ``$(find hrc_bridge)``: the source checkout (holding ``launch_scripts/``) or the installed package.
PACKAGE_ROOT = PACKAGE_DIR.parent if (PACKAGE_DIR.parent / "launch_scripts").is_dir() else PACKAGE_DIR
LAUNCH_SCRIPTS = PACKAGE_ROOT / "launch_scripts"


class LaunchError(ValueError):
    """A problem in a launch file, reported as ``FILE:LINE: message``."""

    def __init__(self, message: str, file: str | os.PathLike[str] | None = None, line: int | None = None):
        self.message, self.file, self.line = message, str(file) if file else None, line
        where = f"{self.file}:{line}: " if self.file and line else f"{self.file}: " if self.file else ""
        super().__init__(f"{where}{message}")


# -------------------------------------------------------------------------------------------------
# Executables


@dataclass(frozen=True)
class NodeType:
    """What a launch file's ``pkg``/``type`` starts here: an hrc_bridge subcommand, or nothing."""

    command: tuple[str, ...] = ()  # ``hrc-bridge`` subcommand and fixed leading args; () = skipped
    note: str = ""  # why a node is skipped, or what stands in for it
    ros_args: bool = True  # append remaps and __name:= (False: a tool whose parser takes no ROS args)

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
    ("rosbridge_server", "rosbridge_websocket"): NodeType(note="no websocket bridge in hrc_bridge"),
    ("rosapi", "rosapi_node"): NodeType(note="no websocket bridge in hrc_bridge"),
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
        "bag",
        "topic",
        "service",
        "param",
        "exec",
    }
)


def node_type(pkg: str, type_: str) -> NodeType | None:
    """The :class:`NodeType` for ``pkg``/``type``, or None if unknown."""
    if pkg == "hrc_bridge":
        if type_ not in HRC_BRIDGE_NODES:
            return None
        return NodeType((type_,), ros_args=type_ not in ("bag", "topic", "service", "param", "exec"))
    return NODE_TYPES.get((pkg, type_))


# -------------------------------------------------------------------------------------------------
# XML with line numbers


@dataclass
class _Element:
    tag: str
    attrib: dict[str, str]
    line: int
    children: list[_Element] = field(default_factory=list)
    text: str = ""


def _parse_xml(path: Path) -> _Element:
    """Parse ``path`` into a small tree that keeps each element's line (expat tracks positions)."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LaunchError(f"cannot read launch file: {exc.strerror or exc}", path) from None
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_Element] = []
    roots: list[_Element] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        element = _Element(tag, dict(attrib), parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(_tag: str) -> None:
        stack.pop()

    def chars(text: str) -> None:
        if stack:
            stack[-1].text += text

    parser.StartElementHandler, parser.EndElementHandler, parser.CharacterDataHandler = start, end, chars
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        reason = xml.parsers.expat.ErrorString(exc.code)
        raise LaunchError(f"malformed XML: {reason} (column {exc.offset + 1})", path, exc.lineno) from None
    if roots[0].tag != "launch":
        raise LaunchError(f"root element must be <launch>, not <{roots[0].tag}>", path, roots[0].line)
    return roots[0]


# -------------------------------------------------------------------------------------------------
# Names


def _ns_join(ns: str, name: str) -> str:
    if name.startswith("/"):
        return name
    return (ns if ns.endswith("/") else ns + "/") + name


def _canonical_ns(ns: str) -> str:
    ns = re.sub("/+", "/", ns)
    return ns if ns.endswith("/") else ns + "/"


_NAME_RE = re.compile(r"^[~/]?[A-Za-z_][A-Za-z0-9_/]*$")


def _check_name(name: str, what: str, err: Callable[[str], LaunchError]) -> None:
    if not _NAME_RE.match(name) or "//" in name:
        raise err(f"illegal {what} {name!r}")


# -------------------------------------------------------------------------------------------------
# The parsed launch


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

    def get(self, name: str) -> Any:
        """The value of parameter ``name``: a leaf, or the dictionary of the leaves below it."""
        if name in self.params:
            return self.params[name]
        prefix = _canonical_ns(name)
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


@dataclass
class _Scope:
    """The lexical context of a tag: namespace, remaps and env inherited by the nodes below it."""

    ns: str = "/"
    remaps: list[tuple[str, str]] = field(default_factory=list)
    env: dict[str, str] = field(default_factory=dict)

    def child(self, ns: str | None = None) -> _Scope:
        return _Scope(
            _canonical_ns(_ns_join(self.ns, ns)) if ns else self.ns, list(self.remaps), dict(self.env)
        )


_TRUE, _FALSE = {"true", "1"}, {"false", "0"}


class _FileContext:
    """Per-file state: the file's path and its args (roslaunch scopes args per file)."""

    def __init__(self, path: Path, passed: Mapping[str, str]):
        self.path = path
        self.passed = dict(passed)
        self.args: dict[str, str | None] = {}
        self.used_passed: set[str] = set()

    def error(self, message: str, line: int | None = None) -> LaunchError:
        return LaunchError(message, self.path, line)


class _Loader:
    """Walks the XML of a launch file (and its includes) into a :class:`LaunchConfig`."""

    def __init__(self, config: LaunchConfig, python: str):
        self.config = config
        self.python = python
        self.anon: dict[str, str] = {}
        self.depth = 0

    # --- substitutions -------------------------------------------------------------------------

    def subst(self, text: str, ctx: _FileContext, line: int) -> str:
        """Expand every ``$(...)`` of ``text``; ``$(eval ...)`` may contain parentheses."""
        if "$(" not in text:
            return text
        out, pos = [], 0
        while True:
            start = text.find("$(", pos)
            if start < 0:
                out.append(text[pos:])
                return "".join(out)
            out.append(text[pos:start])
            depth, end = 0, start + 1
            while end < len(text):
                depth += {"(": 1, ")": -1}.get(text[end], 0)
                if depth == 0:
                    break
                end += 1
            if depth:
                raise ctx.error(f"unterminated substitution in {text!r}", line)
            body = text[start + 2 : end]
            if body.startswith("eval "):
                out.append(self._eval(body[5:], ctx, line))
            elif "(" in body:
                raise ctx.error(f"nested substitution $({body}) is only allowed in $(eval ...)", line)
            else:
                out.append(self._one(body.split(), ctx, line))
            pos = end + 1

    def _one(self, words: list[str], ctx: _FileContext, line: int) -> str:
        if not words:
            raise ctx.error("empty substitution $()", line)
        kind, rest = words[0], words[1:]
        if kind == "arg" and len(rest) == 1:
            return self._arg(rest[0], ctx, line)
        if kind == "find" and len(rest) == 1:
            return str(_find_package(rest[0], ctx, line))
        if kind == "env" and len(rest) == 1:
            if rest[0] not in os.environ:
                raise ctx.error(f"environment variable {rest[0]!r} is not set", line)
            return os.environ[rest[0]]
        if kind == "optenv" and rest:
            return os.environ.get(rest[0], " ".join(rest[1:]))
        if kind == "anon" and len(rest) == 1:
            return self.anon.setdefault(rest[0], f"{rest[0]}_{uuid.uuid4().hex[:12]}")
        if kind == "dirname" and not rest:
            return str(ctx.path.parent)
        raise ctx.error(f"unknown or malformed substitution $({' '.join(words)})", line)

    def _arg(self, name: str, ctx: _FileContext, line: int) -> str:
        if name not in ctx.args:
            raise ctx.error(f"arg {name!r} is not declared", line)
        value = ctx.args[name]
        if value is None:
            raise ctx.error(f"arg {name!r} is required: pass {name}:=VALUE", line)
        return value

    def _eval(self, expr: str, ctx: _FileContext, line: int) -> str:
        # as in roslaunch, bare arg names are usable; "true"/"false" read as booleans
        names: dict[str, Any] = {
            k: {"true": True, "false": False}.get(v.lower(), v) for k, v in ctx.args.items() if v is not None
        }
        funcs = {
            "arg": lambda n: self._arg(n, ctx, line),
            "env": lambda n: os.environ[n],
            "optenv": lambda n, d="": os.environ.get(n, d),
            "find": lambda p: str(_find_package(p, ctx, line)),
            "dirname": lambda: str(ctx.path.parent),
            "true": True,
            "false": False,
            "True": True,
            "False": False,
            "int": int,
            "float": float,
            "str": str,
            "len": len,
            "min": min,
            "max": max,
            "abs": abs,
        }
        try:
            tree = ast.parse(expr.strip(), mode="eval")
            for node in ast.walk(tree):
                if isinstance(node, ast.Attribute | ast.Lambda) or (
                    isinstance(node, ast.Name) and node.id.startswith("__")
                ):
                    raise ValueError("attributes, lambdas and dunder names are not allowed")
            value = eval(compile(tree, "<eval>", "eval"), {"__builtins__": {}}, {**names, **funcs})
        except LaunchError:
            raise
        except Exception as exc:
            raise ctx.error(f"$(eval {expr.strip()}) failed: {exc}", line) from None
        return str(value).lower() if isinstance(value, bool) else str(value)

    # --- attribute helpers ---------------------------------------------------------------------

    def attr(self, el: _Element, name: str, ctx: _FileContext, default: str | None = None) -> str | None:
        if name not in el.attrib:
            return default
        return self.subst(el.attrib[name], ctx, el.line)

    def required_attr(self, el: _Element, name: str, ctx: _FileContext) -> str:
        value = self.attr(el, name, ctx)
        if value is None or value == "":
            raise ctx.error(f"<{el.tag}> needs a {name!r} attribute", el.line)
        return value

    def boolean(self, el: _Element, name: str, ctx: _FileContext, default: bool = False) -> bool:
        value = self.attr(el, name, ctx)
        if value is None:
            return default
        if value.strip().lower() in _TRUE:
            return True
        if value.strip().lower() in _FALSE:
            return False
        raise ctx.error(f"{name}={value!r} is not a boolean (true/false)", el.line)

    def allowed(self, el: _Element, ctx: _FileContext, known: Iterable[str]) -> None:
        unknown = set(el.attrib) - set(known) - {"if", "unless"}
        if unknown:
            raise ctx.error(f"<{el.tag}>: unknown attribute(s) {', '.join(sorted(unknown))}", el.line)

    def active(self, el: _Element, ctx: _FileContext) -> bool:
        if "if" in el.attrib and "unless" in el.attrib:
            raise ctx.error(f"<{el.tag}> cannot have both 'if' and 'unless'", el.line)
        if "if" in el.attrib:
            return self.boolean(el, "if", ctx)
        if "unless" in el.attrib:
            return not self.boolean(el, "unless", ctx)
        return True

    # --- tags ----------------------------------------------------------------------------------

    def load_file(
        self,
        path: Path,
        scope: _Scope,
        passed: Mapping[str, str],
        origin: tuple[Path, int] | None = None,
        allow_unused: bool = False,
    ) -> _FileContext:
        """Load one file; ``origin`` is the including file and line (for errors about passed args)."""
        self.depth += 1
        if self.depth > 32:
            raise LaunchError("include nesting deeper than 32 (recursive include?)", *(origin or (path,)))
        root = _parse_xml(path)
        self.config.files.append(str(path))
        ctx = _FileContext(path, passed)
        self.children(root, ctx, scope)
        # pass_all_args may hand over args the child does not declare: that is not an error
        unused = [] if allow_unused else sorted(set(ctx.passed) - ctx.used_passed)
        if unused and origin is not None:
            raise LaunchError(f"unused args [{', '.join(unused)}] for include of {path}", *origin)
        if unused:
            raise LaunchError(f"unused args [{', '.join(unused)}]: not declared in this file", path)
        self.depth -= 1
        return ctx

    def children(self, parent: _Element, ctx: _FileContext, scope: _Scope) -> None:
        handlers = {
            "arg": self.tag_arg,
            "param": self.tag_param,
            "rosparam": self.tag_rosparam,
            "node": self.tag_node,
            "group": self.tag_group,
            "include": self.tag_include,
            "remap": self.tag_remap,
            "env": self.tag_env,
            "machine": self.tag_skip,
            "test": self.tag_skip,
        }
        for el in parent.children:
            handler = handlers.get(el.tag)
            if handler is None:
                raise ctx.error(f"unknown tag <{el.tag}>", el.line)
            if el.tag != "arg" and not self.active(el, ctx):
                continue
            handler(el, ctx, scope)

    def tag_arg(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(el, ctx, ("name", "default", "value", "doc"))
        if not self.active(el, ctx):
            return
        name = self.required_attr(el, "name", ctx)
        if "default" in el.attrib and "value" in el.attrib:
            raise ctx.error(f"arg {name!r} has both 'default' and 'value'", el.line)
        if name in ctx.args:
            raise ctx.error(f"arg {name!r} is declared twice", el.line)
        if name in ctx.passed:
            if "value" in el.attrib:
                raise ctx.error(f"arg {name!r} has a fixed value and cannot be overridden", el.line)
            ctx.used_passed.add(name)
            ctx.args[name] = ctx.passed[name]
        else:
            ctx.args[name] = self.attr(el, "value", ctx, self.attr(el, "default", ctx))
        if ctx.path == Path(self.config.files[0]) and ctx.args[name] is not None:
            self.config.args[name] = ctx.args[name]  # type: ignore[assignment]

    def tag_param(self, el: _Element, ctx: _FileContext, scope: _Scope, node_ns: str | None = None) -> None:
        self.allowed(el, ctx, ("name", "value", "type", "textfile", "binfile", "command"))
        name = self.required_attr(el, "name", ctx)
        full = self.resolve_param(name, ctx, el, scope, node_ns)
        if "command" in el.attrib:
            raise ctx.error(f"param {name!r}: command= is not supported (put the value in the file)", el.line)
        if "binfile" in el.attrib:
            raise ctx.error(f"param {name!r}: binfile= is not supported", el.line)
        type_ = (self.attr(el, "type", ctx) or "auto").strip()
        if "textfile" in el.attrib:
            file = Path(self.required_attr(el, "textfile", ctx))
            try:
                text = file.read_text()
            except OSError as exc:
                raise ctx.error(
                    f"param {name!r}: cannot read textfile {file}: {exc.strerror}", el.line
                ) from None
            self.config.params[full] = text
            return
        value = self.attr(el, "value", ctx)
        if value is None:
            raise ctx.error(f"param {name!r} needs value= (or textfile=)", el.line)
        self.config.params[full] = self.convert(value, type_, ctx, el.line, name)

    def convert(self, value: str, type_: str, ctx: _FileContext, line: int, name: str) -> Any:
        try:
            if type_ == "str" or type_ == "string":
                return value
            if type_ == "int":
                return int(value.strip(), 0)
            if type_ == "double":
                return float(value)
            if type_ == "bool":
                if value.strip().lower() in _TRUE:
                    return True
                if value.strip().lower() in _FALSE:
                    return False
                raise ValueError("not a boolean")
            if type_ == "yaml":
                return yaml.safe_load(value)
            if type_ != "auto":
                raise ctx.error(f"param {name!r}: unknown type {type_!r} (str|int|double|bool|yaml)", line)
        except (ValueError, yaml.YAMLError) as exc:
            raise ctx.error(f"param {name!r}: value {value!r} is not a valid {type_}: {exc}", line) from None
        stripped = value.strip()
        if stripped.lower() in ("true", "false"):
            return stripped.lower() == "true"
        for cast in (int, float):
            try:
                return cast(stripped)
            except ValueError:
                pass
        return value

    def resolve_param(
        self, name: str, ctx: _FileContext, el: _Element, scope: _Scope, node_ns: str | None
    ) -> str:
        _check_name(name, "parameter name", lambda m: ctx.error(m, el.line))
        if name.startswith("~"):
            if node_ns is None:
                raise ctx.error(f"private parameter {name!r} outside a <node>", el.line)
            return _ns_join(node_ns, name[1:])
        return _ns_join(node_ns or scope.ns, name)

    def tag_rosparam(
        self, el: _Element, ctx: _FileContext, scope: _Scope, node_ns: str | None = None
    ) -> None:
        self.allowed(el, ctx, ("command", "file", "param", "ns", "subst_value"))
        command = self.attr(el, "command", ctx, "load")
        ns = node_ns or scope.ns
        sub_ns = self.attr(el, "ns", ctx)
        if sub_ns:
            ns = _canonical_ns(_ns_join(ns, sub_ns))
        param = self.attr(el, "param", ctx)
        target = self.resolve_param(param, ctx, el, _Scope(ns), node_ns and ns) if param else ns
        if command == "delete":
            self.config.deleted.append(target)
            for key in [k for k in self.config.params if k == target or k.startswith(_canonical_ns(target))]:
                del self.config.params[key]
            return
        if command == "dump":
            self.config.notes.append(f"{ctx.path}:{el.line}: rosparam dump is ignored")
            return
        if command != "load":
            raise ctx.error(f"rosparam command={command!r} is not supported (load|delete|dump)", el.line)
        if "file" in el.attrib:
            file = Path(self.required_attr(el, "file", ctx))
            try:
                text = file.read_text()
            except OSError as exc:
                raise ctx.error(f"rosparam: cannot read {file}: {exc.strerror}", el.line) from None
        else:
            text = el.text
        if self.boolean(el, "subst_value", ctx):
            text = self.subst(text, ctx, el.line)
        try:
            value = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            offset = mark.line if mark is not None and "file" not in el.attrib else 0
            detail = str(getattr(exc, "problem", None) or exc).strip()
            raise ctx.error(f"rosparam: invalid YAML: {detail}", el.line + offset) from None
        if value is None:
            return
        if param:
            self._set_tree(target, value)
        elif isinstance(value, dict):
            self._set_tree(ns, value)
        else:
            raise ctx.error("rosparam: YAML without param= must be a dictionary", el.line)

    def _set_tree(self, name: str, value: Any) -> None:
        """Set ``name`` to ``value``, dictionaries key by key (roslaunch flattens them to leaves)."""
        if isinstance(value, dict) and value:
            for key, sub in value.items():
                self._set_tree(_ns_join(_canonical_ns(name), str(key)), sub)
            return
        for key in [k for k in self.config.params if k.startswith(_canonical_ns(name))]:
            del self.config.params[key]
        self.config.params[name] = value

    def tag_remap(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(el, ctx, ("from", "to"))
        src, dst = self.required_attr(el, "from", ctx), self.required_attr(el, "to", ctx)
        for name in (src, dst):
            _check_name(name, "remap name", lambda m: ctx.error(m, el.line))
        scope.remaps.append((src, dst))

    def tag_env(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(el, ctx, ("name", "value"))
        value = self.attr(el, "value", ctx)
        if value is None:
            raise ctx.error("<env> needs a 'value' attribute", el.line)
        scope.env[self.required_attr(el, "name", ctx)] = value

    def tag_skip(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.config.notes.append(f"{ctx.path}:{el.line}: <{el.tag}> is not supported here and was skipped")

    def tag_group(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(el, ctx, ("ns", "clear_params"))
        ns = self.attr(el, "ns", ctx)
        if ns:
            _check_name(ns, "namespace", lambda m: ctx.error(m, el.line))
        self.children(el, ctx, scope.child(ns))

    def tag_include(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(el, ctx, ("file", "ns", "clear_params", "pass_all_args"))
        file = Path(self.required_attr(el, "file", ctx))
        if not file.is_absolute():
            file = ctx.path.parent / file
        if not file.is_file():
            raise ctx.error(f"included file {file} does not exist", el.line)
        ns = self.attr(el, "ns", ctx)
        child = scope.child(ns)
        passed: dict[str, str] = {}
        if self.boolean(el, "pass_all_args", ctx):
            passed.update({k: v for k, v in ctx.args.items() if v is not None})
        for sub in el.children:
            if sub.tag == "env":
                if self.active(sub, ctx):
                    self.tag_env(sub, ctx, child)
            elif sub.tag == "arg":
                self.allowed(sub, ctx, ("name", "value", "default", "doc"))
                if not self.active(sub, ctx):
                    continue
                value = self.attr(sub, "value", ctx, self.attr(sub, "default", ctx))
                if value is None:
                    raise ctx.error(f"include arg {sub.attrib.get('name')!r} needs a value", sub.line)
                passed[self.required_attr(sub, "name", ctx)] = value
            else:
                raise ctx.error(f"<include> may contain only <arg> and <env>, not <{sub.tag}>", sub.line)
        self.load_file(file, child, passed, (ctx.path, el.line), self.boolean(el, "pass_all_args", ctx))

    def tag_node(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(
            el,
            ctx,
            (
                "pkg",
                "type",
                "name",
                "ns",
                "args",
                "output",
                "respawn",
                "respawn_delay",
                "required",
                "launch-prefix",
                "cwd",
                "machine",
                "clear_params",
            ),
        )
        pkg, type_ = self.required_attr(el, "pkg", ctx), self.required_attr(el, "type", ctx)
        name = self.required_attr(el, "name", ctx)
        if "/" in name:
            raise ctx.error(f"node name {name!r} must not contain '/' (use ns=)", el.line)
        _check_name(name, "node name", lambda m: ctx.error(m, el.line))
        node_scope = scope.child(self.attr(el, "ns", ctx))
        full_name = _ns_join(node_scope.ns, name)
        if any(n.name == full_name for n in self.config.nodes):
            raise ctx.error(f"node name {full_name!r} is used twice", el.line)
        output = self.attr(el, "output", ctx, "log")
        if output not in ("log", "screen"):
            raise ctx.error(f"output={output!r}: must be 'log' or 'screen'", el.line)
        respawn, required = self.boolean(el, "respawn", ctx), self.boolean(el, "required", ctx)
        if respawn and required:
            raise ctx.error(f"node {name!r} cannot be both respawn and required", el.line)
        delay_text = self.attr(el, "respawn_delay", ctx, "0")
        try:
            delay = float(delay_text or 0)
        except ValueError:
            raise ctx.error(f"respawn_delay={delay_text!r} is not a number", el.line) from None
        # children: private params and node-local remaps/env
        private_ns = _canonical_ns(full_name)
        for sub in el.children:
            if not self.active(sub, ctx):
                continue
            if sub.tag == "param":
                self.tag_param(sub, ctx, node_scope, private_ns)
            elif sub.tag == "rosparam":
                self.tag_rosparam(sub, ctx, node_scope, private_ns)
            elif sub.tag == "remap":
                self.tag_remap(sub, ctx, node_scope)
            elif sub.tag == "env":
                self.tag_env(sub, ctx, node_scope)
            else:
                raise ctx.error(f"<node> may not contain <{sub.tag}>", sub.line)
        kind = node_type(pkg, type_)
        if kind is None:
            raise ctx.error(f"unknown node type {pkg}/{type_}", el.line)
        args_text = self.attr(el, "args", ctx, "") or ""
        try:
            args = shlex.split(args_text)
        except ValueError as exc:
            raise ctx.error(f"args: {exc}", el.line) from None
        prefix = shlex.split(self.attr(el, "launch-prefix", ctx, "") or "")
        argv = [*prefix, self.python, "-m", "hrc_bridge", *kind.command, *args]
        if kind.ros_args:
            argv += [f"{src}:={dst}" for src, dst in node_scope.remaps]
            argv.append(f"__name:={name}")
            if node_scope.ns != "/":
                argv.append(f"__ns:={node_scope.ns.rstrip('/')}")
        env = dict(node_scope.env)
        if node_scope.ns != "/":
            env["ROS_NAMESPACE"] = node_scope.ns.rstrip("/")
        spec = NodeSpec(
            full_name, pkg, type_, argv, env, respawn, delay, required, output, str(ctx.path), el.line
        )
        if kind.skipped:
            self.config.skipped.append((spec, kind.note))
        else:
            self.config.nodes.append(spec)


def _find_package(pkg: str, ctx: _FileContext, line: int) -> Path:
    if pkg == "hrc_bridge":
        return PACKAGE_ROOT
    raise ctx.error(f"$(find {pkg}): unknown package (only hrc_bridge is installed here)", line)


def parse_cli_args(items: Iterable[str]) -> dict[str, str]:
    """``name:=value`` words as a dict; anything else raises :class:`LaunchError`."""
    out = {}
    for item in items:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise LaunchError(f"expected NAME:=VALUE, got {item!r}")
        out[name] = value
    return out


def load_launch(
    path: str | os.PathLike[str], args: Mapping[str, str] | None = None, python: str | None = None
) -> LaunchConfig:
    """Parse a launch file (and its includes) with top-level ``args`` into a :class:`LaunchConfig`."""
    config = LaunchConfig()
    path = Path(path).resolve()
    if not path.is_file():
        raise LaunchError("launch file does not exist", path)
    loader = _Loader(config, python or sys.executable)
    loader.load_file(path, _Scope(), dict(args or {}))
    config.params.setdefault("/run_id", str(uuid.uuid4()))
    return config


def find_launch_file(words: list[str]) -> tuple[Path, list[str]]:
    """Resolve ``FILE`` or ``PKG FILE`` (roslaunch style) to a path; returns it and the rest."""
    if len(words) >= 2 and words[0] == "hrc_bridge" and ":=" not in words[1]:
        return LAUNCH_SCRIPTS / words[1], words[2:]
    first = Path(words[0])
    if not first.exists() and not first.is_absolute() and (LAUNCH_SCRIPTS / first).is_file():
        return LAUNCH_SCRIPTS / first, words[1:]
    return first, words[1:]


# -------------------------------------------------------------------------------------------------
# Running


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@dataclass
class _Proc:
    spec: NodeSpec
    popen: subprocess.Popen[bytes] | None = None
    restarts: int = 0
    respawn_at: float | None = None
    threads: list[threading.Thread] = field(default_factory=list)
    log: IO[str] | None = None


class Launcher:
    """Run a :class:`LaunchConfig`: parameter server, processes, supervision and shutdown.

    ``env`` replaces the environment given to every process (default: ``os.environ``);
    ``isolated=True`` picks a free loopback port for the Zenoh rendezvous (``HRC_BRIDGE_ZENOH_PORT``)
    so the launch forms a graph of its own. ``embedded_core`` starts the parameter server in this
    process (needed unless a ``hrc-bridge core`` already runs on the graph).
    """

    def __init__(
        self,
        config: LaunchConfig,
        *,
        env: Mapping[str, str] | None = None,
        isolated: bool = False,
        embedded_core: bool = True,
        log_dir: str | os.PathLike[str] | None = None,
        out: IO[str] | None = None,
        sigint_timeout: float = 15.0,
        sigterm_timeout: float = 2.0,
        quiet: bool = False,
    ):
        self.config = config
        self.env = dict(os.environ if env is None else env)
        if isolated:
            self.env["HRC_BRIDGE_ZENOH_PORT"] = str(free_port())
            self.env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
        self.embedded_core = embedded_core
        self.log_dir = Path(log_dir) if log_dir else None
        self.out = out or sys.stdout
        self.sigint_timeout, self.sigterm_timeout = sigint_timeout, sigterm_timeout
        self.quiet = quiet
        self.procs = [_Proc(spec) for spec in config.nodes]
        self.core: Any = None
        self.exit_reason = ""
        self.exit_code = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._saved_env: dict[str, str | None] = {}

    # --- output --------------------------------------------------------------------------------

    def say(self, text: str) -> None:
        if self.quiet:
            return
        with self._lock:
            try:
                self.out.write(text + "\n")
                self.out.flush()
            except (ValueError, OSError):
                pass

    def _pump(self, proc: _Proc, stream: IO[bytes], to_screen: bool) -> None:
        prefix = f"[{proc.spec.name.lstrip('/')}] "
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace").rstrip("\n")
            if proc.log is not None:
                try:
                    proc.log.write(line + "\n")
                    proc.log.flush()
                except (ValueError, OSError):
                    pass
            if to_screen:
                self.say(prefix + line)
        stream.close()

    # --- lifecycle -----------------------------------------------------------------------------

    def __enter__(self) -> Launcher:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def start(self) -> None:
        """Start the parameter server, load the parameters, then start every node."""
        if "HRC_BRIDGE_ZENOH_CONFIG" in self.env:
            self.say(f"[launch] graph: zenoh config {self.env['HRC_BRIDGE_ZENOH_CONFIG']}")
        else:
            port = self.env.get("HRC_BRIDGE_ZENOH_PORT", "7447")
            self.say(f"[launch] graph: HRC_BRIDGE_ZENOH_PORT={port} (tools join it with that variable)")
        if self.embedded_core:
            self._start_core()
        for note in self.config.notes:
            self.say(f"[launch] {note}")
        for spec, why in self.config.skipped:
            self.say(f"[launch] skipping {spec.name} ({spec.pkg}/{spec.type}): {why}")
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
        for proc in self.procs:
            self._spawn(proc)

    def _start_core(self) -> None:
        # The Core joins the graph through this process's Zenoh session, which reads the graph
        # configuration from the environment when it first opens: set it before. (A session this
        # process has already opened keeps its graph; run the CLI in a subprocess to isolate.)
        for key in ("HRC_BRIDGE_ZENOH_PORT", "HRC_BRIDGE_ZENOH_CONFIG", "HRC_BRIDGE_NS"):
            self._saved_env[key] = os.environ.get(key)
            if key in self.env:
                os.environ[key] = self.env[key]
            else:
                os.environ.pop(key, None)
        from hrc_bridge.transport.core import Core

        self.core = Core(params=dict(self.config.params))
        self.core.start()

    def _spawn(self, proc: _Proc) -> None:
        spec = proc.spec
        env = {**self.env, **spec.env, "PYTHONUNBUFFERED": "1"}
        if self.log_dir and proc.log is None:
            proc.log = open(self.log_dir / f"{spec.name.strip('/').replace('/', '-')}.log", "a")
        try:
            proc.popen = subprocess.Popen(
                spec.argv,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                start_new_session=True,
            )
        except OSError as exc:
            raise LaunchError(f"cannot start node {spec.name}: {exc}", spec.file, spec.line) from None
        proc.respawn_at = None
        proc.threads = [
            threading.Thread(
                target=self._pump, args=(proc, proc.popen.stdout, spec.output == "screen"), daemon=True
            ),
            threading.Thread(target=self._pump, args=(proc, proc.popen.stderr, True), daemon=True),
        ]
        for thread in proc.threads:
            thread.start()
        self.say(f"[launch] started {spec.name} [pid {proc.popen.pid}]")

    def poll(self) -> bool:
        """Supervise once: reap, respawn, stop on required deaths. False once the launch is over."""
        now = time.monotonic()
        alive = False
        for proc in self.procs:
            popen = proc.popen
            if popen is None:
                if proc.respawn_at is not None and not self._stop.is_set():
                    if now >= proc.respawn_at:
                        proc.restarts += 1
                        self._spawn(proc)
                    alive = True
                continue
            code = popen.poll()
            if code is None:
                alive = True
                continue
            for thread in proc.threads:
                thread.join(timeout=1.0)
            proc.popen = None
            spec = proc.spec
            how = "finished cleanly" if code == 0 else f"died [pid {popen.pid}, exit code {code}]"
            self.say(f"[launch] process {spec.name} has {how}")
            if spec.required and not self._stop.is_set():
                self.exit_reason = f"required node {spec.name} exited with code {code}"
                self.exit_code = code if code > 0 else (0 if code == 0 else 1)
                self.say(f"[launch] {self.exit_reason}: stopping the launch")
                self._stop.set()
                return False
            if spec.respawn and not self._stop.is_set():
                proc.respawn_at = now + spec.respawn_delay
                self.say(f"[launch] respawning {spec.name} in {spec.respawn_delay:g} s")
                alive = True
        return alive and not self._stop.is_set()

    def spin(self, timeout: float | None = None, interval: float = 0.05) -> int:
        """Supervise until a required node ends, nothing is left running, stop(), or ``timeout``."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll():
            if deadline is not None and time.monotonic() >= deadline:
                self.exit_reason = f"timed out after {timeout:g} s"
                self.exit_code = 124
                break
            self._stop.wait(interval)
        if not self.exit_reason:
            self.exit_reason = "stopped" if self._stop.is_set() else "all processes have exited"
        return self.exit_code

    def stop(self) -> None:
        """Ask :meth:`spin` to return (thread- and signal-safe)."""
        self._stop.set()

    def shutdown(self) -> None:
        """Stop every process (SIGINT, SIGTERM, SIGKILL to each process group) and the Core."""
        self._stop.set()
        running = [p for p in reversed(self.procs) if p.popen is not None and p.popen.poll() is None]
        for step, sig, wait in (
            (0, signal.SIGINT, self.sigint_timeout),
            (1, signal.SIGTERM, self.sigterm_timeout),
            (2, signal.SIGKILL, 5.0),
        ):
            running = [p for p in running if p.popen is not None and p.popen.poll() is None]
            if not running:
                break
            if step:
                self.say(
                    f"[launch] {', '.join(p.spec.name for p in running)} still running: sending {sig.name}"
                )
            for proc in running:
                _signal_group(proc.popen, sig)  # type: ignore[arg-type]
            deadline = time.monotonic() + wait
            while time.monotonic() < deadline and any(p.popen.poll() is None for p in running):  # type: ignore[union-attr]
                time.sleep(0.02)
        for proc in self.procs:
            if proc.popen is not None:
                proc.popen.poll()
                # the group may hold grandchildren that outlived their parent
                _signal_group(proc.popen, signal.SIGKILL)
            for thread in proc.threads:
                thread.join(timeout=1.0)
            if proc.log is not None:
                proc.log.close()
                proc.log = None
        if self.core is not None:
            try:
                self.core.stop()
            finally:
                self.core = None
                for key, value in self._saved_env.items():
                    if value is None:
                        os.environ.pop(key, None)
                    else:
                        os.environ[key] = value

    def process(self, name: str) -> subprocess.Popen[bytes] | None:
        """The running process of node ``name`` (None while it is dead or respawning)."""
        for proc in self.procs:
            if proc.spec.name == name or proc.spec.name == "/" + name.lstrip("/"):
                return proc.popen
        raise KeyError(name)

    def restarts(self, name: str) -> int:
        for proc in self.procs:
            if proc.spec.name == "/" + name.lstrip("/"):
                return proc.restarts
        raise KeyError(name)


def _signal_group(popen: subprocess.Popen[bytes], sig: signal.Signals) -> None:
    try:
        os.killpg(popen.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


# -------------------------------------------------------------------------------------------------
# CLI


def _dump_params(params: Mapping[str, Any]) -> str:
    return yaml.safe_dump(dict(sorted(params.items())), default_flow_style=False, sort_keys=False)


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge launch [options] FILE|PKG FILE [arg:=value ...]``."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge launch",
        description="Start the processes of a roslaunch XML file (a subset of roslaunch) with an "
        "embedded parameter server. Ctrl-C stops every process.",
    )
    parser.add_argument(
        "words",
        nargs="+",
        metavar="FILE [arg:=value ...]",
        help="a launch file path, a file of launch_scripts/, or 'hrc_bridge FILE', then args",
    )
    graph = parser.add_mutually_exclusive_group()
    graph.add_argument(
        "--isolated", action="store_true", help="run on a graph of its own (a free loopback port)"
    )
    graph.add_argument(
        "--port", type=int, help="Zenoh rendezvous port on 127.0.0.1 (sets HRC_BRIDGE_ZENOH_PORT)"
    )
    graph.add_argument("--zenoh-config", metavar="FILE", help="Zenoh JSON5 config for every process")
    parser.add_argument(
        "--no-core", action="store_true", help="do not embed a parameter server (one runs already)"
    )
    parser.add_argument("--nodes", action="store_true", help="print the names of the nodes and exit")
    parser.add_argument(
        "--args", metavar="NODE", dest="node_args", help="print the command line of NODE and exit"
    )
    parser.add_argument("--dump-params", action="store_true", help="print the parameters as YAML and exit")
    parser.add_argument("--log-dir", metavar="DIR", help="also write each node's output to DIR/<node>.log")
    parser.add_argument(
        "--sigint-timeout",
        type=float,
        default=15.0,
        metavar="S",
        help="seconds to wait after SIGINT before SIGTERM (default 15)",
    )
    opts = parser.parse_intermixed_args(argv)
    try:
        path, rest = find_launch_file(opts.words)
        config = load_launch(path, parse_cli_args(rest))
    except LaunchError as exc:
        print(f"hrc-bridge launch: {exc}", file=sys.stderr)
        return 1
    if opts.nodes:
        print("\n".join(n.name for n in config.nodes))
        return 0
    if opts.node_args:
        try:
            print(shlex.join(config.node(opts.node_args).argv))
        except KeyError:
            print(f"hrc-bridge launch: no node {opts.node_args!r} in {path}", file=sys.stderr)
            return 1
        return 0
    if opts.dump_params:
        sys.stdout.write(_dump_params(config.params))
        return 0
    env = dict(os.environ)
    if opts.port is not None:
        env["HRC_BRIDGE_ZENOH_PORT"] = str(opts.port)
    if opts.zenoh_config:
        if not Path(opts.zenoh_config).is_file():
            print(f"hrc-bridge launch: zenoh config {opts.zenoh_config} does not exist", file=sys.stderr)
            return 1
        env["HRC_BRIDGE_ZENOH_CONFIG"] = str(Path(opts.zenoh_config).resolve())
    launcher = Launcher(
        config,
        env=env,
        isolated=opts.isolated,
        embedded_core=not opts.no_core,
        log_dir=opts.log_dir,
        sigint_timeout=opts.sigint_timeout,
    )

    def on_signal(signum: int, _frame: object) -> None:
        launcher.exit_reason = f"{signal.Signals(signum).name} received"
        launcher.exit_code = 130 if signum == signal.SIGINT else 143
        launcher.stop()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        launcher.start()
        launcher.spin()
    except LaunchError as exc:
        print(f"hrc-bridge launch: {exc}", file=sys.stderr)
        launcher.exit_code = 1
    except Exception as exc:  # the core failed to start, a port is taken, ...
        print(f"hrc-bridge launch: {type(exc).__name__}: {exc}", file=sys.stderr)
        launcher.exit_code = 1
    finally:
        launcher.say(f"[launch] shutting down: {launcher.exit_reason or 'error'}")
        launcher.shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return launcher.exit_code
