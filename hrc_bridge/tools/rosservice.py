"""``hrc-bridge service``: rosservice on hrc_bridge: ``list [-n] [NS]``, ``call [--wait] /srv [ARGS...]``,
``type /srv``, ``info /srv``, ``args /srv``, ``find TYPE`` (same arguments and output as ROS 1's).
Left out on purpose: ``uri`` (services have no ``rosrpc://`` URI here).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from hrc_bridge import msg as _msg
from hrc_bridge.tools.base import Parser, Tool, ToolError, one_line, resolve, run
from hrc_bridge.tools.message_text import fill, strify, yaml_args
from hrc_bridge.transport import graph
from hrc_bridge.transport.exceptions import ServiceException
from hrc_bridge.transport.services import ServiceProxy


def _service_token(tool: Tool, spec: str, wait: bool = False) -> Any:
    name = resolve(spec)
    toks = tool.wait_for(lambda: tool.find("srv", name), None if wait else tool.discovery_wait)
    if not toks:
        raise ToolError(f"Service [{name}] is not available.")
    return toks[0]


def _service_list(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    prefix = resolve(args.namespace) if args.namespace else "/"
    prefix = prefix if prefix.endswith("/") else prefix + "/"
    rows = sorted(
        {(s.name, s.node) for s in graph.services(session=tool.session) if s.name.startswith(prefix)}
    )
    for name, node in rows:
        print(f"{name} {node}" if args.nodes else name)
    return 0


def _service_find(tool: Tool, args: argparse.Namespace) -> int:
    """rosservice find: the services of a type, one per line, sorted."""
    tool.settle()
    wanted = _msg.normalize(args.type)
    for name in sorted({s.name for s in graph.services(session=tool.session) if s.type == wanted}):
        print(name)
    return 0


def _service_type(tool: Tool, args: argparse.Namespace) -> int:
    print(_service_token(tool, args.service).type)
    return 0


def _service_class(type_: str) -> Any:
    try:
        return _msg.get_service_class(type_)
    except _msg.UnknownTypeError as exc:
        raise ToolError(f"Unknown service type [{type_}]") from exc


def _service_info(tool: Tool, args: argparse.Namespace) -> int:
    tok = _service_token(tool, args.service)
    lines = [f"Node: {tok.node}", f"Type: {tok.type}"]
    try:
        lines.append("Args: " + " ".join(_service_class(tok.type)._request_class.__slots__))
    except ToolError:
        lines.append("Args: ?")
    print("\n".join(lines))
    return 0


def _service_args(tool: Tool, args: argparse.Namespace) -> int:
    tok = _service_token(tool, args.service)
    print(" ".join(_service_class(tok.type)._request_class.__slots__))
    return 0


def _service_call(tool: Tool, args: argparse.Namespace) -> int:
    tok = _service_token(tool, args.service, args.wait)
    srv = _service_class(tok.type)
    if srv._md5sum != tok.md5sum:
        raise ToolError(f"service [{tok.name}] has md5 {tok.md5sum} for {tok.type}, ours is {srv._md5sum}")
    request = srv._request_class()
    try:
        fill(request, yaml_args(args.args), tool.node.clock.now())
    except ToolError as exc:
        raise ToolError(f"Incompatible arguments to call service: {exc}") from exc
    proxy = ServiceProxy(tok.name, srv, timeout=args.timeout, node=tool.node)
    try:
        response = proxy.call(request)
    except ServiceException as exc:
        raise ToolError(f"service call failed: {one_line(exc)}") from exc
    finally:
        proxy.close()
    if args.verbose:
        print(strify(request))
        print("---")
    print(strify(response))
    return 0


def main(argv: Sequence[str]) -> int:
    """``hrc-bridge service ...`` (rosservice)."""
    parser = Parser(
        prog="hrc-bridge service",
        description="rosservice: list, call and inspect services. Left out on purpose: uri (no rosrpc URIs).",
    )
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=Parser)
    p = verbs.add_parser("list", help="list active services")
    p.add_argument("namespace", nargs="?")
    p.add_argument("-n", "--nodes", action="store_true", help="print nodes that provide service(s)")
    p = verbs.add_parser("call", help="call the service with the provided args")
    p.add_argument("service")
    p.add_argument("args", nargs="*", help="request fields as YAML (a dict, or values in field order)")
    p.add_argument("--wait", action="store_true", help="wait for service to be advertised")
    p.add_argument("-v", dest="verbose", action="store_true", help="print the request too")
    p.add_argument("--timeout", type=float, default=None, help="seconds the call may take")
    for verb, text in (
        ("type", "print service type"),
        ("info", "print information about service"),
        ("args", "print service arguments"),
    ):
        verbs.add_parser(verb, help=text).add_argument("service")
    verbs.add_parser("find", help="find services by service type").add_argument("type")
    commands = {
        "list": _service_list,
        "call": _service_call,
        "type": _service_type,
        "info": _service_info,
        "args": _service_args,
        "find": _service_find,
    }
    return run("hrc-bridge service", parser, argv, commands, "rosservice")

