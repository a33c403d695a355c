"""Services between real processes: calls, errors, missing and dying servers, mirroring."""

from __future__ import annotations

import time

import pytest
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionRequest, DoActionResponse

from hrc_bridge import rospy
from hrc_bridge.transport import graph

SERVER = """
import os, time
from hrc_bridge import rospy
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
rospy.init_node("action_provider")

def handle(req):
    if req.action == "fail":
        raise ValueError("cannot do that")
    if req.action == "die":
        print("dying", flush=True)
        time.sleep(0.3)
        os._exit(3)
    if req.action == "tuple":
        return (True, "as tuple")
    return DoActionResponse(success=True, response=req.action + ":" + ",".join(map(str, req.objects)))

rospy.Service("/action_provider/service_left", DoAction, handle)
print("ready", flush=True)
rospy.spin()
"""


def _server(ros_graph):
    proc = ros_graph.python(SERVER, name="server")
    proc.wait_output("ready")
    return proc


def test_service_call_request_fields_and_errors(ros_graph):
    server = _server(ros_graph)
    rospy.init_node("client", anonymous=True)
    rospy.wait_for_service("/action_provider/service_left", timeout=10)
    proxy = rospy.ServiceProxy("/action_provider/service_left", DoAction)
    resp = proxy(DoActionRequest(action="get", objects=[1, 2]))
    assert isinstance(resp, DoActionResponse) and resp.success and resp.response == "get:1,2"
    assert proxy("hold", [7]).response == "hold:7"  # positional field args
    assert proxy.call(action="x", objects=[]).response == "x:"  # keyword field args
    assert proxy("tuple", []).response == "as tuple"
    with pytest.raises(rospy.ServiceException, match="cannot do that"):
        proxy("fail", [])
    persistent = rospy.ServiceProxy("/action_provider/service_left", DoAction, persistent=True)
    assert [persistent("p", [i]).response for i in range(3)] == ["p:0", "p:1", "p:2"]
    assert "Error processing request: cannot do that" in server.stderr()
    infos = graph.services(definitions=True)
    assert [(s.name, s.type, s.node) for s in infos] == [
        ("/action_provider/service_left", "human_robot_collaboration_msgs/DoAction", "/action_provider")]
    assert infos[0].md5sum == DoAction._md5sum and "---" in infos[0].definition


def test_missing_service_fails_at_once(ros_graph):
    rospy.init_node("lonely", anonymous=True)
    proxy = rospy.ServiceProxy("/nobody_home", DoAction)
    start = time.monotonic()
    with pytest.raises(rospy.ServiceException, match=r"\[/nobody_home\] unavailable"):
        proxy("get", [])
    assert time.monotonic() - start < 1.0
    with pytest.raises(rospy.ROSException, match="timeout exceeded while waiting for service /nobody_home"):
        rospy.wait_for_service("/nobody_home", timeout=0.3)


def test_server_dying_mid_call_raises_quickly(ros_graph):
    server = _server(ros_graph)
    rospy.init_node("victim", anonymous=True)
    proxy = rospy.ServiceProxy("/action_provider/service_left", DoAction, timeout=20)
    rospy.wait_for_service("/action_provider/service_left", timeout=10)
    start = time.monotonic()
    with pytest.raises(rospy.ServiceException, match="service_left"):
        proxy("die", [])
    assert time.monotonic() - start < 5.0
    assert server.wait(10) == 3


def test_hanging_server_hits_call_timeout(ros_graph):
    ros_graph.python(
        """
import time
from hrc_bridge import rospy
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction
rospy.init_node("sloth")
rospy.Service("/slow", DoAction, lambda req: time.sleep(30))
print("ready", flush=True)
rospy.spin()
""", name="sloth").wait_output("ready")
    rospy.init_node("impatient", anonymous=True)
    rospy.wait_for_service("/slow", timeout=30)  # the server's declaration reaches this node first
    proxy = rospy.ServiceProxy("/slow", DoAction, timeout=0.5)
    start = time.monotonic()
    with pytest.raises(rospy.ServiceException, match=r"did not respond within 0.5 s"):
        proxy("get", [])
    assert time.monotonic() - start < 3.0


def test_service_traffic_mirrored_while_subscribed(ros_graph):
    _server(ros_graph)
    rospy.init_node("recorder", anonymous=True)
    requests: list = []
    responses: list = []
    rospy.Subscriber("/action_provider/service_left/request", DoActionRequest, requests.append)
    rospy.Subscriber("/action_provider/service_left/response", DoActionResponse, responses.append)
    names = {t.name: t for t in graph.topics()}
    request_topic = names["/action_provider/service_left/request"]
    assert request_topic.type == "human_robot_collaboration_msgs/DoActionRequest"
    proxy = rospy.ServiceProxy("/action_provider/service_left", DoAction)
    ros_graph.wait_for(
        lambda: any(t.node == "/action_provider" for t in graph.tokens("sub")) or
        graph.tokens("sub", "/action_provider/service_left/request"), 10, "mirror subscription")
    time.sleep(0.3)
    proxy("bring", [3])
    ros_graph.wait_for(lambda: requests and responses, 10, "mirrored call")
    assert requests[0].action == "bring" and list(requests[0].objects) == [3]
    assert responses[0].response == "bring:3"


def test_persistent_proxy_direct_connection_errors_death_and_restart(ros_graph):
    """A persistent proxy calls over its direct socket; errors, a dying server and a new one behave as
    over Zenoh."""
    server = _server(ros_graph)
    rospy.init_node("steady", anonymous=True)
    rospy.wait_for_service("/action_provider/service_left", timeout=10)
    proxy = rospy.ServiceProxy("/action_provider/service_left", DoAction, persistent=True, timeout=20)
    assert proxy("get", [1, 2]).response == "get:1,2"
    conn = proxy.transport
    assert conn is not None and conn.address.startswith("@hrc_bridge/")
    assert [proxy("p", [i]).response for i in range(3)] == ["p:0", "p:1", "p:2"]
    assert proxy.transport is conn  # one connection for every call
    with pytest.raises(rospy.ServiceException, match="responded with an error: error processing request: "
                                                     "cannot do that"):
        proxy("fail", [])
    assert proxy("tuple", []).response == "as tuple" and proxy.transport is conn
    start = time.monotonic()
    with pytest.raises(rospy.ServiceException, match=r"service_left\] returned no response"):
        proxy("die", [])
    assert time.monotonic() - start < 5.0 and proxy.transport is None
    assert server.wait(10) == 3
    with pytest.raises(rospy.ServiceException, match="service_left"):  # nobody serves it now
        proxy("get", [])
    _server(ros_graph)  # a new server process: the proxy connects to it
    # through Zenoh at first, directly once the proxy looks again (services.DIRECT_RETRY)
    ros_graph.wait_for(lambda: _answers(proxy) and proxy.transport is not None, 10, "the new server")
    assert proxy("again", [5]).response == "again:5" and proxy.transport not in (None, conn)


def _answers(proxy) -> bool:
    try:
        return proxy("probe", []).response == "probe:"
    except rospy.ServiceException:
        return False
