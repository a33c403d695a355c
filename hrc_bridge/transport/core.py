"""``hrc-bridge core``: the parameter server and ``/rosout`` aggregation (what ``roscore`` adds).

Topics and services never need it (peers find each other through the rendezvous port, see
``session``); parameters do. ``Core`` runs in-process too (launcher, tests)::

    with Core() as core:          # serves @hrc/param/*, node /rosout: /rosout -> /rosout_agg
        core.params.set("/use_sim_time", True)

``--router`` opens the session as a Zenoh *router* listening on ``--listen`` endpoints (default
``tcp/127.0.0.1:<HRC_BRIDGE_ZENOH_PORT>``) and connecting to ``--connect`` endpoints: run one per
host and connect the routers to span machines; local nodes keep using the default port.
Like roscore it sets ``/run_id``, ``/rosdistro`` and ``/rosversion``.

One parameter server per graph: ``hrc-bridge core`` refuses to start while a server answers on
the graph (:func:`param_server_up`: a query on the server's keys, so any server counts, the
launcher's embedded one or ``ros1-bridge`` serving a ROS master's). A ``--router`` joining a graph
that has one routes without serving parameters, and loads its ``--param`` values into that server.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
import uuid
from collections.abc import Sequence
from typing import Any

import yaml
import zenoh

from hrc_bridge import msg as _msg
from hrc_bridge.transport import keys
from hrc_bridge.transport.exceptions import ROSException, TransportException
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.params import DISCOVERY_WINDOW, ParamClient, ParamServer, ParamTree
from hrc_bridge.transport.session import get_session, joined_at, peer_config, zenoh_error, zenoh_port
from hrc_bridge.transport.topics import Publisher, RawSubscriber


class CoreError(ROSException):
    """The core cannot start: another parameter server runs on the graph."""


def param_server_up(session: zenoh.Session, window: float | None = None, timeout: float = 2.0) -> bool:
    """Whether a parameter server answers on the graph of ``session``.

    Asks the server's ``has`` key, so whatever serves the protocol counts. A session that has just
    joined may not see the server's queryable yet: the question is repeated until ``window`` s have
    passed (default: :data:`DISCOVERY_WINDOW` after the process-wide session opened).
    """
    joined = joined_at(session)
    start = time.monotonic() if window is not None else joined
    window = DISCOVERY_WINDOW if window is None else window
    while True:
        replies = list(session.get(keys.param_key("has"), payload=b'{"key": "/"}', timeout=timeout))
        if replies:
            return True
        if start is None or time.monotonic() - start > window:
            return False
        time.sleep(0.05)


class Core:
    """Parameter server + rosout aggregator; ``start()``/``stop()`` or use as a context manager."""

    def __init__(self, *, router: bool = False, listen: Sequence[str] | None = None,
                 connect: Sequence[str] | None = None, params: dict[str, Any] | None = None,
                 rosout: bool = True, exclusive: bool = False, join: bool = False) -> None:
        """``exclusive``: refuse to start (:class:`CoreError`) while another parameter server runs;
        ``join`` (with ``exclusive``): instead route only, loading ``params`` into that server."""
        self.router = router
        self.exclusive = exclusive
        self.join = join
        self.serving = True
        self.listen = list(listen or [])
        self.connect = list(connect or [])
        self.params = ParamTree()
        self.params.set("/run_id", str(uuid.uuid1()))
        self.params.set("/rosdistro", "noetic\n")
        self.params.set("/rosversion", "1.15.15\n")
        self.given = dict(params or {})
        for key, value in self.given.items():
            self.params.set(key, value)
        self._rosout = rosout
        self._session: zenoh.Session | None = None
        self._own_session = False
        self._server: ParamServer | None = None
        self._node: Any = None
        self._agg_sub: Any = None
        self._agg_pub: Any = None

    def start(self) -> Core:
        """Open the session, then serve the parameters and aggregate ``/rosout``.

        Raises:
            CoreError: ``exclusive`` and another parameter server runs (without ``join``).
            TransportException: the router cannot listen where asked.
        """
        if self._server is not None or not self.serving:
            return self
        if self.router:
            listen = self.listen or [f"tcp/127.0.0.1:{zenoh_port()}"]
            try:
                self._session = zenoh.open(zenoh.Config.from_json5(
                    json.dumps(peer_config(listen, self.connect, mode="router"))))
            except Exception as exc:
                raise TransportException(
                    f"cannot start zenoh router on {', '.join(listen)}: {zenoh_error(exc)}") from exc
            self._own_session = True
        else:
            self._session = get_session()
        if self.exclusive and param_server_up(self._session, DISCOVERY_WINDOW if self.connect else None):
            if not self.join:
                if self._own_session:
                    self._session.close()
                self._session = None
                raise CoreError(
                    "cannot run as another parameter server is already running on this graph "
                    f"(HRC_BRIDGE_ZENOH_PORT={zenoh_port()}): stop it first, or use it")
            client = ParamClient(self._session)
            for key, value in self.given.items():
                client.request("set", key, value=value)
            self.serving = False
            return self
        self._server = ParamServer(self._session, self.params)
        if self._rosout:
            self._node = Node("rosout", disable_rosout=True, disable_rostime=True, session=self._session)
            log_class = _msg.get_message_class("rosgraph_msgs/Log")
            self._agg_pub = Publisher("/rosout_agg", log_class, queue_size=100, node=self._node)

            def aggregate(data: bytes, info: Any) -> None:
                if info.md5sum == log_class._md5sum:
                    self._agg_pub.publish_bytes(data)

            self._agg_sub = RawSubscriber("/rosout", aggregate, node=self._node)
        return self

    def stop(self) -> None:
        if self._node is not None:
            self._node.shutdown("core stopped")
            self._node = None
        if self._server is not None:
            self._server.close()
            self._server = None
        if self._own_session and self._session is not None:
            self._session.close()
        self._session = None

    def __enter__(self) -> Core:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge core [--router] [--listen EP]... [--connect EP]... [--param KEY=YAML]...``."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge core",
        description="Parameter server and /rosout aggregation (roscore). Topics and services work "
                    "without it. Rendezvous port: HRC_BRIDGE_ZENOH_PORT (default 7447).")
    parser.add_argument("--router", action="store_true",
                        help="run as a Zenoh router (multi-host); listens on --listen endpoints")
    parser.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                        help="router listen endpoint, e.g. tcp/0.0.0.0:7447 (default tcp/127.0.0.1:<port>)")
    parser.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                        help="router endpoint of another host to connect to, e.g. tcp/10.0.0.2:7447")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                        help="set a parameter at start (VALUE parsed as YAML), e.g. /use_sim_time=true")
    args = parser.parse_args(argv)
    if (args.listen or args.connect) and not args.router:
        print("hrc-bridge core: --listen/--connect need --router", file=sys.stderr)
        return 2
    params: dict[str, Any] = {}
    for item in args.param:
        key, sep, value = item.partition("=")
        if not sep or not key.startswith("/"):
            print(f"hrc-bridge core: --param {item!r}: expected /global/name=value", file=sys.stderr)
            return 2
        try:
            params[key] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            first = f"hrc-bridge core: --param {item!r}: bad YAML value: {exc}".splitlines()[0]
            print(first, file=sys.stderr)
            return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        core = Core(router=args.router, listen=args.listen, connect=args.connect, params=params,
                    exclusive=True, join=args.router).start()
    except (ROSException, ValueError) as exc:
        print(f"hrc-bridge core: {exc}", file=sys.stderr)
        return 1
    where = ", ".join(args.listen) if args.listen else f"tcp/127.0.0.1:{zenoh_port()}"
    what = "parameter server up" if core.serving else "routing; the graph's parameter server is used"
    print(f"hrc-bridge core: {what} ({'router on ' if args.router else 'peer, port '}{where})", flush=True)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        core.stop()
    return 0
