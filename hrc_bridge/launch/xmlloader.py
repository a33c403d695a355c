"""The roslaunch XML loader: a launch file (and its includes) into a :class:`LaunchConfig`.

The subset of roslaunch XML that the original system's launch files use. Supported tags:
``launch``, ``arg`` (``default``/``value``/``doc``), ``param`` (``value``, ``type``, ``textfile``;
``command`` is refused), ``rosparam`` (``command="load|delete"``, ``file``, ``param``, ``ns``,
``subst_value``, inline YAML), ``node`` (``pkg``, ``type``, ``name``, ``ns``, ``args``, ``output``,
``respawn``, ``respawn_delay``, ``required``, ``launch-prefix``; children ``param``, ``rosparam``,
``remap``, ``env``), ``group`` (``ns``), ``include`` (``file``, ``ns``, ``pass_all_args``; children
``arg``, ``env``), ``remap`` and ``env`` at any scope; ``machine`` and ``test`` are skipped with a
note. Every tag takes ``if``/``unless``. Substitutions: :mod:`hrc_bridge.launch.substitution_args`.

Packages (``$(find pkg)``, a node's ``pkg``) resolve through :class:`hrc_bridge.rospack.RosPack`: the
package path, ``hrc_bridge`` itself, then hrc_bridge's stand-ins; each one used is recorded in
:attr:`LaunchConfig.packages`. What a node line runs is :func:`hrc_bridge.launch.config.node_command`.
Errors in a launch file are one line naming the file and the line (:class:`LaunchError`).
"""

from __future__ import annotations

import os
import shlex
import sys
import uuid
import xml.parsers.expat
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hrc_bridge.launch.config import (
    LaunchConfig,
    LaunchError,
    NodeSpec,
    canonical_ns,
    check_name,
    node_command,
    ns_join,
    subcommand_available,
)
from hrc_bridge.launch.substitution_args import SubstContext, resolve_args
from hrc_bridge.resources import launch_dir
from hrc_bridge.rospack import Package, PackageNotFoundError, RosPack

__all__ = ["find_launch_file", "load_launch", "parse_cli_args"]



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
        raise LaunchError(f"cannot read launch file: {exc.strerror or exc}", path) from exc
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
        raise LaunchError(f"malformed XML: {reason} (column {exc.offset + 1})", path, exc.lineno) from exc
    if roots[0].tag != "launch":
        raise LaunchError(f"root element must be <launch>, not <{roots[0].tag}>", path, roots[0].line)
    return roots[0]






@dataclass
class _Scope:
    """The lexical context of a tag: namespace, remaps and env inherited by the nodes below it."""

    ns: str = "/"
    remaps: list[tuple[str, str]] = field(default_factory=list)
    env: dict[str, str] = field(default_factory=dict)

    def child(self, ns: str | None = None) -> _Scope:
        return _Scope(
            canonical_ns(ns_join(self.ns, ns)) if ns else self.ns, list(self.remaps), dict(self.env)
        )


_TRUE, _FALSE = {"true", "1"}, {"false", "0"}


class _FileContext(SubstContext):
    """Per-file state: the file's path, the args passed to it and its own (roslaunch scopes args
    per file); the anonymous names and the package finder are the launch's."""

    def __init__(self, path: Path, passed: Mapping[str, str], anon: dict[str, str],
                 find: Callable[[str, SubstContext, int], Path]):
        super().__init__(path, {}, anon, find)
        self.passed = dict(passed)
        self.used_passed: set[str] = set()


class _Loader:
    """Walks the XML of a launch file (and its includes) into a :class:`LaunchConfig`."""

    def __init__(self, config: LaunchConfig, python: str, rospack: RosPack,
                 commands: Callable[[str], bool]):
        self.config = config
        self.python = python
        self.rospack = rospack
        self.commands = commands
        self.anon: dict[str, str] = {}
        self.depth = 0

    # --- packages ------------------------------------------------------------------------------

    def find_package(self, name: str, ctx: SubstContext, line: int) -> Path:
        """``$(find name)``: the package's folder, recorded in :attr:`LaunchConfig.packages`."""
        try:
            package = self.rospack.find(name)
        except PackageNotFoundError as exc:
            raise ctx.error(f"$(find {name}): {exc}", line) from exc
        self.config.packages.setdefault(name, package)
        return package.path

    def node_package(self, name: str) -> Package | None:
        """The package of a node line, when one is found (the table may map the type anyway)."""
        try:
            package = self.rospack.find(name)
        except PackageNotFoundError:
            return None
        self.config.packages.setdefault(name, package)
        return package

    # --- attribute helpers ---------------------------------------------------------------------

    def attr(self, el: _Element, name: str, ctx: _FileContext, default: str | None = None) -> str | None:
        if name not in el.attrib:
            return default
        return resolve_args(el.attrib[name], ctx, el.line)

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
        ctx = _FileContext(path, passed, self.anon, self.find_package)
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
        value = ctx.args[name]
        if ctx.path == Path(self.config.files[0]) and value is not None:
            self.config.args[name] = value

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
                ) from exc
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
            raise ctx.error(f"param {name!r}: value {value!r} is not a valid {type_}: {exc}", line) from exc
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
        check_name(name, "parameter name", lambda m: ctx.error(m, el.line))
        if name.startswith("~"):
            if node_ns is None:
                raise ctx.error(f"private parameter {name!r} outside a <node>", el.line)
            return ns_join(node_ns, name[1:])
        return ns_join(node_ns or scope.ns, name)

    def tag_rosparam(
        self, el: _Element, ctx: _FileContext, scope: _Scope, node_ns: str | None = None
    ) -> None:
        self.allowed(el, ctx, ("command", "file", "param", "ns", "subst_value"))
        command = self.attr(el, "command", ctx, "load")
        ns = node_ns or scope.ns
        sub_ns = self.attr(el, "ns", ctx)
        if sub_ns:
            ns = canonical_ns(ns_join(ns, sub_ns))
        param = self.attr(el, "param", ctx)
        target = self.resolve_param(param, ctx, el, _Scope(ns), node_ns and ns) if param else ns
        if command == "delete":
            self.config.deleted.append(target)
            for key in [k for k in self.config.params if k == target or k.startswith(canonical_ns(target))]:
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
                raise ctx.error(f"rosparam: cannot read {file}: {exc.strerror}", el.line) from exc
        else:
            text = el.text
        if self.boolean(el, "subst_value", ctx):
            text = resolve_args(text, ctx, el.line)
        try:
            value = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            offset = mark.line if mark is not None and "file" not in el.attrib else 0
            detail = str(getattr(exc, "problem", None) or exc).strip()
            raise ctx.error(f"rosparam: invalid YAML: {detail}", el.line + offset) from exc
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
                self._set_tree(ns_join(canonical_ns(name), str(key)), sub)
            return
        for key in [k for k in self.config.params if k.startswith(canonical_ns(name))]:
            del self.config.params[key]
        self.config.params[name] = value

    def tag_remap(self, el: _Element, ctx: _FileContext, scope: _Scope) -> None:
        self.allowed(el, ctx, ("from", "to"))
        src, dst = self.required_attr(el, "from", ctx), self.required_attr(el, "to", ctx)
        for name in (src, dst):
            check_name(name, "remap name", lambda m: ctx.error(m, el.line))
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
            check_name(ns, "namespace", lambda m: ctx.error(m, el.line))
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
        check_name(name, "node name", lambda m: ctx.error(m, el.line))
        node_scope = scope.child(self.attr(el, "ns", ctx))
        full_name = ns_join(node_scope.ns, name)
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
        except ValueError as exc:
            raise ctx.error(f"respawn_delay={delay_text!r} is not a number", el.line) from exc
        # children: private params and node-local remaps/env
        private_ns = canonical_ns(full_name)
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
        try:
            kind = node_command(pkg, type_, self.node_package(pkg), self.python, self.commands)
        except LaunchError as exc:
            raise ctx.error(exc.message, el.line) from exc
        args_text = self.attr(el, "args", ctx, "") or ""
        try:
            args = shlex.split(args_text)
        except ValueError as exc:
            raise ctx.error(f"args: {exc}", el.line) from exc
        prefix = shlex.split(self.attr(el, "launch-prefix", ctx, "") or "")
        argv = [*prefix, *kind.argv, *args]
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
    path: str | os.PathLike[str],
    args: Mapping[str, str] | None = None,
    python: str | None = None,
    *,
    rospack: RosPack | None = None,
    commands: Callable[[str], bool] | None = None,
) -> LaunchConfig:
    """Parse a launch file (and its includes) with top-level ``args`` into a :class:`LaunchConfig`.

    Args:
        path: the launch file.
        args: ``name -> value`` of the top-level file's ``<arg>``s.
        python: the interpreter the nodes run under (default: this one).
        rospack: the packages to resolve (default: the package path of ``os.environ``).
        commands: whether an ``hrc-bridge`` subcommand is registered (default: the dispatcher's).

    Raises:
        LaunchError: the file or an include is missing or wrong (``FILE:LINE: message``).
    """
    config = LaunchConfig()
    path = Path(path).resolve()
    if not path.is_file():
        raise LaunchError("launch file does not exist", path)
    loader = _Loader(config, python or sys.executable, rospack or RosPack(), commands or subcommand_available)
    loader.load_file(path, _Scope(), dict(args or {}))
    config.params.setdefault("/run_id", str(uuid.uuid4()))
    return config


def find_launch_file(words: list[str], rospack: RosPack | None = None) -> tuple[Path, list[str]]:
    """Resolve ``FILE`` or ``PKG FILE`` (roslaunch style) to a path; returns it and the rest.

    ``PKG FILE`` looks for ``FILE`` below the package's folder (``launch/`` first, as roslaunch
    finds it); a bare ``FILE`` that does not exist is looked up among hrc_bridge's launch files.

    Raises:
        LaunchError: the package is unknown, or holds no (or several) files of that name.
    """
    if len(words) >= 2 and ":=" not in words[0] and ":=" not in words[1] and not (
        words[0].endswith(".launch") or Path(words[0]).is_file()
    ):
        pkg, name = words[0], words[1]
        if pkg == "hrc_bridge":
            return launch_dir() / name, words[2:]
        try:
            package = (rospack or RosPack()).find(pkg)
        except PackageNotFoundError as exc:
            raise LaunchError(str(exc)) from exc
        found = sorted(p for p in package.path.rglob(name) if p.is_file())
        if not found:
            raise LaunchError(f"no launch file {name!r} in package {pkg} ({package.path})")
        preferred = [p for p in found if p.parent == package.path / "launch"]
        if len(preferred) != 1 and len(found) > 1:
            raise LaunchError(f"several files {name!r} in package {pkg}: {', '.join(map(str, found))}")
        return (preferred or found)[0], words[2:]
    first = Path(words[0])
    if not first.exists() and not first.is_absolute() and (launch_dir() / first).is_file():
        return launch_dir() / first, words[1:]
    return first, words[1:]
