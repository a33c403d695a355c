"""``hrc-bridge rosbridge``: the rosbridge v2 websocket server (node ``/rosbridge_websocket``).

It reads the real node's private parameters from the parameter server (``~port`` 9090,
``~address`` 127.0.0.1 here, ``~unregister_timeout`` 10 s, ``~fragment_timeout`` 600 s,
``~delay_between_messages``, ``~max_message_size``, ``~use_compression``, ``~websocket_ping_interval``,
``~websocket_ping_timeout``, ``~topics_glob``, ``~services_glob``, ``~params_glob``), then the
command line (``--port``, ``--address``, ...) overrides them, as rosbridge_websocket's does. Port 0
picks a free port; the line ``Rosbridge WebSocket server started at ws://ADDR:PORT`` on stdout says
which. The rosapi services run in the same process as node ``/rosapi`` (``--no-rosapi``: not), and
plain HTTP requests on the same port get the live view (``hrc_bridge.rosbridge.view``;
``--no-view``: 404).

There is no authentication (rosbridge's default): any client that reaches the port can publish,
call every service and set parameters. The default address is loopback; another ``--address`` is
the user's explicit choice and is warned about.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any

from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.transport.node import Node

from .bridge import Bridge, Settings
from .protocol import Client
from .rosapi import RosApi
from .view import static_file

LOOPBACK = ("127.0.0.1", "localhost", "::1")
SWITCH_INTERVAL = float(os.environ.get("HRC_BRIDGE_ROSBRIDGE_SWITCH_INTERVAL", "0.0005"))


class ServerError(HrcBridgeError):
    """The server cannot start (the port is taken, a parameter has a wrong value)."""


def _globs(value: Any) -> list[str]:
    """rosbridge's ``['/a*', '/b']`` glob parameters (a list, or that list as a string)."""
    if isinstance(value, list):
        return [str(v) for v in value]
    text = str(value or "").strip()
    if text.startswith("[") and text.endswith("]"):
        text = text[1:-1]
    return [g.strip().strip("'\"") for g in text.split(",") if g.strip().strip("'\"")]


def settings_from_params(node: Node) -> Settings:
    """The :class:`Settings` from the node's private parameters (defaults where unset)."""
    s = Settings()

    def get(name: str, default: Any) -> Any:
        return node.get_param("~" + name, default)

    try:
        s.port = int(get("port", s.port))
        s.address = str(get("address", s.address))
        s.unregister_timeout = float(get("unregister_timeout", s.unregister_timeout))
        s.fragment_timeout = float(get("fragment_timeout", s.fragment_timeout))
        s.delay_between_messages = float(get("delay_between_messages", s.delay_between_messages))
        size = get("max_message_size", None)
        s.max_message_size = None if size in (None, "None", "") else int(size)
        s.use_compression = bool(get("use_compression", s.use_compression))
        s.websocket_ping_interval = float(get("websocket_ping_interval", s.websocket_ping_interval))
        s.websocket_ping_timeout = float(get("websocket_ping_timeout", s.websocket_ping_timeout))
    except (TypeError, ValueError) as exc:
        raise ServerError(f"rosbridge_websocket: a private parameter has a wrong value: {exc}") from exc
    s.topics_glob = _globs(get("topics_glob", ""))
    s.services_glob = _globs(get("services_glob", ""))
    s.params_glob = _globs(get("params_glob", ""))
    return s


class Server:
    """The websocket server, its :class:`Bridge` and the rosapi node (start with :meth:`run`)."""

    def __init__(self, node: Node, settings: Settings) -> None:
        self.node = node
        self.settings = settings
        self.clients: set[Client] = set()
        self.port = settings.port
        self.rosapi: RosApi | None = None
        self._stop: asyncio.Event | None = None

    async def _handler(self, ws: ServerConnection) -> None:
        client = Client(self.bridge, ws.send, name=str(ws.remote_address))
        self.clients.add(client)
        writer = asyncio.get_running_loop().create_task(client.writer())
        try:
            async for data in ws:
                client.incoming(data)
        except ConnectionClosed:
            pass
        finally:
            client.close()
            self.clients.discard(client)
            writer.cancel()

    def _http(self, connection: ServerConnection, request: Request) -> Response | None:
        if request.headers.get("Upgrade", "").lower() == "websocket":
            return None
        found = static_file(request.path) if self.settings.view else None
        if found is None:
            return connection.respond(404, "Not Found\n")
        body, content_type = found
        headers = Headers([("Content-Type", content_type), ("Content-Length", str(len(body))),
                           ("Cache-Control", "no-cache")])
        return Response(200, "OK", headers, body)

    async def run(self, ready: Any = None) -> None:
        """Serve until :meth:`stop` (or SIGINT/SIGTERM when on the main thread)."""
        loop = asyncio.get_running_loop()
        # transport threads hand every message to the event loop's thread: with CPython's default
        # 5 ms GIL switch interval each hand-over can wait that long
        sys.setswitchinterval(SWITCH_INTERVAL)
        self._stop = asyncio.Event()
        self.bridge = Bridge(self.node, self.settings, loop)
        s = self.settings
        try:
            server = await serve(
                self._handler, s.address, s.port, process_request=self._http,
                max_size=s.websocket_max_size, compression="deflate" if s.use_compression else None,
                ping_interval=s.websocket_ping_interval or None,
                ping_timeout=s.websocket_ping_timeout or None,
                write_limit=1 << 20)
        except OSError as exc:
            self.bridge.close()
            raise ServerError(f"rosbridge_websocket: cannot listen on {s.address}:{s.port}: "
                              f"{exc.strerror}") from exc
        self.port = server.sockets[0].getsockname()[1]
        if s.rosapi:
            self.rosapi = RosApi(Node("rosapi", session=self.node.session), s.params_glob)
        host = f"[{s.address}]" if ":" in s.address else s.address
        print(f"Rosbridge WebSocket server started at ws://{host}:{self.port}", flush=True)
        if s.address not in LOOPBACK:
            print(f"[WARN] rosbridge_websocket listens on {s.address}: any client that reaches it can "
                  "publish, call every service and set parameters (no authentication)",
                  file=sys.stderr, flush=True)
        if ready is not None:
            ready(self)
        try:
            for sig in (signal.SIGINT, signal.SIGTERM):
                loop.add_signal_handler(sig, self._stop.set)
        except (ValueError, RuntimeError, NotImplementedError):  # not the main thread
            pass
        try:
            await self._stop.wait()
        finally:
            server.close()
            for client in list(self.clients):
                client.close()
            await server.wait_closed()
            if self.rosapi is not None:
                self.rosapi.close()
                self.rosapi.node.shutdown("rosbridge closed")
            self.bridge.close()

    def stop(self) -> None:
        if self._stop is not None:
            self.bridge.loop.call_soon_threadsafe(self._stop.set)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hrc-bridge rosbridge",
        description="rosbridge v2 websocket server (node /rosbridge_websocket) with the rosapi services "
                    "and the live view on the same port. Options override the node's private parameters "
                    "(~port, ~address, ...). No authentication: bind another address only on purpose.")
    p.add_argument("--port", type=int, help="websocket port (default ~port, 9090; 0: a free port)")
    p.add_argument("--address", help="address to listen on (default ~address, 127.0.0.1)")
    p.add_argument("--unregister_timeout", "--unregister-timeout", type=float,
                   help="seconds a publisher outlives its last client (default 10)")
    p.add_argument("--fragment_timeout", "--fragment-timeout", type=float,
                   help="seconds an incomplete fragmented message is kept (default 600)")
    p.add_argument("--delay_between_messages", "--delay-between-messages", type=float,
                   help="seconds between two outgoing frames of a client (default 0)")
    p.add_argument("--max_message_size", "--max-message-size", type=int,
                   help="outgoing messages longer than this are sent as fragments (default: none)")
    p.add_argument("--websocket_max_size", "--websocket-max-size", type=int,
                   help="largest incoming frame in bytes (default 128 MiB; larger closes with 1009)")
    p.add_argument("--no-rosapi", action="store_true", help="do not serve the rosapi services")
    p.add_argument("--no-view", action="store_true", help="do not serve the live view over HTTP")
    return p


def main(argv: Sequence[str]) -> int:
    """``hrc-bridge rosbridge [options] [ROS args: __name:=, _port:=, remaps]``."""
    argv = list(argv)
    args = _parser().parse_args([a for a in argv if ":=" not in a])
    node = Node("rosbridge_websocket", argv=[a for a in argv if ":=" in a])
    try:
        settings = settings_from_params(node)
        for name in ("port", "address", "unregister_timeout", "fragment_timeout", "delay_between_messages"):
            if getattr(args, name) is not None:
                setattr(settings, name, getattr(args, name))
        if args.max_message_size is not None:
            settings.max_message_size = args.max_message_size
        if args.websocket_max_size is not None:
            settings.websocket_max_size = args.websocket_max_size
        settings.rosapi = not args.no_rosapi
        settings.view = not args.no_view
        asyncio.run(Server(node, settings).run())
    finally:
        node.shutdown("rosbridge_websocket exiting")
    return 0
