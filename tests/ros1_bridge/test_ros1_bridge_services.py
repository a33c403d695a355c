"""Services across the bridge, both ways: ``rosservice call`` -> hrc_bridge, hrc_bridge -> rospy."""

from __future__ import annotations

import time

import oracle
import pytest
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionRequest
from r1b_helpers import wait_for, wait_line

from hrc_bridge.transport.exceptions import ServiceException
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.services import Service, ServiceProxy, wait_for_service
from hrc_bridge.transport.topics import Subscriber

pytestmark = oracle.requires_ros1

# A small stand-in for the original C++ action provider: DoAction services per arm and the
# ArmState of each arm (WORKING during an action, DONE/ERROR after), latched like the original.
ROS_ACTION_PROVIDER = r"""
import rospy, threading
from human_robot_collaboration_msgs.msg import ArmState
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
rospy.init_node("action_provider")
states = {arm: rospy.Publisher("/action_provider/%s/state" % arm, ArmState, queue_size=10, latch=True)
          for arm in ("left", "right")}
for pub in states.values():
    pub.publish(ArmState("START", "", ""))
def serve(arm):
    def handle(req):
        if req.action == "explode":
            raise rospy.ServiceException("cannot explode")
        if req.action == "hang":
            rospy.sleep(30)
        if req.action == DoAction._request_class.LIST_ACTIONS:
            return DoActionResponse(True, "home, release, get, pass, hold")
        obj = ",".join(str(o) for o in req.objects)
        states[arm].publish(ArmState("WORKING", req.action, obj))
        rospy.sleep(0.2)
        ok = req.action != "fail"
        states[arm].publish(ArmState("DONE" if ok else "ERROR", req.action, obj))
        return DoActionResponse(ok, "" if ok else DoActionResponse.ACT_FAILED)
    return handle
services = [rospy.Service("/action_provider/service_%s" % arm, DoAction, serve(arm))
            for arm in ("left", "right")]
print("ready", flush=True)
rospy.spin()
"""


def _hrc_doaction_server(node: Node, name: str, calls: list) -> Service:
    def handle(req):
        calls.append((req.action, list(req.objects)))
        if req.action == "explode":
            raise ServiceException("the table is not a bomb")
        return DoAction._response_class(True, f"{req.action} {list(req.objects)} by hrc_bridge")

    return Service(name, DoAction, handle, node=node)


def test_rosservice_call_reaches_hrc_doaction_server(ros1):
    """``rosservice call`` -> an hrc_bridge DoAction server; an hrc_bridge client -> rospy Speech."""
    ros1.start_bridge()
    calls: list = []
    _hrc_doaction_server(Node("action_provider"), "/action_provider/service_left", calls)
    ros1.wait_bridge("zenoh -> ROS: service /action_provider/service_left")
    res = ros1.ros_tool(["/usr/bin/rosservice", "call", "/action_provider/service_left",
                         "{action: 'get', objects: [3, 7]}"])
    assert res.returncode == 0, res.stderr
    assert "success: True" in res.stdout
    assert "get [3, 7] by hrc_bridge" in res.stdout
    assert calls == [("get", [3, 7])]
    err = ros1.ros_tool(["/usr/bin/rosservice", "call", "/action_provider/service_left",
                         "{action: 'explode', objects: []}"])
    assert err.returncode != 0
    assert "the table is not a bomb" in err.stderr + err.stdout

    # the other way on the same bridge: the planner's speech, served by rospy
    server = ros1.ros_python(r"""
import rospy
from svox_tts.srv import Speech, SpeechResponse
rospy.init_node("svox_tts")
said = []
def handle(req):
    said.append(req.string)
    return SpeechResponse(True, "said %s" % req.string, len(said))
rospy.Service("/svox_tts/speech", Speech, handle)
print("ready", flush=True)
rospy.spin()
""", "svox_tts")
    server.wait_output("ready", timeout=40)
    from hrc_bridge.msgs.svox_tts.srv import Speech

    node = Node("hrc_speaker")
    wait_for_service("/svox_tts/speech", timeout=40, node=node)
    proxy = ServiceProxy("/svox_tts/speech", Speech, timeout=10, node=node)
    for i, text in enumerate(["Hello", "Do you need the leg?"], 1):
        resp = proxy(mode=Speech._request_class.SAY, string=text)
        assert (resp.success, resp.response, resp.value) == (True, f"said {text}", i)
    assert wait_line(ros1.bridge, "[ros1-bridge] ROS -> zenoh: service /svox_tts/speech")


def test_hrc_client_drives_rospy_action_provider(ros1):
    """The planner-side pattern: wait for the arm services, call DoAction, watch the ArmState."""
    ros1.start_bridge("--service-timeout", "2")
    provider = ros1.ros_python(ROS_ACTION_PROVIDER, "action_provider")
    provider.wait_output("ready", timeout=40)
    node = Node("supportive_controller")
    traffic: list = []  # service calls are visible as topics, as an hrc_bridge server shows them
    Subscriber("/action_provider/service_left/request", DoAction._request_class,
               lambda m: traffic.append(("request", m.action, list(m.objects))), node=node)
    Subscriber("/action_provider/service_left/response", DoAction._response_class,
               lambda m: traffic.append(("response", m.success)), node=node)
    for arm in ("left", "right"):
        wait_for_service(f"/action_provider/service_{arm}", timeout=40, node=node)
    states: list = []
    Subscriber("/action_provider/left/state", ArmState,
               lambda m: states.append((m.state, m.action, m.object)), node=node)
    left = ServiceProxy("/action_provider/service_left", DoAction, timeout=20, node=node)
    right = ServiceProxy("/action_provider/service_right", DoAction, timeout=20, node=node)
    assert left(DoActionRequest(action=DoActionRequest.LIST_ACTIONS)).response.startswith("home")
    t0 = time.monotonic()
    resp = left("get", [4])
    assert resp.success and resp.response == ""
    assert time.monotonic() - t0 >= 0.2  # the call lasted as long as the action
    resp = right(action="fail", objects=[1])
    assert not resp.success and resp.response == DoAction._response_class.ACT_FAILED
    with pytest.raises(ServiceException, match="cannot explode"):
        left("explode", [])
    t0 = time.monotonic()
    with pytest.raises(ServiceException, match="did not respond within 2 s"):
        right("hang", [])  # the bridge's --service-timeout bounds a hung ROS service
    assert time.monotonic() - t0 < 15
    wait_for(lambda: ("DONE", "get", "4") in states, 20, "ArmState DONE of the left arm")
    wait_for(lambda: len(traffic) >= 4, 20, "service traffic topics")
    time.sleep(0.2)
    # the left arm's successful calls, each once; the failed one is not a response
    requests = [t for t in traffic if t[0] == "request"]
    assert requests == [("request", "list_actions", []), ("request", "get", [4])]
    assert [t for t in traffic if t[0] == "response"] == [("response", True)] * 2
    assert ("WORKING", "get", "4") in states
    assert states.index(("WORKING", "get", "4")) < states.index(("DONE", "get", "4"))

    # a ROS provider dying mid-call: the hrc_bridge client gets an error at once, not a hang
    code = r"""
import rospy, os
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
rospy.init_node("dying_provider")
def handle(req):
    if req.action == "die":
        os._exit(1)
    return DoActionResponse(True, "alive")
rospy.Service("/ros_side/service", DoAction, handle)
print("ready", flush=True)
rospy.spin()
"""
    provider = ros1.ros_python(code, "provider1")
    provider.wait_output("ready", timeout=40)
    wait_for_service("/ros_side/service", timeout=40, node=node)
    proxy = ServiceProxy("/ros_side/service", DoAction, timeout=20, node=node)
    assert proxy("ping", []).response == "alive"
    t0 = time.monotonic()
    with pytest.raises(ServiceException):
        proxy("die", [])
    assert time.monotonic() - t0 < 15
    # the node comes back under the same name: the bridge follows it to its new port
    provider2 = ros1.ros_python(code, "provider2")
    provider2.wait_output("ready", timeout=40)
    wait_for(lambda: _answer(proxy) == "alive", 30, "the restarted provider answering")
    assert ros1.bridge.returncode is None


def _answer(proxy: ServiceProxy) -> str | None:
    try:
        return proxy("ping", []).response
    except ServiceException:
        return None
