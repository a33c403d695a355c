"""``hrc-bridge param``: rosparam on hrc_bridge: ``get [-p] NAME``, ``set [-t FILE] NAME VALUE``,
``list [NS]``, ``load FILE [NS]``, ``dump FILE [NS]``, ``delete NAME`` (YAML like rosparam; a dict
value updates key by key).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Any

import yaml

from hrc_bridge.tools.base import Parser, Tool, ToolError, one_line, resolve, run
from hrc_bridge.transport import names
from hrc_bridge.transport.exceptions import ROSException
from hrc_bridge.transport.params import ParamClient


class _Params:
    """The graph's parameter server; its absence is one line naming what could not be done."""

    def __init__(self, tool: Tool) -> None:
        self._client = ParamClient(tool.session)

    def request(self, op: str, key: str = "/", **fields: Any) -> Any:
        try:
            return self._client.request(op, key, **fields)
        except ROSException as exc:
            if self._client.available():
                raise
            what = "list parameters" if op == "names" else f"{op} parameter [{key}]"
            raise ToolError(
                f"no parameter server on the graph (start 'hrc-bridge core' or a launcher): cannot {what}"
            ) from exc


def _params(tool: Tool) -> _Params:
    return _Params(tool)


def _param_yaml(value: Any) -> str:
    dump = yaml.safe_dump(value, default_flow_style=False)
    if dump.endswith("\n...\n"):
        dump = dump[:-5]
    return dump


def _set_tree(client: Any, key: str, value: Any) -> None:
    """rosparam's ``set_param_raw``: a dict updates its keys one by one, anything else is set."""
    if isinstance(value, dict) and value:
        for k, v in value.items():
            _set_tree(client, names.ns_join(key if key.endswith("/") else key + "/", str(k)), v)
    else:
        client.request("set", key, value=value)


def _param_get(tool: Tool, args: argparse.Namespace) -> int:
    key = resolve(args.name)
    try:
        value = _params(tool).request("get", key)
    except KeyError as exc:
        raise ToolError(f"Parameter [{key}] is not set") from exc
    if args.pretty and isinstance(value, dict):
        _pretty_print(value)
    elif args.pretty and isinstance(value, str):
        print(value)
    else:
        sys.stdout.write(_param_yaml(value) + "\n")
    return 0


def _pretty_print(value: dict, indent: str = "") -> None:
    for k in sorted(value):
        v = value[k]
        if isinstance(v, dict):
            print(f"{indent}{k}:")
            _pretty_print(v, indent + "  ")
        elif isinstance(v, str) and "\n" in v:
            print(f"{indent}{k}: |")
            for line in v.split("\n"):
                print(f"{indent}  {line}")
        elif isinstance(v, str):
            print(f"{indent}{k}: {v}")
        else:
            sys.stdout.write(f"{indent}{k}: {_param_yaml(v).rstrip()}\n")


def _param_set(tool: Tool, args: argparse.Namespace) -> int:
    key = resolve(args.name)
    if args.textfile:
        if args.value is not None:
            raise ToolError("give either a value or -t FILE, not both")
        with open(args.textfile) as f:
            value: Any = f.read()
    elif args.value is None:
        raise ToolError("a value is required")
    else:
        try:
            value = yaml.safe_load(args.value) if args.value != "" else ""
        except yaml.YAMLError as exc:
            raise ToolError(f"invalid value: {one_line(exc)}") from exc
    if key == "/" and not isinstance(value, dict):
        raise ToolError("global / can only be set to a dictionary")
    _set_tree(_params(tool), key, value)
    return 0


def _param_list(tool: Tool, args: argparse.Namespace) -> int:
    prefix = resolve(args.namespace) if args.namespace else "/"
    names_ = _params(tool).request("names", "/")
    base = prefix.rstrip("/")
    for name in sorted(names_):
        if not base or name == base or name.startswith(base + "/"):
            print(name)
    return 0


def _param_dump(tool: Tool, args: argparse.Namespace) -> int:
    key = resolve(args.namespace) if args.namespace else "/"
    try:
        tree = _params(tool).request("get", key)
    except KeyError as exc:
        raise ToolError(f"Parameter [{key}] is not set") from exc
    text = yaml.safe_dump(tree, default_flow_style=False)
    if args.file == "-":
        sys.stdout.write(text)
    else:
        with open(args.file, "w") as f:
            f.write(text)
    return 0


def _param_load(tool: Tool, args: argparse.Namespace) -> int:
    ns = resolve(args.namespace) if args.namespace else "/"
    if args.file == "-":
        text = sys.stdin.read()
    else:
        if not os.path.isfile(args.file):
            raise ToolError(f"file [{args.file}] does not exist")
        with open(args.file) as f:
            text = f.read()
    try:
        docs = [d for d in yaml.safe_load_all(text) if d is not None]
    except yaml.YAMLError as exc:
        raise ToolError(f"{args.file}: invalid YAML: {one_line(exc)}") from exc
    client = _params(tool)
    for doc in docs:
        if ns == "/" and not isinstance(doc, dict):
            raise ToolError(f"{args.file}: global / can only be set to a dictionary")
        _set_tree(client, ns, doc)
    return 0


def _param_delete(tool: Tool, args: argparse.Namespace) -> int:
    key = resolve(args.name)
    try:
        _params(tool).request("delete", key)
    except KeyError as exc:
        raise ToolError(f"Parameter [{key}] is not set") from exc
    return 0


def main(argv: Sequence[str]) -> int:
    """``hrc-bridge param ...`` (rosparam)."""
    parser = Parser(
        prog="hrc-bridge param",
        description="rosparam: get, set and delete parameters on the parameter server.",
    )
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=Parser)
    p = verbs.add_parser("get", help="get parameter")
    p.add_argument("name")
    p.add_argument("-p", dest="pretty", action="store_true", help="pretty print (not YAML-safe)")
    p = verbs.add_parser("set", help="set parameter")
    p.add_argument("name")
    p.add_argument("value", nargs="?", help="YAML value")
    p.add_argument("-t", "--textfile", help="set the parameter to the contents of a text file")
    p = verbs.add_parser("list", help="list parameter names")
    p.add_argument("namespace", nargs="?")
    p = verbs.add_parser("load", help="load parameters from a YAML file ('-' for stdin)")
    p.add_argument("file")
    p.add_argument("namespace", nargs="?")
    p = verbs.add_parser("dump", help="dump parameters to a YAML file ('-' for stdout)")
    p.add_argument("file")
    p.add_argument("namespace", nargs="?")
    p = verbs.add_parser("delete", help="delete parameter")
    p.add_argument("name")
    commands = {
        "get": _param_get,
        "set": _param_set,
        "list": _param_list,
        "load": _param_load,
        "dump": _param_dump,
        "delete": _param_delete,
    }
    return run("hrc-bridge param", parser, argv, commands, "rosparam")

