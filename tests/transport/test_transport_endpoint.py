"""The endpoint lifecycle every kind shares (``transport.endpoint``): announce, move on adoption, close."""

from __future__ import annotations

from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge.transport import init, registration
from hrc_bridge.transport.clock import Timer
from hrc_bridge.transport.services import Service, ServiceProxy
from hrc_bridge.transport.topics import Publisher, RawSubscriber


def _kinds(node, name):
    return sorted(t.kind for kind in ("pub", "sub", "srv") for t in node.graph.find(kind, name)
                  if t.node == node.name)


def test_every_kind_moves_to_the_init_node_with_its_remappings(ros_graph):
    raw: list = []
    rsub = RawSubscriber("raw", lambda data, info: raw.append((data, info.callerid)))
    srv = Service("trigger", DoAction, lambda req: DoActionResponse(True, req.action))
    proxy = ServiceProxy("trigger", DoAction)
    ticks: list = []
    timer = Timer(0.05, ticks.append)
    implicit = registration.get_node()
    assert rsub._node is srv._node is proxy._node is timer._node is implicit
    ros_graph.wait_for(lambda: _kinds(implicit, "/trigger") == ["srv"], 30, "served by the implicit node")

    node = init.init_node("mover", ["raw:=/raw2", "trigger:=/renamed"])
    assert implicit.is_shutdown()
    assert rsub._node is srv._node is proxy._node is timer._node is node
    assert (rsub.name, srv.name, proxy.name) == ("/raw2", "/renamed", "/renamed")
    ros_graph.wait_for(lambda: _kinds(node, "/renamed") == ["srv"] and _kinds(node, "/raw2") == ["sub"],
                       30, "announced under /mover with the remapped names")
    assert not node.graph.find("srv", "/trigger")  # the old queryable's token is gone with its node
    proxy.wait_for_service(30)
    assert proxy("home", []).response == "home"  # the proxy's querier moved to the new name
    pub = Publisher("/raw2", String, node=node)
    ros_graph.wait_for(lambda: pub.get_num_connections() > 0, 30, "raw subscriber")
    pub.publish("x")
    ros_graph.wait_for(lambda: raw, 30, "raw message")
    assert raw[0][1] == "/mover"
    seen = len(ticks)
    ros_graph.wait_for(lambda: len(ticks) > seen, 30, "timer ticks on the new node")


def test_close_once_and_shutdown_closes_owned_endpoints_only(ros_graph):
    node = init.init_node("closer")
    pub = Publisher("/closing", String, node=node)
    srv = Service("/closing_srv", DoAction, lambda req: DoActionResponse(True, ""), node=node)
    proxy = ServiceProxy("/closing_srv", DoAction, node=node)
    ros_graph.wait_for(lambda: _kinds(node, "/closing") == ["pub"], 30, "publisher announced")
    pub.unregister()
    pub.unregister()  # a second close does nothing
    assert pub._uid is None and not [e for e in node.endpoints("pub") if e["name"] == "/closing"]
    ros_graph.wait_for(lambda: _kinds(node, "/closing") == [], 30, "publisher withdrawn")
    other = init.implicit_node()
    try:
        pub._rebind(other)  # a closed endpoint is not moved
        assert pub._node is node
    finally:
        other.shutdown("test")
    node.shutdown("test")
    assert srv._closed and not proxy._closed  # a proxy follows its node; its user closes it
    proxy.close()
    assert proxy._closed
