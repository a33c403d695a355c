"""``Publisher(subscriber_listener=)``, ``Publisher(headers=)`` and ``ServiceProxy(headers=)``:
the programs of ``data/listener_headers`` as separate processes, under ``hrc-bridge exec`` and,
where Debian's ROS 1 runs, under ``/usr/bin/python3`` with a real ``rosmaster`` (same lines);
and the wire without headers, seen by plain Zenoh endpoints."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import oracle
import pytest
import zenoh
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge.transport import keys
from hrc_bridge.transport.node import get_node
from hrc_bridge.transport.services import ServiceProxy
from hrc_bridge.transport.topics import Publisher

PROGRAMS = Path(__file__).parent / "data" / "listener_headers"


class _Runner:
    """Starts a program of ``PROGRAMS`` as ours (``hrc-bridge exec``) or Debian's (``/usr/bin/python3``)."""

    def __init__(self, ros_graph, debian_env: dict | None) -> None:
        self.graph = ros_graph
        self.env = debian_env

    def start(self, script: str, *args: str, name: str | None = None):
        path = str(PROGRAMS / script)
        if self.env is None:
            argv = [sys.executable, "-m", "hrc_bridge", "exec", "--", "python", path, *args]
            return self.graph.spawn(argv, name=name)
        return self.graph.spawn([oracle.SYSTEM_PYTHON, path, *args], name=name, env=self.env)


def _greetings(run: _Runner, tmp_path: Path) -> list[str]:
    """Two guests join one after the other, each greeted by peer_publish alone, then both leave."""
    stop = tmp_path / "stop"
    greeter = run.start("greeter.py", name="greeter")
    greeter.wait_output("ready", 30)
    a = run.start("guest.py", "a", str(stop), name="guest_a")
    a.wait_output("a first ['welcome 1']", 30)
    greeter.wait_output("subscribe /greet", 10)
    b = run.start("guest.py", "b", str(stop), name="guest_b")
    b.wait_output("b first ['welcome 2']", 30)
    stop.write_text("")
    for proc in (a, b, greeter):
        assert proc.wait(40) == 0, proc.stdout() + proc.stderr()
    return [a.stdout(), b.stdout(), greeter.stdout()]


def _cookies(run: _Runner) -> list[str]:
    """Two publishers on one topic, one with extra headers: each connection's own header."""
    jar = run.start("cookie_jar.py", name="cookie_jar")
    run.start("cookie_pub.py", "baker", "cookies=oatmeal", "flavour=ginger", name="baker")
    run.start("cookie_pub.py", "plain", name="plain")
    assert jar.wait(40) == 0, jar.stdout() + jar.stderr()
    return [jar.stdout()]


def _service_headers(run: _Runner) -> list[str]:
    server = run.start("header_server.py", name="header_server")
    server.wait_output("ready", 30)
    client = run.start("header_client.py", name="header_client")
    assert client.wait(40) == 0, client.stdout() + client.stderr()
    server.wait_output("call cookies None service /jar", 10)
    return [client.stdout(), server.stdout()]


@pytest.fixture(scope="module")
def debian(tmp_path_factory):
    """A real ``rosmaster`` for the Debian runs (``None`` where Debian's ROS 1 is missing)."""
    if not oracle.ROS1:
        yield None
        return
    with oracle.roscore(tmp_path_factory.mktemp("roscore")) as env:
        yield env


def test_subscriber_listener_greets_each_node_alone(ros_graph, tmp_path, debian):
    ours = _greetings(_Runner(ros_graph, None), tmp_path)
    guest_a, guest_b, greeter = ours
    assert "a heard ['welcome 1']" in guest_a.splitlines()  # b's welcome went to b only
    assert "b heard ['welcome 2']" in guest_b.splitlines()
    assert greeter.splitlines() == ["ready", "subscribe /greet", "subscribe /greet",
                                    "unsubscribe /greet 1", "unsubscribe /greet 0"]
    if debian is not None:
        (tmp_path / "stop").unlink()
        assert ours == _greetings(_Runner(ros_graph, debian), tmp_path)


def test_publisher_headers_in_that_connections_header(ros_graph, debian):
    ours = _cookies(_Runner(ros_graph, None))
    lines = ours[0].splitlines()
    assert lines[0] == "both True"
    assert "('cookies', 'oatmeal')" in lines[1] and "('flavour', 'ginger')" in lines[1]
    assert "('callerid', '/baker')" in lines[1]
    assert "('cookies'," not in lines[2] and "('callerid', '/plain')" in lines[2]
    if debian is not None:
        assert ours == _cookies(_Runner(ros_graph, debian))


def test_service_proxy_headers_reach_the_handler(ros_graph, debian):
    ours = _service_headers(_Runner(ros_graph, None))
    client, server = (out.splitlines() for out in ours)
    assert client == ["with /header_client", "persistent /header_client", "plain True"]
    assert server == ["ready", "call cookies oatmeal service /jar", "call cookies ginger service /jar",
                      "call cookies None service /jar"]
    if debian is not None:
        assert ours == _service_headers(_Runner(ros_graph, debian))


def test_wire_unchanged_without_headers(ros_graph):
    """No headers: the bridge's encoding and no attachment; with headers, only the marker/attachment."""
    node = get_node()
    session = node.session
    samples: list = []
    got = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        samples.append((str(sample.encoding), sample.attachment))
        got.set()

    key = keys.data_key(String._type, String._md5sum, "/plain_wire", "*")
    sub = session.declare_subscriber(key, on_sample)
    queries: list = []

    def on_query(query: zenoh.Query) -> None:
        attachment = query.attachment
        queries.append(None if attachment is None else attachment.to_bytes())
        query.reply_err(b"no")

    queryable = session.declare_queryable(keys.data_key(DoAction._type, DoAction._md5sum, "/plain_srv",
                                                        node.bridge_ns), on_query)
    try:
        for headers in (None, {"cookies": "oatmeal"}):
            got.clear()
            pub = Publisher("/plain_wire", String, headers=headers)
            ros_graph.wait_for(lambda p=pub: p.has_subscribers(), 10, "the raw subscriber")
            pub.publish(String("x"))
            assert got.wait(10)
            pub.unregister()
            with pytest.raises(Exception, match="no"):
                ServiceProxy("/plain_srv", DoAction, headers=headers, timeout=5)("a", [])
        assert samples[0] == (f"application/x-ros1;callerid={node.name}", None)
        assert samples[1] == (f"application/x-ros1;callerid={node.name};headers", None)
        assert queries[0] is None
        assert b'"cookies": "oatmeal"' in queries[1] and b'"service": "/plain_srv"' in queries[1]
    finally:
        sub.undeclare()
        queryable.undeclare()
