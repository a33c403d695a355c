"""What Foxglove's Rosbridge connection relies on (ROS 1): ``/rosapi/topics_and_raw_types`` with
each topic's type and full definition text, ``cbor-raw`` subscriptions carrying the ROS 1
serialized bytes, and the graph services (nodes, node details, services). The definition is
parsed and the bytes decoded by mcap-ros1-support's own genpy (not ours)."""

from __future__ import annotations

import time

import cbor2
import pytest
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from rb_helpers import Ws

from hrc_bridge import rospy
from hrc_bridge.msg import get_message_class

dynamic = pytest.importorskip("mcap_ros1._vendor.genpy.dynamic")


def test_foxglove_rosbridge_connection(rosbridge):
    rospy.init_node("foxglove_peer", anonymous=True, disable_signals=True)
    decision_cls = get_message_class("hrc_bridge_msgs/SupportiveDecision")
    pub = rospy.Publisher("/supportive_controller/decision", decision_cls, queue_size=10)
    arm = rospy.Publisher("/action_provider/left/state", ArmState, queue_size=1, latch=True)
    arm.publish(ArmState("WORKING", "get", "leg_1"))
    ws = Ws(rosbridge.url)

    def topics() -> dict:
        ws.send({"op": "call_service", "service": "/rosapi/topics_and_raw_types", "id": "t"})
        return ws.recv_op("service_response", id="t")["values"]

    deadline = time.monotonic() + 20
    while "/supportive_controller/decision" not in (values := topics())["topics"]:
        assert time.monotonic() < deadline, values
        time.sleep(0.2)
    by_topic = {t: (ty, text) for t, ty, text in zip(values["topics"], values["types"],
                                                    values["typedefs_full_text"], strict=True)}
    type_, text = by_topic["/supportive_controller/decision"]
    assert type_ == "hrc_bridge_msgs/SupportiveDecision" and text == decision_cls._full_text
    assert by_topic["/action_provider/left/state"][0] == "human_robot_collaboration_msgs/ArmState"
    assert "/rosout" in by_topic  # every node's logger

    # Foxglove parses the definition itself and subscribes with cbor-raw
    classes = dynamic.generate_dynamic(type_, text)
    cls = classes[type_]
    ws.send({"op": "subscribe", "topic": "/supportive_controller/decision", "compression": "cbor-raw"})
    sent = decision_cls(step=3, action="hold H", observation="fail", arm="right", robot_action="hold_leg",
                        objects=[1, -2], p_h=0.25, p_h_before=0.9, htm_nodes=["a", "b"], htm_belief=[0.5,
                                                                                                     0.5])
    deadline = time.monotonic() + 20
    frame = None
    while frame is None and time.monotonic() < deadline:
        pub.publish(sent)
        try:
            data = ws.recv(0.2)
        except TimeoutError:
            continue
        if isinstance(data, bytes):
            frame = cbor2.loads(data)
    assert frame is not None and frame["op"] == "publish"
    assert frame["topic"] == "/supportive_controller/decision"
    msg = cls()
    msg.deserialize(frame["msg"]["bytes"])
    assert (msg.step, msg.action, msg.observation, list(msg.objects), msg.p_h) == (3, "hold H", "fail",
                                                                                   [1, -2], 0.25)
    assert list(msg.htm_nodes) == ["a", "b"] and list(msg.htm_belief) == [0.5, 0.5]
    assert abs(frame["msg"]["secs"] - time.time()) < 60

    # the graph panels: nodes, node details, services
    ws.send({"op": "call_service", "service": "/rosapi/nodes", "id": "n"})
    nodes = ws.recv_op("service_response", id="n")["values"]["nodes"]
    me = rospy.get_name()
    assert me in nodes and "/rosbridge_websocket" in nodes
    ws.send({"op": "call_service", "service": "/rosapi/node_details", "args": {"node": me}, "id": "d"})
    details = ws.recv_op("service_response", id="d")["values"]
    assert "/supportive_controller/decision" in details["publishing"]
    ws.send({"op": "call_service", "service": "/rosapi/services", "id": "s"})
    assert "/rosapi/topics_and_raw_types" in ws.recv_op("service_response", id="s")["values"]["services"]
    ws.close()
