"""Helpers of the rosbridge tests: start a server process, and a bare websocket client (``Ws``)."""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

from hrc_bridge.testing.graph import Process, RosGraph, free_port


class Ws:
    """One connection: ``send(op dict)``, ``recv_op(op, **match)`` (skipping other frames)."""

    def __init__(self, url: str, **kwargs: Any) -> None:
        self.conn = connect(url, max_size=None, compression=None, open_timeout=30, **kwargs).__enter__()
        self.seen: list[Any] = []

    def send(self, msg: dict[str, Any] | str | bytes) -> None:
        self.conn.send(msg if isinstance(msg, (str, bytes)) else json.dumps(msg))

    def recv(self, timeout: float = 10.0) -> Any:
        """The next frame: a dict for JSON text, bytes for binary frames."""
        data = self.conn.recv(timeout=timeout)
        return json.loads(data) if isinstance(data, str) else data

    def recv_op(self, op: str, timeout: float = 10.0, **match: Any) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {op} op matching {match} within {timeout} s; seen {self.seen[-5:]}")
            frame = self.recv(left)
            self.seen.append(frame)
            if isinstance(frame, dict) and frame.get("op") == op and all(
                    frame.get(k) == v for k, v in match.items()):
                return frame

    def error(self, timeout: float = 10.0) -> str:
        return self.recv_op("status", timeout, level="error")["msg"]

    def close(self) -> None:
        self.conn.close()


def hrc_bridge_exe() -> str:
    """The ``hrc-bridge`` of this interpreter's environment."""
    exe = Path(sys.executable).parent / "hrc-bridge"
    return str(exe) if exe.exists() else (shutil.which("hrc-bridge") or "hrc-bridge")


@dataclass
class RosbridgeServer:
    """A server process on ``port`` of ``graph``."""

    graph: RosGraph
    process: Process
    port: int

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"


def start_server(graph: RosGraph, *args: str, name: str = "rosbridge") -> RosbridgeServer:
    port = free_port()
    proc = graph.spawn([hrc_bridge_exe(), "rosbridge", "--port", str(port), *args], name=name)
    proc.wait_output("Rosbridge WebSocket server started", timeout=30)
    return RosbridgeServer(graph, proc, port)
