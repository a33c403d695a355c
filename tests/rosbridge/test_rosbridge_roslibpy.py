"""roslibpy (from PyPI) against ``hrc-bridge rosbridge``: pub/sub and services both ways, params.

The graph side is this test process's own hrc_bridge rospy node, so every message and call
crosses the real server and the real transport.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
from hrc_bridge.msgs.sensor_msgs.msg import Image
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge import rospy

roslibpy = pytest.importorskip("roslibpy")


def wait_until(predicate, timeout: float = 10.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"{what} not reached within {timeout} s")


@pytest.fixture
def ros(rosbridge) -> Iterator[roslibpy.Ros]:
    client = roslibpy.Ros(host="127.0.0.1", port=rosbridge.port)
    client.run()
    yield client
    client.close()


@pytest.fixture
def node(rosbridge):
    rospy.init_node("roslibpy_peer", anonymous=True, disable_signals=True)
    return rospy


def test_publish_from_roslibpy_reaches_rospy(ros, node):
    got: list[str] = []
    sub = rospy.Subscriber("/from_web", String, lambda m: got.append(m.data))
    talker = roslibpy.Topic(ros, "/from_web", "std_msgs/String")
    talker.advertise()

    def sent() -> bool:
        talker.publish(roslibpy.Message({"data": "hello from roslibpy"}))
        time.sleep(0.05)
        return bool(got)

    wait_until(sent, what="a message from roslibpy")
    assert got[0] == "hello from roslibpy"
    talker.unadvertise()
    sub.unregister()


def test_subscribe_in_roslibpy_to_rospy_publisher(ros, node):
    pub = rospy.Publisher("/to_web", Image, queue_size=10)
    got: list[dict] = []
    listener = roslibpy.Topic(ros, "/to_web", "sensor_msgs/Image")
    listener.subscribe(got.append)
    image = Image(height=2, width=3, encoding="rgb8", step=9, data=bytes(range(18)))
    image.header.stamp = rospy.Time(12, 345)

    def arrived() -> bool:
        pub.publish(image)
        time.sleep(0.05)
        return bool(got)

    wait_until(arrived, what="a message in roslibpy")
    msg = got[0]
    assert msg["width"] == 3 and msg["encoding"] == "rgb8"
    assert msg["header"]["stamp"] == {"secs": 12, "nsecs": 345}
    import base64

    assert base64.b64decode(msg["data"]) == bytes(range(18))  # uint8[] as base64
    listener.unsubscribe()


def test_roslibpy_calls_a_rospy_service(ros, node):
    def handle(req):
        return DoActionResponse(success=req.action == "list_actions", response=f"{req.action}:{req.objects}")

    srv = rospy.Service("/test_do_action", DoAction, handle)
    client = roslibpy.Service(ros, "/test_do_action", "human_robot_collaboration_msgs/DoAction")
    result = client.call(roslibpy.ServiceRequest({"action": "list_actions", "objects": [3, 4]}), timeout=10)
    assert result["success"] is True
    assert result["response"] == "list_actions:[3, 4]"
    srv.shutdown()


def test_rospy_calls_a_roslibpy_service(ros, node):
    calls: list[dict] = []

    def handler(request, response):
        calls.append(dict(request))
        response["success"] = True
        response["response"] = "served by roslibpy: " + request["action"]
        return True

    service = roslibpy.Service(ros, "/web_do_action", "human_robot_collaboration_msgs/DoAction")
    service.advertise(handler)
    rospy.wait_for_service("/web_do_action", timeout=10)
    proxy = rospy.ServiceProxy("/web_do_action", DoAction)
    res = proxy("hold", [7])
    assert res.success and res.response == "served by roslibpy: hold"
    assert calls == [{"action": "hold", "objects": [7]}]
    service.unadvertise()


def test_params_through_rosapi(ros, node):
    rospy.set_param("/session/condition", "B")
    param = roslibpy.Param(ros, "/session/condition")
    assert param.get(timeout=10) == "B"
    roslibpy.Param(ros, "/web/gain").set({"p": 1.5, "list": [1, 2]}, timeout=10)
    assert rospy.get_param("/web/gain") == {"p": 1.5, "list": [1, 2]}
    assert "/web/gain/p" in ros.get_params()
    roslibpy.Param(ros, "/web/gain").delete(timeout=10)
    assert not rospy.has_param("/web/gain")


def test_rosapi_graph_queries(ros, node):
    pub = rospy.Publisher("/graph_topic", String, queue_size=1)
    wait_until(lambda: "/graph_topic" in ros.get_topics(), what="/graph_topic listed")
    assert ros.get_topic_type("/graph_topic") == "std_msgs/String"
    assert "/rosapi/topics" in ros.get_services()
    assert ros.get_service_type("/rosapi/topics") == "rosapi/Topics"
    nodes = ros.get_nodes()
    assert "/rosbridge_websocket" in nodes and "/rosapi" in nodes
    details = ros.get_message_details("std_msgs/Header")
    types = {td["type"]: td for td in details["typedefs"]}
    assert types["std_msgs/Header"]["fieldnames"] == ["seq", "stamp", "frame_id"]
    assert types["std_msgs/Header"]["fieldtypes"] == ["uint32", "time", "string"]
    assert "time" in types
    pub.unregister()
