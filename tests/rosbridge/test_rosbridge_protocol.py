"""The rosbridge v2 ops over a bare websocket, and bad input: every problem is an error ``status``
and the server keeps serving (malformed JSON, unknown op, wrong types, a 50 MB frame, a client
that disconnects mid-call, 20 clients at once)."""

from __future__ import annotations

import base64
import json
import threading
import time

import cbor2
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
from hrc_bridge.msgs.sensor_msgs.msg import Image
from hrc_bridge.msgs.std_msgs.msg import Float64MultiArray, String
from rb_helpers import Ws, hrc_bridge_exe, start_server

from hrc_bridge import rospy
from hrc_bridge.msg import get_message_class
from hrc_bridge.rosbridge.encoding import png_decode
from hrc_bridge.testing.graph import free_port


def _pump(pub, ws: Ws, op: str = "publish", make=None, timeout: float = 10.0, **match):
    """Publish on ``pub`` until ``ws`` receives a matching frame (discovery takes a moment)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pub.publish(make() if make else pub.data_class())
        try:
            frame = ws.recv(0.2)
        except TimeoutError:
            continue
        if isinstance(frame, bytes):
            return frame
        if frame.get("op") == op and all(frame.get(k) == v for k, v in match.items()):
            return frame
    raise AssertionError(f"no {op} frame within {timeout} s")


def test_bad_input_gets_error_status_and_connection_stays(rosbridge):
    ws = Ws(rosbridge.url)
    ws.send("{not json")
    assert "Unable to deserialize" in ws.error()
    ws.send("[1, 2]")
    assert "not a JSON object" in ws.error()
    ws.send({"topic": "/x"})
    assert "without an op" in ws.error()
    ws.send({"op": "frobnicate", "id": "q1"})
    status = ws.recv_op("status", level="error")
    assert "Unknown operation: frobnicate" in status["msg"] and status["id"] == "q1"
    ws.send({"op": "subscribe", "topic": 42})
    assert "Expected key topic to be type str but was int" in ws.error()
    ws.send({"op": "advertise", "topic": "/typo", "type": "std_msgs/NoSuchType"})
    assert "std_msgs/NoSuchType" in ws.error()
    ws.send({"op": "advertise", "topic": "/chat", "type": "std_msgs/String"})
    ws.send({"op": "publish", "topic": "/chat", "msg": {"dat": "x"}})
    assert "does not have a field dat" in ws.error()
    ws.send({"op": "publish", "topic": "/chat", "msg": {"data": 5}})
    assert "requires a string for field data, but got a int" in ws.error()
    ws.send({"op": "advertise", "topic": "/img", "type": "sensor_msgs/Image"})
    ws.send({"op": "publish", "topic": "/img", "msg": {"height": -1}})
    assert "out of the range of uint32" in ws.error()
    ws.send({"op": "publish", "topic": "/img", "msg": {"data": "!!notbase64"}})
    assert "not a base64 string" in ws.error()
    ws.send({"op": "call_service", "service": "/no/such/service", "id": "c1"})
    reply = ws.recv_op("service_response", id="c1")
    assert reply["result"] is False and "does not exist" in reply["values"]
    ws.send({"op": "set_level", "level": "loud"})
    assert "unknown status level" in ws.error()
    ws.send({"op": "subscribe", "topic": "/never_advertised"})
    assert "Cannot infer topic type" in ws.error()
    # a 50 MB frame of garbage: an error, and the same connection still works
    ws.send('{"op": "publish", "topic": "/chat", "msg": {"data": "' + "x" * (50 << 20) + '"')
    assert "Unable to deserialize" in ws.error(timeout=60)
    ws.send({"op": "call_service", "service": "/rosapi/get_time", "id": "alive"})
    assert ws.recv_op("service_response", id="alive", timeout=20)["result"] is True
    ws.close()


def test_publish_subscribe_and_conversion(rosbridge):
    rospy.init_node("protocol_peer", anonymous=True, disable_signals=True)
    got: list[String] = []
    sub = rospy.Subscriber("/chat", String, got.append)
    ws = Ws(rosbridge.url)
    ws.send({"op": "set_level", "level": "info"})
    ws.send({"op": "advertise", "topic": "/chat", "type": "std_msgs/String", "id": "a1"})
    assert ws.recv_op("status", level="info", id="a1")["msg"] == "Advertised /chat"
    deadline = time.monotonic() + 10
    while not got and time.monotonic() < deadline:
        ws.send({"op": "publish", "topic": "/chat", "msg": {"data": "hi"}})
        time.sleep(0.05)
    assert got and got[0].data == "hi"
    sub.unregister()

    # defaults for missing fields; header stamps filled in; uint8[] from base64 or a list
    images: list[Image] = []
    isub = rospy.Subscriber("/img", Image, images.append)
    ws.send({"op": "advertise", "topic": "/img", "type": "sensor_msgs/Image"})
    deadline = time.monotonic() + 10
    while not images and time.monotonic() < deadline:
        ws.send({"op": "publish", "topic": "/img",
                 "msg": {"header": {"frame_id": "cam"}, "width": 2,
                         "data": base64.b64encode(b"\x01\x02").decode()}})
        time.sleep(0.05)
    img = images[0]
    assert img.width == 2 and img.height == 0 and img.encoding == "" and bytes(img.data) == b"\x01\x02"
    assert img.header.frame_id == "cam" and abs(img.header.stamp.to_sec() - time.time()) < 30
    isub.unregister()

    # subscribe: JSON with time as {secs, nsecs}, NaN as null
    pub = rospy.Publisher("/arrays", Float64MultiArray, queue_size=10)
    ws.send({"op": "subscribe", "topic": "/arrays", "type": "std_msgs/Float64MultiArray", "id": "s1"})
    frame = _pump(pub, ws, topic="/arrays", make=lambda: Float64MultiArray(data=[1.5, float("nan")]))
    assert frame["msg"]["data"] == [1.5, None]
    ws.send({"op": "unsubscribe", "topic": "/arrays", "id": "s1"})
    assert ws.recv_op("status", level="info", id="s1")["msg"] == "Unsubscribed from /arrays"
    ws.close()


def test_subscribe_options(rosbridge):
    rospy.init_node("options_peer", anonymous=True, disable_signals=True)
    pub = rospy.Publisher("/opts", Image, queue_size=100)
    image = Image(height=1, width=4, encoding="mono8", step=4, data=bytes([9, 8, 7, 6]))
    image.header.stamp = rospy.Time(3, 4)

    # png: the JSON frame as pixels of a PNG
    ws = Ws(rosbridge.url)
    ws.send({"op": "subscribe", "topic": "/opts", "type": "sensor_msgs/Image", "compression": "png"})
    frame = _pump(pub, ws, op="png", make=lambda: image)
    inner = json.loads(png_decode(frame["data"]))
    assert inner["op"] == "publish" and inner["msg"]["header"]["stamp"] == {"secs": 3, "nsecs": 4}
    ws.close()

    # cbor: a binary frame, bytes stay bytes
    ws = Ws(rosbridge.url)
    ws.send({"op": "subscribe", "topic": "/opts", "type": "sensor_msgs/Image", "compression": "cbor"})
    data = _pump(pub, ws, make=lambda: image)
    msg = cbor2.loads(data)
    assert msg["op"] == "publish" and msg["msg"]["data"] == bytes([9, 8, 7, 6])
    assert msg["msg"]["header"]["stamp"] == {"secs": 3, "nsecs": 4}
    ws.close()

    # cbor-raw: the ROS 1 serialized body
    ws = Ws(rosbridge.url)
    ws.send({"op": "subscribe", "topic": "/opts", "compression": "cbor-raw"})
    data = _pump(pub, ws, make=lambda: image)
    raw = cbor2.loads(data)["msg"]
    from hrc_bridge.msg import deserialize

    back = deserialize(Image, raw["bytes"])
    assert bytes(back.data) == bytes([9, 8, 7, 6]) and raw["secs"] > 0
    ws.close()

    # fragment_size: frames split into fragment ops that join to the publish frame
    ws = Ws(rosbridge.url)
    ws.send({"op": "subscribe", "topic": "/opts", "type": "sensor_msgs/Image", "fragment_size": 50})
    first = _pump(pub, ws, op="fragment", make=lambda: image)
    parts = {first["num"]: first["data"]}
    while len(parts) < first["total"]:
        f = ws.recv_op("fragment")
        parts[f["num"]] = f["data"]
    whole = json.loads("".join(parts[i] for i in range(first["total"])))
    assert whole["op"] == "publish" and whole["msg"]["width"] == 4
    ws.close()

    # throttle_rate: at most one message per 300 ms; queue_length 1 with throttle keeps the newest
    ws = Ws(rosbridge.url)
    ws.send({"op": "subscribe", "topic": "/opts", "type": "sensor_msgs/Image", "throttle_rate": 300})
    _pump(pub, ws, make=lambda: image)
    t0 = time.monotonic()
    count = 0
    while time.monotonic() - t0 < 1.0:
        pub.publish(image)
        time.sleep(0.01)
        try:
            while True:
                ws.recv(0.001)
                count += 1
        except TimeoutError:
            pass
    assert 1 <= count <= 5, count
    ws.close()


def test_fragmented_incoming_message(rosbridge):
    rospy.init_node("frag_peer", anonymous=True, disable_signals=True)
    ws = Ws(rosbridge.url)
    text = json.dumps({"op": "call_service", "service": "/rosapi/topic_type", "id": "f1",
                       "args": {"topic": "/rosapi/get_time/request"}})
    parts = [text[i:i + 10] for i in range(0, len(text), 10)]
    for n, part in reversed(list(enumerate(parts))):
        ws.send({"op": "fragment", "id": "big", "data": part, "num": n, "total": len(parts)})
    reply = ws.recv_op("service_response", id="f1")
    assert reply["result"] is True
    ws.send({"op": "fragment", "id": "bad", "data": "x", "num": 5, "total": 2})
    assert "out of range" in ws.error()
    ws.close()


def test_services_both_ways_and_a_client_leaving_mid_call(rosbridge):
    rospy.init_node("service_peer", anonymous=True, disable_signals=True)
    release = threading.Event()

    def slow(req):
        release.wait(10)
        return DoActionResponse(True, "slow done")

    rospy.Service("/slow_action", DoAction, slow)
    leaver = Ws(rosbridge.url)
    rospy.wait_for_service("/slow_action", timeout=10)
    leaver.send({"op": "call_service", "service": "/slow_action", "args": {"action": "hold"}, "id": "x"})
    time.sleep(0.5)
    leaver.close()  # gone mid-call
    release.set()

    # a client serves a service; rospy calls it; a second client calls it through the server
    server = Ws(rosbridge.url)
    server.send({"op": "advertise_service", "service": "/web/do",
                 "type": "human_robot_collaboration_msgs/DoAction"})
    rospy.wait_for_service("/web/do", timeout=10)
    proxy = rospy.ServiceProxy("/web/do", DoAction)
    result: list = []
    t = threading.Thread(target=lambda: result.append(proxy("get", [1, 2])))
    t.start()
    call = server.recv_op("call_service", service="/web/do")
    assert call["args"] == {"action": "get", "objects": [1, 2]}
    server.send({"op": "service_response", "service": "/web/do", "id": call["id"], "result": True,
                 "values": {"success": True, "response": "got it"}})
    t.join(10)
    assert result and result[0].success and result[0].response == "got it"

    caller = Ws(rosbridge.url)
    caller.send({"op": "call_service", "service": "/web/do", "args": ["clear", []], "id": "c2"})
    call = server.recv_op("call_service", service="/web/do")
    server.send({"op": "service_response", "service": "/web/do", "id": call["id"], "result": False,
                 "values": "cannot clear"})
    reply = caller.recv_op("service_response", id="c2")
    assert reply["result"] is False and "cannot clear" in reply["values"]

    # the serving client leaves mid-call: the caller gets an error at once
    caller.send({"op": "call_service", "service": "/web/do", "args": {"action": "x"}, "id": "c3"})
    server.recv_op("call_service", service="/web/do")
    t0 = time.monotonic()
    server.close()
    reply = caller.recv_op("service_response", id="c3", timeout=20)
    assert reply["result"] is False and time.monotonic() - t0 < 15

    # unadvertise_service
    s2 = Ws(rosbridge.url)
    s2.send({"op": "advertise_service", "service": "/web/two",
             "type": "human_robot_collaboration_msgs/DoAction"})
    rospy.wait_for_service("/web/two", timeout=10)
    s2.send({"op": "unadvertise_service", "service": "/web/two"})
    s2.send({"op": "unadvertise_service", "service": "/web/two"})
    assert "not advertised" in s2.error()
    caller.close()
    s2.close()


def test_twenty_clients_at_once(rosbridge):
    rospy.init_node("many_peer", anonymous=True, disable_signals=True)
    pub = rospy.Publisher("/arm", ArmState, queue_size=100, latch=True)
    pub.publish(ArmState("START", "hold", "leg"))
    results: dict[int, object] = {}

    def one(i: int) -> None:
        try:
            ws = Ws(rosbridge.url)
            ws.send({"op": "subscribe", "topic": "/arm", "type": "human_robot_collaboration_msgs/ArmState"})
            frame = ws.recv_op("publish", topic="/arm", timeout=60)
            ws.send({"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/arm"},
                     "id": i})
            reply = ws.recv_op("service_response", id=i, timeout=60)
            results[i] = (frame["msg"]["state"], reply["values"]["type"])
            ws.close()
        except Exception as exc:  # reported below
            results[i] = exc

    threads = [threading.Thread(target=one, args=(i,)) for i in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(90)
    assert results == {i: ("START", "human_robot_collaboration_msgs/ArmState") for i in range(20)}


def test_node_params_from_the_parameter_server(ros_graph):
    """The node's private parameters come from the parameter server, the command line overrides."""
    port = free_port()
    rospy.init_node("param_peer", anonymous=True, disable_signals=True)
    rospy.set_param("/rosbridge_websocket/port", port)
    rospy.set_param("/rosbridge_websocket/unregister_timeout", 0.2)
    proc = ros_graph.spawn([hrc_bridge_exe(), "rosbridge"], name="param_server")
    out = proc.wait_output("Rosbridge WebSocket server started", timeout=30)
    assert f"ws://127.0.0.1:{port}" in out
    ws = Ws(f"ws://127.0.0.1:{port}")
    ws.send({"op": "advertise", "topic": "/short_lived", "type": "std_msgs/String"})
    ws.send({"op": "call_service", "service": "/rosapi/publishers", "args": {"topic": "/short_lived"},
             "id": 1})
    assert ws.recv_op("service_response", id=1)["values"]["publishers"] == ["/rosbridge_websocket"]
    ws.send({"op": "unadvertise", "topic": "/short_lived"})
    time.sleep(1.0)  # past the 0.2 s unregister_timeout
    ws.send({"op": "call_service", "service": "/rosapi/publishers", "args": {"topic": "/short_lived"},
             "id": 2})
    assert ws.recv_op("service_response", id=2)["values"]["publishers"] == []
    ws.close()
    other = start_server(ros_graph, name="override")  # --port on the command line wins
    assert other.port != port
    get_message_class("std_msgs/String")
