"""Wire compatibility (zenoh-bridge-ros1 keys, payloads, beacons) and the ``hrc-bridge core`` process."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import zenoh
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionRequest, DoActionResponse
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge import rospy
from hrc_bridge.msg import serialize
from hrc_bridge.transport import keys
from hrc_bridge.transport.session import get_session

STRING_KEY = "7374645f6d7367732f537472696e67/992ce8a1687cec8c8bd883ec73ca41d1/*/chatter"


def test_keys_match_the_bridge_format():
    assert keys.data_key("std_msgs/String", String._md5sum, "/chatter") == STRING_KEY
    assert keys.discovery_key("pub", "std_msgs/String", String._md5sum, "/a/b/") == (
        "ros1_discovery_info/*/pub/7374645f6d7367732f537472696e67/992ce8a1687cec8c8bd883ec73ca41d1/*/a/b")
    kind, dk = keys.parse_discovery_key(keys.discovery_key("srv", "x/Y", "0" * 32, "/s/t", "ns1"))
    assert (kind, dk.type, dk.md5sum, dk.bridge_ns, dk.name) == ("srv", "x/Y", "0" * 32, "ns1", "/s/t")


def test_wire_payloads_and_beacons_seen_by_plain_zenoh(ros_graph):
    """A bare Zenoh session, as zenoh-bridge-ros1 would use it, sees our data, beacons and services."""
    child = ros_graph.python(
        """
import time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
rospy.init_node("wire")
pub = rospy.Publisher("/chatter", String, queue_size=10)
rospy.Service("/wire/do", DoAction, lambda r: DoActionResponse(True, "did " + r.action))
got = []
rospy.Subscriber("/from_bridge", String, lambda m: print("got", m.data, flush=True))
print("ready", flush=True)
while not rospy.is_shutdown():
    pub.publish(String("hello"))
    time.sleep(0.05)
""", name="wire")
    child.wait_output("ready")
    sess = get_session()
    data: list = []
    beacons: dict = {}
    sub = sess.declare_subscriber("*/*/*/chatter",
                                  lambda s: data.append((str(s.key_expr), s.payload.to_bytes())))
    disc = sess.declare_subscriber(keys.DISCOVERY_ALL, lambda s: beacons.setdefault(str(s.key_expr), 0))
    ros_graph.wait_for(lambda: data, 10, "raw data sample")
    assert data[0] == (STRING_KEY, serialize(String("hello")))  # raw ROS 1 body, no length prefix
    srv_key = keys.data_key(DoAction._type, DoAction._md5sum, "/wire/do")
    ros_graph.wait_for(lambda: len(beacons) >= 3, 5, "ALOHA beacons (one per second)")
    parsed = {keys.parse_discovery_key(k)[0]: keys.parse_discovery_key(k)[1] for k in beacons}
    assert parsed["pub"].name in ("/chatter", "/wire/do/request", "/wire/do/response", "/rosout")
    assert any(k.endswith("/*/chatter") and "/pub/" in k for k in beacons)
    assert any(k.endswith("/*/from_bridge") and "/sub/" in k for k in beacons)
    assert any(k.endswith("/*/wire/do") and "/srv/" in k for k in beacons)
    replies = list(sess.get(srv_key, payload=serialize(DoActionRequest("x", [])), timeout=5))
    resp = DoActionResponse().deserialize(replies[0].ok.payload.to_bytes())
    assert resp.success and resp.response == "did x"
    sess.put(keys.data_key("std_msgs/String", String._md5sum, "/from_bridge", "bridge1"),
             serialize(String("over the bridge")))  # a concrete bridge_ns is accepted
    child.wait_output("got over the bridge")
    sub.undeclare()
    disc.undeclare()


def test_core_cli_router_serves_parameters(ros_graph_nocore):
    g = ros_graph_nocore
    core = g.spawn([sys.executable, "-m", "hrc_bridge", "core", "--router", "--param", "/answer=42"],
                   name="core")
    core.wait_output("parameter server up")
    child = g.python(
        """
from hrc_bridge import rospy
rospy.init_node("asker")
rospy.set_param("/nested", {"a": [1, 2], "b": {"c": "d"}})
print("answer", rospy.get_param("/answer"), rospy.get_param("/nested/b/c"), flush=True)
""", name="asker")
    assert child.wait(20) == 0, child.stderr()
    assert "answer 42 d" in child.stdout()
    core.signal(signal.SIGINT)
    assert core.wait(10) == 0
    bad = subprocess.run([sys.executable, "-m", "hrc_bridge", "core", "--listen", "tcp/127.0.0.1:1"],
                         capture_output=True, text=True, env=g.env, timeout=30)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0 and "--router" in bad.stderr
    import socket

    with socket.socket() as holder:  # someone else holds the port
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        taken = subprocess.run([sys.executable, "-m", "hrc_bridge", "core", "--router", "--listen",
                                f"tcp/127.0.0.1:{holder.getsockname()[1]}"], capture_output=True, text=True,
                               env=g.env, timeout=30)
    assert taken.returncode == 1 and taken.stderr.count("\n") == 1, taken.stderr
    assert "Address already in use" in taken.stderr and ".rs:" not in taken.stderr


def test_service_md5_mismatch_is_named(ros_graph):
    rospy.init_node("mixed_srv", anonymous=True)
    rospy.Service("/typed_srv", DoAction, lambda r: DoActionResponse(True, ""))
    from hrc_bridge.msg import get_service_class

    other = get_service_class("human_robot_collaboration_msgs/AskFeedback")
    proxy = rospy.ServiceProxy("/typed_srv", other)
    ros_graph.wait_for(lambda: rospy.get_published_topics("/typed_srv"), 5, "service visible")
    time.sleep(0.2)
    try:
        proxy()
    except rospy.ServiceException as exc:
        assert "md5sums do not match" in str(exc) and DoAction._md5sum in str(exc)
    else:
        raise AssertionError("call with the wrong md5 succeeded")
    assert json.dumps(ros_graph.core.params.get("/run_id"))
    assert isinstance(zenoh.KeyExpr(STRING_KEY), zenoh.KeyExpr)


def test_zenoh_config_file_points_nodes_at_a_router(ros_graph_nocore, tmp_path):
    """The documented multi-host set-up: a router (``core --router``) and clients from a config file."""
    from hrc_bridge.testing.graph import free_port

    g = ros_graph_nocore
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    g.spawn([sys.executable, "-m", "hrc_bridge", "core", "--router", "--listen", endpoint],
            name="router").wait_output("parameter server up")
    config = tmp_path / "client.json5"
    config.write_text(json.dumps({"mode": "client", "connect": {"endpoints": [endpoint]},
                                  "scouting": {"multicast": {"enabled": False}}}))
    env = {"HRC_BRIDGE_ZENOH_CONFIG": str(config), "HRC_BRIDGE_ZENOH_PORT": str(free_port())}
    listener = g.python(
        """
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("far_listener")
print("param", rospy.get_param("/rosdistro").strip(), flush=True)
print("got", rospy.wait_for_message("/far", String, timeout=20).data, flush=True)
""", name="far_listener", env=env)
    listener.wait_output("param noetic")
    g.python(
        """
import time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("far_talker")
pub = rospy.Publisher("/far", String, latch=True)
pub.publish(String("through the router"))
time.sleep(20)
""", name="far_talker", env=env)
    assert listener.wait(25) == 0, listener.stderr()
    assert "got through the router" in listener.stdout()


def test_wait_for_service_sees_a_bridged_ros1_service(ros_graph):
    """A ROS 1 service behind zenoh-bridge-ros1 shows only as ALOHA beacons and a queryable."""
    import threading

    sess = get_session()
    name = "/ros1/add"
    key = keys.data_key(DoAction._type, DoAction._md5sum, name)
    # the bridge answers with the raw response body (and ROS 1 errors as plain text replies)
    def answer(q):
        req = DoActionRequest().deserialize(q.payload.to_bytes())
        ok = serialize(DoActionResponse(True, "ros1:" + req.action))
        body = b"ROS 1 error" if req.action == "bad" else ok
        q.reply(q.key_expr, body)

    queryable = sess.declare_queryable(key, answer)
    stop = threading.Event()

    def beacons():
        while not stop.wait(0.2):
            sess.put(keys.discovery_key("srv", DoAction._type, DoAction._md5sum, name), b"")

    threading.Thread(target=beacons, daemon=True).start()
    try:
        rospy.init_node("bridge_user", anonymous=True)
        rospy.wait_for_service(name, timeout=5)
        proxy = rospy.ServiceProxy(name, DoAction)
        assert proxy("go", []).response == "ros1:go"
        try:
            proxy("bad", [])
        except rospy.ServiceException as exc:
            assert "ROS 1 error" in str(exc)
        else:
            raise AssertionError("an error text reply was accepted as a response")
    finally:
        stop.set()
        queryable.undeclare()
