"""``hrc-bridge node``: rosnode on hrc_bridge (arguments and output as ROS 1's).

``list``, ``info NODE...``, ``ping [-c N] NODE`` / ``ping -a`` (a round trip to the node's metadata
queryable, where rosnode calls the node's XML-RPC ``getPid``), ``kill NODE...`` / ``kill -a`` (the
node shuts down, as on the XML-RPC ``shutdown`` call; a rospy program's ``spin()`` then returns).
Left out on purpose: ``machine`` (no machine URIs here) and ``cleanup`` (a node that dies takes its
registrations with it: there is nothing stale to clean).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from collections.abc import Sequence

from hrc_bridge.tools.base import Interrupt, Parser, Tool, ToolError, resolve, run
from hrc_bridge.transport import graph, keys

#: rosnode's ping timeout (seconds)
PING_TIMEOUT = 3.0


def _node_list(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    for name in graph.nodes(session=tool.session):
        print(name)
    return 0


def _node_info(tool: Tool, args: argparse.Namespace) -> int:
    for spec in args.nodes:
        name = resolve(spec)
        if not tool.wait_for(functools.partial(tool.has_node, name), tool.discovery_wait):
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


def _known_nodes(tool: Tool, wanted: list[str]) -> list[str]:
    """The resolved names of ``wanted``, once discovery has seen them all (ToolError naming the rest)."""
    resolved = [resolve(n) for n in wanted]
    tool.wait_for(lambda: all(tool.has_node(n) for n in resolved), tool.discovery_wait)
    unknown = [n for n in resolved if not tool.has_node(n)]
    if unknown:
        raise ToolError("Unknown node(s): " + ", ".join(unknown))
    return resolved


def _ping_once(tool: Tool, name: str) -> float | None:
    """Milliseconds of one round trip to ``name``, or None when it does not answer in time."""
    start = time.perf_counter()
    for reply in tool.session.get(keys.meta_key(name), timeout=PING_TIMEOUT):
        if reply.ok is not None:
            return (time.perf_counter() - start) * 1000.0
    return None


def _node_ping(tool: Tool, args: argparse.Namespace) -> int:
    if args.all:
        if args.node:
            raise ToolError(f"Invalid arguments '{args.node}' used with --all")
        if args.count:
            raise ToolError("-c may not be used with --all")
        tool.settle()
        names = graph.nodes(session=tool.session)
        print("Will ping the following nodes: \n" + "".join(f" * {n}\n" for n in names), end="")
        failed = []
        for name in names:
            ms = _ping_once(tool, name)
            if ms is None:
                failed.append(name)
                print(f"connection to [{name}] timed out", file=sys.stderr)
            else:
                print(f"reply from {name}\ttime={ms:f}ms")
        if failed:
            print("ERROR: connection to the following nodes failed: " + ", ".join(failed), file=sys.stderr)
        return 1 if failed else 0
    if not args.node:
        raise ToolError("Please enter a node to ping")
    name = resolve(args.node)
    print(f"rosnode: node is [{name}]")
    if not tool.wait_for(lambda: tool.has_node(name), tool.discovery_wait):
        raise ToolError(f"cannot ping [{name}]: unknown node")
    print(f"pinging {name} with a timeout of {PING_TIMEOUT}s", flush=True)
    count, total = 0, 0.0
    with Interrupt() as interrupted:
        while not interrupted.is_set():
            ms = _ping_once(tool, name)
            if ms is None:
                raise ToolError(f"connection to [{name}] timed out")
            count, total = count + 1, total + ms
            print(f"reply from {name}\ttime={ms:f}ms", flush=True)
            if args.count and count >= args.count:
                break
            interrupted.wait(1.0)
    if count > 1:
        print(f"ping average: {total / count:f}ms")
    return 0


def _node_kill(tool: Tool, args: argparse.Namespace) -> int:
    if args.all:
        tool.settle()
        names = graph.nodes(session=tool.session)
        if not names:
            raise ToolError("No nodes running")
    elif not args.nodes:
        raise ToolError("Please specify nodes to kill, or -a for all")
    else:
        names = _known_nodes(tool, args.nodes)
    if len(names) > 1:
        print("killing:\n" + "\n".join(f" * {n}" for n in names), flush=True)
    else:
        print(f"killing {names[0]}", flush=True)
    for name in names:
        list(tool.session.get(f"{keys.meta_key(name)}?shutdown", timeout=PING_TIMEOUT))
    # done when their graph registrations are gone (as rosnode, which unregisters them)
    tool.wait_for(lambda: not any(tool.has_node(n) for n in names), PING_TIMEOUT)
    failed = [n for n in names if tool.has_node(n)]
    if failed:
        raise ToolError("Failed to kill: " + ", ".join(failed))
    print("killed")
    return 0


def main(argv: Sequence[str]) -> int:
    """``hrc-bridge node ...`` (rosnode)."""
    parser = Parser(
        prog="hrc-bridge node",
        description="rosnode: information about nodes. Left out on purpose: machine (no machine URIs) "
        "and cleanup (nothing goes stale: a dead node's registrations go with it).",
    )
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=Parser)
    verbs.add_parser("list", help="list active nodes")
    p = verbs.add_parser("info", help="print information about node")
    p.add_argument("nodes", nargs="+", metavar="node")
    p = verbs.add_parser("ping", help="test connectivity to node")
    p.add_argument("node", nargs="?")
    p.add_argument("-a", "--all", action="store_true", help="ping all nodes")
    p.add_argument("-c", dest="count", type=int, metavar="COUNT", help="number of pings to send")
    p = verbs.add_parser("kill", help="kill a running node")
    p.add_argument("nodes", nargs="*", metavar="node")
    p.add_argument("-a", "--all", action="store_true", help="kill all nodes")
    commands = {"list": _node_list, "info": _node_info, "ping": _node_ping, "kill": _node_kill}
    return run("hrc-bridge node", parser, argv, commands, "rosnode")
