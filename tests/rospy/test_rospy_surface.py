"""rospy 1.15's module surface: ``__all__``, the submodules, and rospy's unit-level behaviours
(ported from the cases of rospy's own unit tests: names, remapping, validators, time, exceptions,
message framing), plus ``rosgraph``/``roslib``. Names and submodules are checked against Debian's
rospy when it is installed."""

from __future__ import annotations

import io
import json
import pickle
import struct
import subprocess
import sys

import oracle
import pytest
from hrc_bridge.msgs.std_msgs.msg import Header, String

from hrc_bridge import rosgraph, roslib, rospy
from hrc_bridge.rospy import names as rnames
from hrc_bridge.rospy.impl.validators import ParameterInvalid

SUBMODULES = ["client", "core", "exceptions", "impl", "impl.init", "impl.paramserver", "impl.registration",
              "impl.simtime", "impl.tcpros", "impl.tcpros_base", "impl.transport", "impl.validators", "msg",
              "msproxy", "names", "numpy_msg", "rosconsole", "rostime", "service", "timer", "topics"]

RUFF_FREE_IMPORTS = """
import json, importlib, rospy
mods = {m: sorted(n for n in dir(importlib.import_module('rospy.' + m)) if not n.startswith('_'))
        for m in %r}
print(json.dumps({'all': sorted(rospy.__all__), 'mods': mods}))
""" % (SUBMODULES,)


def _debian_surface() -> dict:
    run = oracle.run_py(RUFF_FREE_IMPORTS)
    assert run.returncode == 0, run.stderr.decode()
    return json.loads(run.stdout)


@oracle.requires_ros1
def test_rospy_all_and_submodules_as_debians():
    real = _debian_surface()
    assert sorted(set(real["all"]) - set(rospy.__all__)) == []
    assert all(hasattr(rospy, n) for n in real["all"])
    # each submodule holds the public names rospy's does that programs use (its own functions and classes)
    ours = {m: set(dir(__import__("hrc_bridge.rospy." + m, fromlist=["x"]))) for m in SUBMODULES}
    for module, names in {"exceptions": ["ROSException", "TransportTerminated", "TransportInitError"],
                          "rostime": ["Time", "Duration", "get_rostime", "set_rostime_initialized",
                                      "is_wallclock", "wallsleep"],
                          "names": ["scoped_name", "resolve_name", "get_mappings", "valid_name", "global_name",
                                    "canonicalize_name", "TOPIC_ANYTYPE"],
                          "msg": ["AnyMsg", "args_kwds_to_message", "serialize_message", "deserialize_messages"],
                          "topics": ["Publisher", "Subscriber", "SubscribeListener"],
                          "client": ["init_node", "get_master", "spin", "wait_for_message"],
                          "core": ["parse_rosrpc_uri", "get_ros_root", "is_initialized", "signal_shutdown"],
                          "impl.validators": ["ParameterInvalid", "non_empty"],
                          "timer": ["Rate", "Timer", "TimerEvent", "sleep"]}.items():
        assert set(names) <= set(real["mods"][module]), module
        assert set(names) <= ours[module], module


def test_rospy_submodules_import_under_exec(tmp_path):
    code = ("import rospy, rospy.rostime, rospy.impl.validators, rosgraph.names, roslib.names, roslib.packages\n"
            "from rospy.exceptions import ROSException\n"
            "import hrc_bridge.rospy\n"
            "print(rospy is hrc_bridge.rospy, rospy.rostime is hrc_bridge.rospy.rostime, ROSException is rospy.ROSException)")
    run = subprocess.run([sys.executable, "-m", "hrc_bridge", "exec", "--", "python", "-c", code], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["True", "True", "True"]


@pytest.mark.parametrize("caller_id,name,expected", [
    ("/", "/name", "name"), ("/", "/ns/name", "ns/name"), ("/ns", "/ns/name", "ns/name"),
    ("/ns/node", "/ns/name", "name"), ("/ns/", "/ns/name", "ns/name"), ("/ns/ns2/", "/ns/name", "name")])
def test_rospy_names_scoped_name(caller_id, name, expected):
    assert rnames.scoped_name(caller_id, name) == expected


def test_rospy_names_scoped_name_needs_a_global_caller():
    for caller_id in ("name", "~name"):
        with pytest.raises(rospy.ROSException):
            rnames.scoped_name(caller_id, "/name")


@pytest.mark.parametrize("name,node,expected", [
    ("", "/", "/"), ("", None, "/"), ("", "/node", "/"), ("", "/ns1/node", "/ns1/"), ("foo", "", "/foo"),
    ("foo", None, "/foo"), ("foo/", "", "/foo"), ("/foo", "", "/foo"), ("/foo/", "/bar", "/foo"),
    ("foo", "/ns1/ns2", "/ns1/foo"), ("foo", "/ns1/ns2/", "/ns1/foo"), ("foo", "/ns1/ns2/ns3/", "/ns1/ns2/foo"),
    ("foo//bar", "/ns1/ns2", "/ns1/foo/bar"), ("foo//bar//", "/ns1/ns2/ns3", "/ns1/ns2/foo/bar"),
    ("~foo", "/", "/foo"), ("~foo", "/node", "/node/foo"), ("~foo/", "/ns1/ns2", "/ns1/ns2/foo"),
    ("~foo/bar", "/ns1/ns2", "/ns1/ns2/foo/bar")])
def test_rospy_names_resolve_name(name, node, expected):
    assert rnames.resolve_name(name, node) == expected


def test_rospy_names_canonicalize_and_anytype():
    cases = [("", ""), ("/", "/"), ("foo", "foo"), ("/foo/", "/foo"), ("/foo/bar//", "/foo/bar"),
             ("/foo//bar", "/foo/bar"), ("//foo/bar", "/foo/bar"), ("foo//bar", "foo/bar"), ("foo/bar/", "foo/bar")]
    assert [rnames.canonicalize_name(a) for a, _ in cases] == [b for _, b in cases]
    assert rnames.TOPIC_ANYTYPE == rnames.SERVICE_ANYTYPE == "*"


def test_rospy_names_mappings(monkeypatch):
    monkeypatch.setattr(rnames, "_mappings", roslib.names.load_mappings(
        ["__name:=newname", "__log:=blah", "_param:=value", "foo:=bar", "/baz:=a/b", "~car:=c/d/e"]))
    assert rnames.get_mappings() == {"__name": "newname", "__log": "blah", "foo": "bar", "/baz": "a/b",
                                     "~car": "c/d/e"}
    rnames.initialize_mappings("/ns/name")
    assert rnames.get_resolved_mappings() == {"__name": "newname", "__log": "blah", "/ns/foo": "/ns/bar",
                                              "/baz": "/ns/a/b", "/ns/name/car": "/ns/c/d/e"}
    rnames.initialize_mappings("/name")
    assert rnames.get_resolved_mappings()["/name/car"] == "/c/d/e"


def test_rospy_names_validators():
    resolved, unresolved, glob = rnames.valid_name("p", True), rnames.valid_name("p", False), rnames.global_name("p")
    assert resolved("~name", "/node") == "/node/name" and resolved("name", "/node") == "/name"
    assert unresolved("~name", "/node") == "~name"
    assert glob("/", "/node") == "/" and glob("/name", "/node") == "/name"
    for bad in (1, None, "localhost:123", "Bob Barker"):
        for validator in (resolved, unresolved):
            with pytest.raises(ParameterInvalid):
                validator(bad, "/node")
    for bad in (1, None, "name", "~name"):
        with pytest.raises(ParameterInvalid):
            glob(bad, "/node")


def test_rospy_time_arithmetic_and_pickling():
    t, d = rospy.Time(5, 500000000), rospy.Duration(1, 700000000)
    assert (t + d) == rospy.Time(7, 200000000) and (d + t) == rospy.Time(7, 200000000)
    assert t - d == rospy.Time(3, 800000000) and t - rospy.Time(1) == rospy.Duration(4, 500000000)
    assert d * 2 == rospy.Duration(3, 400000000) and -d == rospy.Duration(-1, -700000000)
    assert rospy.Duration(-1, 300000000).to_nsec() == -700000000
    with pytest.raises(TypeError):
        t + t  # noqa: B018 (rospy refuses Time + Time)
    for value in (t, d, rospy.Time(), rospy.Duration(-3)):
        assert pickle.loads(pickle.dumps(value)) == value
    assert rospy.rostime.Time is rospy.Time and rospy.rostime.Duration is rospy.Duration


def test_rospy_exceptions_hierarchy():
    ex = rospy.exceptions
    assert issubclass(ex.ROSInterruptException, ex.ROSException)
    assert issubclass(ex.ROSInterruptException, KeyboardInterrupt)
    assert issubclass(ex.ROSTimeMovedBackwardsException, ex.ROSInterruptException)
    for cls in (ex.ROSSerializationException, ex.ROSInitException, ex.TransportException):
        assert issubclass(cls, ex.ROSException)
    assert issubclass(ex.TransportTerminated, ex.ROSInternalException)
    assert issubclass(ex.TransportInitError, ex.ROSInternalException)
    assert not issubclass(ex.ROSInternalException, ex.ROSException)


def test_rospy_msg_serialize_into_bytesio():
    buff = io.BytesIO()
    String("hi").serialize(buff)
    rospy.Message().serialize(buff)
    assert buff.getvalue() == b"\x02\x00\x00\x00hi"


def test_rospy_msg_framing():
    buff = io.BytesIO()
    text = "foostr"
    valid = struct.pack(f"<II{len(text)}s", 4 + len(text), len(text), text.encode())
    val = String(text)
    for _ in range(3):
        rospy.msg.serialize_message(buff, 1, val)
    assert buff.getvalue() == valid * 3
    buff.seek(0)
    rospy.msg.serialize_message(buff, 1, val)  # writes at the position: overwrites the first frame
    assert buff.getvalue() == valid * 3
    queue: list = []
    buff = io.BytesIO()
    buff.write(valid + valid[:-1])
    rospy.msg.deserialize_messages(buff, queue, String)
    assert [m.data for m in queue] == [text] and buff.tell() == len(valid) - 1
    buff.write(valid[-1:])
    rospy.msg.deserialize_messages(buff, queue, String)
    assert len(queue) == 2 and buff.tell() == 0
    h = Header(frame_id="f")
    from hrc_bridge.msg import get_message_class

    stamped = get_message_class("geometry_msgs/PointStamped")(header=h)
    rospy.msg.serialize_message(io.BytesIO(), 42, stamped)
    assert stamped.header.seq == 42


def test_rospy_anymsg_and_args():
    assert rospy.AnyMsg._type == "*" and rospy.msg.AnyMsg is rospy.AnyMsg
    assert rospy.msg.args_kwds_to_message(String, (), {"data": "x"}).data == "x"
    with pytest.raises(TypeError):
        rospy.msg.args_kwds_to_message(String, ("a",), {"data": "b"})
    with pytest.raises(TypeError):
        rospy.msg.args_kwds_to_message(Header, (String("z"),), None)


def test_rospy_core_uris_and_ros_root(monkeypatch):
    assert rospy.parse_rosrpc_uri("rosrpc://localhost:1234") == ("localhost", 1234)
    for bad in ("http://localhost:1234", "rosrpc://localhost", "rosrpc://localhost:port"):
        with pytest.raises(ParameterInvalid):
            rospy.parse_rosrpc_uri(bad)
    monkeypatch.setenv("ROS_ROOT", "/opt/ros")
    assert rospy.get_ros_root() == "/opt/ros"


def test_rosgraph_and_roslib_names(tmp_path, monkeypatch):
    names = rosgraph.names
    assert names.ns_join("/a", "b") == "/a/b" and names.ns_join("~", "b") == "~b" and names.ns_join("a", "/b") == "/b"
    assert names.make_global_ns("foo") == "/foo/" and names.namespace("/a/b/c") == "/a/b/"
    assert names.resolve_name("~p", "/ns/node") == "/ns/node/p" and names.resolve_name("p", "/ns/node") == "/ns/p"
    assert names.is_legal_name("/a/b") and not names.is_legal_name("a b") and names.is_legal_base_name("a1")
    assert names.get_ros_namespace(env={"ROS_NAMESPACE": "robot"}, argv=[]) == "/robot/"
    assert names.anonymous_name("talker").startswith("talker_")
    assert roslib.names.package_resource_name("std_msgs/String") == ("std_msgs", "String")
    assert roslib.names.resource_name_base("a/b") == "b" and roslib.names.is_legal_resource_name("pkg/Type")
    assert roslib.load_manifest("anything") is None
    pkg = tmp_path / "src" / "my_pkg"
    pkg.mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>my_pkg</name></package>")
    monkeypatch.setenv("HRC_BRIDGE_PACKAGE_PATH", str(tmp_path / "src"))
    assert roslib.packages.get_pkg_dir("my_pkg") == str(pkg)
    with pytest.raises(roslib.packages.InvalidROSPkgException):
        roslib.packages.get_pkg_dir("no_such_pkg")
    assert roslib.packages.get_pkg_dir("no_such_pkg", required=False) is None
    assert roslib.message.get_message_class("std_msgs/String") is String
    assert roslib.message.get_message_class("no/Such") is None


def test_master_api_shapes(ros_graph):
    rospy.init_node("master_probe", disable_signals=True)
    pub = rospy.Publisher("/probe/out", String, queue_size=1)
    raw = rospy.get_master()
    me = rospy.get_name()
    ros_graph.wait_for(lambda: ["/probe/out", "std_msgs/String"] in raw.getPublishedTopics("/")[2], 10,
                       "the publication on the graph")
    code, msg, (pubs, subs, srvs) = raw.getSystemState()
    assert code == 1 and isinstance(msg, str) and ["/probe/out", [me]] in pubs
    assert raw.lookupNode(me)[0] == 1 and raw.lookupNode("/nobody")[:1] == [-1]
    assert raw.lookupService("/no_service")[0] == -1
    assert raw.setParam("/probe/k", 3)[0] == 1 and raw.getParam("/probe/k") == [1, "Parameter [/probe/k]", 3]
    assert raw.hasParam("/probe/k")[2] is True and raw.getParam("/probe/none")[0] == -1
    assert raw.searchParam("probe")[2] == "/probe" and "/probe/k" in raw.getParamNames()[2]
    assert raw["/probe/k"] == 3 and "/probe/k" in raw
    del raw["/probe/k"]
    with pytest.raises(KeyError):
        raw["/probe/k"]  # noqa: B018
    master = rosgraph.Master("/probe_tool")
    assert ["/probe/out", "std_msgs/String"] in master.getTopicTypes()
    with pytest.raises(rosgraph.MasterError):
        master.lookupNode("/nobody")
    with pytest.raises(AttributeError):
        master.registerPublisher  # noqa: B018 (endpoints register by existing)
    assert master.is_online()
    pub.unregister()
