"""What every ros* tool shares: its graph connection, argument parser, dispatch and one-line errors.

A tool run is one :class:`Tool` (a Zenoh session, the graph cache, a node made on first use); a verb
is ``func(tool, args) -> exit code``. :func:`run` parses ``argv``, runs the verb and turns any
:class:`ToolError` (and the transport's and message layer's errors) into one line on stderr with exit
code 1; argparse usage errors exit 2 (:class:`Parser`).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from hrc_bridge import msg as _msg
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.subcommands import Parser
from hrc_bridge.transport import graph, names, session
from hrc_bridge.transport.exceptions import ROSException
from hrc_bridge.transport.node import Node

#: how long a tool that just joined the graph waits for an endpoint it does not know yet
DISCOVERY_WAIT = 2.0
#: the same, for a tool run inside a process that was already on the graph (its view is current)
WARM_DISCOVERY_WAIT = 0.5

__all__ = ["Interrupt", "Parser", "Tool", "ToolError", "one_line", "resolve", "run", "write_out"]


class ToolError(HrcBridgeError):
    """A user-facing failure: printed as one line, exit code 1."""


# --- shared plumbing --------------------------------------------------------------------------------


class Tool:
    """The graph connection of one tool run: session, graph cache and (lazily) a node."""

    def __init__(self, name: str) -> None:
        self.name = name
        current = session._session
        # a tool run inside a process that is already on the graph (tests, scripts) leaves it there
        self._owns_session = current is None or current.is_closed()
        self.session = session.get_session()
        self._node: Any = None

    @property
    def node(self) -> Any:
        if self._node is None:
            self._node = Node(self.name, anonymous=True, disable_rosout=True, session=self.session)
        return self._node

    def cache(self) -> Any:
        return graph.GraphCache.of(self.session)

    def settle(self, timeout: float = 1.0, quiet: float = 0.2) -> None:
        """Let discovery catch up: wait until the endpoint set stops changing (at most ``timeout``)."""
        cache = self.cache()
        deadline = time.monotonic() + timeout
        last, since = -1, time.monotonic()
        while time.monotonic() < deadline:
            with cache.cond:
                count = len(cache.tokens)
            if count != last:
                last, since = count, time.monotonic()
            elif time.monotonic() - since >= quiet and count:
                return
            time.sleep(0.02)

    def wait_for(self, predicate: Callable[[], Any], timeout: float | None) -> Any:
        """``predicate()`` once true (re-checked on graph changes); falsy after ``timeout``."""
        cache = self.cache()
        box: list[Any] = []

        def check() -> bool:
            value = predicate()
            if value:
                box.append(value)
            return bool(value)

        cache.wait_for(check, timeout)
        return box[0] if box else None

    @property
    def discovery_wait(self) -> float:
        return DISCOVERY_WAIT if self._owns_session else WARM_DISCOVERY_WAIT

    def find(self, kind: str, name: str) -> list[Any]:
        return self.cache().find(kind, name)

    def has_node(self, name: str) -> bool:
        cache = self.cache()
        with cache.cond:
            return any(t.kind == "node" and t.node == name for t in cache.tokens.values())

    def close(self) -> None:
        if self._node is not None:
            self._node.shutdown("tool done")
        if self._owns_session:
            session.close_session()


def resolve(name: str) -> str:
    """A command-line graph name, resolved in the caller's namespace (``ROS_NAMESPACE``) like rostopic."""
    if not name:
        raise ToolError("empty name")
    ns = os.environ.get("ROS_NAMESPACE", "/") or "/"
    try:
        return names.resolve_name(name, names.ns_join(names.canonicalize_name("/" + ns.lstrip("/")), "tool"))
    except ValueError as exc:
        raise ToolError(str(exc)) from exc


def run(
    prog: str,
    parser: argparse.ArgumentParser,
    argv: Sequence[str],
    commands: Mapping[str, Callable[[Tool, argparse.Namespace], int | None]],
    node_name: str,
) -> int:
    """Parse ``argv`` with ``parser`` and run the chosen verb of ``commands`` as node ``node_name``.

    Returns the exit code: the verb's, 1 after a one-line error on stderr, 2 with no verb.
    """
    args = parser.parse_args(list(argv))
    if not getattr(args, "verb", None):
        parser.print_help()
        return 2
    tool: Tool | None = None
    try:
        tool = Tool(node_name)
        return int(commands[args.verb](tool, args) or 0)
    except (HrcBridgeError, ROSException, _msg.MessageError, ValueError, KeyError, OSError) as exc:
        text = str(exc) if not isinstance(exc, KeyError) else f"{exc.args[0]} is not set"
        print(
            f"{prog}: {text.strip().splitlines()[0] if text.strip() else type(exc).__name__}", file=sys.stderr
        )
        return 1
    except KeyboardInterrupt:
        return 0
    finally:
        if tool is not None:
            tool.close()


def one_line(exc: BaseException) -> str:
    """An exception's text on one line (its class name when it has none)."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def write_out(text: str) -> bool:
    """Write and flush stdout; False once the reader has gone (``| head``): the tool then ends quietly."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
        return True
    except (BrokenPipeError, ValueError):
        try:  # keep the interpreter's final flush from failing on the closed pipe
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return False


class Interrupt:
    """Turn SIGINT/SIGTERM into an event (a tool's loop ends cleanly, like rostopic on Ctrl-C)."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self._prev: dict[int, Any] = {}

    def __enter__(self) -> threading.Event:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._prev[sig] = signal.signal(sig, lambda s, f: self.event.set())
        return self.event

    def __exit__(self, *exc: object) -> None:
        for sig, prev in self._prev.items():
            signal.signal(sig, prev)
