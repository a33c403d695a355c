"""Fixtures of the bag room: reference bags written by Debian's real rosbag, and small bags of ours."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import oracle
import pytest

sys.path.insert(0, str(Path(__file__).parent))
DATA = Path(__file__).resolve().parents[1] / "data"
FULLTEXT: dict[str, str] = json.loads((DATA / "FULLTEXT.json").read_text())

# Written by the real rosbag Python API: every layout real ROS 1 produces that we must read.
_REFERENCE = r"""
import sys, rosbag, genpy, genpy.dynamic
from std_msgs.msg import String, Int32
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image
from human_robot_collaboration_msgs.msg import ArmState
out = sys.argv[1]
full = ("int32 a\nstring name\nfoo_pkg/Inner inner\n" + "=" * 80 + "\nMSG: foo_pkg/Inner\nfloat64 x\n")
def hdr(cls, topic, **extra):
    h = {"topic": topic, "type": cls._type, "md5sum": cls._md5sum, "message_definition": cls._full_text}
    h.update(extra)
    return h
Outer = genpy.dynamic.generate_dynamic("foo_pkg/Outer", full)["foo_pkg/Outer"]
for comp in ("none", "bz2", "lz4"):
    with rosbag.Bag("%s/ref_%s.bag" % (out, comp), "w", compression=comp, chunk_threshold=3000) as b:
        for i in range(120):
            t = genpy.Time(100 + i * 0.1)
            b.write("/chatter", String(data="hello %d" % i), t)
            p = PoseStamped(); p.header.seq = i; p.header.stamp = t; p.header.frame_id = "base"
            p.pose.position.x = i * 0.25; p.pose.orientation.w = 1.0
            b.write("/pose", p, t)
            if i % 10 == 0:
                b.write("/img", Image(height=8, width=6, encoding="rgb8", step=18, data=bytes(range(144))), t)
                b.write("/state", ArmState(state="WORKING", action="get", object="leg"), t,
                        connection_header=hdr(ArmState, "/state", callerid="/action_provider", latching="1"))
            # several connections on one topic (two publishers)
            caller = "/a" if i % 2 else "/b"
            b.write("/multi", Int32(data=i), t, connection_header=hdr(Int32, "/multi", callerid=caller))
            m = Outer(); m.a = i; m.name = "n%d" % i; m.inner.x = i * 1.5
            b.write("/foo", m, t)
            # stamps going backwards across chunks
            b.write("/back", Int32(data=i), genpy.Time(200 - i * 0.5))
with rosbag.Bag("%s/ref_empty.bag" % out, "w") as b:
    pass
with rosbag.Bag("%s/ref_one.bag" % out, "w") as b:
    b.write("/chatter", String(data="only"), genpy.Time(5))
with rosbag.Bag("%s/ref_many.bag" % out, "w", compression="lz4", chunk_threshold=64) as b:
    for i in range(2000):
        b.write("/n", Int32(data=i), genpy.Time(1 + i * 0.001))
"""


@pytest.fixture(scope="session")
def reference_bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Bags written by Debian's rosbag: none/bz2/lz4 (many kinds of topics), empty, one, many chunks."""
    if not oracle.ROS1:
        pytest.skip("Debian ROS 1 not importable with /usr/bin/python3")
    out = tmp_path_factory.mktemp("reference")
    result = oracle.run_py(_REFERENCE.replace("sys.argv[1]", repr(str(out))), timeout=120)
    assert result.returncode == 0, result.stderr.decode()[-2000:]
    return {p.stem.removeprefix("ref_"): p for p in sorted(out.glob("ref_*.bag"))}


try:  # the transport room's isolated-graph fixture (absent: the graph tests skip)
    from hrc_bridge.testing.graph import RosGraph
except ImportError:  # pragma: no cover
    RosGraph = None


class BagGraph:
    """A private graph (``hrc_bridge.testing.graph.RosGraph``, no core) plus ``bag(...)`` shorthand."""

    def __init__(self, graph, cwd: Path) -> None:
        self.graph = graph
        self.cwd = cwd

    def bag(self, *args: str):
        return self.graph.spawn(
            [sys.executable, "-m", "hrc_bridge", "bag", *args],
            cwd=self.cwd,
            name=f"bag_{args[0]}_{len(self.graph.processes)}",
        )

    def python(self, code: str):
        return self.graph.python(code, name=f"py_{len(self.graph.processes)}")


@pytest.fixture
def graph(tmp_path):
    """``bag`` processes on a private hrc_bridge graph (its own Zenoh port), killed at teardown."""
    if RosGraph is None:
        pytest.skip("hrc_bridge.testing.graph (transport) not available")
    ros_graph = RosGraph(tmp_path, core=False)
    try:
        yield BagGraph(ros_graph, tmp_path)
    finally:
        ros_graph.close()
