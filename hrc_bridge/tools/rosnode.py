"""``hrc-bridge node``: rosnode on hrc_bridge: ``list``, ``info NODE...`` (output as ROS 1's)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from hrc_bridge.tools.base import Parser, Tool, ToolError, resolve, run
from hrc_bridge.transport import graph


def _node_list(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    for name in graph.nodes(session=tool.session):
        print(name)
    return 0


def _node_info(tool: Tool, args: argparse.Namespace) -> int:
    for spec in args.nodes:
        name = resolve(spec)
        if not tool.wait_for(lambda name=name: tool.has_node(name), tool.discovery_wait):
            raise ToolError(f"Unknown node [{name}]")
        tool.settle(0.5, 0.1)
        info = graph.node_info(name, session=tool.session)
        if info is None:
            raise ToolError(f"node [{name}] does not answer")
        pubs = sorted({(t.name, t.type) for t in info.publications})
        subs = sorted({(t.name, t.type) for t in info.subscriptions})
        srvs = sorted({s.name for s in info.services})
        lines = ["-" * 80, f"Node [{name}]"]
        lines += ["Publications: ", *(f" * {n} [{t}]" for n, t in pubs)] if pubs else ["Publications: None"]
        lines.append("")
        lines += ["Subscriptions: ", *(f" * {n} [{t}]" for n, t in subs)] if subs else ["Subscriptions: None"]
        lines.append("")
        lines += ["Services: ", *(f" * {n}" for n in srvs)] if srvs else ["Services: None"]
        lines += ["", "", f"Pid: {info.pid}", ""]
        print("\n".join(lines))
    return 0


def main(argv: Sequence[str]) -> int:
    """``hrc-bridge node ...`` (rosnode)."""
    parser = Parser(prog="hrc-bridge node", description="rosnode: information about nodes.")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=Parser)
    verbs.add_parser("list", help="list active nodes")
    p = verbs.add_parser("info", help="print information about node")
    p.add_argument("nodes", nargs="+", metavar="node")
    return run("hrc-bridge node", parser, argv, {"list": _node_list, "info": _node_info}, "rosnode")
