"""Fixtures of the rosbridge tests: a running ``hrc-bridge rosbridge`` on a free port of a test graph."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from rb_helpers import RosbridgeServer, start_server

from hrc_bridge.testing.graph import RosGraph


@pytest.fixture
def rosbridge(ros_graph: RosGraph) -> Iterator[RosbridgeServer]:
    """``hrc-bridge rosbridge`` on a free port of the test's graph (with its parameter server)."""
    server = start_server(ros_graph)
    yield server
    server.process.terminate()
