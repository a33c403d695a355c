"""Parameters through ``Core`` (and without one), names and command-line remapping."""

from __future__ import annotations

import json

import pytest

from hrc_bridge import rospy
from hrc_bridge.transport import names
from hrc_bridge.transport.params import ParamTree

NODE = """
import json, sys
from hrc_bridge import rospy
rospy.init_node("worker")
print(json.dumps({
    "name": rospy.get_name(), "ns": rospy.get_namespace(),
    "chatter": rospy.resolve_name("chatter"), "private": rospy.resolve_name("~x"),
    "rate": rospy.get_param("~rate"), "global": rospy.get_param("/shared/list"),
    "relative": rospy.get_param("shared_rel", "default"),
    "search": rospy.search_param("tool"),
    "argv": rospy.myargv(),
}), flush=True)
rospy.set_param("~done", {"ok": True, "n": [1, 2.5, "x"]})
"""


def test_params_remapping_and_names_in_child(ros_graph):
    ros_graph.core.params.set("/shared/list", [1, 2, 3])
    ros_graph.core.params.set("/robots/tool", "gripper")
    child = ros_graph.python(NODE, name="worker",
                             args=["__ns:=/robots", "__name:=left", "chatter:=/remapped", "_rate:=12.5",
                                   "positional"])
    assert child.wait(20) == 0, child.stderr()
    out = json.loads(child.stdout().strip().splitlines()[-1])
    assert out["name"] == "/robots/left" and out["ns"] == "/robots/"
    assert out["chatter"] == "/remapped" and out["private"] == "/robots/left/x"
    assert out["rate"] == 12.5 and out["global"] == [1, 2, 3] and out["relative"] == "default"
    assert out["search"] == "/robots/tool"
    assert out["argv"][-1] == "positional" and not any(":=" in a for a in out["argv"])
    rospy.init_node("checker", anonymous=True)
    assert rospy.get_param("/robots/left/done") == {"ok": True, "n": [1, 2.5, "x"]}
    assert rospy.get_param("/robots/left/done/n") == [1, 2.5, "x"]
    assert rospy.get_param("/robots/left/rate") == 12.5
    assert rospy.has_param("/robots/left/done/ok") and not rospy.has_param("/nope")
    assert "/robots/left/done/ok" in rospy.get_param_names()
    rospy.delete_param("/robots/left/done")
    with pytest.raises(KeyError):
        rospy.get_param("/robots/left/done")
    with pytest.raises(KeyError):
        rospy.delete_param("/robots/left/done")
    assert rospy.get_param("/rosdistro").strip() == "noetic"


def test_params_without_server_raise_clearly(ros_graph_nocore):
    rospy.init_node("no_core", anonymous=True, argv=["_speed:=3"])
    with pytest.raises(rospy.ROSException, match="no parameter server"):
        rospy.get_param("/anything")
    with pytest.raises(rospy.ROSException, match="no parameter server"):
        rospy.set_param("/anything", 1)
    assert rospy.get_param("/anything", 5) == 5
    assert rospy.get_param("~speed") == 3  # the command line's private parameter, kept locally


def test_init_node_rules(ros_graph_nocore):
    with pytest.raises(rospy.ROSException, match=r"\[a/b\]"):
        rospy.init_node("a/b")
    with pytest.raises(rospy.ROSInitException):
        rospy.get_name()
    rospy.init_node("anon", anonymous=True, disable_signals=True)
    assert rospy.get_name().startswith("/anon_")
    rospy.init_node("anon", anonymous=True, disable_signals=True)  # same arguments: no-op
    with pytest.raises(rospy.ROSException, match="already been called"):
        rospy.init_node("other")
    hooks: list = []
    rospy.on_shutdown(lambda: hooks.append("bye"))
    rospy.signal_shutdown("test over")
    assert rospy.is_shutdown() and hooks == ["bye"]


def test_param_tree_semantics():
    tree = ParamTree()
    tree.set("/a/b", {"c": 1, "d": {"e": 2}})
    assert tree.get("/a") == {"b": {"c": 1, "d": {"e": 2}}}
    tree.set("/a/b", 5)  # a value replaces the subtree
    assert tree.get("/a/b") == 5 and tree.names() == ["/a/b"]
    tree.set("/x/y/z", 1)
    assert tree.search("/x/y/w/node", "z") == "/x/y/z"
    assert tree.search("/q", "z") is None
    assert tree.search("/x/y/w", "y/z") == "/x/y/z"
    assert tree.search("/x/y", "z") == "/x/y/z"


def test_name_resolution_rules():
    assert names.resolve_name("x", "/ns/node") == "/ns/x"
    assert names.resolve_name("~x", "/ns/node") == "/ns/node/x"
    assert names.resolve_name("/x/y/", "/ns/node") == "/x/y"
    assert names.resolve_name("x", "/ns/node", {"/ns/x": "/y"}) == "/y"
    assert names.load_mappings(["a:=b", "_p:=1", "__name:=n", "plain"]) == {"a": "b", "__name": "n"}
    assert names.load_private_params(["_p:=1", "_q:=[1, 2]", "_s:=hi"]) == {"p": 1, "q": [1, 2], "s": "hi"}
    for bad in ("a b", "1x", "a//b", "a-b"):
        with pytest.raises(rospy.ROSException, match=bad):
            names.resolve_name(bad, "/n")
    with pytest.raises(ValueError):  # also a ValueError, as rospy raises
        names.check_name("bad name")
