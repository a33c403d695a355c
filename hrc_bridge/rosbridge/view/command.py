"""``hrc-bridge view``: the live view of a session in the browser, or of a recorded one (``--bag``).

The page is served by a rosbridge server of its own (node ``/hrc_view``; the same server and page
as ``hrc-bridge rosbridge`` on its port), on 127.0.0.1:9090 unless told otherwise. With ``--bag``
the process also plays the bag into the graph with play controls on the page (pause, play,
restart, rate).
"""

from __future__ import annotations

import argparse
import asyncio
from collections.abc import Sequence

from hrc_bridge.transport.node import Node

from ..bridge import Settings
from ..server import Server
from .player import BagPlayer


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hrc-bridge view",
        description="Live view of a session at http://ADDRESS:PORT/ (hand cameras with detections, "
                    "ArmStates, the builder, the planner's history and p_H, cuff buttons); --bag plays a "
                    "recorded session.")
    p.add_argument("--port", type=int, default=9090,
                   help="HTTP/websocket port (default 9090; 0: a free port)")
    p.add_argument("--address", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--bag", help="play this session bag into the graph (with play controls)")
    p.add_argument("--rate", type=float, default=1.0, help="bag play rate (default 1)")
    p.add_argument("--paused", action="store_true", help="start the bag paused")
    p.add_argument("--no-rosapi", action="store_true",
                   help="do not serve /rosapi (when a rosbridge already serves it on this graph)")
    return p


def main(argv: Sequence[str]) -> int:
    args = _parser().parse_args(list(argv))
    node = Node("hrc_view", argv=[])
    player = None
    try:
        if args.bag:
            player = BagPlayer(node, args.bag, rate=args.rate, paused=args.paused)
        settings = Settings(port=args.port, address=args.address, rosapi=not args.no_rosapi)
        server = Server(node, settings)

        def ready(srv: Server) -> None:
            print(f"Live view at http://{args.address}:{srv.port}/", flush=True)
            if player is not None:
                player.publish_status()

        asyncio.run(server.run(ready))
    finally:
        if player is not None:
            player.close()
        node.shutdown("view exiting")
    return 0
