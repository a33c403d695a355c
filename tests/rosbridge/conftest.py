"""Fixtures of the rosbridge tests: a running ``hrc-bridge rosbridge`` on a free port of a test graph."""

from __future__ import annotations

import shutil
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from hrc_bridge.testing.graph import Process, RosGraph, free_port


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


@pytest.fixture
def rosbridge(ros_graph: RosGraph) -> Iterator[RosbridgeServer]:
    """``hrc-bridge rosbridge`` on a free port of the test's graph (with its parameter server)."""
    server = start_server(ros_graph)
    yield server
    server.process.terminate()
