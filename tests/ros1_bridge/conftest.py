"""Fixtures of the ROS 1 bridge tests: a private rosmaster that can be restarted, the bridge process.

Everything runs as real processes on loopback: Debian's ``rosmaster`` and ``/usr/bin/python3``
rospy nodes on the ROS side, hrc_bridge nodes in the test process (``ros_graph``) and the bridge
(``hrc-bridge ros1-bridge``) in between. Tests skip without Debian's ROS 1.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

import oracle
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from r1b_helpers import Ros1, RosMaster

from hrc_bridge.testing.graph import RosGraph, ros_graph, ros_graph_nocore  # noqa: F401


@pytest.fixture
def master(tmp_path: Path) -> Iterator[RosMaster]:
    if not oracle.ROS1:
        pytest.skip("Debian ROS 1 not importable with /usr/bin/python3")
    m = RosMaster(tmp_path)
    m.start()
    try:
        yield m
    finally:
        m.stop()


@pytest.fixture
def ros1(ros_graph: RosGraph, master: RosMaster) -> Iterator[Ros1]:  # noqa: F811
    r = Ros1(ros_graph, master)
    yield r
    if r.bridge is not None:
        r.bridge.signal(signal.SIGINT)
        with contextlib.suppress(Exception):
            r.bridge.popen.wait(5)




@pytest.fixture
def ros1_nocore(ros_graph_nocore: RosGraph, master: RosMaster) -> Iterator[Ros1]:  # noqa: F811
    """The two graphs with no parameter server on the hrc_bridge side: the bridge serves the master's."""
    r = Ros1(ros_graph_nocore, master)
    yield r
    if r.bridge is not None:
        r.bridge.signal(signal.SIGINT)
        with contextlib.suppress(Exception):
            r.bridge.popen.wait(5)
