"""rospy semantics reported by other rooms: endpoints created before ``init_node`` belong to its node,
``rospy.numpy_msg`` imports, ``rospy.Time``/``Duration`` reprs, and a lazy message registry."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import oracle
from hrc_bridge.msgs.std_msgs.msg import Header, String

from hrc_bridge import msg as _msg
from hrc_bridge import rospy
from hrc_bridge.transport import graph

DATA = Path(__file__).parent / "data"

# Every endpoint kind created before init_node, names relative and remapped on the command line,
# a latched message published before init_node (rospy keeps and delivers it).
EARLY = """
import sys, rospy
from std_msgs.msg import String
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
latched = rospy.Publisher("state", String, latch=True, queue_size=1)
latched.publish("before init")
heard = []
rospy.Subscriber("in", String, lambda m: heard.append(m.data))
rospy.Service("trigger", DoAction, lambda req: DoActionResponse(True, "ok " + rospy.get_name()))
proxy = rospy.ServiceProxy("trigger", DoAction)
rospy.init_node("early")
rospy.wait_for_service("trigger", 10)
print("self-call", proxy("home", []).response, flush=True)
while not heard and not rospy.is_shutdown():
    rospy.sleep(0.02)
print("heard", heard[0], flush=True)
"""


def _hrc(*args: str) -> list[str]:
    return [sys.executable, "-m", "hrc_bridge", *args]


def test_tutorial_talker_publisher_before_init_node_is_the_talkers(ros_graph):
    talker = ros_graph.spawn(_hrc("exec", "--", "python", str(DATA / "tutorial_talker.py")), name="talker")
    early = ros_graph.spawn(_hrc("exec", "--", "python", "-c", EARLY, "in:=/inbox"), name="early")

    def chatter():  # before init_node the implicit node holds it for a moment: wait for the move
        pubs = [t for t in graph.topics(definitions=False) if t.name == "/chatter"]
        return pubs if len(pubs) == 1 and pubs[0].node.startswith("/talker_") else None  # anonymous

    pubs = ros_graph.wait_for(chatter, 30, "/chatter published by /talker_<pid>_<ms> only")
    message = rospy.wait_for_message("/chatter", String, 10)
    assert message.data.startswith("hello world ")
    assert message._connection_header["callerid"] == pubs[0].node

    ros_graph.wait_for(lambda: [t.node for t in graph.topics(definitions=False) if t.name == "/state"]
                       == ["/early"], 30, "/state published by /early only")
    state = rospy.wait_for_message("/state", String, 20)  # published before init_node, latched
    assert state.data == "before init" and state._connection_header["callerid"] == "/early"
    subs = ros_graph.wait_for(lambda: [t for t in graph.subscriptions() if t.node == "/early"], 10, "sub")
    assert {t.name for t in subs} == {"/inbox"}  # the in:=/inbox remapping applies
    # served before init_node too: the implicit node holds it until the move, as for /chatter
    ros_graph.wait_for(lambda: [s.node for s in graph.services() if s.name == "/trigger"] == ["/early"],
                       30, "/trigger served by /early only")
    early.wait_output("self-call ok /early", 20)
    pub = rospy.Publisher("/inbox", String, latch=True)
    pub.publish("mail")
    early.wait_output("heard mail", 20)
    assert early.wait(20) == 0, early.stderr()
    # no endpoint or node is left on the implicit /hrc_bridge_<pid>_<ms> node of either script
    names = graph.nodes()
    assert not [n for n in names if n.startswith("/hrc_bridge_") and n != pub._node.name], names
    assert talker.returncode is None, talker.stderr()


def test_implicit_node_endpoints_move_in_process(ros_graph):
    got: list = []
    sub = rospy.Subscriber("/loop", String, got.append)
    pub = rospy.Publisher("/loop", String)
    timer_ticks: list = []
    rospy.Timer(rospy.Duration(0.05), timer_ticks.append)
    implicit = pub._node
    rospy.init_node("mover")
    assert pub._node is sub._node is rospy._node.default_node()
    assert implicit.is_shutdown()
    ros_graph.wait_for(lambda: pub.get_num_connections() > 0, 10, "own subscriber")
    pub.publish("x")
    ros_graph.wait_for(lambda: got, 10, "message")
    assert got[0]._connection_header["callerid"] == "/mover"
    ticks = len(timer_ticks)
    ros_graph.wait_for(lambda: len(timer_ticks) > ticks + 1, 10, "timer ticks after init_node")
    tokens = {(t.kind, t.name, t.node) for t in pub._node.graph.find("pub", "/loop")}
    assert tokens == {("pub", "/loop", "/mover")}


def test_rospy_time_and_duration_reprs():
    exprs = ["rospy.Time(1, 5)", "rospy.Duration(2)", "rospy.Time(1) + rospy.Duration(1)",
             "rospy.Time(2) - rospy.Time(1)", "rospy.Duration(1) * 2", "-rospy.Duration(1, 5)",
             "rospy.Time.from_sec(1.5)", "rospy.Duration.from_sec(0.25)", "[rospy.Time(1)]"]
    ours = [repr(eval(e, {"rospy": rospy})) for e in exprs]
    assert ours[:3] == ["rospy.Time[1000000005]", "rospy.Duration[2000000000]", "rospy.Time[2000000000]"]
    assert ours[3] == "genpy.Duration[1000000000]"  # Time - Time is genpy's Duration, as in rospy
    if oracle.ROS1:
        code = f"import json, rospy; print(json.dumps([repr(eval(e)) for e in {exprs!r}]))"
        real = oracle.run_py(code)
        assert real.returncode == 0, real.stderr
        assert ours == json.loads(real.stdout)
    # still genpy values: equal to hrc_bridge.msg's, serialized the same in messages
    assert rospy.Time(3, 4) == _msg.Time(3, 4) and rospy.Duration(1) == _msg.Duration(1)
    assert hash(rospy.Time(3, 4)) == hash(_msg.Time(3, 4))
    header = Header(seq=1, stamp=rospy.Time(7, 8), frame_id="f")
    assert _msg.serialize(header) == _msg.serialize(Header(seq=1, stamp=_msg.Time(7, 8), frame_id="f"))
    assert _msg.deserialize(Header, _msg.serialize(header)).stamp == rospy.Time(7, 8)


NUMPY = """
import rospy, rospy.numpy_msg, hrc_bridge.rospy
from rospy.numpy_msg import numpy_msg
from rospy_tutorials_floats import Floats
assert rospy.numpy_msg is hrc_bridge.rospy.numpy_msg
N = numpy_msg(Floats)
assert N is numpy_msg(Floats) and N._md5sum == Floats._md5sum and N._type == Floats._type
from hrc_bridge.msg import deserialize, serialize
import numpy
m = deserialize(N, serialize(Floats(data=[1.5, 2.5])))
plain = Floats().deserialize(serialize(N(data=numpy.array([3.5], dtype=numpy.float32))))
print(type(m.data).__name__, m.data.dtype, m.data.tolist(), plain.data)
"""


def test_rospy_numpy_msg_submodule(tmp_path):
    (tmp_path / "rospy_tutorials_floats.py").write_text(
        "from hrc_bridge.msg import register_definition\n"
        "Floats = register_definition('rospy_tutorials/Floats', 'float32[] data\\n')\n")
    run = subprocess.run(_hrc("exec", "--", "python", "-c", NUMPY), cwd=tmp_path, capture_output=True,
                         text=True, timeout=60, env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["ndarray", "float32", "[1.5,", "2.5]", "[3.5]"]
    from hrc_bridge.rospy.numpy_msg import numpy_msg  # and the plain package import
    assert numpy_msg(String).__name__ == "Numpy_std_msgs__String"


LAZY = """
import sys, time
t = time.perf_counter()
from hrc_bridge import rospy
rospy.init_node("lazy")
init = time.perf_counter() - t
rospy.loginfo("logged")
lazy = ["rosbags.typesys.stores.ros1_noetic" not in sys.modules, "yaml" not in sys.modules]
from hrc_bridge.msg import get_message_class
odom = get_message_class("nav_msgs/Odometry")  # a Noetic type still resolves, on first use
print(*lazy, odom._type, f"{init:.3f}", flush=True)
"""


def test_init_node_does_not_load_the_noetic_store(ros_graph_nocore):
    proc = ros_graph_nocore.python(LAZY, name="lazy")
    assert proc.wait(30) == 0, proc.stderr()
    assert proc.stdout().splitlines()[-1].split()[:3] == ["True", "True", "nav_msgs/Odometry"], proc.stdout()



REMOTE_PUB = """
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("far")
rospy.Publisher("/mix", String, latch=True).publish("remote")
rospy.spin()
"""


def test_raw_subscriber_can_skip_its_own_session(ros_graph):
    import pytest
    import zenoh

    from hrc_bridge.transport.topics import RawSubscriber

    local = rospy.Publisher("/mix", String, latch=True)
    local.publish("local")
    every: list = []
    remote_only: list = []
    local_only: list = []
    decode = lambda data: _msg.deserialize(String, data).data  # noqa: E731
    RawSubscriber("/mix", lambda data, info: every.append(decode(data)))
    RawSubscriber("/mix", lambda data, info: remote_only.append((decode(data), info.callerid)),
                  allowed_origin="remote")
    RawSubscriber("/mix", lambda data, info: local_only.append(decode(data)),
                  allowed_origin=zenoh.Locality.SESSION_LOCAL)
    ros_graph.python(REMOTE_PUB, name="far")
    ros_graph.wait_for(lambda: {"local", "remote"} <= set(every), 20, "both publishers heard")
    ros_graph.wait_for(lambda: remote_only, 10, "the remote publisher heard")
    local.publish("local again")
    ros_graph.wait_for(lambda: "local again" in every, 10, "second local message")
    assert remote_only == [("remote", "/far")]
    ros_graph.wait_for(lambda: len(local_only) >= 2, 10, "local messages")
    assert local_only == ["local", "local again"]
    with pytest.raises(ValueError, match="allowed_origin must be"):
        RawSubscriber("/mix", lambda data, info: None, allowed_origin="elsewhere")
